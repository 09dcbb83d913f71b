"""``bvr-missile-defence``: fly-outs of the real missile against the real aircraft, per defence.

Which defence defeats a shot depends on when the target starts it and from where the shot
came. This sweep measures it as the launch zones are measured: the missile model, seeker,
Doppler notch and fuze of :mod:`~bvr_nodes.core.weapons.missile`, shot by a JSBSim F-16 at a
JSBSim F-16 flown by the shipped actor, in the world the rounds use
(:class:`~bvr_nodes.core.simulation.world.World`).

One fly-out:

| part | what it does |
| --- | --- |
| shooter (red) | starts at the origin heading at the target, fires one missile at step 0, then points its radar at the track (datalink support) at its start altitude and 280 m/s |
| target (blue) | starts ``range`` north at the ``aspect`` (0: nose on the shooter, 90: beam, 180: cold), 280 m/s; flies on until the ``trigger``, then the ``defence``; never fires |
| trigger | ``launch``: at once (a launch indication or the shot belief); ``warning``: when the missile-warning receiver hears the seeker (W) |
| end | the missile's hit or miss, or 150 s |

Defences (headings from the target's own sensors: the shooter's bearing from the RWR, the
missile's from the warning once heard):

| defence | flies |
| --- | --- |
| ``hold`` | straight and level (no defence) |
| ``drag`` | tail on the threat at 340 m/s: the missile's bearing when heard, else the shooter's + π |
| ``beam`` | 90° off the threat's bearing, the side nearer the nose, own altitude |
| ``beam_descend`` | the beam while descending to 2000 m: the missile looks down, the target's closing speed vanishes in the clutter (the notch) |
| ``beam_drag`` | the beam for ``beam_s``, then the drag |
| ``crank`` | 50° off the shooter's bearing, still closing (its own missile would stay supported) |
| ``pump`` | the drag for 20 s, then back nose on the shooter |

Result per cell: the expected kill, the fuze's pk (1 − pk if the warhead went off and the
draw spared the target), so one flight per cell is enough: geometry, missile and actor are
deterministic. Outputs (``--out``): ``table.json`` (every cell: range, aspect, altitudes,
defence, trigger, expected kill, end reason, time of flight) and ``table.md`` (miss
probability per defence and trigger against range, over aspects and altitude cases).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import ConfigError, Scenario, load_scenario
from bvr_nodes.core.common.frames import wrap_2pi, wrap_pi
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.simulation.runner import PilotStep, make_controller, run_engagement
from bvr_nodes.core.simulation.world import World
from bvr_nodes.models import default_actor_path
from bvr_nodes.training.parallel import map_jobs, single_thread_torch

DEFENCES: tuple[str, ...] = ("hold", "drag", "beam", "beam_descend", "beam_drag", "crank",
                             "pump")
TRIGGERS: tuple[str, ...] = ("launch", "warning")
RANGES_M: tuple[float, ...] = (15e3, 20e3, 25e3, 30e3, 35e3, 40e3, 45e3, 50e3)
ASPECTS_DEG: tuple[float, ...] = (0.0, 45.0, 90.0)
#: (shooter, target) altitudes: co-altitude and a look-down shot.
ALTITUDES_M: tuple[tuple[float, float], ...] = ((7000.0, 7000.0), (9000.0, 5000.0))
SPEED_MPS = 280.0
DRAG_SPEED_MPS = 340.0
BEAM_S = 10.0
PUMP_S = 20.0
CRANK_RAD = math.radians(50.0)
DESCEND_M = 2000.0
MAX_TIME_S = 150.0


@dataclasses.dataclass(frozen=True)
class Cell:
    """One fly-out (module table)."""

    range_m: float
    aspect_deg: float
    shooter_altitude_m: float
    target_altitude_m: float
    defence: str
    trigger: str


class SetpointSeat:
    """A runner seat flying ``setpoint(state, report, time_s)`` with the shipped actor."""

    def __init__(self, role: str, cell: Cell, actor_path: str) -> None:
        self.role, self.cell = role, cell
        self.controller = make_controller("actor", actor_path)
        self.reset()

    def reset(self) -> None:
        self.controller.reset()
        self.fired = False
        self.start_s: float | None = None
        self.side = 0.0
        self.threat_bearing = math.nan

    def step(self, state: AircraftState, world: World, name: str, stamp_ns: int) -> PilotStep:
        report = world.sensor_report(name)
        t = world.time_s
        fire = False
        if self.role == "shooter":
            heading = report.target_bearing_rad if report.radar_track else state.heading_rad
            alt, speed = self.cell.shooter_altitude_m, SPEED_MPS
            fire = not self.fired and report.radar_track
            self.fired = self.fired or fire
        else:
            heading, alt, speed = self._defend(state, report, t)
        cmd = self.controller.act(state, heading, alt, speed, 0.0 if self.start_s else 0.8)
        return PilotStep(cmd, fire)

    def _defend(self, state: AircraftState, report, t: float) -> tuple[float, float, float]:
        c = self.cell
        if math.isfinite(report.rwr_bearing_rad):
            self.threat_bearing = report.rwr_bearing_rad
        triggered = (report.mwr_warning if c.trigger == "warning" else t > 0.0)
        if self.start_s is None and triggered and c.defence != "hold":
            self.start_s = t
        if self.start_s is None:
            return state.heading_rad, c.target_altitude_m, SPEED_MPS
        threat = report.missile_bearing_rad if report.mwr_warning else self.threat_bearing
        if not math.isfinite(threat):
            threat = state.heading_rad + math.pi
        if self.side == 0.0:  # the beam side nearer the nose, chosen once
            self.side = 1.0 if abs(wrap_pi(threat + math.pi / 2 - state.heading_rad)) <= \
                abs(wrap_pi(threat - math.pi / 2 - state.heading_rad)) else -1.0
        since = t - self.start_s
        drag = wrap_2pi(threat + math.pi), c.target_altitude_m, DRAG_SPEED_MPS
        beam = wrap_2pi(threat + self.side * math.pi / 2), c.target_altitude_m, DRAG_SPEED_MPS
        if c.defence == "drag" or (c.defence == "beam_drag" and since >= BEAM_S):
            return drag
        if c.defence in ("beam", "beam_drag"):
            return beam
        if c.defence == "beam_descend":
            return beam[0], DESCEND_M, DRAG_SPEED_MPS
        if c.defence == "crank":
            shooter = self.threat_bearing if math.isfinite(self.threat_bearing) else threat
            return wrap_2pi(shooter + self.side * CRANK_RAD), c.target_altitude_m, SPEED_MPS
        if c.defence == "pump":
            if since < PUMP_S:
                return drag
            shooter = self.threat_bearing if math.isfinite(self.threat_bearing) else threat
            return shooter, c.target_altitude_m, SPEED_MPS
        raise ValueError(f"defence: {c.defence!r} is not one of {DEFENCES}")


def cell_scenario(base: Scenario, cell: Cell) -> Scenario:
    """``base`` with red at the origin and blue ``range_m`` north at the cell's aspect."""
    plane = frames.LocalTangentPlane(math.radians(base.origin_lat_deg),
                                     math.radians(base.origin_lon_deg))
    lat, lon, _ = plane.enu_to_geodetic(0.0, cell.range_m, 0.0)
    by = {a.name: a for a in base.aircraft}
    red = dataclasses.replace(by["red"], lat_deg=base.origin_lat_deg,
                              lon_deg=base.origin_lon_deg, altitude_m=cell.shooter_altitude_m,
                              heading_deg=0.0, speed_mps=SPEED_MPS)
    blue = dataclasses.replace(by["blue"], lat_deg=math.degrees(lat), lon_deg=math.degrees(lon),
                               altitude_m=cell.target_altitude_m,
                               heading_deg=(180.0 + cell.aspect_deg) % 360.0,
                               speed_mps=SPEED_MPS)
    rules = dataclasses.replace(base.rules, area_shape="circle", area_radius_m=400_000.0)
    return dataclasses.replace(base, aircraft=(red, blue), max_time_s=MAX_TIME_S, rules=rules,
                               seed=0)


def fly_cell(cell: Cell, base: Scenario, actor_path: str) -> dict:
    """Fly one cell; its row of ``table.json``."""
    single_thread_torch()
    scenario = cell_scenario(base, cell)
    pilots = {"red": SetpointSeat("shooter", cell, actor_path),
              "blue": SetpointSeat("target", cell, actor_path)}
    result = run_engagement(scenario, pilots)
    end = next((e for e in result.events if e["kind"] in ("hit", "miss")
                and e["aircraft"] == "red"), None)
    kill = 0.0
    reason = "in flight at the end"
    tof = math.nan
    if end is not None:
        tof = float(end.get("time_of_flight_s", math.nan))
        if end["kind"] == "hit":
            kill, reason = float(end.get("pk", 1.0)), "hit"
        else:
            reason = end["reason"]
            if reason.startswith("fuzed"):
                kill = float(reason.split("pk ")[1].rstrip(")"))
    crashed = result.status.get("blue") not in ("alive", "destroyed")
    return {**dataclasses.asdict(cell), "expected_kill": round(kill, 4), "end": reason,
            "time_of_flight_s": tof, "target_status": result.status.get("blue"),
            "target_crashed": crashed}


def _fly_star(args: tuple[Cell, Scenario, str]) -> dict:
    return fly_cell(*args)


def cells(ranges_m: Sequence[float] = RANGES_M, aspects_deg: Sequence[float] = ASPECTS_DEG,
          altitudes_m: Sequence[tuple[float, float]] = ALTITUDES_M,
          defences: Sequence[str] = DEFENCES) -> list[Cell]:
    """Every cell of the sweep (``hold`` once, without a trigger of its own)."""
    out = []
    for (hs, ht), r, a, d in itertools.product(altitudes_m, ranges_m, aspects_deg, defences):
        for trig in (("launch",) if d == "hold" else TRIGGERS):
            out.append(Cell(r, a, hs, ht, d, trig))
    return out


def table_md(rows: Sequence[dict]) -> str:
    """Miss probability (1 − mean expected kill over aspects and altitude cases) per defence
    and trigger against launch range, then the same per altitude case."""
    ranges = sorted({r["range_m"] for r in rows})
    keys = list(dict.fromkeys((r["defence"], r["trigger"]) for r in rows))

    def block(sub: list[dict]) -> str:
        head = ["defence", "trigger", *[f"{x / 1000:g} km" for x in ranges]]
        lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        for d, trig in keys:
            cellv = []
            for x in ranges:
                ks = [r["expected_kill"] for r in sub if r["defence"] == d
                      and r["trigger"] == trig and r["range_m"] == x]
                cellv.append(f"{1.0 - sum(ks) / len(ks):.2f}" if ks else "-")
            lines.append("| " + " | ".join([d, trig if d != "hold" else "-", *cellv]) + " |")
        return "\n".join(lines) + "\n"

    alts = sorted({(r["shooter_altitude_m"], r["target_altitude_m"]) for r in rows})
    text = ("# Missile defence fly-outs: miss probability (1 − expected kill)\n\n"
            "Over aspects " + ", ".join(f"{a:g}°" for a in sorted({r['aspect_deg']
                                                                     for r in rows}))
            + " and both altitude cases:\n\n" + block(list(rows)))
    for hs, ht in alts:
        text += f"\nShooter {hs:g} m, target {ht:g} m:\n\n" + block(
            [r for r in rows if (r["shooter_altitude_m"], r["target_altitude_m"]) == (hs, ht)])
    crashed = sum(r["target_crashed"] for r in rows)
    text += f"\nTarget crashed (operator error) in {crashed} of {len(rows)} fly-outs.\n"
    return text


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="bvr-missile-defence", description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=None, help="scenario YAML the fly-outs start from "
                   "(default: the package's config/scenario_default.yaml)")
    p.add_argument("--actor-model", default=default_actor_path(), help="actor state_dict")
    p.add_argument("--ranges-km", default=",".join(f"{r / 1000:g}" for r in RANGES_M),
                   help="launch ranges, km, comma-separated")
    p.add_argument("--aspects-deg", default=",".join(f"{a:g}" for a in ASPECTS_DEG),
                   help="target aspects at launch, deg (0 nose on the shooter)")
    p.add_argument("--defences", default=",".join(DEFENCES), help="defences to fly")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    p.add_argument("--out", required=True, help="output folder")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        ranges = [float(x) * 1000.0 for x in args.ranges_km.split(",")]
        aspects = [float(x) for x in args.aspects_deg.split(",")]
    except ValueError as exc:
        print(f"bvr-missile-defence: --ranges-km / --aspects-deg: {exc}", file=sys.stderr)
        return 2
    defences = [d.strip() for d in args.defences.split(",")]
    bad = [d for d in defences if d not in DEFENCES]
    if bad:
        print(f"bvr-missile-defence: --defences: {bad[0]!r} is not one of {DEFENCES}",
              file=sys.stderr)
        return 2
    if args.workers < 1:
        print(f"bvr-missile-defence: --workers: {args.workers} must be >= 1", file=sys.stderr)
        return 2
    from bvr_nodes.paths import share_path

    try:
        base = load_scenario(args.scenario or share_path("config", "scenario_default.yaml"))
    except ConfigError as exc:
        print(f"bvr-missile-defence: {exc}", file=sys.stderr)
        return 2
    todo = cells(ranges, aspects, ALTITUDES_M, defences)
    t0 = time.perf_counter()
    rows = map_jobs(_fly_star, [(c, base, args.actor_model) for c in todo], args.workers)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "table.json").write_text(json.dumps(
        {"command": "bvr-missile-defence " + " ".join(argv or sys.argv[1:]),
         "wall_time_s": round(time.perf_counter() - t0, 1), "rows": rows}, indent=1),
        encoding="utf-8")
    (out / "table.md").write_text(table_md(rows), encoding="utf-8")
    print(f"{len(rows)} fly-outs: {out / 'table.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
