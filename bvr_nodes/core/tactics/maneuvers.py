"""The six tactical maneuvers of the paper's Table 1 → heading / altitude / speed setpoints.

Each maneuver turns the current :class:`~bvr_nodes.core.sensing.situation.Situation` into a
:class:`Setpoint` for the PHP-ROW actor: a compass heading, an altitude, an airspeed, the roll
weight ROW the actor observes (1 = stability, roll strongly penalised; 0 = agility, roll
freely) and the fire flag. Every setpoint is finite: missing information falls back as listed.

| maneuver | heading (compass) | altitude | speed | ROW | fire | fallback (unknown → next) |
| --- | --- | --- | --- | --- | --- | --- |
| directional_attack | P_az | 6000 m | 280 m/s | 0.8 | no | P_az → own heading |
| climbing_expansion | T_az | 8000 m | 280 m/s | 0.5 | no | T_az → T_last → P_az → own heading |
| tail_escape | M_az + π | 6000 m | 300 m/s | 0.0 | no (``shoot_back``: L and not G) | M_az + π → T_az + π → RWR bearing + π → T_last + π → own |
| offset_guidance | G_az + π/6 | 6000 m | 280 m/s | 0.8 | no | G_az + π/6 → T_az + π/6 → own |
| s_maneuver | C_az = base ± A | 6000 m | 280 m/s | 0.3 | no | base: T_az → T_last → P_az → own |
| weapon_launch | hold own | hold own | hold own | 1.0 | L and not G | directional-attack values |

(Altitudes, speeds and ROW are the :class:`ManeuverConfig` defaults.) P_az is undefined within
``arrival_radius_m`` of the penetration point; the weapon launch holds the situation's own
heading, altitude and speed (ground speed: there is no wind) and falls back only if they are NaN.

P_az: compass bearing from own position to the penetration point; T_az: to the radar track;
M_az: to the warned missile; G_az: to own missile under datalink support (all from the
situation). T_last: the bearing of the last radar track, for ``search_memory_s`` after it was
lost (:class:`TrackMemory`; 0 = never, Table 1): a track at the edge of the radar's ±60° comes
and goes, and without it every drop-out sent the search back toward P_az, away from the
target, so the aircraft never turned onto it. The S pattern is a square wave in sim time:
C_az = base + A for ``t mod T < T/2``, base − A otherwise, so a weave is reproducible in
lockstep and needs no state. The fire flag of the weapon launch also needs "not G": the
launch cue stays up after a launch, so holding the maneuver would otherwise ripple-fire every
missile on consecutive steps; with one missile under support the next shot waits until its
seeker goes active.

ROW per maneuver follows the paper's maneuverability remarks (section 2.3.1): low requirement →
stability (directional attack, offset guidance, weapon launch), moderate → 0.5 (climbing
expansion), high → agility (tail escape), situation-dependent large turns → 0.3 (S maneuver).

Deviations from Table 1 (all configurable; the paper's exact values are one YAML away):

- Altitudes "2000/4000 km" (text) / "2000/4000 (m)" (table): read as metres, and as the
  *difference* between cruise and climb kept at 2000 m, but the base lifted to 6000 m
  (20 000 ft): at 2000 m an F-16 flies only 1000 m above the paper's own 1 km crash floor and
  an AIM-120-class missile loses much of its range in dense air. Defaults: cruise 6000 m,
  climb 8000 m (inside the actor's training range 2000–11 000 m).
- Speed "0.59 m/s" (text) / "0.59 (M)" (table): read as Mach per the table header; Mach 0.59 is
  a subsonic-drone cruise (≈ 187 m/s at 6000 m), slow for an F-16 BVR shooter whose missile
  inherits its speed, so the default cruise is 280 m/s (≈ Mach 0.88 at 6000 m) and the tail
  escape runs at 300 m/s to drain the missile's energy (the table uses one speed for all).
"""

from __future__ import annotations

import enum
import math
import os
import typing
from dataclasses import dataclass, field, replace

from bvr_nodes.core.common.config import ConfigError, from_dict, load_yaml
from bvr_nodes.core.common.frames import bearing_of_enu_vector, wrap_2pi
from bvr_nodes.core.common.vector import NamedVector
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.weapons.launch_zones import default_zones


class Maneuver(enum.StrEnum):
    """The six maneuvers of Table 1, in the network's state order."""

    DIRECTIONAL_ATTACK = "directional_attack"
    CLIMBING_EXPANSION = "climbing_expansion"
    TAIL_ESCAPE = "tail_escape"
    OFFSET_GUIDANCE = "offset_guidance"
    S_MANEUVER = "s_maneuver"
    WEAPON_LAUNCH = "weapon_launch"


MANEUVERS: tuple[Maneuver, ...] = tuple(Maneuver)
MANEUVER_NAMES: tuple[str, ...] = tuple(m.value for m in Maneuver)


def _rng(lo: float, hi: float) -> dict[str, float]:
    return {"lo": lo, "hi": hi}


@dataclass(frozen=True)
class FlightSpec:
    """Altitude, speed and ROW of one flying maneuver. No defaults here on purpose: the one
    default of each key lives in :class:`ManeuverConfig`, and a partial YAML entry is an error
    rather than a silent mix of two defaults.

    | key | unit | range | meaning |
    | --- | --- | --- | --- |
    | altitude_m | m | 500–20 000 | desired altitude above MSL |
    | speed_mps | m/s | 80–700 | desired true airspeed |
    | row | - | 0–1 | roll weight observed by the actor (1 stability, 0 agility) |
    """

    altitude_m: float = field(metadata=_rng(500.0, 20000.0))
    speed_mps: float = field(metadata=_rng(80.0, 700.0))
    row: float = field(metadata=_rng(0.0, 1.0))


@dataclass(frozen=True)
class HoldSpec:
    """The weapon launch holds altitude and speed; only its ROW is configured.

    | key | unit | range | meaning |
    | --- | --- | --- | --- |
    | row | - | 0–1 | roll weight observed by the actor |
    """

    row: float = field(metadata=_rng(0.0, 1.0))


@dataclass(frozen=True)
class ManeuverConfig:
    """Parameters of the maneuver library (see the module table for how each is used).

    | key | unit | default | meaning |
    | --- | --- | --- | --- |
    | penetration_east_m, penetration_north_m | m | 0, 0 | penetration point in ``map`` (*) |
    | arrival_radius_m | m | 1000 | closer than this to the point, P_az is undefined: hold heading |
    | directional_attack | - | 6000 m, 280 m/s, ROW 0.8 | :class:`FlightSpec` |
    | climbing_expansion | - | 8000 m, 280 m/s, ROW 0.5 | :class:`FlightSpec` |
    | tail_escape | - | 6000 m, 300 m/s, ROW 0.0 | :class:`FlightSpec` |
    | offset_guidance | - | 6000 m, 280 m/s, ROW 0.8 | :class:`FlightSpec` |
    | s_maneuver | - | 6000 m, 280 m/s, ROW 0.3 | :class:`FlightSpec` |
    | weapon_launch | - | ROW 1.0 | :class:`HoldSpec` |
    | offset_angle_rad | rad | π/6 | offset guidance: heading = G_az + this (Table 1) |
    | s_amplitude_rad | rad | π/4 | S maneuver: heading offset either side of the base |
    | s_period_s | s | 60 | S maneuver: one full left-right cycle |
    | escape_offset_rad | rad | 0 | tail escape from a warned missile: heading M_az + π ± this, the side nearer own heading; 0 = drag (Table 1), π/2 = beam (a notch) |
    | fire_zone | - | 1 | weapon launch: fire only when ΔD ≤ R_ne + fire_zone · (R_max − R_ne) of own shot now (:func:`shot_ranges_m`); 1 = on the cue alone (the paper), 0 = inside R_ne |
    | search_memory_s | s | 0 | S maneuver and climbing expansion without a track: steer about the last track's bearing for this long after losing it (T_last, :class:`TrackMemory`); 0 = the penetration point at once (Table 1) |
    | notch_above_m | m | inf | tail escape from a warned missile whose shooter (the track) flies at least this far above us: beam it (M_az ± π/2, the side nearer own heading) instead of the drag, because a look-down seeker loses a beaming target in the Doppler notch (``results/missile_defence``: beam at the warning defeats look-down shots the drag does not); inf = never (Table 1) |
    | shoot_back | 0/1 | false | tail escape: fire on the launch cue first, when no own missile is under support and the track is inside ``shoot_back_zone`` (the step the escape begins, the nose is still on the track); false = never (Table 1: the escape does not fire) |
    | shoot_back_zone | - | 1 | the shoot-back's zone, as ``fire_zone``: ΔD ≤ R_ne + this · (R_max − R_ne) |
    | pursuit_margin_mps | m/s | 0 | S maneuver and climbing expansion on a track that runs (its velocity within 90° of the line of sight, abs φT < π/2): fly at least V_T + this, at most :data:`PURSUIT_SPEED_CAP_MPS` (:func:`pursuit_speed_mps`); 0 = the maneuver's own speed (Table 1) |

    (*) The default is the scenario origin, which lies between the two start points.
    """

    penetration_east_m: float = field(default=0.0, metadata=_rng(-1e7, 1e7))
    penetration_north_m: float = field(default=0.0, metadata=_rng(-1e7, 1e7))
    arrival_radius_m: float = field(default=1000.0, metadata=_rng(0.0, 1e6))
    directional_attack: FlightSpec = field(default_factory=lambda: FlightSpec(6000.0, 280.0, 0.8))
    climbing_expansion: FlightSpec = field(default_factory=lambda: FlightSpec(8000.0, 280.0, 0.5))
    tail_escape: FlightSpec = field(default_factory=lambda: FlightSpec(6000.0, 300.0, 0.0))
    offset_guidance: FlightSpec = field(default_factory=lambda: FlightSpec(6000.0, 280.0, 0.8))
    s_maneuver: FlightSpec = field(default_factory=lambda: FlightSpec(6000.0, 280.0, 0.3))
    weapon_launch: HoldSpec = field(default_factory=lambda: HoldSpec(1.0))
    offset_angle_rad: float = field(default=math.pi / 6.0, metadata=_rng(-math.pi, math.pi))
    s_amplitude_rad: float = field(default=math.pi / 4.0, metadata=_rng(0.0, math.pi / 2.0))
    s_period_s: float = field(default=60.0, metadata=_rng(1.0, 3600.0))
    escape_offset_rad: float = field(default=0.0, metadata=_rng(0.0, math.pi / 2.0))
    fire_zone: float = field(default=1.0, metadata=_rng(0.0, 1.0))
    search_memory_s: float = field(default=0.0, metadata=_rng(0.0, 600.0))
    pursuit_margin_mps: float = field(default=0.0, metadata=_rng(0.0, 200.0))
    notch_above_m: float = field(default=math.inf, metadata=_rng(0.0, math.inf))
    shoot_back: bool = False
    shoot_back_zone: float = field(default=1.0, metadata=_rng(0.0, 1.0))

    @classmethod
    def from_dict(cls, data: typing.Mapping[str, typing.Any]) -> ManeuverConfig:
        """Strict load (unknown keys, wrong types, out-of-range values raise ``ConfigError``)."""
        return from_dict(cls, dict(data))


def load_maneuver_config(path: str | os.PathLike) -> dict[str, typing.Any]:
    """The :class:`ManeuverConfig` keys of a YAML file, checked (an empty file: ``{}``); read
    with :func:`~bvr_nodes.core.common.config.load_yaml`'s bounds. A bad file, key or value
    raises ``ConfigError`` naming the file (what ``tactics_node``'s ``maneuver_config``,
    ``bvr-tournament --maneuver-config`` and ``bvr-train-tactics --maneuver-config`` read)."""
    data = load_yaml(path, "maneuver config")
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ConfigError(f"maneuver config {path}: not a mapping of ManeuverConfig keys")
    try:
        ManeuverConfig.from_dict(data)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"maneuver config {path}: {' '.join(str(exc).split())}") from exc
    return data


@dataclass(frozen=True, slots=True)
class Setpoint(NamedVector):
    """What the actor flies.

    | field | unit | meaning |
    | --- | --- | --- |
    | heading_rad | rad | desired compass heading, [0, 2π) |
    | altitude_m | m | desired altitude above MSL |
    | speed_mps | m/s | desired true airspeed |
    | row | - | roll weight, 0..1 |
    | fire | 0/1 | launch a missile now |
    """

    heading_rad: float
    altitude_m: float
    speed_mps: float
    row: float
    fire: bool = False

    LABEL: typing.ClassVar[str] = "setpoint"
    REQUIRED: typing.ClassVar[tuple[str, ...]] = ("heading_rad", "altitude_m", "speed_mps", "row")

    def clamped(self) -> tuple[Setpoint, list[str]]:
        """This setpoint inside the flight envelope the actor was trained for, and the names of
        the fields that had to move (heading is wrapped to [0, 2π), never counted).

        | field | range |
        | --- | --- |
        | altitude_m | :data:`SETPOINT_ALTITUDE_RANGE_M` |
        | speed_mps | :data:`SETPOINT_SPEED_RANGE_MPS` |
        | row | [0, 1] |
        """
        limits = (("altitude_m", SETPOINT_ALTITUDE_RANGE_M), ("speed_mps", SETPOINT_SPEED_RANGE_MPS),
                  ("row", (0.0, 1.0)))
        values = {n: getattr(self, n) for n, _ in limits}
        moved = []
        for n, (lo, hi) in limits:
            v = min(max(values[n], lo), hi)
            if v != values[n]:
                moved.append(n)
                values[n] = v
        heading = self.heading_rad % (2.0 * math.pi)
        if not moved and heading == self.heading_rad:
            return self, moved
        return Setpoint(heading, values["altitude_m"], values["speed_mps"], values["row"],
                        self.fire), moved


#: Altitude (m MSL) and true-airspeed (m/s) ranges a setpoint is clamped to: the actor's
#: training targets (2–11 km, 180–400 m/s) widened to the envelope it can still fly safely.
SETPOINT_ALTITUDE_RANGE_M = (1500.0, 14000.0)
SETPOINT_SPEED_RANGE_MPS = (150.0, 450.0)

SETPOINT_FIELDS: tuple[str, ...] = Setpoint.field_names()


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _first_finite(*values: float) -> float:
    for v in values:
        if math.isfinite(v):
            return v
    return 0.0  # Nothing known at all (not even own heading): fly north rather than NaN.


def penetration_bearing(situation: Situation, config: ManeuverConfig) -> float:
    """P_az: compass bearing to the penetration point; NaN when at the point or position unknown."""
    de = config.penetration_east_m - situation.own_east_m
    dn = config.penetration_north_m - situation.own_north_m
    if not _finite(de, dn) or math.hypot(de, dn) <= config.arrival_radius_m:
        return math.nan
    return bearing_of_enu_vector(de, dn)


def s_pattern_offset(time_s: float, config: ManeuverConfig) -> float:
    """Heading offset of the S pattern at ``time_s``: +A in the first half period, −A after."""
    phase = math.fmod(time_s, config.s_period_s)
    if phase < 0.0:
        phase += config.s_period_s
    return config.s_amplitude_rad if phase < 0.5 * config.s_period_s else -config.s_amplitude_rad


def _fly(spec: FlightSpec, heading_rad: float, speed_mps: float | None = None) -> Setpoint:
    return Setpoint(wrap_2pi(heading_rad), spec.altitude_m,
                    spec.speed_mps if speed_mps is None else speed_mps, spec.row, False)


#: Fastest pursuit speed (m/s): the top of the actor's training speed targets
#: (:class:`~bvr_nodes.training.env.EnvConfig` ``target_speed_mps``); faster is untested flight.
PURSUIT_SPEED_CAP_MPS = 400.0


def pursuit_speed_mps(spec: FlightSpec, situation: Situation, config: ManeuverConfig) -> float:
    """Speed of a maneuver that closes on the track: the spec's, or, with
    ``pursuit_margin_mps`` > 0 and a track that runs (abs φT < π/2: its velocity points away
    from us), at least V_T + the margin, capped at :data:`PURSUIT_SPEED_CAP_MPS`. Without it an
    opponent that turns cold at the tail escape's 300 m/s is never caught by a pursuit at the
    cruise's 280 m/s (``experiments/pursuit_sweep.sh``)."""
    v_t, phi_t = situation.v_t_mps, situation.phi_t_rad
    if (config.pursuit_margin_mps <= 0.0 or not situation.s_radar_track
            or not _finite(v_t, phi_t) or abs(phi_t) >= 0.5 * math.pi):
        return spec.speed_mps
    return max(spec.speed_mps, min(v_t + config.pursuit_margin_mps, PURSUIT_SPEED_CAP_MPS))


class TrackMemory:
    """T_last: the compass bearing of the last radar track and when it was seen (sim s).

    One per aircraft, fed every situation (:meth:`observe`); :meth:`bearing_rad` gives it for
    ``memory_s`` after the track was lost, NaN after that, before any track, or with memory 0.
    """

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """A new engagement: nothing seen yet."""
        self._bearing_rad, self._time_s = math.nan, -math.inf

    def observe(self, situation: Situation) -> None:
        """Remember the track of ``situation`` if it has one."""
        if situation.s_radar_track and _finite(situation.target_bearing_rad, situation.time_s):
            self._bearing_rad, self._time_s = situation.target_bearing_rad, situation.time_s

    def bearing_rad(self, time_s: float, memory_s: float) -> float:
        """T_last at ``time_s``, or NaN when it is older than ``memory_s``, unknown, or from
        the future (sim time went back: a new engagement on a node that was not reset)."""
        if memory_s > 0.0 and 0.0 <= time_s - self._time_s <= memory_s:
            return self._bearing_rad
        return math.nan


def setpoint(maneuver: Maneuver | str, situation: Situation, config: ManeuverConfig,
             last_track_bearing_rad: float = math.nan) -> Setpoint:
    """The setpoint of ``maneuver`` in ``situation`` (Table 1; see the module table);
    ``last_track_bearing_rad`` is T_last (:class:`TrackMemory`), NaN when there is none."""
    m = Maneuver(maneuver)
    own = situation.own_heading_rad
    p_az = penetration_bearing(situation, config)
    t_az = situation.target_bearing_rad
    t_last = last_track_bearing_rad
    if m is Maneuver.DIRECTIONAL_ATTACK:
        return _fly(config.directional_attack, _first_finite(p_az, own))
    if m is Maneuver.CLIMBING_EXPANSION:
        return _fly(config.climbing_expansion, _first_finite(t_az, t_last, p_az, own),
                    pursuit_speed_mps(config.climbing_expansion, situation, config))
    if m is Maneuver.TAIL_ESCAPE:
        # Run from the missile; without its bearing, from the launcher's track, else from
        # the emitter the radar warning receiver hears, else from where the track was last
        # (a shooter just shot down: its missile may still be in the air).
        away = _first_finite(situation.missile_bearing_rad + math.pi, t_az + math.pi,
                             situation.rwr_bearing_rad + math.pi, t_last + math.pi, own)
        offset = config.escape_offset_rad
        if situation.delta_h_m >= config.notch_above_m:  # False for NaN: no track
            offset = math.pi / 2.0
        if offset > 0.0 and math.isfinite(situation.missile_bearing_rad):
            away = _nearer(own, away + offset, away - offset)
        escape = _fly(config.tail_escape, away)
        if config.shoot_back and _may_fire(situation, config.shoot_back_zone):
            # A shot of our own before the drag: the shooter must defend it, and the drag
            # alone gives up the attack (results/threats: rounds lost without a shot back).
            escape = replace(escape, fire=True)
        return escape
    if m is Maneuver.OFFSET_GUIDANCE:
        off = config.offset_angle_rad
        return _fly(config.offset_guidance,
                    _first_finite(situation.guided_missile_bearing_rad + off, t_az + off, own))
    if m is Maneuver.S_MANEUVER:
        base = _first_finite(t_az, t_last, p_az, own)
        return _fly(config.s_maneuver, base + s_pattern_offset(situation.time_s, config),
                    pursuit_speed_mps(config.s_maneuver, situation, config))
    # Weapon launch: hold what the aircraft is doing now, fire on the cue.
    hold = config.directional_attack
    return Setpoint(
        heading_rad=wrap_2pi(_first_finite(own, p_az)),
        altitude_m=_first_finite(situation.own_altitude_m, hold.altitude_m),
        speed_mps=_first_finite(situation.v_a_mps, hold.speed_mps),
        row=config.weapon_launch.row,
        fire=_may_fire(situation, config.fire_zone),
    )


def _may_fire(situation: Situation, fire_zone: float) -> bool:
    """The launch cue, no own missile under support (G: one shot at a time, no ripple) and
    the track inside ``fire_zone`` (:func:`inside_fire_zone`)."""
    return bool(situation.l_launch_cue and not situation.g_datalink_guidance
                and inside_fire_zone(situation, fire_zone))


def _nearer(own: float, a: float, b: float) -> float:
    """Of headings ``a`` and ``b``, the one fewer radians from ``own`` (``a`` without own)."""
    if not math.isfinite(own):
        return a

    def turn(h: float) -> float:
        return abs(math.remainder(h - own, 2.0 * math.pi))

    return b if turn(b) < turn(a) else a


def inside_fire_zone(situation: Situation, fire_zone: float) -> bool:
    """ΔD ≤ R_ne + ``fire_zone`` · (R_max − R_ne) of own shot now; always true for
    ``fire_zone`` ≥ 1 (the cue decides alone), false without a track or zones."""
    if fire_zone >= 1.0:
        return True
    r_max, r_ne = shot_ranges_m(situation)
    reach = r_ne + fire_zone * (r_max - r_ne)
    return bool(math.isfinite(reach) and situation.delta_d_m <= reach)


# --------------------------------------------------------------------------- ranges

def zone_ranges_m(altitude_m: float, speed_mps: float, aspect_rad: float) -> tuple[float, float]:
    """(R_max, R_ne) of a shot from ``altitude_m`` at ``speed_mps`` against a target at
    ``aspect_rad`` (0 nose on, π tail on): the one place of the tactic layer that reads the
    launch zones (the shipped table, :func:`~bvr_nodes.core.weapons.launch_zones.default_zones`)."""
    zones = default_zones()
    return (zones.r_max_m(altitude_m, speed_mps, aspect_rad),
            zones.r_ne_m(altitude_m, speed_mps, aspect_rad))


def target_aspect_rad(situation: Situation) -> float:
    """Aspect of the track seen from us (0: its nose on us, π: its tail), NaN without one.

    φT is the angle from the target's velocity to our line of sight to it; the line from the
    target to us is that line reversed, so the aspect is π − |φT| (horizontal, as φT).
    """
    return math.pi - abs(situation.phi_t_rad)


def shot_ranges_m(situation: Situation) -> tuple[float, float]:
    """(R_max, R_ne) of own shot at the track now: own altitude and speed, the target's
    aspect (the weapon launch's fire zone, the doctrines' shot rules). NaN, NaN without a
    track."""
    s = situation
    aspect = target_aspect_rad(s)
    if not (s.s_radar_track
            and all(math.isfinite(v) for v in (aspect, s.own_altitude_m, s.v_a_mps))):
        return math.nan, math.nan
    return zone_ranges_m(s.own_altitude_m, s.v_a_mps, aspect)
