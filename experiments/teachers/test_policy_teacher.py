"""bvr-policy-teacher: whole-policy candidates in paired rounds, and one real (short) run."""

from __future__ import annotations

import dataclasses
import json

import pytest

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.tactics.tactic_tables import TacticTables, is_network_file
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.paths import share_path
from bvr_nodes.training import teacher_table as tt
from bvr_nodes.training.dataset import read_rows
from experiments.teachers import improve_tactics as it
from experiments.teachers import policy_teacher as pt

pytestmark = [pytest.mark.unit, pytest.mark.slow]

NEAR = "P|Z|Z|S|N|Y|N|Y|N|Y"  # a near track behind the target, no shot: the expert weaves


def _r(verdict: str, samples=(), keys=()) -> dict:
    return {"verdict": verdict, "samples": list(samples), "keys_seen": list(keys)}


def test_the_paired_difference_counts_every_round_of_the_set():
    base = [_r("draw"), _r("draw"), _r("loss"), _r("win")]
    p = pt.paired(base, {0: _r("win"), 2: _r("win")})
    assert p.delta == pytest.approx(0.75) and p.flown == 2  # (1 + 0 + 2 + 0) / 4
    assert p.se == pytest.approx(0.4787, abs=1e-4)
    assert pt.paired(base, {}).delta == 0.0


def test_per_opponent_differences_and_the_worst_served_opponent():
    base = [{**_r("draw"), "opponent": "expert"}, {**_r("loss"), "opponent": "expert"},
            {**_r("win"), "opponent": "self"}, {**_r("draw"), "opponent": "self"}]
    changed = {1: _r("win"), 2: _r("loss")}
    per = pt.paired_by_opponent(base, changed)
    assert list(per) == ["expert", "self"]
    assert per["expert"].delta == pytest.approx(1.0) and per["expert"].flown == 1
    assert per["self"].delta == pytest.approx(-1.0)
    assert pt.paired(base, changed).delta == pytest.approx(0.0)  # pooled, it hides the loss
    assert pt.worst_z_of(per) == pytest.approx(-1.0)  # (−1) / (SE 1)
    assert pt.worst_z_of(pt.paired_by_opponent(base, {})) == 0.0


def test_candidates_are_the_keys_of_most_time_in_rounds_not_won():
    s = [(f"{NEAR}|0", "s_maneuver", 1.0, False, {})] * 5
    s += [("||||N|N|N|Y|N|Y|0", "s_maneuver", 1.0, False, {})] * 3
    base = [_r("draw", s), _r("win", [("Z|Z|Z|S|N|Y|N|Y|Y|Y|1", "weapon_launch", 1.0, False, {})])]
    assert pt.time_in_unwon(base) == {NEAR: 5.0, "||||N|N|N|Y|N|Y": 3.0}
    assert pt.candidates_of(base, {}, set(), 1) == [(NEAR, 5.0)]
    assert pt.candidates_of(base, {}, {NEAR}, 3) == [("||||N|N|N|Y|N|Y", 3.0)]
    assert pt.candidates_of(base, {NEAR: "climbing_expansion"}, set(), 3)[0][0] != NEAR


def test_the_teacher_is_written_for_both_values_of_the_rne_flag():
    assert pt.label({}, NEAR) == "s_maneuver"
    assert pt.label({NEAR: "climbing_expansion"}, NEAR) == "climbing_expansion"
    full = pt.full_keys({NEAR: "climbing_expansion"})
    assert full == {f"{NEAR}|0": "climbing_expansion", f"{NEAR}|1": "climbing_expansion"}
    assert tt.teacher_label(full, f"{NEAR}|1") == "climbing_expansion"


def test_the_network_check_keeps_self_on_the_start_network():
    scenario = load_scenario(share_path("config", "scenario_default.yaml"))
    jobs = pt.round_jobs(0, 2, 600, ("expert", "self"), "start.bif", scenario, 60.0, "a.pt")
    checked = pt.fitted_jobs(jobs, "fitted.bif", "start.bif")
    assert {j.network for j in checked} == {"fitted.bif"}
    assert {j.opponent: j.opponent_network for j in checked} == {"expert": None,
                                                                "self": "start.bif"}
    assert [dataclasses.replace(j, network="start.bif", opponent_network=None)
            for j in checked] == jobs


def test_an_override_decides_its_key_and_leaves_a_round_that_never_met_it_alone():
    scenario = load_scenario(share_path("config", "scenario_default.yaml"))
    job = it.RoundJob(0, 7, "red", "expert", model_path("tactics.bif"), 0.0, 10.0, scenario,
                      60.0, default_actor_path())
    base = it.play(job)
    assert base["keys_seen"] and all(tt.parent_key(k) in base["keys_seen"]
                                     for k, *_ in base["samples"])
    # The key the learner spends most time in, decided by another maneuver.
    key = max(pt.time_in_unwon([{**base, "verdict": "draw"}]).items(), key=lambda kv: kv[1])[0]
    other = next(m for m in ("tail_escape", "directional_attack") if m != pt.label({}, key))
    changed = it.play(dataclasses.replace(job, overrides=((key, other),)))
    flown = [m for k, m, *_ in changed["samples"] if tt.parent_key(k) == key]
    assert flown and set(flown) == {other}
    # A key the round never met: the same round, sample for sample.
    unmet = "N|P|N|L|Y|Y|Y|N|Y|Y"
    assert unmet not in base["keys_seen"]
    same = it.play(dataclasses.replace(job, overrides=((unmet, "tail_escape"),)))
    assert [s[:3] for s in same["samples"]] == [s[:3] for s in base["samples"]]
    assert same["verdict"] == base["verdict"]


def test_a_past_network_is_a_seat_flown_as_its_metadata_says(tmp_path):
    """A league opponent: the opponent names a fitted network file; a network that does not
    load is a one-line error naming it."""
    scenario = load_scenario(share_path("config", "scenario_default.yaml"))
    league = model_path("tactics.bif")
    assert is_network_file(league) and not is_network_file("self")
    it.check_seats(league, [league, "expert"])
    job = it.RoundJob(0, 7, "red", league, league, 0.0, 10.0, scenario, 40.0,
                      default_actor_path())
    as_self = it.play(dataclasses.replace(job, opponent="self"))
    # The shipped network's metadata says it flies with the disengage and the keep-in, as
    # ``self`` is flown: the same round, step for step.
    assert it.play(job)["samples"] == as_self["samples"]
    bad = tmp_path / "broken.bif"
    bad.write_text("not a network")
    with pytest.raises(it.ConfigError, match="broken"):
        it.check_seats(league, [str(bad)])
    with pytest.raises(it.ConfigError, match="nobody"):
        it.check_seats(league, ["nobody"])


def test_one_short_run_end_to_end(tmp_path, capsys):
    out = tmp_path / "pt"
    args = ["--games", "2", "--max-time", "60", "--keys", "1", "--iterations", "1",
            "--opponents", "expert", "--holdout", "disciplined", "--holdout-rounds", "2",
            "--z", "0", "--z-confirm", "-10", "--worst-z", "-10", "--workers", "1",
            "--out", str(out), "--no-progress"]
    assert pt.main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    report = json.loads((out / "report.json").read_text())
    assert len(report) == 1 and len(report[0]["candidates"]) == 5  # one key, five maneuvers
    assert summary["settings"]["worst_z"] == -10.0
    assert all(set(c["by_opponent"]) == {"expert"} for c in report[0]["candidates"])
    assert "### Iteration 0" in (out / "report.md").read_text()
    teacher = tt.load_teacher(out / "teacher.json")
    assert len(teacher) == 2 * len(summary["teacher"])
    rows = read_rows(out / "dataset" / "dataset.csv")
    assert {r["split"] for r in rows} == {"train", "test"}
    assert all(r["expert_maneuver"] == tt.teacher_label(teacher, tt.row_key(r)) for r in rows)
    assert TacticTables.load(out / "network.bif").metadata["dataset"]["labeller"] == "outcome_teacher"
    check = summary["network_check"]
    assert check["rounds"] == 8 and 0 <= check["rounds_with_the_teachers_outcome"] <= 8
    # A rerun reads every round back (same summary, nothing flown).
    assert pt.main(args) == 0
    assert json.loads((out / "summary.json").read_text())["final_record"] == summary["final_record"]
    capsys.readouterr()
    assert pt.main(["--games", "1", "--out", str(tmp_path / "x")]) == 2
    assert "--games" in capsys.readouterr().err
    assert pt.main(["--confirm-seed", "600", "--out", str(tmp_path / "x")]) == 2
    assert "--confirm-seed" in capsys.readouterr().err
