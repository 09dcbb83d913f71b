"""Random start geometry of an engagement (the expert dataset, ``bvr-engage
--random-geometry`` and ``bvr-tournament`` draw from the same function).

Red and blue start ``range_m`` apart on a random line of sight, their midpoint in a disc around
the scenario origin, each nose near the line of sight with probability ``p_near_aspect``;
altitudes and speeds are uniform in the actor's training ranges. The circular area is sized so
both start inside it.

A team scenario (coalitions ``red`` and ``blue``, any number of aircraft each) draws the same
two points, in the same order from the same generator, and places each coalition's formation
there (:func:`place_formations`): its shape is the scenario's, turned with the drawn heading.

| formation | rule |
| --- | --- |
| reference | the coalition's centroid (ENU) and its lead's heading (its first aircraft, scenario order) in the scenario |
| position | the drawn point + each aircraft's offset from the centroid, turned by drawn heading − lead's heading |
| heading | the drawn heading + the aircraft's heading − the lead's |
| altitude | the drawn altitude + the aircraft's altitude − the coalition's mean |
| speed | the drawn speed, every aircraft |
| area | a circle's radius: the farthest aircraft's distance + the drawn margin |
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import AircraftConfig, Scenario


@dataclass(frozen=True)
class GeometryConfig:
    """Ranges of the random start geometry.

    | key | unit | default | meaning |
    | --- | --- | --- | --- |
    | range_m | m | 40 000–100 000 | distance between the aircraft at the start |
    | center_offset_m | m | 20 000 | radius of the disc the midpoint is drawn in |
    | near_aspect_deg | deg | 60 | nose within ± this of the line of sight ... |
    | p_near_aspect | - | 0.7 | ... with this probability, else any heading |
    | altitude_m | m | 4000–10 000 | start altitude (inside the actor's training range) |
    | speed_mps | m/s | 220–320 | start true airspeed |
    | area_margin_m | m | 3000–30 000 | circular area radius = farther start point's distance + this |
    """

    range_m: tuple[float, float] = (40_000.0, 100_000.0)
    center_offset_m: float = 20_000.0
    near_aspect_deg: float = 60.0
    p_near_aspect: float = 0.7
    altitude_m: tuple[float, float] = (4000.0, 10_000.0)
    speed_mps: tuple[float, float] = (220.0, 320.0)
    area_margin_m: tuple[float, float] = (3000.0, 30_000.0)


def random_aircraft(base: Scenario, rng: np.random.Generator,
                    geometry: GeometryConfig) -> tuple[tuple[AircraftConfig, ...], dict]:
    """Red and blue :class:`AircraftConfig` in a random geometry around the
    origin of ``base`` (module docstring); also returns the drawn values."""
    g = geometry
    range_m = float(rng.uniform(*g.range_m))
    los = float(rng.uniform(0.0, 2.0 * math.pi))  # compass bearing red → blue
    r_off = g.center_offset_m * math.sqrt(float(rng.random()))
    a_off = float(rng.uniform(0.0, 2.0 * math.pi))
    mid_e, mid_n = r_off * math.sin(a_off), r_off * math.cos(a_off)
    ue, un = math.sin(los), math.cos(los)
    plane = frames.LocalTangentPlane(math.radians(base.origin_lat_deg),
                                     math.radians(base.origin_lon_deg))
    drawn: dict[str, float] = {"range_m": range_m, "los_bearing_deg": math.degrees(los),
                               "mid_east_m": mid_e, "mid_north_m": mid_n}
    coalition = {a.name: a.coalition for a in base.aircraft}
    aircraft = []
    for name, sign, bearing in (("red", -1.0, los), ("blue", 1.0, los + math.pi)):
        if rng.random() < g.p_near_aspect:
            off = float(rng.uniform(-g.near_aspect_deg, g.near_aspect_deg))
        else:
            off = float(rng.uniform(-180.0, 180.0))
        heading = (math.degrees(bearing) + off) % 360.0
        alt = float(rng.uniform(*g.altitude_m))
        speed = float(rng.uniform(*g.speed_mps))
        e, n = mid_e + sign * 0.5 * range_m * ue, mid_n + sign * 0.5 * range_m * un
        lat, lon, _ = plane.enu_to_geodetic(e, n, 0.0)
        aircraft.append(AircraftConfig(
            name=name, coalition=coalition.get(name, name), model="f16",
            lat_deg=math.degrees(lat), lon_deg=math.degrees(lon), altitude_m=alt,
            heading_deg=heading, speed_mps=speed, ai=True))
        drawn.update({f"{name}_heading_deg": heading, f"{name}_aspect_off_deg": off,
                      f"{name}_altitude_m": alt, f"{name}_speed_mps": speed})
    farthest = max(math.hypot(mid_e + s * 0.5 * range_m * ue, mid_n + s * 0.5 * range_m * un)
                   for s in (-1.0, 1.0))
    drawn["area_radius_m"] = farthest + float(rng.uniform(*g.area_margin_m))
    return tuple(aircraft), drawn


def place_formations(base: Scenario, points: Sequence[AircraftConfig],
                     drawn: dict) -> tuple[tuple[AircraftConfig, ...], float]:
    """Every aircraft of ``base`` (coalitions ``red`` and ``blue``) placed in its coalition's
    formation at the drawn point of that name (``points``: :func:`random_aircraft`'s red and
    blue; module table), and the circular area's radius for them. ``ValueError`` naming the
    coalitions unless they are exactly red and blue."""
    sides = sorted({a.coalition for a in base.aircraft})
    if sides != ["blue", "red"]:
        raise ValueError(f"random geometry needs coalitions red and blue, got {sides}")
    plane = frames.LocalTangentPlane(math.radians(base.origin_lat_deg),
                                     math.radians(base.origin_lon_deg))

    def enu(a: AircraftConfig) -> tuple[float, float]:
        e, n, _ = plane.geodetic_to_enu(math.radians(a.lat_deg), math.radians(a.lon_deg), 0.0)
        return e, n

    at = {p.name: p for p in points}
    placed: dict[str, AircraftConfig] = {}
    farthest = 0.0
    for side in sides:
        members = [a for a in base.aircraft if a.coalition == side]
        pos = [enu(a) for a in members]
        ce = sum(e for e, _ in pos) / len(pos)
        cn = sum(n for _, n in pos) / len(pos)
        alt = sum(a.altitude_m for a in members) / len(members)
        ref = at[side]
        re, rn = enu(ref)
        turn_deg = ref.heading_deg - members[0].heading_deg
        c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
        for a, (e, n) in zip(members, pos):
            de, dn = e - ce, n - cn
            # A compass turn (clockwise): north turns to east for +90 deg.
            pe, pn = re + de * c + dn * s, rn - de * s + dn * c
            farthest = max(farthest, math.hypot(pe, pn))
            lat, lon, _ = plane.enu_to_geodetic(pe, pn, 0.0)
            placed[a.name] = dataclasses.replace(
                a, lat_deg=math.degrees(lat), lon_deg=math.degrees(lon),
                altitude_m=ref.altitude_m + a.altitude_m - alt,
                heading_deg=(ref.heading_deg + a.heading_deg - members[0].heading_deg) % 360.0,
                speed_mps=ref.speed_mps)
    # random_aircraft's margin, on the farthest aircraft instead of the farther point.
    ue, un = math.sin(math.radians(drawn["los_bearing_deg"])), math.cos(
        math.radians(drawn["los_bearing_deg"]))
    points_far = max(math.hypot(drawn["mid_east_m"] + k * 0.5 * drawn["range_m"] * ue,
                                drawn["mid_north_m"] + k * 0.5 * drawn["range_m"] * un)
                     for k in (-1.0, 1.0))
    radius = farthest + drawn["area_radius_m"] - points_far
    return tuple(placed[a.name] for a in base.aircraft), radius


def random_scenario(base: Scenario, seed: int,
                    geometry: GeometryConfig | None = None) -> tuple[Scenario, dict]:
    """``base`` with seed ``seed`` and its red and blue placed where :func:`random_aircraft`
    draws them from ``numpy.random.default_rng(seed)``: position, altitude, heading and speed
    change, every other aircraft key stays; a circular area gets the drawn radius (to 0.1 m).
    A team scenario places each coalition's formation at its point (:func:`place_formations`).
    The same start as ``bvr-engage --random-geometry --seed <seed>``. Also returns the drawn
    values. ``ValueError`` unless the aircraft are exactly red and blue, or the coalitions
    exactly red and blue."""
    names = sorted(a.name for a in base.aircraft)
    points, drawn = random_aircraft(base, np.random.default_rng(int(seed)),
                                    geometry or GeometryConfig())
    rules = base.rules
    if names != ["blue", "red"]:
        try:
            aircraft, radius = place_formations(base, points, drawn)
        except ValueError as exc:
            raise ValueError(f"{exc} (or aircraft exactly red and blue)") from None
        drawn["area_radius_m"] = radius
        if rules.area_shape == "circle":
            rules = dataclasses.replace(rules, area_radius_m=round(radius, 1))
        return dataclasses.replace(base, aircraft=aircraft, seed=int(seed), rules=rules), drawn
    by_name = {a.name: a for a in points}
    aircraft = tuple(dataclasses.replace(
        a, lat_deg=by_name[a.name].lat_deg, lon_deg=by_name[a.name].lon_deg,
        altitude_m=by_name[a.name].altitude_m, heading_deg=by_name[a.name].heading_deg,
        speed_mps=by_name[a.name].speed_mps) for a in base.aircraft)
    if rules.area_shape == "circle":
        rules = dataclasses.replace(rules, area_radius_m=round(drawn["area_radius_m"], 1))
    return dataclasses.replace(base, aircraft=aircraft, seed=int(seed), rules=rules), drawn
