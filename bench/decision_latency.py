"""Decision latency of the Bayesian tactic selector: p50 / p99 per query (target p99 ≤ 1 ms).

One query = what ``tactics_node`` does per decision: fuzzify a :class:`Situation` and compute
the posterior over the six maneuvers plus its argmax (:meth:`TacticSelector.decide`).

| case | evidence |
| --- | --- |
| full | every variable hard (a radar track) — direct index into the cached CPD |
| partial | no radar track: the four scores left out, summed over their priors |
| soft | the four scores as membership degrees (virtual evidence) |
| ve | pgmpy ``VariableElimination`` on full evidence, the reference path, for comparison |
| node | what ``tactics_node`` runs per situation with ``--network``: :class:`Tactician` on the runtime ``.npz`` (no pgmpy), posterior + gate + setpoint, with the network's keep-in and disengage |

Usage::

    .venv/bin/python bench/decision_latency.py                 # fit on synthetic data
    .venv/bin/python bench/decision_latency.py --network bvr_nodes/models/tactics.bif
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.bayes import TacticSelector

TARGET_P99_US = 1000.0


def _time(fn, items, repeat: int) -> np.ndarray:
    out = np.empty(len(items) * repeat)
    k = 0
    clock = time.perf_counter_ns
    for _ in range(repeat):
        for x in items:
            t0 = clock()
            fn(x)
            out[k] = clock() - t0
            k += 1
    return out / 1000.0  # µs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--network", help="a .bif/.xmlbif network to load instead of fitting one")
    ap.add_argument("--train", type=int, default=20000, help="synthetic rows to fit on")
    ap.add_argument("--queries", type=int, default=5000, help="distinct situations per case")
    ap.add_argument("--repeat", type=int, default=4, help="passes over the situations")
    ap.add_argument("--ve-queries", type=int, default=300, help="queries for the pgmpy path")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    if args.network:
        selector = TacticSelector.load(args.network)
    else:
        sits = [expert.synthetic_situation(rng) for _ in range(args.train)]
        selector = TacticSelector.fit(bayes.evidence_rows(sits),
                                      [expert.choose(s).value for s in sits])
    probes = [expert.synthetic_situation(rng) for _ in range(args.queries)]
    tracked = [dataclasses.replace(s, s_radar_track=True, s_a=0.1, s_h=0.0, s_v=-0.05, s_d=0.5)
               if not s.s_radar_track else s for s in probes]
    untracked = [dataclasses.replace(s, s_radar_track=False, s_a=np.nan, s_h=np.nan,
                                     s_v=np.nan, s_d=np.nan, l_launch_cue=False) for s in probes]
    for s in tracked[:200]:  # warm caches and numpy dispatch
        selector.decide(s)

    cases = {
        "full": _time(selector.decide, tracked, args.repeat),
        "partial": _time(selector.decide, untracked, args.repeat),
        "soft": _time(lambda s: selector.decide(s, soft=True), tracked, args.repeat),
        "ve": _time(lambda s: selector.posterior(s, exact_ve=True), tracked[:args.ve_queries],
                    1),
    }
    if args.network:
        from bvr_nodes.core.tactics.tactics import Tactician

        tactician = Tactician.from_network(args.network, decision_period_s=0.0)
        stamps = iter(range(0, 10**15, 200_000_000))
        node_sits = [dataclasses.replace(s, own_east_m=float(rng.uniform(-6e4, 6e4)),
                                         own_north_m=float(rng.uniform(-6e4, 6e4)),
                                         own_heading_rad=float(rng.uniform(0, 6.28)),
                                         own_altitude_m=7000.0, v_a_mps=280.0,
                                         target_bearing_rad=1.0, missiles_left=2)
                     for s in tracked]
        cases["node"] = _time(lambda s: tactician.decide(s, next(stamps)), node_sits,
                              args.repeat)
    source = f"loaded {args.network}" if args.network else f"fitted on {args.train} synthetic rows"
    print(f"TacticSelector decision latency ({source})")
    print(f"{'case':<8} {'n':>7} {'p50 µs':>9} {'p99 µs':>9} {'max µs':>9}  p99 ≤ 1 ms")
    ok = True
    for name, t in cases.items():
        p50, p99 = np.percentile(t, [50, 99])
        verdict = "yes" if p99 <= TARGET_P99_US else "NO"
        if name != "ve":
            ok = ok and p99 <= TARGET_P99_US
        print(f"{name:<8} {len(t):>7} {p50:>9.1f} {p99:>9.1f} {t.max():>9.1f}  {verdict}")
    print("target met (fast path cases)" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
