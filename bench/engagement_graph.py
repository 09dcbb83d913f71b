"""A full engagement through the ROS 2 graph (``bvr-engage``, lockstep) against the in-process
runner: real-time factor side by side, the graph's summed peak memory and start-up time.

Both fly the same engagement: the default scenario (60 km head-on, ``max_time_s`` 600 s unless
decided earlier), red on the Bayesian tactics, blue on the expert's (``--blue``), both on the
trained actor (or ``--actor-model pid``), the same seed.

| figure | graph | runner | target |
| --- | --- | --- | --- |
| real-time factor | sim s / wall s from step 0 to the end (the simulator's own clock, ``summary.json``), median of ``--graph-repeats`` rounds | sim s / wall s of :func:`~bvr_nodes.core.simulation.runner.run_engagement`'s stepping loop, median of ``--repeats`` | graph >= 50, runner >= 300 (verdicts on the medians; every run is printed) |
| start-up | first child launched -> step 0 (every node up, recorder subscribed), the worst round | - | <= 10 s |
| peak memory | sum over the node processes of their peak RSS (``wait4`` ``ru_maxrss``), the worst round | this process's peak RSS | graph <= 1.5 GiB |
| same event log | the graph's ``/engagement/events`` (minus wall-clock fields) against the runner's | | |

The machine is shared and noisy (the same graph has run at 36x and 61x within minutes): the
load average is printed with the figures, and the graph rounds alternate with the runner's
repeats so that a disturbance hits both.

Usage::

    .venv/bin/python bench/engagement_graph.py                    # recorder on, as the main job
    .venv/bin/python bench/engagement_graph.py --graph-repeats 5 --repeats 5
    .venv/bin/python bench/engagement_graph.py --no-record --actor-model pid --max-time 300
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.runner import TacticalPilot, make_controller, run_engagement
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.orchestrator import deterministic_events
from bvr_nodes.paths import share_path

TARGETS = {"graph_rtf": 50.0, "runner_rtf": 300.0, "startup_s": 10.0, "rss_mib": 1536.0}


def make_runner(scenario_path: Path, seed: int, max_time_s: float | None, actor: str,
                network: str, blue: str):
    """The in-process runner on the graph's engagement, built once: returns a function that
    flies it once and returns the :class:`~bvr_nodes.core.simulation.runner.EngagementResult`."""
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
    return lambda: run_engagement(scenario, pilots, world=world)


def graph_round(cmd: list[str], out: Path) -> tuple[dict, list[dict], float] | int:
    """One ``bvr-engage`` round: (summary, events, whole-round wall s), or its exit code."""
    t0 = time.monotonic()
    done = subprocess.run(cmd + ["--out", str(out)], capture_output=True, text=True,
                          check=False)
    round_s = time.monotonic() - t0
    if done.returncode != 0:
        print(done.stderr[-3000:], file=sys.stderr)
        return done.returncode
    s = json.loads((out / "summary.json").read_text())
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    return s, events, round_s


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
    ap.add_argument("--repeats", type=int, default=5, help="runner repeats (median of)")
    ap.add_argument("--graph-repeats", type=int, default=3, help="graph rounds (median of)")
    ap.add_argument("--keep", type=Path, default=None,
                    help="keep the last graph round's output folder here (default: temporary)")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.graph_repeats < 1:
        ap.error("--repeats and --graph-repeats must be >= 1")
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    scenario = args.scenario or share_path("config", "scenario_default.yaml")
    actor = args.actor_model or (default_actor_path() if os.path.isfile(default_actor_path())
                                 else "pid")
    cmd = [str(Path(sys.executable).with_name("bvr-engage")), "--scenario", str(scenario),
           "--seed", str(args.seed), "--actor-model", actor, "--network", args.network,
           "--blue", args.blue]
    if args.max_time is not None:
        cmd += ["--max-time", str(args.max_time)]
    if args.no_record:
        cmd.append("--no-record")
    fly = make_runner(scenario, args.seed, args.max_time, actor, args.network, args.blue)

    load_before = os.getloadavg()[0]
    rounds: list[tuple[dict, list[dict], float]] = []
    results = []
    # Alternate: graph round i, then its share of the runner repeats.
    share = [args.repeats // args.graph_repeats + (i < args.repeats % args.graph_repeats)
             for i in range(args.graph_repeats)]
    with tempfile.TemporaryDirectory(prefix="bvr_bench_") as tmp:
        for i in range(args.graph_repeats):
            last = i == args.graph_repeats - 1
            out = args.keep if (args.keep and last) else Path(tmp) / f"round_{i}"
            r = graph_round(cmd, out)
            if isinstance(r, int):
                return r
            rounds.append(r)
            results += [fly() for _ in range(share[i])]
    rtfs = [r.real_time_factor for r in results]
    graph_rtfs = [s["real_time_factor"] for s, _, _ in rounds]
    s, graph_events, round_s = rounds[-1]
    sim_s, events = results[0].sim_time_s, results[0].events
    same_all = all(deterministic_events(e) == deterministic_events(rounds[0][1])
                   for _, e, _ in rounds)
    world_events = [e for e in deterministic_events(graph_events)
                    if e["kind"] not in ("start", "end")]
    same = world_events == events
    first_diff = next((i for i, (a, b) in enumerate(zip(world_events, events)) if a != b),
                      min(len(world_events), len(events)))
    longer = world_events if len(world_events) > len(events) else events
    where = (world_events[first_diff] if first_diff < min(len(world_events), len(events))
             else longer[first_diff] if first_diff < len(longer) else {"time_s": "-"})
    runner_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    graph, run_med = statistics.median(graph_rtfs), statistics.median(rtfs)
    startup = max(x["startup_s"] for x, _, _ in rounds)
    rss = max(x["graph_peak_rss_mb"] for x, _, _ in rounds)

    def verdict(ok: bool) -> str:
        return "met" if ok else "NOT met"

    def runs(values: list[float]) -> str:
        return ", ".join(f"{v:.1f}" for v in values)

    print("command: " + shlex.join([sys.executable, *sys.argv]))
    print(f"engagement: red bayes vs blue {args.blue}, actor {actor}, seed {args.seed}; "
          f"{s['steps']} steps = {s['sim_time_s']:.1f} s sim, end {s['end_reason']} "
          f"{s['outcome']}; recorder {'off' if args.no_record else 'on'}")
    print(f"load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after, "
          f"on {os.cpu_count()} cores")
    print()
    print("| figure | graph (bvr-engage, lockstep) | in-process runner | target |")
    print("| --- | --- | --- | --- |")
    print(f"| real-time factor, median | x{graph:.1f} of {len(graph_rtfs)} rounds "
          f"({runs(graph_rtfs)}) | x{run_med:.1f} of {len(rtfs)} ({runs(rtfs)}; "
          f"{sim_s / run_med:.2f} s wall) | "
          f"graph x{TARGETS['graph_rtf']:.0f} {verdict(graph >= TARGETS['graph_rtf'])}; "
          f"runner x{TARGETS['runner_rtf']:.0f} {verdict(run_med >= TARGETS['runner_rtf'])} |")
    print(f"| start-up to step 0, worst round | {startup:.1f} s | - | "
          f"<= {TARGETS['startup_s']:.0f} s {verdict(startup <= TARGETS['startup_s'])} |")
    print(f"| peak memory, worst round | {rss:.0f} MiB summed over "
          f"{len(s['peak_rss_mb'])} nodes | {runner_rss:.0f} MiB | <= "
          f"{TARGETS['rss_mib']:.0f} MiB {verdict(rss <= TARGETS['rss_mib'])} |")
    print(f"| whole round (start, fly, stop), last | {round_s:.1f} s | - | - |")
    diverge = "" if same else (
        f"; first difference at event {first_diff}, t = {where['time_s']} s")
    print(f"| same event log | {'yes' if same else 'no'} "
          f"({len(world_events)} graph / {len(events)} runner events{diverge}); every graph "
          f"round the same: {'yes' if same_all else 'no'} | | |")
    counters = {k: int(v) for k, v in s["simulator_counters"].items() if v}
    print(f"| lockstep counters, last round | {counters or 'all 0'} | | timeouts hold the last "
          "command: the flight then depends on timing |")
    print()
    print("peak RSS per node (MiB), last round: " + ", ".join(
        f"{n} {v:.0f}" for n, v in s["peak_rss_mb"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
