"""bvr-rollout-teacher: the paired lookahead teacher's arithmetic and one real (short) run."""

from __future__ import annotations

import dataclasses
import json
import shutil

import pytest

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.paths import share_path
from bvr_nodes.training import teacher_table as tt
from bvr_nodes.training.dataset import read_rows
from experiments.teachers import improve_tactics as it
from experiments.teachers import rollout_teacher as rt

pytestmark = [pytest.mark.unit, pytest.mark.slow]

LAUNCH = tt.teacher_key({"S_A": "Z", "S_H": "Z", "S_V": "Z", "S_D": "S", "W": "N", "S": "Y",
                         "G": "N", "F": "Y", "L": "Y"}, False)


def _result(verdict: str, end: float, misses: tuple[float, ...] = ()) -> dict:
    return {"verdict": verdict, "end_time_s": end, "miss_times_s": list(misses)}


def test_value_counts_only_what_happens_inside_the_horizon():
    assert rt.value_from(_result("win", 190.0), 100.0, 180.0, 90.0, 0.1) == pytest.approx(0.5)
    assert rt.value_from(_result("loss", 100.0), 100.0, 180.0, 90.0, 0.1) == -1.0
    # Decided after the horizon: no outcome; a miss inside it still costs, one after it not.
    assert rt.value_from(_result("win", 400.0, (190.0, 390.0)), 100.0, 180.0, 90.0,
                         0.1) == pytest.approx(-0.05)
    assert rt.value_from(_result("draw", 600.0), 0.0, 180.0, 90.0, 0.1) == 0.0


def test_teacher_needs_points_and_a_significant_positive_advantage():
    pts = [(0, 10.0, LAUNCH, "weapon_launch")] * 10
    alts = [["climbing_expansion", "s_maneuver"]] * 10
    base = [_result("draw", 600.0)]
    # Climbing expansion wins in 8 of 10 points; the S maneuver changes nothing.
    branches = []
    for i in range(10):
        branches += [_result("win" if i < 8 else "draw", 100.0), _result("draw", 190.0)]
    adv = rt.advantages(base, pts, branches, alts, 180.0, 90.0, 0.1)
    assert adv[LAUNCH]["climbing_expansion"].points == 10
    assert adv[LAUNCH]["s_maneuver"].mean == 0.0
    assert rt.teacher_from(adv, min_points=8, z=2.0) == {LAUNCH: "climbing_expansion"}
    assert rt.teacher_from(adv, min_points=11, z=2.0) == {}  # too few points
    # A loss-making alternative never replaces the expert, whatever its spread.
    worse = [_result("loss", 100.0) for _ in range(20)]
    assert rt.teacher_from(rt.advantages(base, pts, worse, alts, 180.0, 90.0, 0.0), 8, 0.0) == {}


def test_decision_points_are_seeded_and_on_the_experts_own_choice():
    samples = [(LAUNCH, "weapon_launch", float(t), False, {}) for t in range(50)]
    samples += [(LAUNCH, "s_maneuver", 60.0, False, {}), (LAUNCH, "weapon_launch", 70.0, True, {})]
    results = [{"samples": samples}]
    a = rt.decision_points(results, 4, 3, 600.0, 10.0)
    assert a == rt.decision_points(results, 4, 3, 600.0, 10.0) and len(a) == 4
    assert all(m == "weapon_launch" and t < 50 for _i, t, _k, m in a)
    assert len(rt.decision_points(results, 100, 3, 600.0, 10.0)) == 50


def test_a_branch_is_the_same_round_until_its_point():
    """The simulator is deterministic: the branch's samples before its point are the base's."""
    scenario = load_scenario(share_path("config", "scenario_default.yaml"))
    job = it.RoundJob(0, 7, "red", "expert", model_path("tactics.bif"), 0.0, 10.0, scenario,
                      90.0, default_actor_path())
    base = it.play(job)
    t = base["samples"][40][2]
    m = next(n for n in ("tail_escape", "climbing_expansion") if n != base["samples"][40][1])
    branch = it.play(dataclasses.replace(job, branch=(t, m)))
    before = [s[:3] for s in base["samples"] if s[2] < t]
    assert before and before == [s[:3] for s in branch["samples"] if s[2] < t]
    assert [s[1] for s in branch["samples"] if t <= s[2] < t + 10.0] == [m] * 10


def test_one_short_run_end_to_end(tmp_path, capsys):
    out = tmp_path / "rt"
    assert rt.main(["--rounds", "2", "--points", "1", "--horizon-s", "40", "--max-time", "80",
                    "--holdout-rounds", "2", "--holdout", "disciplined", "--min-points", "2",
                    "--workers", "1", "--out", str(out), "--no-progress"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["points"] == 2 and summary["branches"] == 10
    teacher = tt.load_teacher(out / "teacher.json")
    assert len(teacher) == summary["teacher_overrides"]
    rows = read_rows(out / "dataset" / "dataset.csv")
    assert {r["split"] for r in rows} == {"train", "test"}
    assert all(r["expert_maneuver"] == tt.teacher_label(teacher, tt.row_key(r)) for r in rows)
    assert TacticTables.load(out / "network.bif").metadata["dataset"]["labeller"] == "outcome_teacher"
    # Again from the cached rounds, the network fitted on another dataset relabelled by T.
    other = tmp_path / "other"
    shutil.copytree(out / "dataset", other)
    args = ["--rounds", "2", "--points", "1", "--horizon-s", "40", "--max-time", "80",
            "--holdout-rounds", "2", "--holdout", "disciplined", "--min-points", "2",
            "--workers", "1", "--out", str(out), "--no-progress"]
    assert rt.main([*args, "--fit-dataset", str(other)]) == 0
    meta = TacticTables.load(out / "network.bif").metadata
    assert meta["teacher_overrides"] == teacher
    capsys.readouterr()
    assert rt.main([*args, "--fit-dataset", str(tmp_path / "nowhere")]) == 2
    assert "--fit-dataset" in capsys.readouterr().err
    assert rt.main(["--rounds", "1", "--out", str(tmp_path / "x")]) == 2
    assert "--rounds" in capsys.readouterr().err
