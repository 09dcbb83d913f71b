"""The outcome teacher (experiments.teachers.improve_tactics): its statistics, one short iteration."""

from __future__ import annotations

import json

import pytest

from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.models import model_path
from bvr_nodes.training import teacher_table as tt
from bvr_nodes.training.dataset import read_rows
from experiments.teachers import improve_tactics as it

pytestmark = [pytest.mark.unit, pytest.mark.slow]

# A launch-cue key: track, in R_max, not inside R_ne (the expert launches here).
LAUNCH = tt.teacher_key({"S_A": "Z", "S_H": "Z", "S_V": "Z", "S_D": "S", "W": "N", "S": "Y",
                         "G": "N", "F": "Y", "L": "Y", "C": "Y"}, False)


def _round(index: int, verdict: str, samples: list[tuple[str, str, float]],
           end: float = 100.0) -> dict:
    return {"index": index, "verdict": verdict, "end_time_s": end, "opponent": "expert",
            "learner": "red", "samples": [(k, m, t, False, {}) for k, m, t in samples]}


def test_returns_discount_by_time_to_the_end():
    r = _round(0, "loss", [(LAUNCH, "weapon_launch", 10.0), (LAUNCH, "weapon_launch", 100.0)])
    g = it.returns(r, half_life_s=90.0)
    assert g[1] == -1.0 and g[0] == pytest.approx(-0.5)
    assert it.returns(_round(0, "draw", [(LAUNCH, "s_maneuver", 0.0)]), 90.0) == [0.0]
    # A wasted shot costs the samples before its miss, even in a draw.
    r = {**_round(0, "draw", [(LAUNCH, "weapon_launch", 10.0), (LAUNCH, "s_maneuver", 60.0)]),
         "miss_times_s": [50.0]}
    g = it.returns(r, 90.0, miss_cost=0.1)
    assert g[0] == pytest.approx(-0.1 * 0.5 ** (40.0 / 90.0)) and g[1] == 0.0


def test_teacher_changes_only_on_a_significant_difference():
    # Holding fire (climbing expansion) wins; launching at this key loses, over 10 rounds each.
    results = []
    for i in range(10):
        results.append(_round(2 * i, "loss", [(LAUNCH, "weapon_launch", 99.0)]))
        results.append(_round(2 * i + 1, "win" if i % 5 else "draw",
                              [(LAUNCH, "climbing_expansion", 99.0)]))
    stats = it.q_stats(results, 90.0)
    assert stats[LAUNCH]["weapon_launch"].rounds == 10
    teacher, changes = it.improve_teacher({}, stats, min_rounds=8, z=1.0)
    assert teacher == {LAUNCH: "climbing_expansion"}
    assert changes[0]["from"] == "weapon_launch" and changes[0]["to"] == "climbing_expansion"
    # Too few rounds: no change.
    assert it.improve_teacher({}, stats, min_rounds=11, z=1.0)[0] == {}
    # Equal outcomes: no change, whatever the noise.
    even = [_round(i, "win" if i % 2 else "loss",
                   [(LAUNCH, "weapon_launch" if i % 4 < 2 else "climbing_expansion", 99.0)])
            for i in range(40)]
    assert it.improve_teacher({}, it.q_stats(even, 90.0), 8, 1.0)[0] == {}


def test_bad_arguments_are_one_line_errors(tmp_path, capsys):
    assert it.main(["--rounds", "1", "--out", str(tmp_path / "x")]) == 2
    assert "--rounds" in capsys.readouterr().err
    assert it.main(["--opponents", "nobody", "--out", str(tmp_path / "y")]) == 2
    assert "nobody" in capsys.readouterr().err
    assert it.main(["--start", str(tmp_path / "missing.bif"), "--out", str(tmp_path / "z")]) == 2


def test_one_short_iteration_end_to_end(tmp_path):
    """Real rounds (JSBSim, the actor, the shipped network), a real pgmpy fit, the dataset
    readable by bvr-train-tactics."""
    out = tmp_path / "improve"
    summary = it.improve(out, model_path("tactics.bif"), iterations=1, rounds=4,
                         holdout_rounds=2, holdout=["disciplined"], epsilon=0.5, hold_s=5.0,
                         min_rounds=2, workers=1, max_time_s=40.0)
    assert sum(sum(r.values()) for r in summary["iterations"][0]["record"].values()) == 4
    assert sum(summary["holdout_record"]["disciplined"].values()) == 2
    rows = read_rows(out / "dataset" / "dataset.csv")
    assert {r["split"] for r in rows} == {"train", "test"}
    assert all(r["expert_maneuver"] for r in rows) and {r["inside_r_ne"] for r in rows} <= {"0", "1"}
    explored = [r for r in rows if r["flown_maneuver"] != r["expert_maneuver"]]
    assert explored  # epsilon 0.5: the learner flew other maneuvers than its teacher's
    tables = TacticTables.load(out / "iter_0" / "network.bif")
    assert tables.metadata["dataset"]["labeller"] == "outcome_teacher"
    assert tables.metadata["ece"]["full"] is not None
    teacher = json.loads((out / "teacher.json").read_text())
    assert teacher["format"] == "bvr_nodes.tactic_teacher"
    # A rerun with the same settings reads the rounds back instead of flying them.
    again = it.improve(out, model_path("tactics.bif"), iterations=1, rounds=4,
                       holdout_rounds=2, holdout=["disciplined"], epsilon=0.5, hold_s=5.0,
                       min_rounds=2, workers=1, max_time_s=40.0)
    assert again["iterations"][0]["record"] == summary["iterations"][0]["record"]
    assert again["holdout_record"] == summary["holdout_record"]


def test_round_cache_is_keyed_on_the_scenario_content(tmp_path, monkeypatch):
    """A changed scenario (e.g. full fuel by default) must fly again, not reuse rounds
    cached under the same file name."""
    import dataclasses

    from bvr_nodes.core.common.config import load_scenario
    from bvr_nodes.models import default_actor_path
    from bvr_nodes.paths import share_path

    flown = []
    monkeypatch.setattr(it, "_fly", lambda jobs, *a: flown.append(len(jobs)) or [
        {"index": j.index, "samples": []} for j in jobs])
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    lighter = dataclasses.replace(base, aircraft=tuple(
        dataclasses.replace(a, fuel_fraction=0.5) for a in base.aircraft))

    def jobs(scenario):
        return [it.RoundJob(0, 1, "red", "expert", model_path("tactics.bif"), 0.0, 5.0,
                            scenario, 40.0, default_actor_path())]

    cache = tmp_path / "rounds.json.gz"
    it._resume_or_fly(cache, jobs(base), 1, None, "t", False)
    it._resume_or_fly(cache, jobs(base), 1, None, "t", False)
    assert flown == [1]  # the same scenario: read back
    it._resume_or_fly(cache, jobs(lighter), 1, None, "t", False)
    assert flown == [1, 1]  # another fuel load: flown again
