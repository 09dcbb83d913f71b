"""Real-time factor of the in-process runner for a full 1v1 (target ≥ 300×).

Two :class:`~bvr_nodes.core.simulation.runner.TacticalPilot` s fly the default scenario (60 km head-on,
``max_time_s`` 600 s unless the engagement ends earlier): each step both assess their own
sensors, decide (``--policy bayes``: the network's fast path; ``expert``: the rules), turn the
maneuver into a setpoint and fly it with the trained actor (``--controller actor``) or the PID
baseline. For reference the same world is also stepped alone with the recorded commands (the
floor the runner cannot beat).

| figure | what is timed |
| --- | --- |
| runner real-time factor | :func:`~bvr_nodes.core.simulation.runner.run_engagement`: sim s / wall s of the stepping loop |
| world-only real-time factor | ``World.step`` alone, replaying the commands and trigger pulls the pilots gave (the same flight, the same events) |
| per-step cost | wall µs per step, runner and world-only; their difference is the pilots' share |

Each figure is the best of ``--repeats`` runs (the machine is shared; best-of filters other
processes' bursts), the median beside it. torch runs with ``--torch-threads`` (default 1:
one 13-input MLP per step gains nothing from threads and loses a lot on a busy machine).

Usage::

    .venv/bin/python bench/engagement_speed.py                            # actor + bayes
    .venv/bin/python bench/engagement_speed.py --policy expert --controller pid
    .venv/bin/python bench/engagement_speed.py --actor-path runs/php_row__seed1/actor.pt
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import sys
import time

import numpy as np

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.runner import (
    CONTROLLERS,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.tactics import POLICIES, Tactician
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.paths import share_path

TARGET_RTF = 300.0


def _selector(path: str | None) -> bayes.TacticSelector:
    if path:
        return bayes.TacticSelector.load(path)
    shipped = model_path("tactics.bif")
    if os.path.isfile(shipped):
        return bayes.TacticSelector.load(shipped)
    rng = np.random.default_rng(0)  # no network ships: fit one on expert-labelled situations
    sits = [expert.synthetic_situation(rng) for _ in range(5000)]
    return bayes.TacticSelector.fit(bayes.evidence_rows(sits),
                                    [expert.choose(s).value for s in sits])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", choices=POLICIES, default="bayes")
    ap.add_argument("--controller", choices=CONTROLLERS, default="actor")
    ap.add_argument("--actor-path", default=None, help="default: the shipped php_row.pt")
    ap.add_argument("--network", default=None, help="default: the shipped tactics.bif")
    ap.add_argument("--scenario", default=None, help="default: the package's default scenario")
    ap.add_argument("--max-time-s", type=float, default=None, help="override max_time_s")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--torch-threads", type=int, default=1)
    args = ap.parse_args(argv)
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    actor = None
    if args.controller == "actor":
        import torch

        torch.set_num_threads(args.torch_threads)
        actor = args.actor_path or default_actor_path()
        if not os.path.isfile(actor):
            print(f"no actor at {actor}: pass --actor-path or --controller pid",
                  file=sys.stderr)
            return 2
    scenario = load_scenario(args.scenario or share_path("config", "scenario_default.yaml"))
    if args.max_time_s is not None:
        import dataclasses

        scenario = dataclasses.replace(scenario, max_time_s=args.max_time_s)
    selector = _selector(args.network) if args.policy == "bayes" else None
    pilots = {a.name: TacticalPilot(Tactician(args.policy, selector),
                                    make_controller(args.controller, actor))
              for a in scenario.aircraft}
    world = World(scenario)
    runs = []
    for _ in range(args.repeats):
        runs.append(run_engagement(scenario, pilots, world=world))
    steps = runs[0].steps
    assert all(r.events == runs[0].events for r in runs), "runs differ: not deterministic"
    # The floor: the world alone, replaying the very commands the pilots gave (same flight).
    trace = run_engagement(scenario, pilots, world=world, record=True).trace or []
    floor = []
    for _ in range(args.repeats):
        world.reset()
        t0 = time.perf_counter()
        for rec in trace:
            world.step(rec.commands, rec.fire)
        floor.append(time.perf_counter() - t0)
    assert [e.as_dict() for e in world.events] == runs[0].events, "replay differs"

    def line(name: str, walls: list[float]) -> str:
        rtf = [steps * 0.2 / w for w in walls]
        return (f"{name:<14} x{max(rtf):7.1f} real time (median x{statistics.median(rtf):.1f}), "
                f"{1e6 * min(walls) / steps:6.0f} µs/step")

    r = runs[0]
    print("command: " + shlex.join([sys.executable, *sys.argv]))
    print(f"engagement: {args.policy} tactics, {args.controller} controller"
          f"{' ' + actor if actor else ''}; {steps} steps = {r.sim_time_s:.1f} s sim, "
          f"end {r.end_reason} {r.outcome}; {len(r.events)} events; best of {args.repeats}")
    print(line("runner", [x.wall_time_s for x in runs]))
    print(line("world only", floor))
    best = max(x.real_time_factor for x in runs)
    print(f"target x{TARGET_RTF:.0f}: {'met' if best >= TARGET_RTF else 'NOT met'} "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
