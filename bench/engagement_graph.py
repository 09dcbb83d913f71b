"""A full engagement through the ROS 2 graph (``bvr-engage``, lockstep) against the in-process
runner: real-time factor side by side, the graph's summed peak memory and start-up time.

Both fly the same engagement: the default scenario (60 km head-on, ``max_time_s`` 600 s unless
decided earlier), red on the Bayesian tactics, blue on the expert's (``--blue``), both on the
trained actor (or ``--actor-model pid``), the same seed.

| figure | graph | runner | target |
| --- | --- | --- | --- |
| real-time factor | sim s / wall s from step 0 to the end (the simulator's own clock, ``summary.json``) | sim s / wall s of :func:`~bvr_nodes.core.runner.run_engagement`'s stepping loop, best of ``--repeats`` | graph >= 50, runner >= 300 |
| start-up | first child launched -> step 0 (every node up, recorder subscribed) | - | <= 10 s |
| peak memory | sum over the node processes of their peak RSS (``wait4`` ``ru_maxrss``) | this process's peak RSS | graph <= 1.5 GiB |
| same event log | the graph's ``/engagement/events`` (minus wall-clock fields) against the runner's | | |

The machine is shared: the load average is printed with the figures.

Usage::

    .venv/bin/python bench/engagement_graph.py                    # recorder on, as the main job
    .venv/bin/python bench/engagement_graph.py --no-record --actor-model pid --max-time 300
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bvr_nodes.core.config import load_scenario
from bvr_nodes.core.runner import TacticalPilot, make_controller, run_engagement
from bvr_nodes.core.tactic_tables import TacticTables
from bvr_nodes.core.tactics import Tactician
from bvr_nodes.core.world import World
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.nodes import share_path
from bvr_nodes.orchestrator import deterministic_events

TARGETS = {"graph_rtf": 50.0, "runner_rtf": 300.0, "startup_s": 10.0, "rss_mib": 1536.0}


def runner(scenario_path: Path, seed: int, max_time_s: float | None, actor: str, network: str,
           blue: str, repeats: int) -> tuple[list[float], list[dict], float]:
    """The in-process runner on the graph's engagement: (real-time factors, events, sim s)."""
    scenario = load_scenario(scenario_path)
    scenario = dataclasses.replace(scenario, seed=seed, **(
        {"max_time_s": max_time_s} if max_time_s is not None else {}))
    if actor != "pid":
        import torch

        torch.set_num_threads(1)
    selector = TacticTables.load(network)  # what tactics_node decides with (no pgmpy)
    policy = {"red": "bayes", "blue": blue}
    pilots = {a.name: TacticalPilot(
        Tactician(policy[a.coalition], selector if policy[a.coalition] == "bayes" else None),
        make_controller("pid" if actor == "pid" else "actor", None if actor == "pid" else actor))
        for a in scenario.aircraft}
    world = World(scenario)
    results = [run_engagement(scenario, pilots, world=world) for _ in range(repeats)]
    return [r.real_time_factor for r in results], results[0].events, results[0].sim_time_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=None,
                    help="default: the package's config/scenario_default.yaml")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-time", type=float, default=None, help="default: the scenario's")
    ap.add_argument("--actor-model", default=None,
                    help="default: the shipped php_row.pt, or pid while none ships")
    ap.add_argument("--network", default=model_path("tactics.bif"))
    ap.add_argument("--blue", choices=("expert", "bayes"), default="expert")
    ap.add_argument("--no-record", action="store_true", help="graph without the recorder")
    ap.add_argument("--repeats", type=int, default=3, help="runner repeats (best of)")
    ap.add_argument("--keep", type=Path, default=None,
                    help="keep the graph's output folder here (default: a temporary one)")
    args = ap.parse_args(argv)
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    scenario = args.scenario or share_path("config", "scenario_default.yaml")
    actor = args.actor_model or (default_actor_path() if os.path.isfile(default_actor_path())
                                 else "pid")

    with tempfile.TemporaryDirectory(prefix="bvr_bench_") as tmp:
        out = args.keep or Path(tmp) / "run"
        cmd = [str(Path(sys.executable).with_name("bvr-engage")), "--scenario", str(scenario),
               "--out", str(out), "--seed", str(args.seed), "--actor-model", actor,
               "--network", args.network, "--blue", args.blue]
        if args.max_time is not None:
            cmd += ["--max-time", str(args.max_time)]
        if args.no_record:
            cmd.append("--no-record")
        load_before = os.getloadavg()[0]
        t0 = time.monotonic()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        round_s = time.monotonic() - t0
        if done.returncode != 0:
            print(done.stderr[-3000:], file=sys.stderr)
            return done.returncode
        s = json.loads((out / "summary.json").read_text())
        graph_events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]

    rtfs, events, sim_s = runner(scenario, args.seed, args.max_time, actor, args.network,
                                 args.blue, args.repeats)
    world_events = [e for e in deterministic_events(graph_events)
                    if e["kind"] not in ("start", "end")]
    same = world_events == events
    first_diff = next((i for i, (a, b) in enumerate(zip(world_events, events)) if a != b),
                      min(len(world_events), len(events)))
    longer = world_events if len(world_events) > len(events) else events
    where = (world_events[first_diff] if first_diff < min(len(world_events), len(events))
             else longer[first_diff] if first_diff < len(longer) else {"time_s": "-"})
    runner_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    graph = s["real_time_factor"]

    def verdict(ok: bool) -> str:
        return "met" if ok else "NOT met"

    print("command: " + shlex.join([sys.executable, *sys.argv]))
    print(f"engagement: red bayes vs blue {args.blue}, actor {actor}, seed {args.seed}; "
          f"{s['steps']} steps = {s['sim_time_s']:.1f} s sim, end {s['end_reason']} "
          f"{s['outcome']}; recorder {'off' if args.no_record else 'on'}")
    print(f"load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after, "
          f"on {os.cpu_count()} cores")
    print()
    print("| figure | graph (bvr-engage, lockstep) | in-process runner | target |")
    print("| --- | --- | --- | --- |")
    print(f"| real-time factor | x{graph:.1f} ({s['sim_wall_time_s']:.2f} s wall) | "
          f"x{max(rtfs):.1f} (best of {len(rtfs)}; {sim_s / max(rtfs):.2f} s wall) | "
          f"graph x{TARGETS['graph_rtf']:.0f} {verdict(graph >= TARGETS['graph_rtf'])}; "
          f"runner x{TARGETS['runner_rtf']:.0f} "
          f"{verdict(max(rtfs) >= TARGETS['runner_rtf'])} |")
    print(f"| start-up to step 0 | {s['startup_s']:.1f} s (nodes up "
          f"{s['startup_breakdown_s'].get('nodes_up_s', float('nan')):.1f} s) | - | "
          f"<= {TARGETS['startup_s']:.0f} s {verdict(s['startup_s'] <= TARGETS['startup_s'])} |")
    print(f"| peak memory | {s['graph_peak_rss_mb']:.0f} MiB summed over "
          f"{len(s['peak_rss_mb'])} nodes | {runner_rss:.0f} MiB | <= "
          f"{TARGETS['rss_mib']:.0f} MiB {verdict(s['graph_peak_rss_mb'] <= TARGETS['rss_mib'])} |")
    print(f"| whole round (start, fly, stop) | {round_s:.1f} s | - | - |")
    diverge = "" if same else (
        f"; first difference at event {first_diff}, t = {where['time_s']} s")
    print(f"| same event log | {'yes' if same else 'no'} "
          f"({len(world_events)} graph / {len(events)} runner events{diverge}) | | |")
    counters = {k: int(v) for k, v in s["simulator_counters"].items() if v}
    print(f"| lockstep counters | {counters or 'all 0'} | | timeouts hold the last command: "
          "the flight then depends on timing |")
    print()
    print("peak RSS per node (MiB): " + ", ".join(
        f"{n} {v:.0f}" for n, v in s["peak_rss_mb"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
