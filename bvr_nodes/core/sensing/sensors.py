"""What one aircraft's own sensors know: radar, missile-warning receiver, datalink, area, launch cue.

An aircraft never sees the opponent's ground truth except through this report. Unknown values
are NaN (no radar track → no target position), never zero.

| field | unit | meaning (paper's binary signal) |
| --- | --- | --- |
| time_s | s | sim time of the report |
| radar_track | 0/1 | the assigned opponent inside own radar range/azimuth/elevation limits (S) |
| target_east_m, target_north_m, target_up_m | m | assigned opponent's tracked position, ENU ``map``: own radar's, else a wingman's over the datalink (NaN without track) |
| target_v_east_mps, target_v_north_mps, target_v_up_mps | m/s | tracked opponent velocity, ENU (NaN without track) |
| target_range_m | m | slant range to the track (NaN without track) |
| target_bearing_rad | rad | compass bearing to the track, T_az (NaN without track) |
| target_elevation_rad | rad | elevation of the track above own horizon (NaN without track) |
| mwr_warning | 0/1 | an opponent missile with active seeker within MWR range (W) |
| missile_bearing_rad | rad | compass bearing to the nearest warned missile, M_az (NaN if none) |
| datalink_active | 0/1 | own missile in flight that still needs midcourse support (G) |
| guided_missile_bearing_rad | rad | compass bearing to own supported missile, G_az (NaN if none) |
| inside_area | 0/1 | inside the operational-area boundary (F) |
| launch_cue | 0/1 | track inside own launch zone (launch-zone table), a missile left, launch interval elapsed (L) |
| missiles_left | count | own missiles not yet fired |
| contact | 0/1 | a live opponent has been in contact: tracked at least once since the start, and not shot down by an own missile since (C, a tenth network parent: deviation) |
| rwr_tracked | 0/1 | radar warning receiver: an opponent's radar holds us (its track is on us) |
| rwr_bearing_rad | rad | compass bearing to the nearest such emitter (NaN if none) |
| rwr_launch | 0/1 | RWR launch indication: an opponent launch at us, for ``rwr_launch_share`` of launches, shown ``rwr_launch_hold_s`` |
| rwr_launch_bearing_rad | rad | compass bearing to the shooter of the indicated launch (NaN if none) |
| threat_shot_probability | - | shot belief: P(an opponent missile is in the air at us) from the RWR, the launch indications, own track of the emitter and the warning (:mod:`~bvr_nodes.core.sensing.threat`) |
| threat_time_to_impact_s | s | shot belief: estimated time to impact of the soonest believed missile (NaN: none believed) |
| threat_known_time_to_impact_s | s | shot belief, evidence only (a heard seeker, an indicated launch whose missile may still be in the air): its estimated time to impact (NaN: none known; K) |

Sensor models (parameters in :class:`~bvr_nodes.core.common.config.SensorsConfig`):

| sensor | model |
| --- | --- |
| radar | opponent tracked iff slant range <= ``radar_range_m`` and its line of sight lies within ``radar_azimuth_deg`` / ``radar_elevation_deg`` of the nose in body axes; measured range, bearing and elevation carry optional Gaussian noise, velocity per ENU component |
| missile-warning receiver | hears the active seeker of a missile aimed at this aircraft within ``mwr_range_m``; gives its bearing only (no range, no count) |
| datalink | own missiles not yet locked on by their seeker need midcourse support (G); G_az points at the oldest |
| area | own position inside the operational area (:mod:`bvr_nodes.core.weapons.engagement`) |
| launch cue | computed by the rules: track inside the launch zone (R_max or R_ne of the table swept from the missile model), missile left, launch interval elapsed; advice only, the world lets a pilot fire at any track |
| radar warning receiver | hears every opponent radar whose track is on this aircraft (no range limit of its own: the emitter's radar range is the limit); bearing of the nearest; a launch indication for a seeded share of launches (:mod:`~bvr_nodes.core.sensing.threat`) |
| shot belief | :class:`~bvr_nodes.core.sensing.threat.ShotBelief` over the RWR, own track and the warning: a probability and a time to impact, from own observations only |
| contact | the world's memory of this aircraft's radar: set by its first track of an opponent, cleared when one of its own missiles hits the tracked opponent (the missile's datalink reports the hit), so it tells the start of a round and the time after a kill from a search for a lost track |

What the missile-warning receiver hears (W, M_az): a radar warner detects emitters, so it hears
a missile only once its active seeker radiates (``MissileState.seeker_on``: from the moment the
seeker switches on, ~``seeker_range_m`` from the target, to the end of the flight, locked or
not; a seeker that lost the target in the Doppler notch keeps radiating while it searches, so
the warning stays on). A missile in its datalink midcourse is silent: the launch itself is not
heard. The receiver reports the bearing of the nearest such missile, no range or time to go.

The target is the one the coalition's sorting assigned (:mod:`~bvr_nodes.core.weapons.sorting`;
in a 1v1 the only opponent); the threat fields consider every opponent.

The world computes one report per aircraft per agent step (noise drawn once, from the scenario
seed) and serves it from :meth:`~bvr_nodes.core.simulation.world.World.sensor_report`.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

import numpy as np

from bvr_nodes.core.common.config import SensorsConfig
from bvr_nodes.core.common.frames import bearing_of_enu_vector
from bvr_nodes.core.common.vector import NamedVector
from bvr_nodes.core.flight.aircraft import AircraftState

NAN = math.nan


@dataclass(frozen=True, slots=True)
class SensorReport(NamedVector):
    """See module docstring for the table of fields."""

    LABEL: typing.ClassVar[str] = "sensor"

    time_s: float = 0.0
    radar_track: bool = False
    target_east_m: float = NAN
    target_north_m: float = NAN
    target_up_m: float = NAN
    target_v_east_mps: float = NAN
    target_v_north_mps: float = NAN
    target_v_up_mps: float = NAN
    target_range_m: float = NAN
    target_bearing_rad: float = NAN
    target_elevation_rad: float = NAN
    mwr_warning: bool = False
    missile_bearing_rad: float = NAN
    datalink_active: bool = False
    guided_missile_bearing_rad: float = NAN
    inside_area: bool = True
    launch_cue: bool = False
    missiles_left: int = 0
    contact: bool = False
    rwr_tracked: bool = False
    rwr_bearing_rad: float = NAN
    rwr_launch: bool = False
    rwr_launch_bearing_rad: float = NAN
    threat_shot_probability: float = 0.0
    threat_time_to_impact_s: float = NAN
    threat_known_time_to_impact_s: float = NAN


@dataclass(frozen=True, slots=True)
class RadarTrack:
    """One radar track as measured (noise included), ENU ``map`` frame.

    | field | unit | meaning |
    | --- | --- | --- |
    | target | - | name of the tracked aircraft (the rules need it; never put on a topic) |
    | east_m, north_m, up_m | m | measured position |
    | v_east_mps, v_north_mps, v_up_mps | m/s | measured velocity |
    | range_m | m | measured slant range |
    | bearing_rad | rad | measured compass bearing from own position |
    | elevation_rad | rad | measured elevation above own horizon |
    | off_boresight_rad | rad | true angle between own nose and the line of sight |
    """

    target: str
    east_m: float
    north_m: float
    up_m: float
    v_east_mps: float
    v_north_mps: float
    v_up_mps: float
    range_m: float
    bearing_rad: float
    elevation_rad: float
    off_boresight_rad: float


def line_of_sight_body(own: AircraftState, de: float, dn: float,
                       du: float) -> tuple[float, float]:
    """Azimuth (right +) and elevation (up +) of the ENU vector (de, dn, du) in body axes (rad).

    The NED vector is rotated by the aerospace Euler angles (roll, pitch, heading) into FRD.
    """
    sp, cp = math.sin(own.roll_rad), math.cos(own.roll_rad)
    st, ct = math.sin(own.pitch_rad), math.cos(own.pitch_rad)
    ss, cs = math.sin(own.heading_rad), math.cos(own.heading_rad)
    n, e, d = dn, de, -du
    x = ct * cs * n + ct * ss * e - st * d
    y = (sp * st * cs - cp * ss) * n + (sp * st * ss + cp * cs) * e + sp * ct * d
    z = (cp * st * cs + sp * ss) * n + (cp * st * ss - sp * cs) * e + cp * ct * d
    return math.atan2(y, x), math.atan2(-z, math.hypot(x, y))


def radar_track(own: AircraftState, other: AircraftState, other_name: str, cfg: SensorsConfig,
                rng: np.random.Generator | None = None) -> RadarTrack | None:
    """Own radar's track of ``other``, or ``None`` when it lies outside the radar's limits.

    Noise (when a sigma is non-zero) is drawn from ``rng``; the caller owns the seeded
    generator so that a run is reproducible.
    """
    de = other.east_m - own.east_m
    dn = other.north_m - own.north_m
    du = other.up_m - own.up_m
    r = math.sqrt(de * de + dn * dn + du * du)
    if r > cfg.radar_range_m or r <= 0.0:
        return None
    az, el = line_of_sight_body(own, de, dn, du)
    if abs(az) > math.radians(cfg.radar_azimuth_deg) or abs(el) > math.radians(
            cfg.radar_elevation_deg):
        return None
    bearing = math.atan2(de, dn)
    elevation = math.asin(max(-1.0, min(1.0, du / r)))
    ve, vn, vu = other.v_east_mps, other.v_north_mps, other.v_up_mps
    noisy = cfg.radar_range_sigma_m > 0.0 or cfg.radar_angle_sigma_deg > 0.0 or (
        cfg.radar_velocity_sigma_mps > 0.0)
    if noisy:
        if rng is None:
            raise ValueError("radar noise is configured but no random generator was given")
        z = rng.standard_normal(6)
        sa = math.radians(cfg.radar_angle_sigma_deg)
        r = max(1.0, r + cfg.radar_range_sigma_m * z[0])
        bearing += sa * z[1]
        elevation += sa * z[2]
        sv = cfg.radar_velocity_sigma_mps
        ve, vn, vu = ve + sv * z[3], vn + sv * z[4], vu + sv * z[5]
        horiz = r * math.cos(elevation)
        de, dn, du = horiz * math.sin(bearing), horiz * math.cos(bearing), r * math.sin(elevation)
    return RadarTrack(
        target=other_name, east_m=own.east_m + de, north_m=own.north_m + dn, up_m=own.up_m + du,
        v_east_mps=ve, v_north_mps=vn, v_up_mps=vu, range_m=r,
        bearing_rad=bearing % (2.0 * math.pi), elevation_rad=elevation,
        off_boresight_rad=math.acos(max(-1.0, min(1.0, math.cos(az) * math.cos(el)))))


def nearest_bearing(own: AircraftState, pos: np.ndarray, max_range_m: float = math.inf) -> float:
    """Compass bearing to the nearest of the ENU points ``pos`` (3, k) within range, else NaN."""
    if pos.shape[1] == 0:
        return NAN
    d = pos - np.array([[own.east_m], [own.north_m], [own.up_m]])
    r2 = (d * d).sum(axis=0)
    i = int(np.argmin(r2))
    if r2[i] > max_range_m * max_range_m:
        return NAN
    return bearing_of_enu_vector(float(d[0, i]), float(d[1, i]))


def build_report(time_s: float, own: AircraftState, track: RadarTrack | None,
                 mwr_bearing_rad: float, guided_bearing_rad: float, datalink_active: bool,
                 inside_area: bool, launch_cue: bool, missiles_left: int,
                 contact: bool = False, threat: typing.Mapping[str, float] | None = None,
                 radar: bool = True) -> SensorReport:
    """Assemble a :class:`SensorReport` from the sensor outputs (NaN where nothing is known);
    ``contact`` is the world's memory (module table), which a track sets; ``threat`` the
    ``rwr_*`` and ``threat_*`` fields (absent: nothing heard); ``radar``: ``track`` is own
    radar's (false: a wingman's over the datalink, so ``radar_track`` and the cue are 0)."""
    common = {**(threat or {}),
        "time_s": time_s, "mwr_warning": math.isfinite(mwr_bearing_rad),
        "missile_bearing_rad": mwr_bearing_rad, "datalink_active": datalink_active,
        "guided_missile_bearing_rad": guided_bearing_rad, "inside_area": inside_area,
        "launch_cue": launch_cue and track is not None and radar,
        "missiles_left": missiles_left,
        "contact": contact}
    if track is None:
        return SensorReport(radar_track=False, **common)
    return SensorReport(
        radar_track=radar, target_east_m=track.east_m, target_north_m=track.north_m,
        target_up_m=track.up_m, target_v_east_mps=track.v_east_mps,
        target_v_north_mps=track.v_north_mps, target_v_up_mps=track.v_up_mps,
        target_range_m=track.range_m, target_bearing_rad=track.bearing_rad,
        target_elevation_rad=track.elevation_rad, **common)
