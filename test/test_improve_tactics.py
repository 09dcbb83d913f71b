"""bvr-improve-tactics: the outcome teacher's statistics and one real (short) iteration."""

from __future__ import annotations

import csv
import json
import math
from collections import Counter

import numpy as np
import pytest

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics.maneuvers import ManeuverConfig
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.models import model_path
from bvr_nodes.training import improve_tactics as it
from bvr_nodes.training.dataset import read_rows
from bvr_nodes.training.train_tactics import calibration

pytestmark = [pytest.mark.unit, pytest.mark.slow]

# A launch-cue key: track, in R_max, not inside R_ne (the expert launches here).
LAUNCH = it.teacher_key({"S_A": "Z", "S_H": "Z", "S_V": "Z", "S_D": "S", "W": "N", "S": "Y",
                         "G": "N", "F": "Y", "L": "Y", "C": "Y"}, False)


def _round(index: int, verdict: str, samples: list[tuple[str, str, float]],
           end: float = 100.0) -> dict:
    return {"index": index, "verdict": verdict, "end_time_s": end, "opponent": "expert",
            "learner": "red", "samples": [(k, m, t, False, {}) for k, m, t in samples]}


def test_key_round_trip_and_expert_label():
    states = it.key_states(LAUNCH)
    assert states["L"] == "Y" and states["S_D"] == "S" and LAUNCH.endswith("|0")
    assert it.expert_label(LAUNCH) == "weapon_launch"
    no_track = it.teacher_key({v: None for v in fuzzy.VARIABLES}, False)
    assert it.key_states(no_track) == {v: None for v in fuzzy.VARIABLES}


def test_a_key_of_the_papers_nine_states_stands_for_both_values_of_c(tmp_path):
    """Teachers written before the contact parent C existed still load, for C = Y and N."""
    old = "Z|Z|Z|L|N|Y|N|Y|N"
    assert it.expand_key(f"{old}|0") == [f"{old}|Y|0", f"{old}|N|0"]
    assert it.expand_key(old, flagged=False) == [f"{old}|Y", f"{old}|N"]
    assert it.expand_key(f"{old}|Y|0") == [f"{old}|Y|0"]
    teacher = tmp_path / "teacher.json"
    teacher.write_text(json.dumps({"format": it.TEACHER_FORMAT,
                                   "overrides": {f"{old}|1": "s_maneuver"}}))
    assert it.load_teacher(teacher) == {f"{old}|Y|1": "s_maneuver", f"{old}|N|1": "s_maneuver"}
    # Without C the expert reads a key as before C existed (no track: the search).
    assert it.expert_label("||||N|N|N|Y|N||0") == "s_maneuver"
    assert it.expert_label("||||N|N|N|Y|N|N|0") == "directional_attack"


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


def test_calibration_bins_and_ece():
    top = np.array([0.95, 0.95, 0.55, 0.55])
    correct = np.array([True, True, True, False])
    c = calibration(top, correct, np.where(correct, top, 0.1))
    assert c["ece"] == pytest.approx(0.5 * 0.05 + 0.5 * 0.05)
    assert [b[2] for b in c["bins"]] == [2, 2]
    assert c["accuracy"] == 0.75 and math.isfinite(c["nll"])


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


def test_reliability_diagram_of_the_shipped_network(tmp_path, capsys):
    from bvr_nodes.analysis import calibration as cal

    png = tmp_path / "rel.png"
    assert cal.main([model_path("tactics.json"), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.json"
    bad.write_text('{"evaluation": {}}')
    assert cal.main([str(bad), "--out", str(png)]) == 2
    assert "no calibration" in capsys.readouterr().err


def test_train_tactics_records_how_the_network_flies(tmp_path, capsys):
    """The network's metadata says whether it flies with the disengage and the keep-in: as the
    dataset's labels were flown, or as the command line says."""
    from bvr_nodes.training import train_tactics

    out = tmp_path / "improve"
    it.improve(out, model_path("tactics.bif"), iterations=1, rounds=2, holdout_rounds=2,
               holdout=["defensive"], epsilon=0.0, min_rounds=2, workers=1, max_time_s=20.0)
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "a")]) == 0
    meta = json.loads((tmp_path / "a.json").read_text())
    assert meta["disengage_when_empty"] is True and meta["keep_in_area"] is True
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "b"),
                               "--no-keep-in-area"]) == 0
    assert json.loads((tmp_path / "b.json").read_text())["keep_in_area"] is False
    # The maneuver parameters it is to be flown with travel in the metadata to the Tactician.
    flies = tmp_path / "flies.yaml"
    flies.write_text("fire_zone: 0.5\nescape_offset_rad: 1.5\n")
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "c"),
                               "--maneuver-config", str(flies)]) == 0
    assert json.loads((tmp_path / "c.json").read_text())["maneuvers"] == {
        "fire_zone": 0.5, "escape_offset_rad": 1.5}
    ai = Tactician.from_network(tmp_path / "c.bif")
    assert ai.config.fire_zone == 0.5 and ai.config.escape_offset_rad == 1.5
    # Unset, it is as the learner flew: the start network's parameters (the shipped AI's).
    start = TacticTables.load(model_path("tactics.bif")).metadata.get("maneuvers") or {}
    assert meta.get("maneuvers", {}) == start
    assert Tactician.from_network(tmp_path / "a.bif").config == ManeuverConfig.from_dict(start)
    flies.write_text("fire_zone: 2.0\n")
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "d"),
                               "--maneuver-config", str(flies)]) == 2
    assert not (tmp_path / "d.json").exists()
    # --teacher relabels every row by its key before the fit: an override for every key seen
    # makes the network's labels that override, and the metadata names the table.
    rows = read_rows(out / "dataset" / "dataset.csv")
    keys = sorted({it.row_key(r) for r in rows})
    table = {k: ("tail_escape" if it.expert_label(k) != "tail_escape" else "s_maneuver")
             for k in keys}
    tfile = tmp_path / "teacher.json"
    tfile.write_text(json.dumps({"format": it.TEACHER_FORMAT, "overrides": table}))
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "e"),
                               "--teacher", str(tfile)]) == 0
    relabelled = json.loads((tmp_path / "e.json").read_text())
    assert relabelled["teacher_overrides"] == table
    support = relabelled["evaluation"]["train_full"]["support"]
    assert sum(support.values()) == relabelled["train_rows"]
    assert {m for m, n in support.items() if n} <= {"tail_escape", "s_maneuver"}
    # Bad teachers and an expert dataset (no inside_r_ne) are one-line errors, nothing written.
    tfile.write_text(json.dumps({"format": it.TEACHER_FORMAT, "overrides": {keys[0]: "loop"}}))
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    tfile.write_text(json.dumps({"format": it.TEACHER_FORMAT, "overrides": {"Z|Z": "s_maneuver"}}))
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    tfile.write_text("{not json")
    assert train_tactics.main(["--dataset", str(out / "dataset"), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    assert not (tmp_path / "f.json").exists()
    plain = tmp_path / "plain"
    plain.mkdir()
    with open(plain / "dataset.csv", "w", newline="") as fh:
        names = [c for c in rows[0] if c != "inside_r_ne"]
        writer = csv.DictWriter(fh, fieldnames=names, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    (plain / "dataset.json").write_text((out / "dataset" / "dataset.json").read_text())
    # Without the R_ne flag a teacher that decides a key by it cannot relabel the rows ...
    original = [r for r in rows if r["split"] == "train"]
    one = Counter(it.row_key(r) for r in original).most_common(1)[0][0]
    tfile.write_text(json.dumps({"format": it.TEACHER_FORMAT,
                                 "overrides": {one: table[one]}}))
    capsys.readouterr()
    assert train_tactics.main(["--dataset", str(plain), "--out", str(tmp_path / "g"),
                               "--teacher", str(tfile)]) == 2
    assert "inside_r_ne" in capsys.readouterr().err and not (tmp_path / "g.json").exists()
    # ... one keyed on what the network sees (bvr-policy-teacher's) relabels its rows only.
    parent = it.parent_key(one)
    tfile.write_text(json.dumps({"format": it.TEACHER_FORMAT, "overrides": {
        f"{parent}|0": table[one], f"{parent}|1": table[one]}}))
    assert train_tactics.main(["--dataset", str(plain), "--out", str(tmp_path / "g"),
                               "--teacher", str(tfile)]) == 0
    plain_fit = json.loads((tmp_path / "g.json").read_text())["evaluation"]["train_full"]
    moved = sum(it.parent_key(it.row_key(r)) == parent and r["expert_maneuver"] != table[one]
                for r in original)
    assert moved > 0
    assert plain_fit["support"][table[one]] == moved + sum(r["expert_maneuver"] == table[one]
                                                           for r in original)
    # A dataset written before the contact parent C existed fits the paper's nine parents.
    nine = tmp_path / "nine"
    nine.mkdir()
    with open(nine / "dataset.csv", "w", newline="") as fh:
        names = [c for c in rows[0] if c != "C" and not c.startswith("mu_C_")]
        writer = csv.DictWriter(fh, fieldnames=names, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    (nine / "dataset.json").write_text((out / "dataset" / "dataset.json").read_text())
    assert train_tactics.main(["--dataset", str(nine), "--out", str(tmp_path / "h")]) == 0
    assert TacticTables.load(tmp_path / "h.bif").variables == fuzzy.PAPER_VARIABLES


def test_round_cache_is_keyed_on_the_scenario_content(tmp_path, monkeypatch):
    """A changed scenario (e.g. full fuel by default) must fly again, not reuse rounds
    cached under the same file name."""
    import dataclasses

    from bvr_nodes.core.common.config import load_scenario
    from bvr_nodes.models import default_actor_path
    from bvr_nodes.nodes import share_path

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
