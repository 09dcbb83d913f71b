"""One seat's record against each opponent, pooled over one or more tournament runs.

Reads the ``results.json`` of ``bvr-tournament`` runs (e.g. Experiment 2 on two seed sets) and
prints, per opponent of ``--seat``: rounds, W / D / L, W − L per round, win rate and engagement
losses (destroyed) per round with their 95 % intervals (the tournament's own
``net_score`` / ``wilson``), the rounds in which the seat never fired, and each outcome by how many missiles the seat
fired in it.

    .venv/bin/python scripts/seat_record.py results/experiment2/seeds0 \\
        results/experiment2/seeds50

A folder's ``results.json`` may be gzipped (``results.json.gz``, as kept under ``results/``).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from bvr_nodes.analysis.tournament import net_score, read_results, wilson
from bvr_nodes.core.weapons.engagement import DESTROYED


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="tournament output folders")
    p.add_argument("--seat", default="bayes")
    args = p.parse_args()
    rec: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for run in args.runs:
        for r in read_results(run)["rounds"]:
            mine = [c for c, s in r["seats"].items() if s == args.seat]
            if len(mine) != 1:
                continue  # not this seat's pairing (or a self pairing)
            me = mine[0]
            opp = next(s for c, s in r["seats"].items() if c != me)
            t = rec[opp]
            t["rounds"] += 1
            t[r["outcome"][me]] += 1
            t["destroyed"] += r["status"][me] == DESTROYED
            t["never_fired"] += not any(x["aircraft"] == me for x in r["launches"])
            shots = sum(x["aircraft"] == me for x in r["launches"])
            t[f"{r['outcome'][me]} after {shots} shots"] += 1
    for opp, t in rec.items():
        n, w, d, lost = t["rounds"], t["win"], t["draw"], t["loss"]
        net = net_score(w, d, lost)
        win, loss = wilson(w, n), wilson(t["destroyed"], n)
        print(f"{args.seat} vs {opp}: {n} rounds, {w} / {d} / {lost}, "
              f"W - L {net[0]:+.2f} [{net[1]:+.2f}, {net[2]:+.2f}], "
              f"win {w / n:.3f} [{win[0]:.3f}, {win[1]:.3f}], "
              f"losses {t['destroyed'] / n:.3f} [{loss[0]:.3f}, {loss[1]:.3f}], "
              f"never fired {t['never_fired']}")
        print("  outcome by own launches: " + ", ".join(
            f"{k.replace(' shots', '')}: {v}" for k, v in sorted(t.items()) if " after " in k))


if __name__ == "__main__":
    main()
