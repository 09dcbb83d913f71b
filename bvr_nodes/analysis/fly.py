"""``bvr-fly``: fly a scenario in-process with the core World and write what a person can look at.

A flight-only check of a scenario (no tactics, no weapons; ``bvr-engage`` flies the full
engagement). Every aircraft flies a gentle level turn (``--turn-deg-s``, red right, blue left) at its initial altitude and speed
through :func:`~bvr_nodes.core.weapons.engagement.hold_command`; no weapons are fired.

| output | content |
| --- | --- |
| ``<out>/flight.png`` | plan view (east/north, km) and altitude over time of every aircraft |
| ``<out>/flight.json`` | scenario, duration, speed of the run, per-aircraft summary, events |

Usage: ``bvr-fly [--seconds 120] [--scenario FILE] [--out out] [--turn-deg-s 1.5]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from bvr_nodes.core.common.config import ConfigError, load_scenario, to_dict
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import hold_command


def fly(world: World, seconds: float, turn_rad_s: float) -> dict[str, list[tuple]]:
    """Step ``world`` for ``seconds``; returns per-aircraft tracks (t, east, north, alt, speed)."""
    start = {n: world.states[n] for n in world.aircraft}
    tracks = {n: [] for n in world.aircraft}
    steps = round(seconds / 0.2)
    for _ in range(steps + 1):
        for n, s in world.states.items():
            tracks[n].append((world.time_s, s.east_m, s.north_m, s.altitude_m, s.airspeed_mps))
        if world.step_count == steps or not any(world.alive.values()):
            break
        commands = {}
        for i, (n, s0) in enumerate(start.items()):
            sign = 1.0 if i % 2 == 0 else -1.0  # first aircraft turns right, the next left
            bearing = s0.heading_rad + sign * turn_rad_s * world.time_s
            commands[n] = hold_command(world.states[n], bearing % (2 * math.pi), s0.altitude_m,
                                       s0.airspeed_mps)
        world.step(commands)
    return tracks


def plot(tracks: dict[str, list[tuple]], colours: dict[str, str], path: Path) -> None:
    """Plan view and altitude profile, as a PNG (matplotlib Agg: no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (plan, alt) = plt.subplots(1, 2, figsize=(12, 5))
    for n, tr in tracks.items():
        t, e, no, h, _ = zip(*tr)
        c = colours.get(n, "grey")
        plan.plot([x / 1e3 for x in e], [y / 1e3 for y in no], color=c, label=n)
        plan.plot(e[0] / 1e3, no[0] / 1e3, "o", color=c)
        alt.plot(t, h, color=c, label=n)
    plan.set(xlabel="east (km)", ylabel="north (km)", title="plan view (o = start)")
    plan.set_aspect("equal", adjustable="datalim")
    plan.grid(True)
    plan.legend()
    alt.set(xlabel="sim time (s)", ylabel="altitude MSL (m)", title="altitude")
    alt.grid(True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def summary(world: World, tracks: dict[str, list[tuple]], wall_s: float, scenario_path: str) -> dict:
    names = list(tracks)
    sep = [math.dist(a[1:4], b[1:4]) for a, b in zip(tracks[names[0]], tracks[names[-1]])]
    out = {"scenario": scenario_path, "sim_time_s": world.time_s, "steps": world.step_count,
           "wall_time_s": round(wall_s, 3),
           "real_time_factor": round(world.time_s / max(wall_s, 1e-9), 1),
           "min_separation_m": round(min(sep), 1) if len(names) > 1 else None,
           "aircraft": {}, "events": [e.as_dict() for e in world.events],
           "config": to_dict(world.scenario)}
    for n, tr in tracks.items():
        s = world.states[n]
        out["aircraft"][n] = {
            "alive": world.alive[n], "final_east_m": round(s.east_m, 1),
            "final_north_m": round(s.north_m, 1), "final_altitude_m": round(s.altitude_m, 1),
            "final_heading_deg": round(math.degrees(s.heading_rad), 1),
            "altitude_min_m": round(min(p[3] for p in tr), 1),
            "altitude_max_m": round(max(p[3] for p in tr), 1),
            "speed_min_mps": round(min(p[4] for p in tr), 1),
            "speed_max_mps": round(max(p[4] for p in tr), 1),
        }
    return out


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-fly``; 0 on success, 2 on a configuration error."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=120.0, help="sim seconds to fly")
    parser.add_argument("--scenario", default="", help="scenario YAML (default: the package's)")
    parser.add_argument("--out", default="out", help="output folder")
    parser.add_argument("--turn-deg-s", type=float, default=1.5, help="turn rate (deg/s)")
    args = parser.parse_args(argv)
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    try:
        if not args.scenario:
            from bvr_nodes.paths import share_path

            args.scenario = str(share_path("config", "scenario_default.yaml"))
        if not 0.2 <= args.seconds <= 36000.0:
            raise ConfigError(f"--seconds: {args.seconds} is out of range [0.2, 36000]")
        world = World(load_scenario(args.scenario))
    except (ConfigError, FileNotFoundError) as exc:
        print(f"bvr-fly: configuration error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    tracks = fly(world, args.seconds, math.radians(args.turn_deg_s))
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    colours = {a.name: a.coalition for a in world.scenario.aircraft}
    plot(tracks, colours, out / "flight.png")
    result = summary(world, tracks, wall, args.scenario)
    (out / "flight.json").write_text(json.dumps(result, indent=2))
    for n, a in result["aircraft"].items():
        print(f"{n}: alive={a['alive']} altitude {a['altitude_min_m']:.0f}..{a['altitude_max_m']:.0f}"
              f" m, speed {a['speed_min_mps']:.0f}..{a['speed_max_mps']:.0f} m/s")
    print(f"{result['sim_time_s']:.1f} s flown in {wall:.2f} s wall "
          f"(x{result['real_time_factor']:.0f}); wrote {out / 'flight.png'} and "
          f"{out / 'flight.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
