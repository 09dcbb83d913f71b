"""``experiments.teachers.policy_teacher``: a tactic teacher that keeps a change only if the whole policy wins more.

The two earlier teachers score a *single deviation*: the outcome teacher
(``improve_tactics``) by returns across different rounds, the rollout teacher
(``rollout_teacher``) by a forced branch in the same round. The rollout teacher's runs measured why neither
paid: a key's situations are aliased (the ten fuzzy states are not the whole state), so a
deviation that helps once changes where a policy that takes it *every time* goes (the rollout
override made the AI spend 0.69 of its time in the key instead of 0.13 and lose the round).
This teacher evaluates the policy it proposes, in paired rounds.

The in-process runner is deterministic and a candidate policy differs from the current one in
one key only, so a round that never met the key is flown identically by both: only the rounds
that met it are flown again, and the comparison is exact pairwise.

| step | what |
| --- | --- |
| 0 | policy π₀ = the ``--start`` network (fitted to the expert); teacher T₀ = no override |
| 1 | fly the **selection** rounds (``--games`` geometries from ``--seed`` per training opponent, each in both colours) and the **confirmation** rounds (the same from ``--confirm-seed``) with π_i |
| 2 | candidate keys: the ``--keys`` parent keys (the ten hard states the network sees) where the learner spent the most time in selection rounds it did not win, not tried before |
| 3 | per candidate key k and each maneuver m it does not fly: π_i with k → m, flown on the selection rounds that met k; Δ = mean over *all* selection rounds of (score' − score), score = +1 won / 0 draw / −1 lost, and its paired standard error. Flown on the first half of the geometries first; only a candidate with Δ > 0 there is flown on the second half |
| 4 | the best Δ above ``--z`` standard errors (and, with ``--worst-z``, not worse against any opponent) is flown on the confirmation rounds that met k; it is kept if its Δ there exceeds ``--z-confirm`` standard errors (and passes ``--worst-z`` there too; else the next best, up to ``--confirm-tries``) |
| 5 | kept: T_i+1 = T_i + (k → m), π_i+1 = π_i with it, and the rounds that met k are replaced by the candidate's; else π_i+1 = π_i. Repeat from 2 (the next keys by time) for ``--iterations`` |
| 6 | relabel every sample of the final rounds (and ``--fit-dataset``'s, if given) with T and fit the paper's network (``bvr-train-tactics``' fit; test split: rounds of the final policy against the ``--holdout`` opponents) |
| 7 | fly the fitted network, without overrides, on the selection and confirmation rounds: its record against the teacher policy's says whether the network learnt its teacher |

Because T is keyed on what the network sees, the network can represent the teacher exactly.
The opponents are training ones only (default ``expert``, ``aggressive``); the held-out
doctrines meet the result in ``bvr-tournament``. ``--opponents`` may add ``self``: the ``--start``
network without the teacher's overrides, so against it a kept change is one that beats the policy
the search started from (the expert and the aggressive doctrine leave little to win: the start
policy beats them in most rounds, and most of the rest are chases no decision changes). An
opponent may also be a fitted network's file (``.bif`` / ``.xmlbif`` / ``.npz``): a past
policy flown as its metadata says (maneuvers, disengage, keep-in), so a league of earlier
teachers' networks (``docs/teacher_session{5,6,8}/network/``) widens what a change is tested
against. ``--worst-z`` also requires a candidate not to be worse against any one opponent
(Δ ≥ that many standard errors per opponent, on selection and confirmation): a pooled gain
can hide a loss against the opponent it does not suit (a best response to the
training seats that lost to a held-out doctrine).

Outputs (``--out DIR``): ``teacher.json`` (the ``improve_tactics`` format, both values of
the R_ne flag per override, so ``bvr-train-tactics --teacher`` reads it), ``report.json`` (per
iteration the candidates, Δ, standard errors, rounds flown, what was kept, records),
``dataset/``, ``network.*``, ``network_check`` records in ``summary.json``, and every round
(``rounds/*.json.gz``: a rerun with the same settings reads them back and resumes).

Usage: ``.venv/bin/python -m experiments.teachers.policy_teacher [--games 50] [--keys 3] [--iterations 3] [--workers 2]
[--out runs/policy_teacher]``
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

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.models import model_path
from bvr_nodes.training import teacher_table as tt
from experiments.teachers import improve_tactics as it

TRAIN_OPPONENTS: tuple[str, ...] = ("expert", "aggressive")


def round_jobs(first_index: int, games: int, seed: int, opponents: Sequence[str], network: str,
               base: Any, max_time_s: float, actor_model: str) -> list[it.RoundJob]:
    """Greedy rounds as the tournament pairs them: per opponent ``games`` geometries from
    ``seed``, each flown with the learner red, then blue."""
    jobs = []
    for opp in opponents:
        for g in range(games):
            for colour in ("red", "blue"):
                jobs.append(it.RoundJob(first_index + len(jobs), seed + g, colour, opp, network,
                                        0.0, 10.0, base, max_time_s, actor_model))
    return jobs


def score(result: Mapping[str, Any]) -> float:
    """+1 won, 0 draw, −1 lost (the tournament's W − L per round)."""
    return it.SIGN[result["verdict"]]


def time_in_unwon(results: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """Parent key → seconds the learner spent in it in rounds it did not win (1 s samples)."""
    out: dict[str, float] = defaultdict(float)
    for r in results:
        if r["verdict"] != "win":
            for key, *_rest in r["samples"]:
                out[tt.parent_key(key)] += 1.0
    return dict(out)


def met(result: Mapping[str, Any], key: str) -> bool:
    """Whether the learner decided on a situation of parent ``key`` in this round."""
    return key in result["keys_seen"]


@dataclasses.dataclass(frozen=True)
class Paired:
    """A candidate's paired difference over a round set: mean of score' − score over *all*
    its rounds (those that never met the key count 0), standard error, rounds flown again."""

    delta: float
    se: float
    flown: int

    @property
    def z(self) -> float:
        if self.se > 0:
            return self.delta / self.se
        return math.copysign(math.inf, self.delta) if self.delta else 0.0


def paired(base: Sequence[Mapping[str, Any]], changed: Mapping[int, Mapping[str, Any]]
           ) -> Paired:
    """:class:`Paired` of the rounds ``changed`` (position in ``base`` → the candidate's round)."""
    d = np.zeros(len(base))
    for i, r in changed.items():
        d[i] = score(r) - score(base[i])
    se = float(np.std(d, ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.inf
    return Paired(float(d.mean()), se, len(changed))


def paired_by_opponent(base: Sequence[Mapping[str, Any]],
                       changed: Mapping[int, Mapping[str, Any]]) -> dict[str, Paired]:
    """:func:`paired` per opponent of ``base`` (each over that opponent's rounds only)."""
    out = {}
    for opp in dict.fromkeys(r["opponent"] for r in base):
        idx = [j for j, r in enumerate(base) if r["opponent"] == opp]
        out[opp] = paired([base[j] for j in idx],
                          {n: changed[j] for n, j in enumerate(idx) if j in changed})
    return out


def worst_z_of(by_opponent: Mapping[str, Paired]) -> float:
    """The smallest :attr:`Paired.z` over the opponents (an opponent whose rounds never changed
    counts 0): how much worse off the candidate leaves its worst-served opponent."""
    return min(p.z for p in by_opponent.values())


def label(teacher: Mapping[str, str], key: str) -> str:
    """The maneuver of parent ``key`` under ``teacher`` (else the expert's)."""
    return teacher.get(key) or tt.expert_label(key + "|0")


def full_keys(teacher: Mapping[str, str]) -> dict[str, str]:
    """The teacher on ``improve_tactics``' keys: both values of the R_ne flag."""
    return {f"{k}|{e}": m for k, m in teacher.items() for e in ("0", "1")}


def record_of(results: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """W/D/L per opponent and W − L per round over all."""
    return {"by_opponent": it.record(results),
            "w_minus_l": round(float(np.mean([score(r) for r in results])), 4)}


def report_markdown(report: Sequence[Mapping[str, Any]]) -> str:
    """``report.json`` as tables: per iteration its candidates (Δ ± SE, rounds flown again),
    confirmations and record."""
    lines = []
    for e in report:
        keys = ", ".join(f"`{c['key']}` ({c['unwon_s']:.0f} s)" for c in e["candidate_keys"])
        lines += [f"### Iteration {e['iteration']}", "", f"Keys (time in rounds not won): {keys}",
                  "", "| key | from | to | rounds | Δ W − L per round | SE | flown again |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        lines += [f"| `{c['key']}` | {c['from']} | {c['to']} | {c['rounds']} | "
                  f"{c['delta']:+.3f} | {c['se']:.3f} | {c['flown']} |" for c in e["candidates"]]
        for c in e["confirmations"]:
            lines += ["", f"Confirmation of `{c['key']}` → {c['to']}: Δ "
                      f"{c['confirmation']['delta']:+.3f} ± {c['confirmation']['se']:.3f} "
                      f"({c['confirmation']['flown']} rounds flown again): "
                      + ("kept" if c["kept"] else "not kept")]
        rec = e["record"]
        after = (f"W − L per round after it: selection {rec['selection']['w_minus_l']:+.3f}, "
                 f"confirmation {rec['confirmation']['w_minus_l']:+.3f}")
        lines += ["", after, ""]
    return "\n".join(lines)


class Search:
    """The rounds of one run, flown through a cache per batch (resume on rerun)."""

    def __init__(self, out: Path, workers: int, ray: str | None, progress: bool) -> None:
        self.out, self.workers, self.ray, self.progress = out, workers, ray, progress

    def fly(self, name: str, jobs: Sequence[it.RoundJob]) -> list[dict[str, Any]]:
        if not jobs:
            return []
        return it._resume_or_fly(self.out / "rounds" / f"{name}.json.gz", jobs, self.workers,
                                 self.ray, name, self.progress)


def with_teacher(jobs: Sequence[it.RoundJob], teacher: Mapping[str, str]) -> list[it.RoundJob]:
    ov = tuple(sorted(teacher.items()))
    return [dataclasses.replace(j, overrides=ov) for j in jobs]


def fitted_jobs(jobs: Sequence[it.RoundJob], network: str, start: str) -> list[it.RoundJob]:
    """``jobs`` with the learner on the fitted ``network``; ``self`` stays on the ``start``
    network, so the check flies the teacher's rounds against the same opponents."""
    return [dataclasses.replace(j, network=network,
                                opponent_network=start if j.opponent == "self" else None)
            for j in jobs]


def candidates_of(base: Sequence[Mapping[str, Any]], teacher: Mapping[str, str],
                  tried: set[str], keys: int) -> list[tuple[str, float]]:
    """(parent key, seconds in unwon rounds) of the ``keys`` keys to try (module table, step 2)."""
    share = time_in_unwon(base)
    ranked = sorted((k for k in share if k not in tried and k not in teacher),
                    key=lambda k: (-share[k], k))
    return [(k, share[k]) for k in ranked[:keys]]


def search(out: str | Path, start: str, games: int = 50, seed: int = 600,
           confirm_seed: int = 700, keys: int = 3, iterations: int = 3, z: float = 2.0,
           z_confirm: float = 1.0, confirm_tries: int = 2, worst_z: float | None = None,
           opponents: Sequence[str] = TRAIN_OPPONENTS,
           holdout: Sequence[str] = it.HOLDOUT_OPPONENTS, holdout_rounds: int = 50,
           holdout_seed: int = 900, workers: int = 2, ray: str | None = None,
           max_time_s: float = 600.0, scenario: str | None = None,
           actor_model: str | None = None, progress: bool = False,
           fit_dataset: str | None = None, half_life_s: float = 90.0,
           command: str = "") -> dict[str, Any]:
    """Run the module table; returns the summary written to ``summary.json``."""
    from bvr_nodes.training.train_tactics import train  # pgmpy: only here

    it.check_ranges((("--games", games, 2, 100_000), ("--keys", keys, 1, 1000),
                     ("--iterations", iterations, 1, 1000), ("--z", z, 0.0, 10.0),
                     ("--z-confirm", z_confirm, -10.0, 10.0),
                     ("--confirm-tries", confirm_tries, 1, 100),
                     *((("--worst-z", worst_z, -10.0, 10.0),) if worst_z is not None else ()),
                     ("--holdout-rounds", holdout_rounds, 2, 100_000),
                     ("--workers", workers, 1, 256)))
    if seed == confirm_seed:
        raise ConfigError("--confirm-seed: must differ from --seed (the confirmation rounds "
                          "are the check on the selection)")
    actor_model, base_scenario, flies = it.teacher_inputs(
        start, (*opponents, *holdout), fit_dataset, actor_model, scenario)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    settings = {"command": command, "start": str(start), "games": games, "seed": seed,
                "confirm_seed": confirm_seed, "keys": keys, "iterations": iterations, "z": z,
                "z_confirm": z_confirm, "confirm_tries": confirm_tries, "worst_z": worst_z,
                "opponents": list(opponents), "holdout": list(holdout),
                "holdout_rounds": holdout_rounds, "holdout_seed": holdout_seed,
                "max_time_s": max_time_s, "actor_model": actor_model, "maneuver_config": flies,
                "fit_dataset": fit_dataset,
                "scenario": scenario or "config/scenario_default.yaml (package default)"}
    fly = Search(out, workers, ray, progress).fly
    sel_jobs = round_jobs(0, games, seed, opponents, str(start), base_scenario, max_time_s,
                          actor_model)
    conf_jobs = round_jobs(len(sel_jobs), games, confirm_seed, opponents, str(start),
                           base_scenario, max_time_s, actor_model)
    sel, conf = fly("selection_0", sel_jobs), fly("confirmation_0", conf_jobs)
    start_record = {"selection": record_of(sel), "confirmation": record_of(conf)}
    teacher: dict[str, str] = {}
    tried: set[str] = set()
    report = []
    for i in range(iterations):
        cands = candidates_of(sel, teacher, tried, keys)
        if not cands:
            break
        tried.update(k for k, _s in cands)
        trials = [(k, m) for k, _s in cands for m in MANEUVER_NAMES if m != label(teacher, k)]
        # Two halves of the selection geometries: a candidate no better than the policy on
        # the first is not flown on the second (most are worse; this halves their cost).
        half = {j for j, job in enumerate(sel_jobs) if job.seed < seed + games // 2}
        changed_by: dict[tuple[str, str], dict[int, dict[str, Any]]] = {}
        for stage, part in enumerate((half, set(range(len(sel))) - half)):
            alive = [t for t in trials if stage == 0
                     or paired([sel[j] for j in sorted(half)],
                               {n: changed_by[t][j] for n, j in enumerate(sorted(half))
                                if j in changed_by[t]}).delta > 0]
            jobs, where = [], []
            for k, m in alive:
                idx = [j for j in sorted(part) if met(sel[j], k)]
                jobs += with_teacher([sel_jobs[j] for j in idx], {**teacher, k: m})
                where.append(idx)
            flown = fly(f"candidates_{i}_{stage}", jobs)
            pos = 0
            for t, idx in zip(alive, where):
                changed_by.setdefault(t, {}).update(zip(idx, flown[pos:pos + len(idx)]))
                pos += len(idx)
        stats = []
        for t in trials:
            full_set = all(j in changed_by[t] or not met(sel[j], t[0]) for j in range(len(sel)))
            rounds = sel if full_set else [sel[j] for j in sorted(half)]
            changed = (changed_by[t] if full_set else
                       {n: changed_by[t][j] for n, j in enumerate(sorted(half))
                        if j in changed_by[t]})
            stats.append((*t, paired(rounds, changed), changed_by[t], full_set,
                          paired_by_opponent(rounds, changed)))

        def robust(by_opponent: Mapping[str, Paired]) -> bool:
            return worst_z is None or worst_z_of(by_opponent) >= worst_z

        passing = sorted((s for s in stats if s[4] and s[2].delta > 0 and s[2].delta > z * s[2].se
                          and robust(s[5])), key=lambda s: -s[2].delta)
        entry: dict[str, Any] = {
            "iteration": i, "candidate_keys": [{"key": k, "unwon_s": s} for k, s in cands],
            "candidates": [{"key": k, "from": label(teacher, k), "to": m,
                            "rounds": "all" if full_set else "first half",
                            **dataclasses.asdict(p),
                            "by_opponent": {o: dataclasses.asdict(q) for o, q in per.items()}}
                           for k, m, p, _c, full_set, per in stats],
            "confirmations": [], "kept": None}
        for k, m, p, changed, _full, _per in passing[:confirm_tries]:
            idx = [j for j, r in enumerate(conf) if met(r, k)]
            c_rounds = fly(f"confirm_{i}_{len(entry['confirmations'])}",
                           with_teacher([conf_jobs[j] for j in idx], {**teacher, k: m}))
            c_changed = dict(zip(idx, c_rounds))
            cp, c_per = paired(conf, c_changed), paired_by_opponent(conf, c_changed)
            ok = cp.delta > z_confirm * cp.se and robust(c_per)
            entry["confirmations"].append({
                "key": k, "to": m, "selection": dataclasses.asdict(p),
                "confirmation": dataclasses.asdict(cp),
                "confirmation_by_opponent": {o: dataclasses.asdict(q) for o, q in c_per.items()},
                "kept": ok})
            if ok:
                entry["kept"] = {"key": k, "from": label(teacher, k), "to": m}
                teacher[k] = m
                sel = [changed.get(j, r) for j, r in enumerate(sel)]
                conf = [c_changed.get(j, r) for j, r in enumerate(conf)]
                break
        entry["record"] = {"selection": record_of(sel), "confirmation": record_of(conf)}
        report.append(entry)
        (out / "report.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
        (out / "report.md").write_text(report_markdown(report) + "\n", encoding="utf-8")
    ov_jobs = []
    for n, opp in enumerate(holdout):
        ov_jobs += round_jobs(len(sel_jobs) + len(conf_jobs) + len(ov_jobs), holdout_rounds // 2,
                              holdout_seed + n * holdout_rounds, [opp], str(start),
                              base_scenario, max_time_s, actor_model)
    held = fly("holdout", with_teacher(ov_jobs, teacher))
    full = full_keys(teacher)
    tt.save_teacher(out / "teacher.json", full)
    summary: dict[str, Any] = {
        "settings": settings, "start_record": start_record,
        "teacher": [{"key": k, "expert": tt.expert_label(k + "|0"), "teacher": m}
                    for k, m in sorted(teacher.items())],
        "final_record": {"selection": record_of(sel), "confirmation": record_of(conf)},
        "holdout_record": record_of(held)}
    it.write_dataset(out / "dataset", [*sel, *conf], held, full, half_life_s, 0.0,
                     {"settings": settings}, flies)
    train(out / "dataset" if fit_dataset is None else fit_dataset, out / "network",
          command=command, teacher=None if fit_dataset is None else full)
    net = str(out / "network.bif")
    check_sel = fly("network_selection", fitted_jobs(sel_jobs, net, str(start)))
    check_conf = fly("network_confirmation", fitted_jobs(conf_jobs, net, str(start)))
    same = sum(a["verdict"] == b["verdict"] for a, b in zip([*check_sel, *check_conf],
                                                            [*sel, *conf]))
    summary["network_check"] = {"selection": record_of(check_sel),
                                "confirmation": record_of(check_conf),
                                "rounds_with_the_teachers_outcome": same,
                                "rounds": len(sel) + len(conf)}
    summary["wall_time_s"] = round(time.perf_counter() - t0, 1)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="experiments.teachers.policy_teacher", description=__doc__.split("\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--start", default=model_path("tactics.bif"),
                   help="the learner's network (fitted to the expert dataset)")
    p.add_argument("--games", type=int, default=50,
                   help="geometries per training opponent and round set (each in both colours)")
    p.add_argument("--confirm-seed", type=int, default=700,
                   help="first geometry seed of the confirmation rounds")
    p.add_argument("--keys", type=int, default=3, help="candidate keys per iteration")
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--z", type=float, default=2.0,
                   help="paired standard errors a candidate's gain must exceed on the "
                   "selection rounds")
    p.add_argument("--z-confirm", type=float, default=1.0,
                   help="the same on the confirmation rounds")
    p.add_argument("--confirm-tries", type=int, default=2,
                   help="candidates per iteration flown on the confirmation rounds")
    p.add_argument("--worst-z", type=float, default=None,
                   help="also require, on selection and confirmation, Δ ≥ this many standard "
                   "errors against every opponent on its own (e.g. 0: no opponent worse off; "
                   "default: the pooled Δ only)")
    it.add_teacher_arguments(p, TRAIN_OPPONENTS, "the final rounds")
    p.add_argument("--holdout-rounds", type=int, default=50, help="per held-out opponent")
    p.add_argument("--holdout-seed", type=int, default=900)
    it.add_round_arguments(p, seed=600, out="runs/policy_teacher")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    summary = it.run_command("experiments.teachers.policy_teacher", lambda: search(
        args.out, args.start, games=args.games, seed=args.seed, confirm_seed=args.confirm_seed,
        keys=args.keys, iterations=args.iterations, z=args.z, z_confirm=args.z_confirm,
        confirm_tries=args.confirm_tries, worst_z=args.worst_z,
        opponents=[o for o in args.opponents.split(",") if o],
        holdout=[o for o in args.holdout.split(",") if o],
        holdout_rounds=args.holdout_rounds, holdout_seed=args.holdout_seed,
        workers=args.workers, ray=args.ray, max_time_s=args.max_time_s,
        scenario=args.scenario, actor_model=args.actor_model, progress=not args.no_progress,
        fit_dataset=args.fit_dataset,
        command="python -m experiments.teachers.policy_teacher " + " ".join(sys.argv[1:] if argv is None else argv)))
    if summary is None:
        return 2
    print(json.dumps({k: summary[k] for k in ("start_record", "teacher", "final_record",
                                              "network_check", "wall_time_s")}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
