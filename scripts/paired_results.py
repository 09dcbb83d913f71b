"""Paired difference of one seat's score between two tournament runs on the same geometries.

The in-process runner is deterministic, so two ``bvr-tournament`` runs with the same seeds,
seats and settings but another network for ``--seat`` fly the same rounds until the networks
decide differently; a round's W − L score (+1 win, 0 draw, −1 loss) can be compared round by
round. Prints, per opponent of the seat, the rounds, the mean difference B − A per round with
its standard error, and how many rounds changed outcome; several pairs of folders (A1 B1 A2 B2
…, e.g. one per seed set) are pooled.

    .venv/bin/python scripts/paired_results.py results/experiment2/seeds0 results/teachers/turn_cold/seeds0
"""

from __future__ import annotations

import argparse
import math
from collections import defaultdict

from bvr_nodes.analysis.tournament import read_results

SCORE = {"win": 1, "draw": 0, "loss": -1}


def rounds_of(folder: str) -> list[dict]:
    """The rounds of a tournament folder (``results.json`` or its gzipped copy)."""
    try:
        return read_results(folder)["rounds"]
    except (OSError, ValueError, KeyError) as exc:
        raise SystemExit(f"{folder}: cannot read the tournament results ({exc})") from exc


def scores(rounds: list[dict], seat: str) -> dict[tuple[int, str, str], int]:
    """(seed, colour of the seat, opponent) → the seat's score, for every round it flew."""
    out = {}
    for r in rounds:
        for colour, s in r["seats"].items():
            if s == seat:
                other = next(v for c, v in r["seats"].items() if c != colour)
                out[(r["seed"], colour, other)] = SCORE[r["outcome"][colour]]
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("folders", nargs="+", metavar="A B",
                   help="pairs of tournament folders: A (the reference), B (the same seeds, "
                   "another network), repeated to pool seed sets")
    p.add_argument("--seat", default="bayes")
    args = p.parse_args()
    if len(args.folders) % 2:
        p.error("folders come in pairs: A B [A B ...]")
    diffs: dict[str, list[int]] = defaultdict(list)
    total = 0
    for fa, fb in zip(args.folders[::2], args.folders[1::2]):
        a, b = scores(rounds_of(fa), args.seat), scores(rounds_of(fb), args.seat)
        common = sorted(set(a) & set(b))
        if not common:
            raise SystemExit(f"{fa} and {fb}: no round in common (other seeds or seats?)")
        if len(common) != len(a) or len(common) != len(b):
            print(f"{fa} / {fb}: {len(a) - len(common)} rounds only in A, "
                  f"{len(b) - len(common)} only in B (left out)")
        for k in common:
            diffs[k[2]].append(b[k] - a[k])
        total += len(common)
    print(f"{args.seat}: B − A per round, {total} rounds in common")
    for opponent, d in sorted(diffs.items()):
        n = len(d)
        mean = sum(d) / n
        var = sum((x - mean) ** 2 for x in d) / (n - 1) if n > 1 else 0.0
        se = math.sqrt(var / n)
        print(f"  {opponent:14s} {n:4d} rounds  Δ {mean:+.3f} ± {se:.3f}  "
              f"({sum(1 for x in d if x > 0)} better, {sum(1 for x in d if x < 0)} worse)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
