"""Shots per kill and duplicated shots per round of each seat of tournament runs, 1v1 or teams.

A team run's rounds carry each launch's target and ``duplicate`` flag; a 1v1 run's do not (its
results.json predates them), so here a 1v1 launch's target is the other aircraft and the flag
is :func:`~bvr_nodes.analysis.tournament.duplicated_shots` over the round's hits and misses:
the same rule as the team tables, so a 1v1 figure can stand beside a 2v2 one.

    .venv/bin/python scripts/shot_economy.py results/experiment2/seeds0 --seats bayes,expert

| column | meaning |
| --- | --- |
| rounds | rounds the seat flew (of pairings among ``--seats``) |
| missiles fired / round | its launches per round |
| kills / round | hits its missiles scored per round |
| shots per kill | launches / hits over all rounds |
| duplicated shots / round | launches at a target already under a friendly missile, per round |
"""

from __future__ import annotations

import argparse
from pathlib import Path

from bvr_nodes.analysis.tournament import duplicated_shots
from bvr_nodes.analysis.tournament_tables import read_results


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+", type=Path, help="tournament output folders")
    p.add_argument("--seats", required=True, help="comma-separated: only their pairings")
    args = p.parse_args(argv)
    seats = args.seats.split(",")
    rounds = [r for f in args.runs for r in read_results(f)["rounds"]
              if set(r["seats"].values()) <= set(seats)]
    print("| seat | rounds | missiles fired / round | kills / round | shots per kill | "
          "duplicated shots / round |")
    print("| --- | --- | --- | --- | --- | --- |")
    for seat in seats:
        n = shots = kills = dups = 0
        for r in rounds:
            coalition = r.get("coalitions") or {c: c for c in r["seats"]}
            launches = r["launches"]
            if "coalitions" not in r:  # 1v1: the target is the other aircraft
                launches = [dict(x, target="blue" if x["aircraft"] == "red" else "red")
                            for x in launches]
                ends = {m["missile_id"]: m["time_s"] for m in r["hits"] + r["misses"]}
                flags = duplicated_shots(launches, ends, coalition)
            else:
                flags = [x["duplicate"] for x in launches]
            for side, s in r["seats"].items():
                if s != seat:
                    continue
                n += 1
                mine = [f for x, f in zip(launches, flags) if coalition[x["aircraft"]] == side]
                shots += len(mine)
                dups += sum(mine)
                kills += sum(coalition[h["aircraft"]] == side for h in r["hits"])
        if n:
            per_kill = f"{shots / kills:.2f}" if kills else "- (no kill)"
            print(f"| {seat} | {n} | {shots / n:.2f} | {kills / n:.2f} | {per_kill} | "
                  f"{dups / n:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
