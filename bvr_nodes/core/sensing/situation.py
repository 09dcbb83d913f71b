"""Situational awareness (paper section 2.2): own state + own sensor report -> :class:`Situation`.

An aircraft assesses the engagement from what it knows: its own :class:`AircraftState` and its
own :class:`SensorReport`. It never reads the opponent's ground truth. Whatever needs the radar
track is NaN without one, never zero.

Definitions (T_az = compass bearing from own aircraft to the track; psi = compass bearing of a
horizontal velocity vector; all angles compass-style, clockwise positive):

| symbol | field | unit | definition |
| --- | --- | --- | --- |
| ΔD | ``delta_d_m`` | m | slant range to the track (the sensor's range, else from positions) |
| ΔH | ``delta_h_m`` | m | target altitude − own altitude (Earth-curvature corrected, see below) |
| φA | ``phi_a_rad`` | rad | wrap(T_az − psi_A) ∈ [−π, π): own velocity → LOS (antenna train) |
| φT | ``phi_t_rad`` | rad | wrap(T_az − psi_T) ∈ [−π, π): target velocity → LOS (aspect) |
| VA | ``v_a_mps`` | m/s | own speed, norm of the ENU velocity |
| VT | ``v_t_mps`` | m/s | target speed, norm of the tracked ENU velocity |
| Δφ | ``delta_phi_rad`` | rad | φT − φA wrapped by the paper's three cases to [−π, π] |
| S_D | ``s_d`` | - | clip(ΔD / 100 km) ∈ [0, 1] |
| S_H | ``s_h`` | - | clip(ΔH / 10 000 m) |
| S_V | ``s_v`` | - | clip((VT − VA) / 340 m/s) |
| S_A | ``s_a`` | - | angle advantage 1 − (abs φA + abs φT) / 180° ∈ [−1, 1] (deviation, below) |
| W | ``w_missile_warning`` | 0/1 | missile-warning receiver: an opponent seeker is active on us |
| S | ``s_radar_track`` | 0/1 | own radar holds a track of the opponent |
| G | ``g_datalink_guidance`` | 0/1 | own missile in flight needs midcourse support |
| F | ``f_inside_area`` | 0/1 | inside the operational area |
| L | ``l_launch_cue`` | 0/1 | track inside the launch zone (table R_max or R_ne) and a missile left |
| C | ``c_contact`` | 0/1 | a live opponent has been in contact: tracked since the start, not shot down since (deviation, below) |

Extra fields the maneuver library needs (the tactics node sees only ``<ac>/situation``):

| field | unit | meaning |
| --- | --- | --- |
| ``time_s`` | s | sim time of the report the situation was built from |
| ``own_heading_rad`` | rad | own compass heading (nose), [0, 2π) |
| ``own_altitude_m`` | m | own altitude above MSL |
| ``own_east_m``, ``own_north_m`` | m | own ENU ``map`` position (for the penetration P_az) |
| ``target_bearing_rad`` | rad | T_az, compass bearing to the track (NaN without track) |
| ``missile_bearing_rad`` | rad | M_az, compass bearing to the warned missile (NaN if none) |
| ``guided_missile_bearing_rad`` | rad | G_az, compass bearing to own guided missile (NaN: none) |
| ``missiles_left`` | count | own missiles not yet fired |

Threat awareness (:mod:`~bvr_nodes.core.sensing.threat`; inputs beyond the paper's, a deviation):

| symbol | field | unit | definition |
| --- | --- | --- | --- |
| T | ``t_threat`` | 0/1 | a shot at us is probably in the air and due soon: ``threat_shot_probability`` ≥ :data:`THREAT_THRESHOLD` and ``threat_time_to_impact_s`` ≤ :data:`THREAT_HORIZON_S` (a heard seeker, W, counts) |
| K | ``k_launch_known`` | 0/1 | a shot at us is known to be in the air and due soon: the belief's evidence without its assumed shots (a launch indication less than its time of flight ago, or a heard seeker, W) with ``threat_known_time_to_impact_s`` ≤ :data:`THREAT_HORIZON_S`; so K is set at the launch of a near shot (25 km and closer) and before the warning of a far one, for the indicated share of launches |
| | ``threat_shot_probability`` | - | the shot belief (sensors) |
| | ``threat_time_to_impact_s`` | s | its estimated time to impact (NaN: no threat) |
| | ``rwr_bearing_rad`` | rad | compass bearing to the emitter that holds us (NaN: none) |
| | ``rwr_launch`` | 0/1 | a launch indication is shown |

Reading of the paper (section 2.2 and Fig. 3) and deviations:

- φA and φT are the two "relative heading angles" of Fig. 3, both measured from each aircraft's
  velocity to the red→blue line of sight, signed in [−180°, 180°] as the text says. With the
  paper's formula Δφ = φT − φA (wrapped) the LOS cancels and Δφ = wrap(psi_A − psi_T): the
  relative heading, which is what the text calls Δφ ("the relative heading angle ... expressed
  by Δφ"). The wrap is the paper's three-case formula, applied once (φT − φA lies in
  (−2π, 2π)); ``delta_phi_rad`` keeps it.
- **S_A is the angle advantage, not Δφ / 180° (deviation).** Because the LOS cancels, Δφ cannot
  tell who is behind whom: a tail chase and being chased give the same Δφ = 0, and the network
  could not tell an attack from a defence. S_A = 1 − (|φA| + |φT|) / π uses both angles of
  Fig. 3 (antenna train |φA|: own nose off the LOS; aspect |φT|: the target's velocity off the
  LOS, 0 when it flies away from us): +1 in the target's rear hemisphere pointing at it
  (offensive), 0 head-on or both cold, −1 with the target behind us pointing at us
  (defensive). Same range and fuzzy sets as before (P > 0.5: offensive, N < −0.5: defensive).
- **C, contact, is a tenth binary signal (deviation).** With no track the nine signals are
  the same at the start of a round, in a search for a lost track and after a kill, so a
  network over them cannot fly the paper's Fig 15 sequence (directional breakthrough at the
  start and again after the kill, the S maneuver to search in between). C is the sensors'
  memory (:class:`~bvr_nodes.core.sensing.sensors.SensorReport` ``contact``): Y from the first
  track of the opponent until an own missile reports hitting it.
- ``S_D = ΔD / 100`` has no unit in the paper; ΔD is read in km so that 100 km → 1 (a BVR
  scale; with metres every BVR range would saturate at 1).
- ΔH sign: target minus own, the same order as the paper's S_V = (VT − VA) / 340.
- The ENU ``up`` of two aircraft far from the origin is not their altitude difference: the
  tangent plane drops below the sphere by r² / 2R (785 m at 100 km), so ΔH adds
  (r_T² − r_A²) / 2R, r being the horizontal distance from the origin.
- VA and VT are ground-velocity norms for both aircraft, so that S_V compares like with like
  (the track gives the target's ground velocity; there is no wind in the simulation).
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass

from bvr_nodes.core.common.frames import bearing_of_enu_vector, wrap_pi
from bvr_nodes.core.common.vector import NamedVector
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.sensors import SensorReport

NAN = math.nan

#: Paper scale of S_D: 100 (km, see module docstring).
DISTANCE_SCALE_M = 100_000.0
#: Paper scale of S_H: 10 000 m.
ALTITUDE_SCALE_M = 10_000.0
#: Paper scale of S_V: 340 m/s (about Mach 1 at sea level).
SPEED_SCALE_MPS = 340.0
#: Mean Earth radius for the tangent-plane curvature correction of ΔH.
EARTH_RADIUS_M = 6_371_000.0
#: P(a shot in the air) from which T is set: a shot more likely than not.
THREAT_THRESHOLD = 0.5
#: T waits until the believed shot is due within this (s): a drag begun ~25 s before impact
#: defeats shots from 25 km and beyond (results/missile_defence), and one begun earlier
#: gives up the attack for nothing when no shot was fired.
THREAT_HORIZON_S = 25.0
#: Below this horizontal speed a velocity has no usable direction; use the nose heading.
_MIN_TRACK_SPEED_MPS = 1.0


@dataclass(frozen=True, slots=True)
class Situation(NamedVector):
    """The situational vector, the four scores and the binary signals (see module tables)."""

    LABEL: typing.ClassVar[str] = "situation"

    delta_d_m: float = NAN
    delta_h_m: float = NAN
    phi_a_rad: float = NAN
    phi_t_rad: float = NAN
    v_a_mps: float = NAN
    v_t_mps: float = NAN
    s_d: float = NAN
    s_h: float = NAN
    s_v: float = NAN
    s_a: float = NAN
    w_missile_warning: bool = False
    s_radar_track: bool = False
    g_datalink_guidance: bool = False
    f_inside_area: bool = True
    l_launch_cue: bool = False
    c_contact: bool = False
    time_s: float = 0.0
    delta_phi_rad: float = NAN
    own_heading_rad: float = NAN
    own_altitude_m: float = NAN
    own_east_m: float = NAN
    own_north_m: float = NAN
    target_bearing_rad: float = NAN
    missile_bearing_rad: float = NAN
    guided_missile_bearing_rad: float = NAN
    missiles_left: int = 0
    t_threat: bool = False
    threat_shot_probability: float = 0.0
    threat_time_to_impact_s: float = NAN
    k_launch_known: bool = False
    rwr_bearing_rad: float = NAN
    rwr_launch: bool = False


SITUATION_FIELDS: tuple[str, ...] = Situation.field_names()


def height_difference_m(own_east_m: float, own_north_m: float, own_up_m: float,
                        east_m: float, north_m: float, up_m: float) -> float:
    """Altitude of the point (east, north, up) minus own altitude, both in ``map`` ENU: the
    ``up`` difference plus the tangent plane's drop below the sphere, (r_T² − r_A²) / 2R
    (module docstring, ΔH). NaN in, NaN out."""
    r2_t = east_m ** 2 + north_m ** 2
    r2_a = own_east_m ** 2 + own_north_m ** 2
    return (up_m - own_up_m) + (r2_t - r2_a) / (2.0 * EARTH_RADIUS_M)


def paper_wrap_deg(delta_deg: float) -> float:
    """The paper's three-case wrap of φT − φA (degrees): −360 above 180, +360 below −180."""
    if delta_deg > 180.0:
        return delta_deg - 360.0
    if delta_deg < -180.0:
        return delta_deg + 360.0
    return delta_deg


def angle_advantage(phi_a_rad: float, phi_t_rad: float) -> float:
    """S_A = 1 − (|φA| + |φT|) / π (module docstring): +1 offensive, −1 defensive, NaN if
    either angle is unknown."""
    return 1.0 - (abs(phi_a_rad) + abs(phi_t_rad)) / math.pi


def _clip(x: float) -> float:
    # NaN passes through: min/max would silently turn it into a bound.
    return x if math.isnan(x) else min(1.0, max(-1.0, x))


def _track_bearing(v_east: float, v_north: float, fallback: float) -> float:
    if math.hypot(v_east, v_north) < _MIN_TRACK_SPEED_MPS:
        return fallback
    return bearing_of_enu_vector(v_east, v_north)


def assess(own: AircraftState, report: SensorReport) -> Situation:
    """Build the :class:`Situation` from own state and own sensors only (see module tables)."""
    v_a = math.sqrt(own.v_east_mps ** 2 + own.v_north_mps ** 2 + own.v_up_mps ** 2)
    psi_a = _track_bearing(own.v_east_mps, own.v_north_mps, own.heading_rad)

    de = report.target_east_m - own.east_m
    dn = report.target_north_m - own.north_m
    du = report.target_up_m - own.up_m
    # NaN positions (no track) make every derived value NaN by arithmetic, as intended.
    delta_d = report.target_range_m
    if not math.isfinite(delta_d):
        delta_d = math.sqrt(de * de + dn * dn + du * du)
    t_az = report.target_bearing_rad
    if not math.isfinite(t_az) and math.isfinite(de) and math.isfinite(dn):
        t_az = bearing_of_enu_vector(de, dn)
    delta_h = height_difference_m(own.east_m, own.north_m, own.up_m, report.target_east_m,
                                  report.target_north_m, report.target_up_m)

    tv_e, tv_n, tv_u = report.target_v_east_mps, report.target_v_north_mps, report.target_v_up_mps
    v_t = math.sqrt(tv_e * tv_e + tv_n * tv_n + tv_u * tv_u)
    if math.isfinite(tv_e) and math.isfinite(tv_n) \
            and math.hypot(tv_e, tv_n) >= _MIN_TRACK_SPEED_MPS:
        psi_t = bearing_of_enu_vector(tv_e, tv_n)
    else:
        psi_t = NAN

    if math.isfinite(t_az):
        phi_a = wrap_pi(t_az - psi_a)
        phi_t = wrap_pi(t_az - psi_t) if math.isfinite(psi_t) else NAN
    else:
        phi_a = phi_t = NAN
    if math.isfinite(phi_a) and math.isfinite(phi_t):
        delta_phi = math.radians(paper_wrap_deg(math.degrees(phi_t - phi_a)))
    else:
        delta_phi = NAN

    return Situation(
        delta_d_m=delta_d,
        delta_h_m=delta_h,
        phi_a_rad=phi_a,
        phi_t_rad=phi_t,
        v_a_mps=v_a,
        v_t_mps=v_t,
        s_d=_clip(delta_d / DISTANCE_SCALE_M),
        s_h=_clip(delta_h / ALTITUDE_SCALE_M),
        s_v=_clip((v_t - v_a) / SPEED_SCALE_MPS),
        s_a=_clip(angle_advantage(phi_a, phi_t)),
        w_missile_warning=bool(report.mwr_warning),
        s_radar_track=bool(report.radar_track),
        g_datalink_guidance=bool(report.datalink_active),
        f_inside_area=bool(report.inside_area),
        l_launch_cue=bool(report.launch_cue),
        c_contact=bool(report.contact),
        time_s=report.time_s,
        delta_phi_rad=delta_phi,
        own_heading_rad=own.heading_rad,
        own_altitude_m=own.altitude_m,
        own_east_m=own.east_m,
        own_north_m=own.north_m,
        target_bearing_rad=t_az,
        missile_bearing_rad=report.missile_bearing_rad,
        guided_missile_bearing_rad=report.guided_missile_bearing_rad,
        missiles_left=int(report.missiles_left),
        t_threat=bool(report.threat_shot_probability >= THREAT_THRESHOLD
                      and report.threat_time_to_impact_s <= THREAT_HORIZON_S),
        threat_shot_probability=report.threat_shot_probability,
        threat_time_to_impact_s=report.threat_time_to_impact_s,
        k_launch_known=bool(report.threat_known_time_to_impact_s <= THREAT_HORIZON_S),
        rwr_bearing_rad=report.rwr_bearing_rad,
        rwr_launch=bool(report.rwr_launch),
    )
