"""Scenario configuration: typed dataclasses loaded strictly from YAML.

Every field has one default, here. Unknown keys, missing required keys, wrong types and
out-of-range values raise :class:`ConfigError` naming the full key path
(``aircraft[1].speed_mps``), so a typo never silently becomes a default.

Files are read through :func:`~bvr_nodes.core.common.bounded_yaml.load_yaml` (the bounded
loader: size, node count, depth, no aliases); :class:`ConfigError` and ``load_yaml`` are
re-exported here.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import typing
from dataclasses import dataclass, field
from typing import Any

from bvr_nodes.core.common.bounded_yaml import ConfigError, cut, load_yaml, shown
from bvr_nodes.core.common.team import TeamConfig

#: Most aircraft in one scenario: each AI aircraft is three node processes (situation,
#: tactics, actor), so 16 already make a graph of ~50 processes.
MAX_AIRCRAFT = 16
#: An aircraft name is a ROS name token (its namespace ``/<name>``): a letter, then letters,
#: digits or single underscores, at most 32 characters.
AIRCRAFT_NAME = re.compile(r"[A-Za-z](?:_?[A-Za-z0-9])*")
AIRCRAFT_NAME_MAX = 32
#: Namespaces the graph itself uses (``/engagement/events``, ``/simulator/stats``, ...): an
#: aircraft of that name would publish into them.
RESERVED_NAMES = ("clock", "engagement", "visualization", "simulator", "rosout",
                  "parameter_events")
#: A JSBSim model is a folder name under its aircraft directory, never a path.
MODEL_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")


def _range(lo: float | None = None, hi: float | None = None, **kw: Any) -> dict:
    return {"lo": lo, "hi": hi, **kw}


@dataclass(frozen=True)
class AircraftConfig:
    """One aircraft of the scenario (``aircraft[]`` entries).

    | key | unit | meaning |
    | --- | --- | --- |
    | name | - | namespace of its topics (``/red`` for ``red``) |
    | model | - | JSBSim aircraft model |
    | coalition | - | ``red`` or ``blue`` (Tacview colour, side of the outcome) |
    | lat_deg, lon_deg | deg | initial geodetic position |
    | altitude_m | m | initial height above MSL |
    | heading_deg | deg | initial compass heading |
    | speed_mps | m/s | initial true airspeed |
    | fuel_fraction | - | initial fuel, fraction of the internal tanks (1: full; ``core.flight.aircraft``) |
    | ai | - | whether the lockstep simulator waits for this aircraft's command |
    """

    name: str
    lat_deg: float = field(metadata=_range(-89.0, 89.0))
    lon_deg: float = field(metadata=_range(-180.0, 180.0))
    altitude_m: float = field(metadata=_range(100.0, 20000.0))
    heading_deg: float = field(metadata=_range(-360.0, 360.0))
    speed_mps: float = field(metadata=_range(80.0, 700.0))
    fuel_fraction: float = field(default=1.0, metadata=_range(0.0, 1.0))
    model: str = "f16"
    coalition: str = field(default="red", metadata={"choices": ("red", "blue")})
    ai: bool = True

    def __post_init__(self) -> None:
        # Checked here, before any process starts: ROS would refuse the name only once a
        # node builds its topics (an RCLError traceback), and a model path could leave
        # JSBSim's aircraft folder.
        if not (len(self.name) <= AIRCRAFT_NAME_MAX and AIRCRAFT_NAME.fullmatch(self.name)):
            raise ConfigError(f"name: {shown(self.name)} is not a ROS name token (a letter, "
                              f"then letters, digits or single underscores, at most "
                              f"{AIRCRAFT_NAME_MAX} characters)")
        if self.name.lower() in RESERVED_NAMES:
            raise ConfigError(f"name: {self.name!r} is a namespace the graph uses itself "
                              f"(reserved: {', '.join(RESERVED_NAMES)})")
        if not MODEL_NAME.fullmatch(self.model) or ".." in self.model:
            raise ConfigError(f"model: {shown(self.model)} is not a JSBSim model name (a "
                              "folder of JSBSim's aircraft directory, such as 'f16'; no path)")


@dataclass(frozen=True)
class LimitsConfig:
    """Crash / extreme-state limits checked after every agent step.

    | key | unit | meaning |
    | --- | --- | --- |
    | altitude_floor_m | m | below this MSL altitude the aircraft has crashed |
    | altitude_ceiling_m | m | above this the state is out of the model's envelope |
    | max_load_factor_g | g | absolute normal load factor limit (airframe) |
    | max_mach | - | overspeed limit |
    | max_rate_radps | rad/s | body rate limit (a tumbling airframe) |
    """

    altitude_floor_m: float = field(default=100.0, metadata=_range(-500.0, 10000.0))
    altitude_ceiling_m: float = field(default=25000.0, metadata=_range(1000.0, 100000.0))
    max_load_factor_g: float = field(default=12.0, metadata=_range(1.0, 50.0))
    max_mach: float = field(default=2.5, metadata=_range(0.5, 10.0))
    max_rate_radps: float = field(default=10.0, metadata=_range(0.1, 100.0))


@dataclass(frozen=True)
class WeaponsConfig:
    """The AIM-120-class missile (``weapons``): airframe, motor, aerodynamics, guidance, fuze.

    Public figures are approximations; where no public figure exists the value is a rationale
    (design-textbook typical value, or tuned so that the open-literature performance below is
    reproduced). Reproduced here (see ``test/test_missile.py``): top speed Mach 3-4, head-on
    kinematic range at 10 km within the open-literature 50-100 km band, tail-on range much
    shorter.

    | key | unit | meaning |
    | --- | --- | --- |
    | launch_mass_kg | kg | mass at launch |
    | diameter_m | m | body diameter (reference area pi d^2 / 4) |
    | boost_propellant_kg, boost_time_s | kg, s | boost grain, burnt at a constant rate |
    | sustain_propellant_kg, sustain_time_s | kg, s | sustain grain, burnt after the boost |
    | isp_s | s | specific impulse (thrust = mass flow * isp * g0) |
    | drag_mach, drag_cd0 | -, - | zero-lift drag coefficient table (linear in Mach) |
    | induced_drag_k | - | drag due to lift: cd_i = k * cn^2 (cn = normal-force coefficient) |
    | cn_max | - | largest normal-force coefficient (lift limit at low dynamic pressure) |
    | g_limit | g | structural / autopilot lateral acceleration limit |
    | nav_constant | - | proportional-navigation gain N |
    | seeker_range_m | m | active seeker acquisition range; also the range-to-go at which it switches on |
    | seeker_gimbal_deg | deg | seeker look-angle limit from the missile's velocity vector |
    | seeker_search_deg | deg | acquisition cone half-angle about the expected target direction |
    | fuze_radius_m | m | proximity-fuze radius: the warhead goes off if the closest approach is inside it |
    | lethal_radius_m | m | kill probability 1 up to this miss distance, falling linearly to 0 at ``fuze_radius_m`` |
    | arm_time_s | s | fuze safe-arm delay after launch |
    | max_flight_time_s | s | miss when exceeded (guidance battery / thermal batteries) |
    | min_speed_mps | m/s | after motor burn-out, a missile slower than this is a miss |
    | notch_gate_mps | m/s | Doppler notch: the seeker cannot see a target whose speed along the line of sight, relative to the ground, is below this (0 = no notch) |
    | notch_time_s | s | a locked seeker loses a target that stays in the notch longer than this |
    | notch_max_elevation_deg | deg | the notch applies only when the line of sight from the missile points below this elevation (look-down: ground clutter behind the target in the seeker's main beam) |
    | substeps | - | end-game integration steps per 0.2 s agent step (12 = every JSBSim frame) |
    | midcourse_substeps | - | the same while every missile is farther than ``endgame_range_m`` |
    | endgame_range_m | m | missile-target distance below which ``substeps`` applies |
    """

    # Wikipedia "AIM-120 AMRAAM" / FAS: 152 kg (335 lb) for AIM-120A/B, 161.5 kg for C-5+.
    launch_mass_kg: float = field(default=152.0, metadata=_range(20.0, 2000.0))
    # Wikipedia / FAS: 7 in = 178 mm body diameter.
    diameter_m: float = field(default=0.178, metadata=_range(0.05, 1.0))
    # No public grain data. Rationale: a boost-sustain solid motor with ~30 % propellant mass
    # fraction (typical of AAMs, Fleeman "Tactical Missile Design" ch. 4); split and burn times
    # chosen so the model reaches Mach ~4 (the figure Wikipedia/FAS quote) after a boost of a
    # few seconds.
    boost_propellant_kg: float = field(default=30.0, metadata=_range(0.0, 1000.0))
    boost_time_s: float = field(default=4.0, metadata=_range(0.1, 60.0))
    sustain_propellant_kg: float = field(default=16.0, metadata=_range(0.0, 1000.0))
    sustain_time_s: float = field(default=6.0, metadata=_range(0.1, 120.0))
    # AP/HTPB composite propellant: 240-265 s (Sutton & Biblarz, "Rocket Propulsion Elements").
    isp_s: float = field(default=250.0, metadata=_range(100.0, 400.0))
    # Generic slender AAM zero-lift drag (skin friction + wave + base), referenced to the body
    # cross-section: ~0.4 subsonic, transonic peak ~0.7, falling to ~0.35 at Mach 4 (shape of
    # Fleeman's component build-up); an approximation, not AIM-120 data.
    drag_mach: tuple[float, ...] = (0.0, 0.8, 0.95, 1.05, 1.2, 1.5, 2.0, 3.0, 4.0, 5.0)
    drag_cd0: tuple[float, ...] = (0.38, 0.40, 0.55, 0.70, 0.68, 0.60, 0.51, 0.41, 0.35, 0.31)
    # cd_i = cn * alpha with cn = cn_alpha * alpha, cn_alpha ~ 12 /rad for body + tail fins
    # (slender-body theory plus fins, Fleeman ch. 2) -> k = 1 / cn_alpha ~ 0.08.
    induced_drag_k: float = field(default=0.08, metadata=_range(0.0, 2.0))
    # cn_max ~ 6 at ~28 deg angle of attack (same cn_alpha); limits turns at low dynamic pressure.
    cn_max: float = field(default=6.0, metadata=_range(0.1, 50.0))
    # ~40 g is the manoeuvre figure commonly quoted for AMRAAM-class missiles (approximation).
    g_limit: float = field(default=40.0, metadata=_range(1.0, 100.0))
    # PN gains of 3-5 are the textbook range (Zarchan, "Tactical and Strategic Missile Guidance").
    nav_constant: float = field(default=4.0, metadata=_range(1.0, 10.0))
    # The active seeker goes autonomous ("pitbull") ~8-10 NM from the target in open accounts.
    seeker_range_m: float = field(default=15000.0, metadata=_range(100.0, 100000.0))
    # Typical radar-seeker gimbal limits in open design texts are +-40..70 deg.
    seeker_gimbal_deg: float = field(default=60.0, metadata=_range(1.0, 90.0))
    # The seeker searches a small volume about where the datalink / its own memory puts the
    # target (a narrow beam cannot search the whole gimbal range in time). Not public; 20 deg
    # is a rationale: wide enough for radar and midcourse errors, narrow enough that a stale
    # aim point (lost datalink, manoeuvring target) leaves the target outside.
    seeker_search_deg: float = field(default=20.0, metadata=_range(1.0, 90.0))
    # ~20 kg blast-fragmentation warhead (Wikipedia: 18-22.7 kg). No public lethality data;
    # rationale: the fuze functions within 15 m, a sure kill within ~8 m of a fighter-size
    # target (fragment density falls with the square of the distance), linear in between.
    fuze_radius_m: float = field(default=15.0, metadata=_range(0.5, 500.0))
    lethal_radius_m: float = field(default=8.0, metadata=_range(0.0, 500.0))
    # Safe-arm delay so the fuze cannot fire on the launcher (rationale, ~1 s).
    arm_time_s: float = field(default=1.0, metadata=_range(0.0, 10.0))
    # Rationale: above the longest kinematic flight (~90 s at 10 km in this model).
    max_flight_time_s: float = field(default=120.0, metadata=_range(1.0, 1000.0))
    # Rationale: below ~Mach 0.8 a coasting AAM has no manoeuvre margin left.
    min_speed_mps: float = field(default=250.0, metadata=_range(0.0, 2000.0))
    # Pulse-Doppler seeker: main-beam clutter sits at the Doppler of the ground along the line
    # of sight, so a target whose own velocity has almost no component along it ("beaming")
    # falls into the clutter filter. Open accounts put the notch at roughly +-30-60 m/s
    # (about 60-110 kt of radial speed); 30 m/s keeps the notch narrow (+-6 deg of the beam at
    # 280 m/s). A tracker coasts through short notch passes; 0.7 s is a rationale (a few
    # track-update periods).
    notch_gate_mps: float = field(default=30.0, metadata=_range(0.0, 500.0))
    notch_time_s: float = field(default=0.7, metadata=_range(0.0, 60.0))
    # Main-beam clutter masks the target when the seeker looks down at it, with the ground
    # behind it in the beam. Rationale for -3 deg: the beam's centre line then ends on the
    # ground, and co-altitude shots (the launch-zone table's, where a few hundred metres of
    # altitude make +-1.5 deg at 10 km) stay clear of it; level and look-up shots see the
    # target against the sky. A positive value also notches level shots.
    notch_max_elevation_deg: float = field(default=-3.0, metadata=_range(-90.0, 90.0))
    # End-game: 6 JSBSim frames per missile step (10 Hz); midcourse: one per agent step (5 Hz,
    # the datalink rate), where the command is smooth. Accuracy against the 60 Hz reference is
    # tested (test/test_missile.py); scheme in bvr_nodes/core/weapons/missile.py.
    substeps: int = field(default=2, metadata={"choices": (1, 2, 3, 4, 6, 12)})
    midcourse_substeps: int = field(default=1, metadata={"choices": (1, 2, 3, 4, 6, 12)})
    # Rationale: >= the seeker range, so lock-on and the whole terminal phase run at the
    # end-game rate (~8-15 s before impact at 1-2 km/s closing).
    endgame_range_m: float = field(default=15000.0, metadata=_range(0.0, 1000000.0))

    def __post_init__(self) -> None:
        if len(self.drag_mach) != len(self.drag_cd0) or len(self.drag_mach) < 2:
            raise ConfigError("weapons.drag_cd0: needs as many values as weapons.drag_mach (>= 2)")
        if any(b <= a for a, b in zip(self.drag_mach, self.drag_mach[1:])):
            raise ConfigError("weapons.drag_mach: must be strictly increasing")
        if any(not 0.0 < c < 10.0 for c in self.drag_cd0):
            raise ConfigError("weapons.drag_cd0: values must lie in (0, 10)")
        if self.lethal_radius_m > self.fuze_radius_m:
            raise ConfigError("weapons.lethal_radius_m: must not exceed weapons.fuze_radius_m")
        if self.boost_propellant_kg + self.sustain_propellant_kg >= self.launch_mass_kg:
            raise ConfigError("weapons.boost_propellant_kg: propellant must be lighter than the "
                              "launch mass")


@dataclass(frozen=True)
class SensorsConfig:
    """Own-aircraft sensors (``sensors``): radar, missile-warning receiver.

    | key | unit | meaning |
    | --- | --- | --- |
    | radar_range_m | m | detection / track range against a fighter |
    | radar_azimuth_deg | deg | half-width of the scan volume about the nose, body axes |
    | radar_elevation_deg | deg | half-height of the scan volume about the nose, body axes |
    | radar_range_sigma_m | m | 1-sigma Gaussian range noise (0 = exact) |
    | radar_angle_sigma_deg | deg | 1-sigma Gaussian noise on azimuth and elevation |
    | radar_velocity_sigma_mps | m/s | 1-sigma Gaussian noise per ENU velocity component |
    | mwr_range_m | m | an opponent missile with active seeker closer than this raises a warning |
    | rwr_launch_share | - | share of opponent launches the radar warning receiver indicates (one seeded draw per missile) |
    | rwr_launch_hold_s | s | how long a launch indication stays on |
    | threat_shot_rate_per_s | 1/s | shot belief: assumed rate of fire of an emitter that holds us inside its range |
    | threat_missile_speed_mps | m/s | shot belief: mean missile speed over a flight (time of flight = range / this) |
    | threat_memory_s | s | shot belief: longest time an assumed shot stays in the air |
    | threat_default_range_m | m | shot belief: launch range assumed for an emitter never tracked |

    The RWR and the shot belief: :mod:`bvr_nodes.core.sensing.threat`.
    """

    # APG-68-class radar: open sources give ~40-50 NM against a fighter-size target.
    radar_range_m: float = field(default=80000.0, metadata=_range(100.0, 500000.0))
    # APG-68 scan limits +-60 deg (open sources; mechanically scanned antenna gimbal).
    radar_azimuth_deg: float = field(default=60.0, metadata=_range(1.0, 180.0))
    radar_elevation_deg: float = field(default=60.0, metadata=_range(1.0, 90.0))
    # Noise off by default so that same-seed runs need no noise model; the draws are seeded from
    # the scenario seed when enabled.
    radar_range_sigma_m: float = field(default=0.0, metadata=_range(0.0, 10000.0))
    radar_angle_sigma_deg: float = field(default=0.0, metadata=_range(0.0, 10.0))
    radar_velocity_sigma_mps: float = field(default=0.0, metadata=_range(0.0, 200.0))
    # An RWR hears an active seeker well before it arrives; 30 km > seeker range (rationale).
    mwr_range_m: float = field(default=30000.0, metadata=_range(100.0, 500000.0))
    # Many RWRs flag a launch from the shooter's radar mode change or the missile's uplink, but
    # not every one: half, so that a silent sky is evidence, not proof.
    rwr_launch_share: float = field(default=0.5, metadata=_range(0.0, 1.0))
    rwr_launch_hold_s: float = field(default=2.0, metadata=_range(0.2, 60.0))
    # Timeline discipline: inside the threat's range with its radar on us, a shot within ~4 s.
    threat_shot_rate_per_s: float = field(default=0.25, metadata=_range(0.0, 10.0))
    # Fly-outs of the missile model (results/missile_defence): head-on, launch range / time
    # of flight is 990-1090 m/s from 15 to 40 km.
    threat_missile_speed_mps: float = field(default=1000.0, metadata=_range(100.0, 3000.0))
    threat_memory_s: float = field(default=90.0, metadata=_range(1.0, 600.0))
    threat_default_range_m: float = field(default=40000.0, metadata=_range(1000.0, 500000.0))


@dataclass(frozen=True)
class RulesConfig:
    """Engagement rules (``rules``): rack, launch cue, operational area.

    A pilot may fire whenever it has a radar track, a missile left and the launch interval
    has elapsed: the missile's physics decides what the shot is worth. The launch cue (L)
    advises: the target is tracked, within ``launch_off_boresight_deg`` of the nose and at a
    range in ``[launch_range_min_m, R]``, where ``R`` is read from the launch-zone table
    (:mod:`~bvr_nodes.core.weapons.launch_zones`, swept from the missile model itself by
    ``bvr-launch-zones``) at the shooter's altitude and speed and the target's aspect angle:
    ``R_max`` (a non-manoeuvring target is hit) or ``R_ne`` (no escape: hit even if the target
    turns cold at launch), as ``launch_cue_zone`` says.

    | key | unit | meaning |
    | --- | --- | --- |
    | missiles_per_aircraft | - | rack size |
    | min_launch_interval_s | s | least time between two launches of one aircraft |
    | launch_range_min_m | m | launch cue: minimum launch range |
    | launch_off_boresight_deg | deg | launch cue: largest angle between nose and target |
    | launch_cue_zone | - | launch cue: ``r_max`` or ``r_ne`` of the launch-zone table |
    | launch_zones_file | - | launch-zone table (JSON); empty: the one shipped in ``bvr_nodes/models`` |
    | area_shape | - | ``circle`` (radius) or ``box`` (half extents) around the map origin |
    | area_radius_m | m | operational-area radius (circle) |
    | area_half_east_m, area_half_north_m | m | operational-area half extents (box) |
    | out_of_area_grace_s | s | time outside the area before the aircraft is out of the fight |
    | fly_on_s | s | the survivors keep flying this long after the outcome is decided (the outcome stands; 0: the round ends with it) |
    """

    #: Keys of earlier versions, refused with what replaces them (:func:`from_dict`).
    REMOVED_KEYS: typing.ClassVar[dict[str, str]] = dict.fromkeys(
        ("launch_range_head_on_m", "launch_range_tail_m", "envelope_reference_altitude_m",
         "envelope_sea_level_factor"),
        "the launch envelope formula was replaced by the launch-zone table swept from the "
        "missile model (bvr-launch-zones); use rules.launch_cue_zone (r_max | r_ne) and, for "
        "another table, rules.launch_zones_file")

    # F-16 carries up to six AIM-120 on its wing and tip stations; four is the usual BVR load.
    missiles_per_aircraft: int = field(default=4, metadata=_range(0, 16))
    # Rationale: a held trigger must not ripple the whole rack in one second.
    min_launch_interval_s: float = field(default=2.0, metadata=_range(0.0, 60.0))
    # Rationale: inside ~1.5 km the missile has not armed (arm_time_s) before it arrives.
    launch_range_min_m: float = field(default=1500.0, metadata=_range(0.0, 50000.0))
    launch_off_boresight_deg: float = field(default=45.0, metadata=_range(1.0, 180.0))
    launch_cue_zone: str = field(default="r_max", metadata={"choices": ("r_max", "r_ne")})
    launch_zones_file: str = ""
    area_shape: str = field(default="circle", metadata={"choices": ("circle", "box")})
    area_radius_m: float = field(default=100000.0, metadata=_range(1000.0, 2000000.0))
    area_half_east_m: float = field(default=100000.0, metadata=_range(1000.0, 2000000.0))
    area_half_north_m: float = field(default=100000.0, metadata=_range(1000.0, 2000000.0))
    out_of_area_grace_s: float = field(default=0.0, metadata=_range(0.0, 3600.0))
    # Rationale: the paper's Fig 15 goes on after the kill (the breakthrough toward the
    # objective); a tournament round needs no more than its outcome.
    fly_on_s: float = field(default=0.0, metadata=_range(0.0, 3600.0))


@dataclass(frozen=True)
class Scenario:
    """A whole scenario file.

    | key | unit | meaning |
    | --- | --- | --- |
    | aircraft | - | list of :class:`AircraftConfig` (at least one, unique names) |
    | origin_lat_deg, origin_lon_deg | deg | anchor of the ENU ``map`` frame |
    | seed | - | seed of every random draw of the run |
    | mode | - | ``lockstep`` (wait for commands) or ``realtime`` (wall clock) |
    | realtime_factor | - | sim seconds per wall second in realtime mode |
    | lockstep_timeout_s | s | wall time to wait for a command before holding the last one |
    | command_timeout_s | s | realtime: a command older than this is replaced by the safe one |
    | max_time_s | s | engagement time limit (sim time) |
    | odom_rate_hz | Hz | state publication rate (at most the 5 Hz agent rate) |
    | marker_rate_hz | Hz | ``/visualization/markers`` rate |
    | limits | - | :class:`LimitsConfig` |
    | weapons | - | :class:`WeaponsConfig` (the missile) |
    | sensors | - | :class:`SensorsConfig` |
    | rules | - | :class:`RulesConfig` (rack, launch cue, operational area) |
    | team | - | :class:`~bvr_nodes.core.common.team.TeamConfig` (coalition datalink, target sorting, team outcome) |
    """

    aircraft: tuple[AircraftConfig, ...]
    origin_lat_deg: float = field(default=30.0, metadata=_range(-89.0, 89.0))
    origin_lon_deg: float = field(default=120.0, metadata=_range(-180.0, 180.0))
    seed: int = field(default=0, metadata=_range(0, 2**31 - 1))
    mode: str = field(default="lockstep", metadata={"choices": ("lockstep", "realtime")})
    realtime_factor: float = field(default=1.0, metadata=_range(0.01, 1000.0))
    lockstep_timeout_s: float = field(default=2.0, metadata=_range(0.01, 60.0))
    command_timeout_s: float = field(default=1.0, metadata=_range(0.05, 60.0))
    max_time_s: float = field(default=600.0, metadata=_range(0.2, 36000.0))
    odom_rate_hz: float = field(default=5.0, metadata=_range(0.1, 5.0))
    marker_rate_hz: float = field(default=1.0, metadata=_range(0.1, 5.0))
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    weapons: WeaponsConfig = field(default_factory=WeaponsConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    rules: RulesConfig = field(default_factory=RulesConfig)
    team: TeamConfig = field(default_factory=TeamConfig)

    def __post_init__(self) -> None:
        names = [a.name for a in self.aircraft]
        if not names:
            raise ConfigError("aircraft: at least one aircraft is required")
        if len(names) > MAX_AIRCRAFT:
            raise ConfigError(f"aircraft: {len(names)} aircraft, more than the {MAX_AIRCRAFT} "
                              "a scenario may hold")
        if len(set(names)) != len(names):
            raise ConfigError(f"aircraft: names must be unique, got {shown(names)}")


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, path)
    if origin is tuple:
        (item_tp, _) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        return tuple(_convert(item_tp, v, f"{path}[{i}]") for i, v in enumerate(value))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true/false, got {shown(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {shown(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {shown(value)}")
        if not math.isfinite(value):
            raise ConfigError(f"{path}: expected a finite number, got {shown(value)}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {shown(value)}")
        return value
    raise TypeError(f"unsupported config type {tp} at {path}")


def from_dict(cls: type, data: Any, path: str = "") -> Any:
    """Build dataclass ``cls`` from a mapping, strictly (see module docstring)."""
    prefix = f"{path}." if path else ""
    if not isinstance(data, dict):
        raise ConfigError(f"{path or 'top level'}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    # keys of any YAML type (1, null, a 1 MiB string): sorted by their text, shown cut
    unknown = sorted((k for k in data if k not in known),
                     key=lambda k: (not isinstance(k, str), k if isinstance(k, str) else shown(k)))
    removed = getattr(cls, "REMOVED_KEYS", {})
    gone = sorted(k for k in unknown if isinstance(k, str) and k in removed)
    if gone:
        raise ConfigError(f"{prefix}{gone[0]}: removed key: {removed[gone[0]]}")
    if unknown:
        bad = unknown[0]
        name = cut(bad) if isinstance(bad, str) else shown(bad)
        raise ConfigError(f"{prefix}{name}: unknown key (known: {', '.join(known)})")
    kwargs = {}
    for name, f in known.items():
        key = f"{prefix}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{key}: required key is missing")
            continue
        value = _convert(hints[name], data[name], key)
        lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
        if lo is not None and value < lo or hi is not None and value > hi:
            raise ConfigError(f"{key}: {shown(value)} is out of range [{lo}, {hi}]")
        choices = f.metadata.get("choices")
        if choices and value not in choices:
            raise ConfigError(f"{key}: {shown(value)} is not one of {choices}")
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except ConfigError as exc:  # a check across keys (__post_init__): name where it is
        raise ConfigError(f"{prefix}{exc}") from None


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario YAML file (read with :func:`load_yaml`'s bounds)."""
    data = load_yaml(path, "scenario file")
    try:
        return from_dict(Scenario, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def to_dict(obj: Any) -> Any:
    """Dataclass -> plain dict (for logging the full config with a run)."""
    return dataclasses.asdict(obj)
