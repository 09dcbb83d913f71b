"""A parametric family of opponents that fight back, and three disjoint sets drawn from it.

The named doctrines (:mod:`~bvr_nodes.core.tactics.doctrines`) hardly shoot: two of the three
fire only inside R_ne, so the AI nearly always fires first. A pilot of this family is one draw
of the parameters below; the same rule book (:class:`FamilyDoctrine`) flies every draw, on the
same six maneuvers, setpoints and actor as every seat.

| parameter | unit | drawn from | meaning |
| --- | --- | --- | --- |
| shot | - | first_track 0.35, r_max 0.35, r_ne 0.3 | when it fires: its first track inside ``shot_cap_m``; or at ``shot_fraction`` of R_max / R_ne of its shot now (the launch-zone table) |
| shot_fraction | - | 0.7–1.0 | of the zone range (r_max, r_ne) |
| shot_cap_m | m | first_track 28–45 km; else 60 km | never fires beyond this |
| crank_deg | deg | 20–55 | offset guidance while it supports its missile (radar gimbal ±60°) |
| support_s | s | 15–45 | how long after its launch it keeps supporting before it is free to defend or re-attack |
| on_warning | - | drag, beam, beam_drag, notch | what a heard seeker makes it do: turn tail; beam it; beam ``beam_s`` then drag; beam while descending to 2000 m (look-down: the Doppler notch) |
| beam_s | s | 6–15 | beam_drag: beam this long |
| recommit_s | s | 3–15 | stays cold this long after the warning ends |
| shoot_back | - | 0.5 | on a launch indication or a warning with a track, fires straight back first |
| pump_range_m | m | 0 (half of the draws), else 15–25 km | inside this, with nothing of its own in the air, it turns cold for ``pump_s`` (a pump), then re-commits |
| pump_s | s | 10–25 | how long a pump lasts |
| altitude_m | m | 5000–10 000 | cruise and commit altitude |
| speed_mps | m/s | 250–340 | cruise and commit speed |
| when_empty | - | disengage 0.7, press 0.3 | no missile left: run (kept inside the area), or keep pressing |
| look_s | s | 6–20 | least time between two of its own launches |

Its rule book (first match wins):

| # | situation | maneuver |
| --- | --- | --- |
| 1 | shoot_back, shot at (RWR launch or W), track inside its R_max, missile left, look elapsed, nothing under support | weapon_launch (fires back) |
| 2 | W | tail_escape the ``on_warning`` way |
| 3 | the warning ended less than ``recommit_s`` ago | tail_escape (stay cold) |
| 4 | F = N | directional_attack |
| 5 | empty | tail_escape (disengage) or, pressing, the climbing expansion / directional attack |
| 6 | G and less than ``support_s`` since its launch | offset_guidance (crank ``crank_deg``) |
| 7 | its shot rule | weapon_launch |
| 8 | pumping, or a track inside ``pump_range_m`` and nothing in the air | tail_escape (pump) |
| 9 | S | climbing_expansion (commit) |
| 10 | no track | s_maneuver about P_az (search) |

Three disjoint sets (:data:`SETS`), each drawn with its own seed (members in draw order, so a
set that grows keeps the members it had); the first two members of each are forced to shoot
early and well (a first-track shooter inside 30–45 km that cranks and
beam-drags, and a straight-back shooter), the rest are free draws:

| set | members | use |
| --- | --- | --- |
| ``league`` | 24 | training opponents |
| ``validation`` | 12 | decides what ships |
| ``test`` | 6 | reported once per shipped AI, never used to choose |

A member's seat and policy name is ``<set>-<i>`` (``test-0``); :func:`member_params` gives its
parameters.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import doctrines
from bvr_nodes.core.tactics.doctrines import Doctrine, DoctrineConfig, out_of_missiles
from bvr_nodes.core.tactics.maneuvers import (
    FlightSpec,
    Maneuver,
    ManeuverConfig,
    Setpoint,
    shot_ranges_m,
)

SHOTS = ("first_track", "r_max", "r_ne")
WARNING_DEFENCES = ("drag", "beam", "beam_drag", "notch")
EMPTY = ("disengage", "press")
#: Set name → (seed, members).
SETS: dict[str, tuple[int, int]] = {"league": (101, 24), "validation": (202, 12),
                                    "test": (303, 6)}
NOTCH_ALTITUDE_M = 2000.0
DRAG_SPEED_MPS = 340.0


@dataclass(frozen=True)
class PilotParams:
    """One pilot of the family (module table)."""

    shot: str
    shot_fraction: float
    shot_cap_m: float
    crank_deg: float
    support_s: float
    on_warning: str
    beam_s: float
    recommit_s: float
    shoot_back: bool
    pump_range_m: float
    pump_s: float
    altitude_m: float
    speed_mps: float
    when_empty: str
    look_s: float

    def maneuvers(self) -> ManeuverConfig:
        """Its maneuver library: its altitude and speed, its crank, a fast tail escape."""
        return ManeuverConfig(
            directional_attack=FlightSpec(self.altitude_m, self.speed_mps, 0.8),
            climbing_expansion=FlightSpec(self.altitude_m, self.speed_mps, 0.5),
            s_maneuver=FlightSpec(self.altitude_m, self.speed_mps, 0.3),
            offset_guidance=FlightSpec(self.altitude_m, self.speed_mps, 0.8),
            tail_escape=FlightSpec(self.altitude_m, DRAG_SPEED_MPS, 0.0),
            offset_angle_rad=math.radians(self.crank_deg))


def draw_params(rng: np.random.Generator, kind: str = "free") -> PilotParams:
    """One pilot: ``free`` (module table), ``first`` (fires at its first track inside
    30–45 km, cranks, beam-drags) or ``back`` (fires straight back, beams)."""
    u = rng.uniform
    shot = str(rng.choice(SHOTS, p=(0.35, 0.35, 0.3)))
    p = PilotParams(
        shot=shot, shot_fraction=float(u(0.7, 1.0)),
        shot_cap_m=float(u(28e3, 45e3)) if shot == "first_track" else 60e3,
        crank_deg=float(u(20.0, 55.0)), support_s=float(u(15.0, 45.0)),
        on_warning=str(rng.choice(WARNING_DEFENCES)), beam_s=float(u(6.0, 15.0)),
        recommit_s=float(u(3.0, 15.0)), shoot_back=bool(rng.random() < 0.5),
        pump_range_m=0.0 if rng.random() < 0.5 else float(u(15e3, 25e3)),
        pump_s=float(u(10.0, 25.0)), altitude_m=float(u(5000.0, 10000.0)),
        speed_mps=float(u(250.0, 340.0)), when_empty=str(rng.choice(EMPTY, p=(0.7, 0.3))),
        look_s=float(u(6.0, 20.0)))
    if kind == "first":
        return dataclasses.replace(p, shot="first_track", shot_cap_m=float(u(30e3, 45e3)),
                                   crank_deg=float(u(40.0, 55.0)), on_warning="beam_drag",
                                   pump_range_m=0.0)
    if kind == "back":
        return dataclasses.replace(p, shot="r_max", shoot_back=True,
                                   on_warning=str(rng.choice(("beam", "beam_drag"))))
    return p


@functools.cache
def set_params(set_name: str) -> tuple[PilotParams, ...]:
    """The members of ``set_name`` (:data:`SETS`), drawn from its own seed."""
    if set_name not in SETS:
        raise ValueError(f"doctrine set: {set_name!r} is not one of {tuple(SETS)}")
    seed, n = SETS[set_name]
    rng = np.random.default_rng(seed)
    kinds = ["first", "back", *["free"] * (n - 2)]
    return tuple(draw_params(rng, k) for k in kinds)


MEMBERS: tuple[str, ...] = tuple(f"{s}-{i}" for s, (_, n) in SETS.items() for i in range(n))


def is_member(name: str) -> bool:
    """``name`` is a member of one of the sets (``test-0``)."""
    return name in MEMBERS


def member_params(name: str) -> PilotParams:
    """The parameters of member ``name``; ``ValueError`` if it is none."""
    if not is_member(name):
        raise ValueError(f"doctrine: {name!r} is not a member of the family ({', '.join(SETS)}"
                         f"-<i>)")
    set_name, i = name.rsplit("-", 1)
    return set_params(set_name)[int(i)]


class FamilyDoctrine(Doctrine):
    """One pilot of the family flying the module's rule book."""

    RULES = (
        (1, Maneuver.WEAPON_LAUNCH, "shot at: fire straight back"),
        (2, Maneuver.TAIL_ESCAPE, "missile warning: defend"),
        (3, Maneuver.TAIL_ESCAPE, "warning just ended: stay cold"),
        (4, Maneuver.DIRECTIONAL_ATTACK, "outside the operational area"),
        (5, Maneuver.TAIL_ESCAPE, "out of missiles"),
        (6, Maneuver.OFFSET_GUIDANCE, "own missile needs support: crank"),
        (7, Maneuver.WEAPON_LAUNCH, "its shot"),
        (8, Maneuver.TAIL_ESCAPE, "pump"),
        (9, Maneuver.CLIMBING_EXPANSION, "track: commit"),
        (10, Maneuver.S_MANEUVER, "no track: search"),
    )

    def __init__(self, name: str, config: DoctrineConfig | None = None,
                 params: PilotParams | None = None) -> None:
        self.NAME = name
        self.params = params or member_params(name)
        self.config = config or DoctrineConfig()
        self.maneuvers = self.params.maneuvers()
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._pump_until_s = -math.inf
        self._pumped = False

    def _remember(self, situation: Situation) -> None:
        s, p = situation, self.params
        if p.pump_range_m > 0.0 and not self._pumped and s.s_radar_track \
                and not s.g_datalink_guidance and s.delta_d_m <= p.pump_range_m:
            self._pump_until_s, self._pumped = s.time_s + p.pump_s, True
        if not s.s_radar_track or s.delta_d_m > p.pump_range_m * 1.3:
            self._pumped = False  # a fresh commit may pump again

    def _can_shoot(self, s: Situation) -> bool:
        return bool(s.s_radar_track and s.missiles_left > 0 and not s.g_datalink_guidance
                    and s.time_s - self._last_shot_s >= self.params.look_s)

    def fire(self, situation: Situation) -> bool:
        s, p = situation, self.params
        if not self._can_shoot(s) or not s.delta_d_m <= p.shot_cap_m:  # NaN: no shot
            return False
        if p.shot == "first_track":
            return True
        r_max, r_ne = shot_ranges_m(s)
        reach = (r_max if p.shot == "r_max" else r_ne) * p.shot_fraction
        return bool(s.delta_d_m <= reach)

    def rule(self, situation: Situation) -> int:
        s, p = situation, self.params
        shot_at = s.rwr_launch or s.w_missile_warning
        if p.shoot_back and shot_at and self._can_shoot(s) \
                and s.delta_d_m <= shot_ranges_m(s)[0]:  # NaN: no shot
            return 1
        if s.w_missile_warning:
            return 2
        if s.time_s - self._last_warned_s < p.recommit_s:
            return 3
        if not s.f_inside_area:
            return 4
        if out_of_missiles(s) and p.when_empty == "disengage":
            return 5
        if s.g_datalink_guidance and s.time_s - self._last_shot_s < p.support_s:
            return 6
        if self.fire(s):
            return 7
        if s.time_s < self._pump_until_s and not s.g_datalink_guidance:
            return 8
        if s.s_radar_track:
            return 9
        return 10

    def setpoint(self, maneuver: Maneuver | str, situation: Situation,
                 maneuvers: ManeuverConfig | None = None) -> Setpoint:
        """The base's setpoint, the warning defence flown the pilot's way, rule 1 firing."""
        m = Maneuver(maneuver)
        sp = super().setpoint(m, situation, maneuvers)
        rule = self.rule(situation)
        if m is Maneuver.WEAPON_LAUNCH and rule == 1:
            sp = dataclasses.replace(sp, fire=True)
        if m is Maneuver.TAIL_ESCAPE and rule == 2:
            how = self.params.on_warning
            beam = how in ("beam", "notch") or (
                how == "beam_drag" and self._warned_for_s(situation) < self.params.beam_s)
            if beam:
                heading = doctrines.keep_in(
                    doctrines.beam_heading_rad(situation, self._beam_side), situation,
                    self.config)
                sp = dataclasses.replace(sp, heading_rad=heading)
            if how == "notch":
                sp = dataclasses.replace(sp, altitude_m=NOTCH_ALTITUDE_M)
        return sp
