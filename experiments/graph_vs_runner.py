"""N random-geometry rounds over the ROS graph (``bvr-engage``) against the same rounds in the
in-process runner: are the event logs equal, and the Table 5 rows of both.

    .venv/bin/python experiments/graph_vs_runner.py --blue disciplined --rounds 20 --out out/g_vs_r

Round i is seed ``--seed + i`` with ``--random-geometry`` on both sides (``bvr-engage`` and
:func:`~bvr_nodes.core.simulation.geometry.random_scenario` draw the same start); red flies the
AI (``bayes``), blue ``--blue``, both on the shipped actor. Writes ``<out>/comparison.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from bvr_nodes.analysis.tournament import Settings, make_pilot
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.geometry import random_scenario
from bvr_nodes.core.simulation.runner import run_engagement
from bvr_nodes.orchestrator import deterministic_events
from bvr_nodes.paths import share_path


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--blue", default="disciplined")
    p.add_argument("--rounds", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("out/graph_vs_runner"))
    args = p.parse_args()
    engage = Path(sys.executable).with_name("bvr-engage")
    proc = subprocess.run([str(engage), "--blue", args.blue, "--rounds", str(args.rounds),
                           "--seed", str(args.seed), "--random-geometry", "--no-record",
                           "--out", str(args.out)], capture_output=True, text=True, check=False)
    if proc.returncode not in (0, 1):
        print(proc.stderr[-3000:], file=sys.stderr)
        return 2
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    settings = Settings(base=base, max_time_s=base.max_time_s)
    rows, equal = [], 0
    for i in range(args.rounds):
        run_dir = args.out / f"round_{i:02d}" if args.rounds > 1 else args.out
        graph = [json.loads(x) for x in (run_dir / "events.jsonl").read_text().splitlines()]
        scenario, _ = random_scenario(base, args.seed + i)
        pilots = {"red": make_pilot("bayes", scenario, settings),
                  "blue": make_pilot(args.blue, scenario, settings)}
        res = run_engagement(scenario, pilots)
        ran = json.loads(json.dumps([e for e in res.events],
                                    default=lambda o: o.item() if hasattr(o, "item") else str(o)))
        same = deterministic_events(graph)[1:-1] == ran
        equal += same
        rows.append({"round": i, "seed": args.seed + i, "equal": same,
                     "graph_outcome": next((e["result"] for e in graph
                                            if e["kind"] == "outcome"), None),
                     "runner_outcome": res.outcome})
        print(f"round {i:2d} seed {args.seed + i:3d}: event logs "
              f"{'equal' if same else 'DIFFER'}; outcome {rows[-1]['runner_outcome']}")
    (args.out / "comparison.json").write_text(json.dumps(
        {"blue": args.blue, "rounds": args.rounds, "equal": equal, "per_round": rows},
        indent=1))
    print(f"{equal} of {args.rounds} rounds: the graph's event log equals the runner's")
    return 0 if equal == args.rounds else 1


if __name__ == "__main__":
    raise SystemExit(main())
