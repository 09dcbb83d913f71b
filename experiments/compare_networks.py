"""Where two tactics networks choose differently, and how often a dataset visits those places.

Prints the full configurations (all states of both networks known) whose argmax maneuver differs, how many
of them have a radar track, the no-track configurations (binaries only) that differ, and, for
``--dataset``, how many of its train rows fall in a differing configuration (experiments/README.md).

    .venv/bin/python experiments/compare_networks.py bvr_nodes/models/tactics.bif \\
        runs/rollout/network.bif                        # 670 of 1,728
    .venv/bin/python experiments/compare_networks.py runs/teacher_keys/net_none/tactics.bif \\
        runs/rollout_fit/tactics.bif --dataset runs/rollout/dataset
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.training.dataset import read_rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--dataset", type=Path, default=None, help="a dataset folder (dataset.csv)")
    args = p.parse_args()
    a, b = TacticTables.load(args.a), TacticTables.load(args.b)
    full = set()
    for combo in itertools.product(*(fuzzy.STATES[v] for v in fuzzy.VARIABLES)):
        e = dict(zip(fuzzy.VARIABLES, combo))
        if a.predict(e) != b.predict(e):
            full.add(combo)
    n_full = len(list(itertools.product(*(fuzzy.STATES[v] for v in fuzzy.VARIABLES))))
    tracked = sum(c[fuzzy.VARIABLES.index("S")] == fuzzy.YES for c in full)
    print(f"full configurations differing: {len(full)} of {n_full} ({tracked} with a track)")
    no_track = []
    for combo in itertools.product(*(fuzzy.STATES[v] for v in fuzzy.BINARY_VARIABLES)):
        e = dict(zip(fuzzy.BINARY_VARIABLES, combo))
        if a.predict(e) != b.predict(e):
            no_track.append((combo, a.predict(e).value, b.predict(e).value))
    print(f"binary-only configurations differing: {len(no_track)}")
    for combo, ma, mb in no_track:
        print(f"  {'|'.join(combo)} ({'|'.join(fuzzy.BINARY_VARIABLES)}): {ma} -> {mb}")
    if args.dataset is not None:
        rows = [r for r in read_rows(args.dataset / "dataset.csv") if r["split"] == "train"]
        changed = {c for c, _ma, _mb in no_track}
        in_full = sum(r["S"] == fuzzy.YES and tuple(r[v] for v in fuzzy.VARIABLES) in full
                      for r in rows)
        in_binary = sum(r["S"] != fuzzy.YES
                        and tuple(r[v] for v in fuzzy.BINARY_VARIABLES) in changed for r in rows)
        print(f"train rows: {len(rows)}; tracked rows in a differing full configuration: "
              f"{in_full}; untracked rows in a differing binary-only one: {in_binary}")


if __name__ == "__main__":
    main()
