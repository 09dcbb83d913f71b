"""``experiments.teachers.rollout_teacher``: a tactic teacher from simulated lookahead, and the network fitted to it.

The outcome teacher of ``improve_tactics`` compares maneuvers across *different* rounds
(whatever else happened in them), so its Q values are noisy and confounded; in sessions 5–8
its changes did not pay in paired tournaments. This teacher compares them in the *same*
situation. The in-process runner is deterministic, so a round flown again is the same round
until the learner does something else: at a decision point, the round is flown once more for
each other maneuver, forced for ``--hold-s``, and the outcomes are compared pairwise.

| step | what |
| --- | --- |
| 1 | fly ``--rounds`` base rounds: the learner flies the ``--start`` network greedily against ``--opponents`` (cycled; each geometry in both colours) |
| 2 | pick ``--points`` decision points per round at random (seeded) among the learner's samples where it flew its teacher's maneuver (the expert's label for the key) |
| 3 | at each point fly the round again once per other maneuver: forced from the point for ``--hold-s``, then the network again, until the point + ``--horizon-s`` |
| 4 | advantage A(point, m) = V(branch m) − V(base); V = the value from the point: ± 0.5^(time to the outcome / ``--half-life-s``) if the round is decided before the horizon (+ won, − lost), minus ``--miss-cost`` × 0.5^(…) per own missile that missed before it |
| 5 | teacher T(key) = the maneuver of largest mean A where that mean exceeds ``--z`` standard errors, over ≥ ``--min-points`` points; elsewhere the expert |
| 6 | relabel every base sample with T and fit the paper's network (``bvr-train-tactics``' fit; test split: greedy rounds of the start network against ``--holdout`` opponents) |

The base rounds see only the configurations the learner meets greedily: 160 rounds (54,009
rows) left 670 of the 1,728 full configurations to the prior, and the network fitted on them
flew worse than its start (results/teachers). ``--fit-dataset DIR`` fits on a larger
``improve_tactics`` dataset of the same learner instead (its exploration covers more),
relabelled by T as ``bvr-train-tactics --teacher`` does; the rollout's own dataset is still
written.

The key is :func:`~bvr_nodes.training.teacher_table.teacher_key`'s (the ten hard states and
whether the track is inside R_ne). Outputs (``--out DIR``): ``teacher.json`` (the
``improve_tactics`` format, so ``bvr-train-tactics --teacher`` reads it),
``advantages.json`` (per key and maneuver: mean A, its standard error, points), ``dataset/``,
``network.*``, ``summary.json``, and the rounds (``base_rounds.json.gz``,
``branch_rounds.json.gz``, ``holdout_rounds.json.gz``: a rerun with the same settings reads
them back).

Usage: ``.venv/bin/python -m experiments.teachers.rollout_teacher [--rounds 160] [--points 4] [--hold-s 10] [--horizon-s 180]
[--workers 2] [--out runs/rollout_teacher]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.models import model_path
from bvr_nodes.training import teacher_table as tt
from experiments.teachers import improve_tactics as it

TRAIN_OPPONENTS: tuple[str, ...] = ("expert", "aggressive")


def value_from(result: Mapping[str, Any], t_s: float, horizon_s: float, half_life_s: float,
               miss_cost: float) -> float:
    """V of a round from sim time ``t_s`` (module table, step 4)."""
    end = float(result["end_time_s"])
    v = 0.0
    if end <= t_s + horizon_s + 1e-6:
        v = it.SIGN[result["verdict"]] * 0.5 ** ((end - t_s) / half_life_s)
    for tm in result.get("miss_times_s", ()):
        if t_s <= tm <= t_s + horizon_s:
            v -= miss_cost * 0.5 ** ((tm - t_s) / half_life_s)
    return v


def decision_points(results: Sequence[Mapping[str, Any]], points: int, seed: int,
                    max_time_s: float, hold_s: float) -> list[tuple[int, float, str, str]]:
    """``(round position, time_s, key, maneuver flown)`` per chosen point (module table, step 2)."""
    rng = np.random.default_rng(seed)
    out = []
    for i, r in enumerate(results):
        ok = [(t, key, m) for key, m, t, exploring, _row in r["samples"]
              if not exploring and m == tt.expert_label(key) and t + hold_s < max_time_s]
        for j in sorted(rng.choice(len(ok), size=min(points, len(ok)), replace=False)):
            t, key, m = ok[int(j)]
            out.append((i, float(t), key, m))
    return out


@dataclasses.dataclass(frozen=True)
class Advantage:
    """Mean advantage of one (key, maneuver) over the points it was tried at."""

    mean: float
    se: float
    points: int


def advantages(base: Sequence[Mapping[str, Any]], pts: Sequence[tuple[int, float, str, str]],
               branches: Sequence[Mapping[str, Any]], alternatives: Sequence[Sequence[str]],
               horizon_s: float, half_life_s: float, miss_cost: float
               ) -> dict[str, dict[str, Advantage]]:
    """key → maneuver → :class:`Advantage` (``branches`` in the order of the points and, per
    point, its ``alternatives``)."""
    per: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    k = 0
    for (i, t, key, _m0), alts in zip(pts, alternatives):
        v0 = value_from(base[i], t, horizon_s, half_life_s, miss_cost)
        for m in alts:
            per[key][m].append(value_from(branches[k], t, horizon_s, half_life_s, miss_cost) - v0)
            k += 1
    out: dict[str, dict[str, Advantage]] = {}
    for key, by_m in per.items():
        out[key] = {}
        for m, a in by_m.items():
            n = len(a)
            se = float(np.std(a, ddof=1) / math.sqrt(n)) if n > 1 else math.inf
            out[key][m] = Advantage(float(np.mean(a)), se, n)
    return out


def teacher_from(adv: Mapping[str, Mapping[str, Advantage]], min_points: int, z: float
                 ) -> dict[str, str]:
    """T (module table, step 5): key → maneuver where it differs from the expert."""
    teacher = {}
    for key, by_m in sorted(adv.items()):
        seen = {m: a for m, a in by_m.items() if a.points >= min_points}
        if not seen:
            continue
        best = max(seen, key=lambda m: seen[m].mean)
        a = seen[best]
        if a.mean > 0.0 and a.mean > z * a.se:
            teacher[key] = best
    return teacher


def rollout(out: str | Path, start: str, rounds: int = 160, points: int = 4,
            hold_s: float = 10.0, horizon_s: float = 180.0, half_life_s: float = 90.0,
            miss_cost: float = 0.1, min_points: int = 8, z: float = 2.0,
            opponents: Sequence[str] = TRAIN_OPPONENTS,
            holdout: Sequence[str] = it.HOLDOUT_OPPONENTS, holdout_rounds: int = 50,
            seed: int = 20_000, workers: int = 2, ray: str | None = None,
            max_time_s: float = 600.0, scenario: str | None = None,
            actor_model: str | None = None, progress: bool = False,
            fit_dataset: str | None = None, command: str = "") -> dict[str, Any]:
    """Run the module table; returns the summary written to ``summary.json``."""
    from bvr_nodes.training.train_tactics import train  # pgmpy: only here

    it.check_ranges((("--rounds", rounds, 2, 100_000), ("--points", points, 1, 1000),
                     ("--hold-s", hold_s, 0.2, 600.0), ("--horizon-s", horizon_s, 1.0, 3600.0),
                     ("--half-life-s", half_life_s, 1.0, 3600.0),
                     ("--miss-cost", miss_cost, 0.0, 10.0),
                     ("--min-points", min_points, 2, 100_000), ("--z", z, 0.0, 10.0),
                     ("--holdout-rounds", holdout_rounds, 2, 100_000),
                     ("--workers", workers, 1, 256)))
    actor_model, base_scenario, flies = it.teacher_inputs(
        start, (*opponents, *holdout), fit_dataset, actor_model, scenario)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    settings = {"command": command, "start": str(start), "rounds": rounds, "points": points,
                "hold_s": hold_s, "horizon_s": horizon_s, "half_life_s": half_life_s,
                "miss_cost": miss_cost, "min_points": min_points, "z": z,
                "opponents": list(opponents), "holdout": list(holdout),
                "holdout_rounds": holdout_rounds, "seed": seed, "max_time_s": max_time_s,
                "actor_model": actor_model, "maneuver_config": flies,
                "fit_dataset": fit_dataset,
                "scenario": scenario or "config/scenario_default.yaml (package default)"}
    jobs = it._jobs(0, rounds, seed, opponents, str(start), 0.0, hold_s, base_scenario,
                    max_time_s, actor_model)
    base = it._resume_or_fly(out / "base_rounds.json.gz", jobs, workers, ray, "base rounds",
                             progress)
    pts = decision_points(base, points, seed, max_time_s, hold_s)
    alternatives = [[m for m in MANEUVER_NAMES if m != m0] for _i, _t, _k, m0 in pts]
    branch_jobs = [dataclasses.replace(jobs[i], branch=(t, m),
                                       max_time_s=min(max_time_s, t + horizon_s))
                   for (i, t, _k, _m0), alts in zip(pts, alternatives) for m in alts]
    branches = it._resume_or_fly(out / "branch_rounds.json.gz", branch_jobs, workers, ray,
                                 "branches", progress)
    adv = advantages(base, pts, branches, alternatives, horizon_s, half_life_s, miss_cost)
    teacher = teacher_from(adv, min_points, z)
    hold_jobs = []
    for k, opp in enumerate(holdout):
        hold_jobs += it._jobs(rounds + len(hold_jobs), holdout_rounds,
                              seed + 500_000 + k * holdout_rounds, [opp], str(start), 0.0,
                              hold_s, base_scenario, max_time_s, actor_model)
    held = it._resume_or_fly(out / "holdout_rounds.json.gz", hold_jobs, workers, ray,
                             "held-out rounds", progress)
    summary = {"settings": settings, "base_record": it.record(base),
               "holdout_record": it.record(held), "points": len(pts),
               "branches": len(branch_jobs), "keys_tried": len(adv),
               "teacher_overrides": len(teacher),
               "overrides": [{"key": k, "expert": tt.expert_label(k), "teacher": m,
                              "advantage": dataclasses.asdict(adv[k][m])}
                             for k, m in sorted(teacher.items())],
               "wall_time_s": round(time.perf_counter() - t0, 1)}
    it.write_dataset(out / "dataset", base, held, teacher, half_life_s, miss_cost,
                     {"settings": settings, "summary": summary}, flies)
    train(out / "dataset" if fit_dataset is None else fit_dataset, out / "network",
          command=command, teacher=None if fit_dataset is None else teacher)
    tt.save_teacher(out / "teacher.json", teacher)
    (out / "advantages.json").write_text(json.dumps(
        {k: {m: dataclasses.asdict(a) for m, a in sorted(by_m.items())}
         for k, by_m in sorted(adv.items())}, indent=1) + "\n", encoding="utf-8")
    summary["wall_time_s"] = round(time.perf_counter() - t0, 1)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="experiments.teachers.rollout_teacher", description=__doc__.split("\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--start", default=model_path("tactics.bif"),
                   help="the learner's network (fitted to the expert dataset)")
    p.add_argument("--rounds", type=int, default=160, help="base rounds")
    p.add_argument("--points", type=int, default=4, help="decision points per base round")
    p.add_argument("--hold-s", type=float, default=10.0, help="how long a branch forces its "
                   "maneuver (sim s)")
    p.add_argument("--horizon-s", type=float, default=180.0,
                   help="a branch is flown until its point + this (sim s)")
    p.add_argument("--half-life-s", type=float, default=90.0)
    p.add_argument("--miss-cost", type=float, default=0.1)
    p.add_argument("--min-points", type=int, default=8,
                   help="points a (key, maneuver) needs before it can change the teacher")
    p.add_argument("--z", type=float, default=2.0,
                   help="standard errors by which the mean advantage must exceed 0")
    it.add_teacher_arguments(p, TRAIN_OPPONENTS, "the rollout's own base rounds")
    p.add_argument("--holdout-rounds", type=int, default=50)
    it.add_round_arguments(p, seed=20_000, out="runs/rollout_teacher")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    summary = it.run_command("experiments.teachers.rollout_teacher", lambda: rollout(
        args.out, args.start, rounds=args.rounds, points=args.points, hold_s=args.hold_s,
        horizon_s=args.horizon_s, half_life_s=args.half_life_s, miss_cost=args.miss_cost,
        min_points=args.min_points, z=args.z,
        opponents=[o for o in args.opponents.split(",") if o],
        holdout=[o for o in args.holdout.split(",") if o],
        holdout_rounds=args.holdout_rounds, seed=args.seed, workers=args.workers,
        ray=args.ray, max_time_s=args.max_time_s, scenario=args.scenario,
        actor_model=args.actor_model, progress=not args.no_progress,
        fit_dataset=args.fit_dataset,
        command="python -m experiments.teachers.rollout_teacher " + " ".join(sys.argv[1:] if argv is None else argv)))
    if summary is None:
        return 2
    print(json.dumps({k: summary[k] for k in ("base_record", "holdout_record", "points",
                                              "branches", "teacher_overrides", "overrides",
                                              "wall_time_s")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
