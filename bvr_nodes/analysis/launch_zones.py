"""Launch-zone sweep: R_max and R_ne of the shipped missile model over altitude x speed x aspect.

    bvr-launch-zones                                    # full sweep -> bvr_nodes/models/launch_zones.json
    bvr-launch-zones --plot results/launch_zones/launch_zones.png
    bvr-launch-zones --quick --out /tmp/zones.json      # coarse grid, for tests

What one shot is (the table's meaning is in :mod:`bvr_nodes.core.weapons.launch_zones`):

| part | model |
| --- | --- |
| missile | :class:`~bvr_nodes.core.weapons.missile.MissileBank` with the default :class:`~bvr_nodes.core.common.config.WeaponsConfig`, launched as ``World._launches`` does: from the shooter's position and velocity, with its radar track as the first datalink message |
| shooter | flies straight and level at the grid speed and altitude, keeps the target on its radar (datalink) whenever it lies inside the radar's range and scan limits (:class:`~bvr_nodes.core.common.config.SensorsConfig`, level attitude) |
| target, R_max | a point flying straight and level at ``TARGET_SPEED_MPS`` with the grid aspect, same altitude |
| target, R_ne | a JSBSim F-16 at the same start, flown by :class:`~bvr_nodes.core.flight.pid.PidAutopilot` from the moment of launch to the heading away from the shooter, full throttle (afterburner), holding its altitude |
| hit | the fuze functions (closest approach inside ``fuze_radius_m`` with the seeker locked): the zone is where the missile gets there; the kill draw (pk) is not the table's business |

Search over range, per cell and zone: all ranges of a ladder (``LADDER_M``) are flown at once
(one missile per range in one bank, each with its own shooter: the missiles do not interact),
the largest range that hits and the next ladder range bound the answer, and rounds of
``PER_ROUND`` evenly spaced shots shrink that bracket below the tolerance. The largest hit
wins, so a short-range gap (minimum range, a notch) does not fool the search. The no-escape
target's path does not depend on the launch range, so it is flown once per altitude and
aspect and shared by every shot of that column. ``R_ne`` is stored as ``min(R_ne, R_max)``:
a no-escape shot must also hit the target that does not turn.

Cost: about ``(ladder + 2 rounds) x 2 zones`` bank flights per cell; the full grid (5 x 5 x 9
cells) takes a few minutes on two cores (the wall time is recorded in the table's ``meta``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from bvr_nodes.core.common.config import SensorsConfig, WeaponsConfig, to_dict
from bvr_nodes.core.common.frames import LocalTangentPlane
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, Aircraft, InitialConditions
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.weapons.launch_zones import DEFAULT_FILE, LaunchZones
from bvr_nodes.core.weapons.missile import EARTH_RADIUS_M, MissileBank
from bvr_nodes.models import model_path

#: Target speed of every shot (m/s): ~Mach 0.85-0.95 between 1.5 and 12 km.
TARGET_SPEED_MPS = 280.0
#: Launch ranges flown first (m); the answer is bracketed between two of them.
LADDER_M = (2000.0, 4000.0, 7000.0, 10000.0, 14000.0, 19000.0, 25000.0, 32000.0, 40000.0,
            50000.0, 62000.0, 76000.0, 92000.0, 110000.0, 135000.0, 165000.0)
#: Shots per refinement round: the bracket shrinks (PER_ROUND + 1) times per round.
PER_ROUND = 9
#: Where the no-escape target starts (the map origin; the shooter is south of it).
ORIGIN_LAT_DEG, ORIGIN_LON_DEG = 30.0, 120.0
#: Commanded speed of the no-escape target: above anything an F-16 reaches, so the speed
#: loop saturates the throttle at full afterburner.
FULL_POWER_SPEED_MPS = 1000.0


@dataclass(frozen=True)
class Grid:
    """Launch conditions of a sweep (shooter altitude, shooter speed, target aspect)."""

    altitudes_m: tuple[float, ...]
    speeds_mps: tuple[float, ...]
    aspects_deg: tuple[float, ...]
    tolerance_m: float

    @property
    def cells(self) -> int:
        return len(self.altitudes_m) * len(self.speeds_mps) * len(self.aspects_deg)


#: The shipped table. Aspects are denser about the beam, where the Doppler notch (+-6 deg of
#: the beam at 280 m/s) makes the zone change fastest.
FULL_GRID = Grid(altitudes_m=(1500.0, 3000.0, 6000.0, 9000.0, 12000.0),
                 speeds_mps=(200.0, 250.0, 300.0, 350.0, 400.0),
                 aspects_deg=(0.0, 30.0, 60.0, 80.0, 90.0, 100.0, 120.0, 150.0, 180.0),
                 tolerance_m=250.0)
#: A coarse grid for tests and a quick look (~1/40 of the full sweep's shots).
QUICK_GRID = Grid(altitudes_m=(3000.0, 9000.0), speeds_mps=(300.0,),
                  aspects_deg=(0.0, 90.0, 180.0), tolerance_m=2000.0)


@dataclass(frozen=True)
class TargetPath:
    """A target's ENU position and velocity at every agent step from launch (``(3, T)``)."""

    pos_m: np.ndarray
    vel_mps: np.ndarray


def _steps(cfg: WeaponsConfig) -> int:
    """Agent steps that cover the longest flight, plus the step's end point."""
    return math.ceil(cfg.max_flight_time_s / AGENT_DT_S) + 2


def _target_velocity(aspect_rad: float, speed_mps: float) -> np.ndarray:
    """ENU velocity of a target north of a north-flying shooter, seen at ``aspect_rad``."""
    return np.array([speed_mps * math.sin(aspect_rad), -speed_mps * math.cos(aspect_rad), 0.0])


def straight_path(altitude_m: float, aspect_rad: float, steps: int,
                  speed_mps: float = TARGET_SPEED_MPS) -> TargetPath:
    """The R_max target: straight and level from the origin at ``altitude_m``."""
    v = _target_velocity(aspect_rad, speed_mps)
    t = np.arange(steps) * AGENT_DT_S
    pos = np.array([0.0, 0.0, altitude_m])[:, None] + v[:, None] * t
    return TargetPath(pos, np.repeat(v[:, None], steps, axis=1))


def cold_turn_path(altitude_m: float, aspect_rad: float, steps: int,
                   speed_mps: float = TARGET_SPEED_MPS) -> TargetPath:
    """The R_ne target: a JSBSim F-16 that turns away from the shooter (to north) at launch.

    Starts trimmed at the origin with the aspect's heading; the PID autopilot then flies
    heading 0 (directly away from the shooter, who is due south), ``altitude_m`` and full
    throttle.
    """
    plane = LocalTangentPlane(math.radians(ORIGIN_LAT_DEG), math.radians(ORIGIN_LON_DEG))
    jet = Aircraft("f16", plane)
    heading = math.atan2(math.sin(aspect_rad), -math.cos(aspect_rad)) % (2.0 * math.pi)
    state = jet.reset(InitialConditions(ORIGIN_LAT_DEG, ORIGIN_LON_DEG, altitude_m, heading,
                                        speed_mps))
    pilot = PidAutopilot()
    pos, vel = np.empty((3, steps)), np.empty((3, steps))
    for k in range(steps):
        pos[:, k] = state.east_m, state.north_m, state.up_m
        vel[:, k] = state.v_east_mps, state.v_north_mps, state.v_up_mps
        state = jet.step(pilot.act(state, 0.0, altitude_m, FULL_POWER_SPEED_MPS))
    return TargetPath(pos, vel)


def fly_shots(path: TargetPath, altitude_m: float, shooter_speed_mps: float,
              ranges_m: list[float], cfg: WeaponsConfig, sensors: SensorsConfig) -> list[bool]:
    """Whether a missile launched at t = 0 from each range hits the target on ``path``.

    Aircraft 0 is the target; aircraft ``1 + i`` is the shooter of range ``i``, due south of
    the target start, flying north straight and level (its tangent-plane height chosen so
    that its altitude at launch is ``altitude_m``). Each shooter datalinks the true target
    state while its radar (level attitude) would see the target.
    """
    m = len(ranges_m)
    rng = np.asarray(ranges_m, dtype=float)
    s0 = np.stack([np.zeros(m), -rng, altitude_m - rng * rng / (2.0 * EARTH_RADIUS_M)])
    sv = np.array([0.0, shooter_speed_mps, 0.0])
    bank = MissileBank(cfg)
    p_t, v_t = path.pos_m, path.vel_mps
    for i in range(m):
        bank.launch(i + 1, i + 1, 0, 0.0, s0[:, i], sv, p_t[:, 0], v_t[:, 0])
    alive = np.ones(m + 1, dtype=bool)
    track_of = np.full(m + 1, -1, dtype=np.intp)
    track_pv = np.zeros((6, m + 1))
    az_lim, el_lim = math.radians(sensors.radar_azimuth_deg), math.radians(
        sensors.radar_elevation_deg)
    hit = [False] * m

    def positions(k: int) -> np.ndarray:
        return np.concatenate([p_t[:, k:k + 1], s0 + sv[:, None] * (k * AGENT_DT_S)], axis=1)

    pos1 = positions(0)
    for k in range(p_t.shape[1] - 1):
        pos0, pos1 = pos1, positions(k + 1)
        d = p_t[:, k:k + 1] - pos0[:, 1:]
        r = np.sqrt((d * d).sum(axis=0))
        seen = (r <= sensors.radar_range_m) & (np.abs(np.arctan2(d[0], d[1])) <= az_lim) & (
            np.abs(np.arcsin(np.clip(d[2] / r, -1.0, 1.0))) <= el_lim)
        track_of[1:] = np.where(seen, 0, -1)
        track_pv[:3, 1:] = p_t[:, k:k + 1]
        track_pv[3:, 1:] = v_t[:, k:k + 1]
        for e in bank.step(k * AGENT_DT_S, AGENT_DT_S, np.stack([pos0, pos1]), alive, track_of,
                           track_pv):
            if e.kind == "hit" or (e.kind == "miss" and e.detail["reason"].startswith("fuzed")):
                hit[e.missile_id - 1] = True
        if bank.n == 0:
            break
    return hit


def largest_hit_range(shots: Callable[[list[float]], list[bool]], tolerance_m: float,
                      ladder_m: tuple[float, ...] = LADDER_M,
                      per_round: int = PER_ROUND) -> tuple[float, int]:
    """Largest range (m) that hits, to ``tolerance_m``, and the number of shots flown.

    0 when no ladder range hits; the top of the ladder when it does.
    """
    ranges = list(ladder_m)
    hits = shots(ranges)
    flown = len(ranges)
    if not any(hits):
        return 0.0, flown
    i = max(k for k, h in enumerate(hits) if h)
    if i == len(ranges) - 1:
        return ranges[-1], flown
    lo, hi = ranges[i], ranges[i + 1]
    while hi - lo > tolerance_m:
        pts = [float(x) for x in np.linspace(lo, hi, per_round + 2)[1:-1]]
        hits = shots(pts)
        flown += len(pts)
        ok = [k for k, h in enumerate(hits) if h]
        if ok:
            lo = pts[ok[-1]]
            hi = pts[ok[-1] + 1] if ok[-1] + 1 < len(pts) else hi
        else:
            hi = pts[0]
    return lo, flown


@dataclass(frozen=True)
class Column:
    """One sweep task: a shooter altitude and a target aspect, every shooter speed."""

    altitude_m: float
    aspect_deg: float
    speeds_mps: tuple[float, ...]
    tolerance_m: float
    weapons: WeaponsConfig
    sensors: SensorsConfig


def sweep_column(col: Column) -> dict:
    """R_max and R_ne (m) of one column for every speed, and the shots flown."""
    aspect = math.radians(col.aspect_deg)
    steps = _steps(col.weapons)
    straight = straight_path(col.altitude_m, aspect, steps)
    cold = cold_turn_path(col.altitude_m, aspect, steps)
    r_max, r_ne, flown = [], [], 0
    for speed in col.speeds_mps:
        for path, out in ((straight, r_max), (cold, r_ne)):
            r, n = largest_hit_range(
                lambda rs, p=path, s=speed: fly_shots(p, col.altitude_m, s, rs, col.weapons,
                                                      col.sensors), col.tolerance_m)
            out.append(r)
            flown += n
    return {"altitude_m": col.altitude_m, "aspect_deg": col.aspect_deg, "r_max_m": r_max,
            "r_ne_m": r_ne, "shots": flown}


def config_hash(cfg: WeaponsConfig) -> str:
    """SHA-256 (first 16 hex digits) of the missile configuration's canonical JSON."""
    text = json.dumps(to_dict(cfg), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def sweep(grid: Grid, weapons: WeaponsConfig | None = None, sensors: SensorsConfig | None = None,
          workers: int = 1, progress: bool = True, command: str = "") -> LaunchZones:
    """Sweep the whole grid (columns spread over ``workers`` processes); the table."""
    weapons = weapons or WeaponsConfig()
    sensors = sensors or SensorsConfig()
    cols = [Column(a, k, grid.speeds_mps, grid.tolerance_m, weapons, sensors)
            for a in grid.altitudes_m for k in grid.aspects_deg]
    t0 = time.perf_counter()
    bar = tqdm(total=len(cols), desc="launch zones", unit="column", disable=not progress)
    results = []
    if workers <= 1:
        for c in cols:
            results.append(sweep_column(c))
            bar.update()
    else:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            for res in pool.imap_unordered(sweep_column, cols):
                results.append(res)
                bar.update()
    bar.close()
    wall_s = time.perf_counter() - t0
    shape = (len(grid.altitudes_m), len(grid.speeds_mps), len(grid.aspects_deg))
    r_max, r_ne = np.zeros(shape), np.zeros(shape)
    for res in results:
        i, k = grid.altitudes_m.index(res["altitude_m"]), grid.aspects_deg.index(res["aspect_deg"])
        r_max[i, :, k], r_ne[i, :, k] = res["r_max_m"], res["r_ne_m"]
    clamped = int(np.count_nonzero(r_ne > r_max))
    meta = {
        "command": command, "wall_time_s": round(wall_s, 1), "workers": workers,
        "shots": int(sum(r["shots"] for r in results)), "tolerance_m": grid.tolerance_m,
        "ladder_m": list(LADDER_M), "per_round": PER_ROUND,
        "r_ne_clamped_to_r_max": clamped,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "target": {"speed_mps": TARGET_SPEED_MPS, "r_max": "straight and level",
                   "r_ne": "JSBSim f16, PidAutopilot to the heading away from the shooter at "
                           "launch, full throttle, same altitude"},
        "shooter": "straight and level, radar track (datalink) while inside SensorsConfig limits",
        "hit": "fuze functions (closest approach <= fuze_radius_m, seeker locked)",
        "weapons_hash": config_hash(weapons), "weapons": to_dict(weapons),
        "sensors": to_dict(sensors),
    }
    return LaunchZones(grid.altitudes_m, grid.speeds_mps,
                       tuple(math.radians(a) for a in grid.aspects_deg), r_max,
                       np.minimum(r_ne, r_max), TARGET_SPEED_MPS, meta)


def plot_zones(zones: LaunchZones, out_png: str, speed_mps: float = 300.0) -> None:
    """Target-centred zone diagram at ``speed_mps`` per altitude, and R vs altitude."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 6))
    ax = fig.add_subplot(1, 2, 1)
    aspects = np.radians(np.linspace(0.0, 180.0, 181))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(zones.altitudes_m)))
    for alt, c in zip(zones.altitudes_m, colors):
        for fn, style, tag in ((zones.r_max_m, "-", "R_max"), (zones.r_ne_m, "--", "R_ne")):
            r = np.array([fn(alt, speed_mps, a) for a in aspects]) / 1000.0
            # The shooter's position relative to the target, target nose up the page: an
            # aspect A puts the shooter A off the target's nose.
            x, y = r * np.sin(aspects), r * np.cos(aspects)
            label = f"{tag} {alt / 1000:g} km" if tag == "R_max" or alt == zones.altitudes_m[0] \
                else None
            ax.plot(x, y, style, color=c, label=label)
            ax.plot(-x, y, style, color=c)
    ax.plot([0.0], [0.0], "k^", ms=10)
    ax.set(aspect="equal", xlabel="km (target at the origin, nose up)", ylabel="km",
           title=f"launch zones vs a {zones.target_speed_mps:g} m/s target, shooter "
                 f"{speed_mps:g} m/s (solid R_max, dashed R_ne)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax2 = fig.add_subplot(1, 2, 2)
    alts = np.linspace(zones.altitudes_m[0], zones.altitudes_m[-1], 50)
    for aspect_deg, c in ((0.0, "C0"), (90.0, "C1"), (180.0, "C2")):
        a = math.radians(aspect_deg)
        for speed, lw in ((zones.speeds_mps[0], 1.0), (zones.speeds_mps[-1], 2.0)):
            ax2.plot(alts / 1000.0, [zones.r_max_m(h, speed, a) / 1000.0 for h in alts], "-",
                     color=c, lw=lw, label=f"R_max aspect {aspect_deg:g}, {speed:g} m/s")
            ax2.plot(alts / 1000.0, [zones.r_ne_m(h, speed, a) / 1000.0 for h in alts], "--",
                     color=c, lw=lw)
    ax2.set(xlabel="shooter altitude (km)", ylabel="range (km)",
            title="R_max (solid), R_ne (dashed) vs altitude")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    os.makedirs(os.path.dirname(out_png) or ".", exist_ok=True)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None,
                    help=f"table path (default: the package's models/{DEFAULT_FILE}; with "
                         "--quick: out/launch_zones_quick.json)")
    ap.add_argument("--plot", default=None, metavar="PNG", help="also draw the zones")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                    help="processes (default: min(2, cpus))")
    ap.add_argument("--quick", action="store_true", help="coarse grid (tests, a quick look)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error("--workers must be >= 1")
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    out = args.out or ("out/launch_zones_quick.json" if args.quick else model_path(DEFAULT_FILE))
    grid = QUICK_GRID if args.quick else FULL_GRID
    command = shlex.join(["bvr-launch-zones", *(sys.argv[1:] if argv is None else argv)])
    zones = sweep(grid, workers=args.workers, progress=not args.no_progress, command=command)
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    zones.save(out)
    print(f"{out}: {grid.cells} cells, {zones.meta['shots']} shots, "
          f"{zones.meta['wall_time_s']:.0f} s on {args.workers} worker(s)")
    if args.plot:
        plot_zones(zones, args.plot)
        print(args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())

