"""Step-by-step trace of one tournament round in the in-process runner.

Flies the round the tournament flies for a geometry seed and prints, for ``--aircraft``,
every step where its maneuver or one of S / L / G / W changes (and every ``--every-s``): sim
time, maneuver, the
signals, ΔD, ΔH, φA, φT, own altitude, speed and roll, and the opponent's line of sight in
own body axes (``sensors.line_of_sight_body``, what the radar's azimuth / elevation limits
see); then the round's launches, hits and misses.

    .venv/bin/python scripts/trace_round.py 3 --ai blue --opponent disciplined \
        --maneuver-config my_maneuvers.yaml
"""

from __future__ import annotations

import argparse
import math

from bvr_nodes.analysis import tournament
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.sensing.fuzzy import hard_states
from bvr_nodes.core.sensing.sensors import line_of_sight_body
from bvr_nodes.core.simulation.runner import TacticalPilot, run_engagement
from bvr_nodes.core.tactics.maneuvers import load_maneuver_config
from bvr_nodes.paths import share_path
from bvr_nodes.training.teacher_table import inside_no_escape, teacher_key


class TracedPilot:
    """A :class:`TacticalPilot` that prints what changed at each step."""

    def __init__(self, pilot: TacticalPilot, label: str, every_s: float = 0.0) -> None:
        self.pilot, self.label, self._last = pilot, label, None
        self.every_s, self._next_s = every_s, 0.0

    def reset(self) -> None:
        self.pilot.reset()
        self._last = None

    def step(self, state, world, name, stamp_ns):
        out = self.pilot.step(state, world, name, stamp_ns)
        sit, d = out.situation, out.decision
        key = (d.maneuver, sit.s_radar_track, sit.l_launch_cue, sit.g_datalink_guidance,
               sit.w_missile_warning)
        periodic = self.every_s > 0 and sit.time_s >= self._next_s
        if key != self._last or periodic:
            if self.every_s > 0:
                self._next_s = (sit.time_s // self.every_s + 1) * self.every_s
            other = next(s for n, s in world.states.items() if n != name)
            az, el = line_of_sight_body(state, other.east_m - state.east_m,
                                        other.north_m - state.north_m, other.up_m - state.up_m)
            deg = math.degrees
            print(f"{self.label} t={sit.time_s:6.1f} {d.maneuver.value:19s} "
                  f"S={sit.s_radar_track:d} L={sit.l_launch_cue:d} G={sit.g_datalink_guidance:d} "
                  f"W={sit.w_missile_warning:d} dD={sit.delta_d_m / 1000:5.1f} km "
                  f"dH={sit.delta_h_m:6.0f} phiA={deg(sit.phi_a_rad):5.0f} "
                  f"phiT={deg(sit.phi_t_rad):5.0f} h={state.altitude_m:5.0f} "
                  f"v={state.airspeed_mps:4.0f} roll={deg(state.roll_rad):5.0f} "
                  f"los az={deg(az):5.0f} el={deg(el):5.0f} "
                  f"opp h={other.altitude_m:5.0f} v={other.airspeed_mps:4.0f} "
                  f"key={teacher_key(hard_states(sit), inside_no_escape(sit))}")
            self._last = key
        return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("seed", type=int, help="geometry seed (the tournament's)")
    p.add_argument("--ai", default="red", choices=("red", "blue"), help="colour of the bayes seat")
    p.add_argument("--opponent", default="expert", help="the other seat")
    p.add_argument("--aircraft", default="ai", choices=("ai", "opponent", "both"),
                   help="whose steps to print")
    p.add_argument("--actor-model", default=None, help="default: the shipped actor")
    p.add_argument("--maneuver-config", default=None,
                   help="the bayes seat's ManeuverConfig YAML (default: the network's own)")
    p.add_argument("--max-time", type=float, default=600.0)
    p.add_argument("--every-s", type=float, default=0.0,
                   help="also print a line every this many sim s (0: only on changes)")
    args = p.parse_args()
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    extra = {"actor_model": args.actor_model} if args.actor_model else {}
    if args.maneuver_config:
        extra["maneuver_config"] = load_maneuver_config(args.maneuver_config)
    settings = tournament.Settings(base, args.max_time, disengage_when_empty=True, **extra)
    scenario, _ = tournament.round_start(args.seed, settings)
    opp = "blue" if args.ai == "red" else "red"
    pilots = {args.ai: tournament.make_pilot("bayes", scenario, settings),
              opp: tournament.make_pilot(args.opponent, scenario, settings)}
    shown = {"ai": {args.ai}, "opponent": {opp}, "both": {args.ai, opp}}[args.aircraft]
    pilots = {c: TracedPilot(pl, "AI " if c == args.ai else "OPP", args.every_s) if c in shown else pl
              for c, pl in pilots.items()}
    result = run_engagement(scenario, pilots)
    for e in result.events:
        if e["kind"] in ("launch", "hit", "miss", "outcome"):
            print({k: v for k, v in e.items() if k in ("time_s", "kind", "aircraft", "range_m",
                                                       "reason", "result")})


if __name__ == "__main__":
    main()
