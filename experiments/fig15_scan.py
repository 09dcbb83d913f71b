"""Which tournament rounds show the paper's Fig 15 sequence.

Flies the AI (``bayes``, red) against ``--opponent`` on each geometry seed in the in-process
runner, as the tournament does, and prints per round which of the paper's phases its maneuver
timeline shows, in this order: directional breakthrough before the first track, S-maneuver
search after a lost track, climbing envelopment on a track, a launch, offset guidance, tail
escape, a kill by the AI, directional breakthrough after the kill. A round with all eight is
a candidate for the graph's Fig 15 round (``bvr-engage --random-geometry --seed N --fly-on
60``: the round goes on after its outcome, as the paper's figure does).

    .venv/bin/python experiments/fig15_scan.py --seeds 0 60 --opponent expert --network runs/net/tactics.bif
"""

from __future__ import annotations

import argparse
import dataclasses
from concurrent.futures import ProcessPoolExecutor

from bvr_nodes.analysis import tournament
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.runner import run_engagement
from bvr_nodes.core.tactics.maneuvers import Maneuver
from bvr_nodes.models import model_path
from bvr_nodes.paths import share_path

PHASES = ("breakthrough at start", "search", "climbing", "launch", "offset guidance",
          "tail escape", "kill", "breakthrough after kill")


def phases(seed: int, opponent: str, network: str, max_time_s: float,
           fly_on_s: float) -> tuple[int, list[str], str]:
    """(seed, phases shown, outcome of red) of one round, the AI red."""
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    settings = tournament.Settings(base, max_time_s, network=network, disengage_when_empty=True)
    scenario, _ = tournament.round_start(seed, settings)
    scenario = dataclasses.replace(scenario, rules=dataclasses.replace(scenario.rules,
                                                                       fly_on_s=fly_on_s))
    pilots = {"red": tournament.make_pilot("bayes", scenario, settings),
              "blue": tournament.make_pilot(opponent, scenario, settings)}
    result = run_engagement(scenario, pilots, record=True)
    kill_s = min((e["time_s"] for e in result.events
                  if e["kind"] == "hit" and e["aircraft"] == "red"), default=None)
    shown: list[str] = []
    tracked = False
    for rec in result.trace or []:
        if "red" not in rec.maneuvers:
            continue
        m, sit = rec.maneuvers["red"], rec.situations["red"]
        tracked = tracked or sit.s_radar_track
        if m is Maneuver.DIRECTIONAL_ATTACK and not tracked and sit.f_inside_area:
            shown.append(PHASES[0])
        elif m is Maneuver.S_MANEUVER and tracked and not sit.s_radar_track:
            shown.append(PHASES[1])
        elif m is Maneuver.CLIMBING_EXPANSION:
            shown.append(PHASES[2])
        elif m is Maneuver.OFFSET_GUIDANCE:
            shown.append(PHASES[4])
        elif m is Maneuver.TAIL_ESCAPE:
            shown.append(PHASES[5])
        if m is Maneuver.DIRECTIONAL_ATTACK and kill_s is not None and rec.time_s > kill_s \
                and sit.f_inside_area:
            shown.append(PHASES[7])
    if any(e["kind"] == "launch" and e["aircraft"] == "red" for e in result.events):
        shown.append(PHASES[3])
    if kill_s is not None:
        shown.append(PHASES[6])
    return seed, [p for p in PHASES if p in shown], (result.outcome or {}).get("red", "?")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs=2, default=(0, 40), help="first and end seed")
    p.add_argument("--opponent", default="expert")
    p.add_argument("--network", default=model_path("tactics.bif"))
    p.add_argument("--max-time", type=float, default=600.0)
    p.add_argument("--fly-on", type=float, default=60.0,
                   help="sim s flown after the outcome (rules.fly_on_s, bvr-engage --fly-on)")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    seeds = range(*a.seeds)
    with ProcessPoolExecutor(a.workers) as pool:
        for seed, shown, outcome in pool.map(phases, seeds, [a.opponent] * len(seeds),
                                             [a.network] * len(seeds),
                                             [a.max_time] * len(seeds),
                                             [a.fly_on] * len(seeds)):
            print(f"seed {seed:4d} red {outcome:5s} {len(shown)}/8: {', '.join(shown)}",
                  flush=True)


if __name__ == "__main__":
    main()
