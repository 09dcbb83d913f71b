"""Rule doctrines nobody fitted the AI to: three opponents that fly the same six maneuvers.

The Bayesian network was fitted to the expert's rules (:mod:`~bvr_nodes.core.tactics.expert`),
so beating the expert says little. A doctrine is another pilot's rule book: it reads the same
:class:`~bvr_nodes.core.sensing.situation.Situation` (own sensors only), picks one of the six
maneuvers of Table 1, and flies it through the same :class:`~bvr_nodes.core.tactics.maneuvers.Setpoint`
to the same actor, so it runs wherever the AI runs: :class:`~bvr_nodes.core.tactics.tactics.Tactician`
policy ``aggressive`` / ``disciplined`` / ``defensive``, hence the in-process runner and
``tactics_node`` (``policy:=<name>``). Unlike the expert it may remember (when a warning began,
how many missiles it just fired) and it reads what the network cannot: missiles left, time and
the launch zones (R_max, R_ne).

First matching rule wins. Missile ranges: ``R_max`` the kinematic maximum launch range, ``R_ne``
the no-escape range (a target that turns cold at launch still cannot outrun the missile), both
from the launch-zone table at own altitude and speed and the target's aspect
(:func:`shot_ranges_m`); L is the rules' launch cue (track inside the boresight limit, beyond
the minimum range, interval elapsed, a missile left; at R_max by default), which every shot
also needs; "empty": no missile left and none under own support (:func:`out_of_missiles`).

``aggressive`` — close at high speed, fire at R_max, keep pressing:

| # | situation | maneuver | shot |
| --- | --- | --- | --- |
| 1 | W and not G | tail_escape (drag: M_az + π) | - |
| 2 | F = N | directional_attack | - |
| 3 | empty | tail_escape (disengage: T_az + π, kept inside the area) | - |
| 4 | L, ΔD ≤ R_max and fewer than ``salvo`` missiles fired while this support lasts | weapon_launch | at R_max, even while a missile is supported |
| 5 | S | climbing_expansion (8000 m, 340 m/s) | - |
| 6 | no track | directional_attack (340 m/s) | - |

1. It defends only when nothing of its own is in the air: with a missile under support it
   keeps pressing and trades (a missile warning does not turn it cold).
2. Outside the operational area: back toward the penetration point (all three doctrines).
3. Nothing left to shoot: pointing at an armed opponent only gives it a shot (all three).
4. The longest shot the rules allow, a two-missile salvo: the first to find the target, the
   second for the chance the first is defeated.
5. Press on the track, nose on (the datalink needs no crank), climbing for missile range.
6. Rush the objective: the opponent defends it, so that is where the track will appear.

``disciplined`` — shoot inside R_ne, crank, notch, drag, re-commit:

| # | situation | maneuver | shot |
| --- | --- | --- | --- |
| 1 | W for less than ``notch_s`` | tail_escape (notch: beam the missile, M_az ± π/2, the side nearer the nose when the warning came) | - |
| 2 | W for ``notch_s`` or more | tail_escape (drag: M_az + π) | - |
| 3 | W ended less than ``recommit_s`` ago | tail_escape (stay cold) | - |
| 4 | F = N | directional_attack | - |
| 5 | empty | tail_escape (disengage) | - |
| 6 | G | offset_guidance (crank: G_az + 50°) | - |
| 7 | L, ΔD ≤ R_ne and ``look_s`` since the last launch | weapon_launch | inside R_ne, one at a time |
| 8 | S | climbing_expansion (commit: 8000 m, 300 m/s) | - |
| 9 | no track | s_maneuver about P_az (search) | - |

1. A seeker on us: beam it first — at the beam the closing speed vanishes and a Doppler seeker
   loses the target in the notch, at no cost in range.
2. Still warned after ``notch_s``: the notch failed, so turn cold and outrun it.
3. Re-commit only when safe: a warning that just stopped may be a seeker that blinked.
4. Outside the operational area: back toward the penetration point.
5. Nothing left to shoot: leave.
6. Support the missile at the radar's gimbal edge (±60°): 50° off keeps the track while
   slowing the closure, so the opponent's counter-shot starts from farther.
7. Shoot only where the target cannot run: a shot at R_max is a shot it can drag out; then
   look before the next (``look_s``), so one missile's result decides whether to spend another.
8. Commit on the track, climbing for missile range, until it is inside R_ne.
9. No track: sweep the radar sector about the penetration point.

``defensive`` — keep range, shoot only inside R_ne, run when empty:

| # | situation | maneuver | shot |
| --- | --- | --- | --- |
| 1 | W | tail_escape (drag at once: M_az + π) | - |
| 2 | F = N | directional_attack | - |
| 3 | empty | tail_escape (run: disengage) | - |
| 4 | G | offset_guidance (crank: G_az + 30°) | - |
| 5 | L, ΔD ≤ R_ne and ``look_s`` since the last launch | weapon_launch | inside R_ne, one at a time |
| 6 | opening range began less than ``open_range_s`` ago | tail_escape (stay cold) | - |
| 7 | S, target hot (aspect ≤ ``hot_aspect_rad``), R_ne < ΔD ≤ its R_max at us | tail_escape (open range; starts rule 6) | - |
| 8 | S | s_maneuver about T_az (250 m/s) | - |
| 9 | no track | s_maneuver about P_az (search, 250 m/s) | - |

1. Never trade: any seeker on us ends the attack.
2. Outside the operational area: back toward the penetration point.
3. Nothing left to shoot: run, staying inside the area.
4. A missile in the air is worth supporting, with the expert's 30° crank.
5. Its own shot waits for the no-escape range, like the disciplined one.
6. Once cold, stay cold long enough to open the range (else it would turn back at once).
7. A hot opponent inside its own R_max but beyond ours: deny it the shot by turning away, so
   a missile it fires now has to chase (the opponent's R_max is ours seen from its side:
   its altitude and speed, our nose on it).
8. A track that is not a threat: close slowly, weaving, so no stable shot is offered.
9. No track: search about the penetration point, slowly.

Every heading a doctrine flies is kept inside the operational area (:func:`keep_in`): the
rules end an aircraft that leaves it (``out of area``), and turning cold usually points out.

Maneuver parameters (speeds, altitudes, crank angle) are each doctrine's own
:class:`~bvr_nodes.core.tactics.maneuvers.ManeuverConfig` (:data:`MANEUVER_CONFIGS`); the
memory parameters are a :class:`DoctrineConfig`. A situation stamped earlier than the last one
(a new engagement) clears the memory.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field

from bvr_nodes.core.common.config import RulesConfig, from_dict
from bvr_nodes.core.common.frames import bearing_of_enu_vector, wrap_2pi, wrap_pi
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.maneuvers import (
    FlightSpec,
    Maneuver,
    ManeuverConfig,
    Setpoint,
    setpoint,
    shot_ranges_m,
    target_aspect_rad,
    zone_ranges_m,
)

DOCTRINES: tuple[str, ...] = ("aggressive", "disciplined", "defensive")

#: Each doctrine's maneuver library: the defaults of :class:`ManeuverConfig` but for what
#: makes the doctrine (module tables).
MANEUVER_CONFIGS: dict[str, ManeuverConfig] = {
    # Speed is range: a faster shooter gives its missile more energy and closes sooner.
    "aggressive": ManeuverConfig(directional_attack=FlightSpec(6000.0, 340.0, 0.8),
                                 climbing_expansion=FlightSpec(8000.0, 340.0, 0.5)),
    # 50° crank: the track stays inside the radar's ±60° azimuth while closure drops to cos 50°.
    "disciplined": ManeuverConfig(climbing_expansion=FlightSpec(8000.0, 300.0, 0.5),
                                  offset_angle_rad=math.radians(50.0)),
    # Slow approach: time on its side, less closure into the opponent's envelope.
    "defensive": ManeuverConfig(s_maneuver=FlightSpec(6000.0, 250.0, 0.3)),
}


def _rng(lo: float, hi: float) -> dict[str, float]:
    return {"lo": lo, "hi": hi}


@dataclass(frozen=True)
class DoctrineConfig:
    """What the doctrines remember and where they must stay (module tables).

    | key | unit | default | meaning |
    | --- | --- | --- | --- |
    | area_radius_m | m | 100 000 | keep-in circle about the ``map`` origin: the operational area (:func:`keep_in_radius_m`) |
    | keep_in_margin_m | m | 10 000 | width of the band inside the boundary where headings are bent inward |
    | notch_s | s | 8 | disciplined: beam a warned missile this long, then drag |
    | recommit_s | s | 6 | disciplined: stay cold this long after the warning ended |
    | salvo | - | 2 | aggressive: missiles fired per support before it waits |
    | hot_aspect_rad | rad | π/3 | defensive: a target whose nose points within this of us is hot |
    | open_range_s | s | 20 | defensive: once turned cold to open range, stay cold this long |
    | look_s | s | 12 | disciplined, defensive: least time from one own launch to the next (shoot, look, shoot) |
    """

    area_radius_m: float = field(default=100_000.0, metadata=_rng(1000.0, 2e6))
    keep_in_margin_m: float = field(default=10_000.0, metadata=_rng(100.0, 1e5))
    notch_s: float = field(default=8.0, metadata=_rng(0.0, 600.0))
    recommit_s: float = field(default=6.0, metadata=_rng(0.0, 600.0))
    salvo: int = field(default=2, metadata=_rng(1, 16))
    hot_aspect_rad: float = field(default=math.pi / 3.0, metadata=_rng(0.0, math.pi))
    open_range_s: float = field(default=20.0, metadata=_rng(0.0, 600.0))
    look_s: float = field(default=12.0, metadata=_rng(0.0, 600.0))

    @classmethod
    def from_dict(cls, data: typing.Mapping[str, typing.Any]) -> DoctrineConfig:
        """Strict load (unknown keys, wrong types, out-of-range values raise ``ConfigError``)."""
        return from_dict(cls, dict(data))


def keep_in_radius_m(rules: RulesConfig) -> float:
    """The keep-in radius of an operational area: its radius, or a box's inscribed circle."""
    if rules.area_shape == "circle":
        return rules.area_radius_m
    return min(rules.area_half_east_m, rules.area_half_north_m)


# --------------------------------------------------------------------------- ranges

def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def threat_range_m(situation: Situation) -> float:
    """The opponent's R_max against us were we nose on to it: its altitude and speed, our
    zones (same aircraft, same missile). NaN without a track. Nose on on purpose: with the
    aspect we show now the range would shrink as we turn cold and the rule would chatter."""
    alt = situation.own_altitude_m + situation.delta_h_m
    if not (situation.s_radar_track and _finite(alt, situation.v_t_mps)):
        return math.nan
    return zone_ranges_m(alt, situation.v_t_mps, 0.0)[0]


def out_of_missiles(situation: Situation) -> bool:
    """No missile left and none of its own in the air needing support: nothing to fight with."""
    return situation.missiles_left <= 0 and not situation.g_datalink_guidance


# --------------------------------------------------------------------------- headings

def keep_in(heading_rad: float, situation: Situation, config: DoctrineConfig) -> float:
    """``heading_rad`` bent so that it does not point out of the operational area.

    Inside ``area_radius_m − keep_in_margin_m`` any heading goes. In the margin the heading
    must lie at least ``off`` from the outward radial, ``off`` growing linearly from 0 at the
    inner edge through π/2 (along the boundary) halfway to π (straight in) at the boundary;
    a heading too far out is turned to that limit on its own side. Continuous in position and
    heading, so the actor sees no jumps.
    """
    e, n = situation.own_east_m, situation.own_north_m
    if not (math.isfinite(e) and math.isfinite(n) and math.isfinite(heading_rad)):
        return heading_rad
    d = math.hypot(e, n)
    inner = config.area_radius_m - config.keep_in_margin_m
    if d <= inner or d <= 0.0:
        return heading_rad
    outward = bearing_of_enu_vector(e, n)
    off_min = math.pi * min((d - inner) / config.keep_in_margin_m, 1.0)
    off = wrap_pi(heading_rad - outward)
    if abs(off) >= off_min:
        return heading_rad
    return wrap_2pi(outward + math.copysign(off_min, off if off != 0.0 else 1.0))


def beam_side(situation: Situation) -> float:
    """Which beam to the warned missile is nearer own heading: +1 for M_az + π/2, −1 for
    M_az − π/2 (ties and unknown bearings: +1). A notch keeps the side it chose at the
    warning: with the missile dead ahead both beams are 90° away and the nearer one would
    flip with every wobble of the nose."""
    m_az, own = situation.missile_bearing_rad, situation.own_heading_rad
    if not _finite(m_az, own):
        return 1.0
    right = abs(wrap_pi(m_az + math.pi / 2.0 - own))
    left = abs(wrap_pi(m_az - math.pi / 2.0 - own))
    return -1.0 if left < right else 1.0


def beam_heading_rad(situation: Situation, side: float) -> float:
    """The beam to the warned missile, M_az + ``side`` · π/2; without a missile bearing the
    tail-escape heading's fallbacks (T_az + π, own heading, north)."""
    m_az = situation.missile_bearing_rad
    if math.isfinite(m_az):
        return wrap_2pi(m_az + side * math.pi / 2.0)
    for h in (situation.target_bearing_rad + math.pi, situation.own_heading_rad):
        if math.isfinite(h):
            return wrap_2pi(h)
    return 0.0


def disengage_setpoint(situation: Situation, maneuvers: ManeuverConfig,
                       config: DoctrineConfig) -> Setpoint:
    """The disengage of an empty aircraft: the tail escape (from the warned missile, else
    from the track, else straight on) kept inside the area (:func:`keep_in`)."""
    sp = setpoint(Maneuver.TAIL_ESCAPE, situation, maneuvers)
    return dataclasses.replace(sp, heading_rad=keep_in(sp.heading_rad, situation, config))


# --------------------------------------------------------------------------- doctrines

Rule = tuple[int, Maneuver, str]


class Doctrine:
    """A rule book with memory (module tables): :meth:`observe` each situation once, in time
    order; then :meth:`choose` is the maneuver and :meth:`setpoint` flies any maneuver the
    tactician's gate holds the doctrine's way.

    | class attribute | meaning |
    | --- | --- |
    | NAME | the policy name |
    | RULES | (number, maneuver, reason) per rule, the module table's order |
    | NOTCH_RULES | rules whose tail escape is a beam (M_az ± π/2), not a drag |
    """

    NAME: typing.ClassVar[str] = ""
    RULES: typing.ClassVar[tuple[Rule, ...]] = ()
    NOTCH_RULES: typing.ClassVar[frozenset[int]] = frozenset()

    def __init__(self, config: DoctrineConfig | None = None) -> None:
        self.config = config or DoctrineConfig()
        self.maneuvers = MANEUVER_CONFIGS[self.NAME]
        self.reset()

    def reset(self) -> None:
        """Forget everything: a new engagement."""
        self._time_s: float | None = None
        self._warned_since_s: float | None = None
        self._beam_side = 1.0
        self._last_warned_s = -math.inf
        self._missiles_left: int | None = None
        self._fired_in_support = 0
        self._last_shot_s = -math.inf
        self._cold_until_s = -math.inf

    def observe(self, situation: Situation) -> None:
        """Update the memory with ``situation`` (once per situation, in time order)."""
        t = situation.time_s
        if self._time_s is not None and t < self._time_s:
            self.reset()
        self._time_s = t
        if situation.w_missile_warning:
            if self._warned_since_s is None:
                self._warned_since_s = t
                self._beam_side = beam_side(situation)
            self._last_warned_s = t
        else:
            self._warned_since_s = None
        left = situation.missiles_left
        if self._missiles_left is not None and left < self._missiles_left:
            self._fired_in_support += self._missiles_left - left
            self._last_shot_s = t
        if not situation.g_datalink_guidance:
            self._fired_in_support = 0
        self._missiles_left = left
        self._remember(situation)

    def _remember(self, situation: Situation) -> None:
        """Doctrine-specific memory, after the common part of :meth:`observe`."""

    def rule(self, situation: Situation) -> int:
        """Number of the first matching rule (module table)."""
        raise NotImplementedError

    def fire(self, situation: Situation) -> bool:
        """The shot rule: pull the trigger now (while flying the weapon launch)."""
        raise NotImplementedError

    def choose(self, situation: Situation) -> Maneuver:
        """The doctrine's maneuver for ``situation``."""
        return self.RULES[self.rule(situation) - 1][1]

    def setpoint(self, maneuver: Maneuver | str, situation: Situation,
                 maneuvers: ManeuverConfig | None = None) -> Setpoint:
        """``maneuver`` flown the doctrine's way: the library's setpoint (``maneuvers``, else
        the doctrine's own), a beam for a notch rule, its shot rule as the fire flag, and the
        heading kept inside the area."""
        m = Maneuver(maneuver)
        cfg = maneuvers or self.maneuvers
        sp = setpoint(m, situation, cfg)
        rule = self.rule(situation)
        if m is Maneuver.TAIL_ESCAPE and rule in self.NOTCH_RULES \
                and self.RULES[rule - 1][1] is m:
            sp = dataclasses.replace(sp, heading_rad=beam_heading_rad(situation,
                                                                       self._beam_side))
        if m is Maneuver.WEAPON_LAUNCH:
            sp = dataclasses.replace(sp, fire=self.fire(situation))
        return dataclasses.replace(sp, heading_rad=keep_in(sp.heading_rad, situation,
                                                           self.config))

    # Shared pieces of the rule books.
    def _warned_for_s(self, situation: Situation) -> float:
        if self._warned_since_s is None:
            return 0.0
        return situation.time_s - self._warned_since_s

    def _looked_shot(self, situation: Situation) -> bool:
        """The shot rule of the disciplined doctrines: the cue, nothing under support, inside
        R_ne, and ``look_s`` since the last launch (at short range a seeker goes active at
        once, so "nothing under support" alone would ripple the rack)."""
        s = situation
        return bool(s.l_launch_cue and not s.g_datalink_guidance
                    and s.time_s - self._last_shot_s >= self.config.look_s
                    and s.delta_d_m <= shot_ranges_m(s)[1])  # False for NaN


class Aggressive(Doctrine):
    """Close at high speed, fire at R_max, keep pressing (module table)."""

    NAME = "aggressive"
    RULES = (
        (1, Maneuver.TAIL_ESCAPE, "missile warning, nothing of its own to support"),
        (2, Maneuver.DIRECTIONAL_ATTACK, "outside the operational area"),
        (3, Maneuver.TAIL_ESCAPE, "out of missiles: disengage"),
        (4, Maneuver.WEAPON_LAUNCH, "launch cue (R_max): salvo"),
        (5, Maneuver.CLIMBING_EXPANSION, "track: press"),
        (6, Maneuver.DIRECTIONAL_ATTACK, "no track: rush the penetration point"),
    )

    def rule(self, situation: Situation) -> int:
        s = situation
        if s.w_missile_warning and not s.g_datalink_guidance:
            return 1
        if not s.f_inside_area:
            return 2
        if out_of_missiles(s):
            return 3
        if self.fire(s):
            return 4
        if s.s_radar_track:
            return 5
        return 6

    def fire(self, situation: Situation) -> bool:
        s = situation
        return bool(s.l_launch_cue and s.delta_d_m <= shot_ranges_m(s)[0]
                    and self._fired_in_support < self.config.salvo)


class Disciplined(Doctrine):
    """Shoot inside R_ne, crank, notch, drag, re-commit when safe (module table)."""

    NAME = "disciplined"
    RULES = (
        (1, Maneuver.TAIL_ESCAPE, "missile warning: notch (beam it)"),
        (2, Maneuver.TAIL_ESCAPE, "still warned: drag"),
        (3, Maneuver.TAIL_ESCAPE, "warning just ended: stay cold"),
        (4, Maneuver.DIRECTIONAL_ATTACK, "outside the operational area"),
        (5, Maneuver.TAIL_ESCAPE, "out of missiles: disengage"),
        (6, Maneuver.OFFSET_GUIDANCE, "own missile needs support: crank"),
        (7, Maneuver.WEAPON_LAUNCH, "launch cue inside R_ne"),
        (8, Maneuver.CLIMBING_EXPANSION, "track: commit"),
        (9, Maneuver.S_MANEUVER, "no track: search"),
    )
    NOTCH_RULES = frozenset({1})

    def rule(self, situation: Situation) -> int:
        s = situation
        if s.w_missile_warning:
            return 1 if self._warned_for_s(s) < self.config.notch_s else 2
        if s.time_s - self._last_warned_s < self.config.recommit_s:
            return 3
        if not s.f_inside_area:
            return 4
        if out_of_missiles(s):
            return 5
        if s.g_datalink_guidance:
            return 6
        if self.fire(s):
            return 7
        if s.s_radar_track:
            return 8
        return 9

    def fire(self, situation: Situation) -> bool:
        return self._looked_shot(situation)


class Defensive(Doctrine):
    """Keep range, shoot only inside R_ne, run when out of missiles (module table)."""

    NAME = "defensive"
    RULES = (
        (1, Maneuver.TAIL_ESCAPE, "missile warning: drag"),
        (2, Maneuver.DIRECTIONAL_ATTACK, "outside the operational area"),
        (3, Maneuver.TAIL_ESCAPE, "out of missiles: run"),
        (4, Maneuver.OFFSET_GUIDANCE, "own missile needs support: crank"),
        (5, Maneuver.WEAPON_LAUNCH, "launch cue inside R_ne"),
        (6, Maneuver.TAIL_ESCAPE, "opening range: stay cold"),
        (7, Maneuver.TAIL_ESCAPE, "hot target inside its R_max: open range"),
        (8, Maneuver.S_MANEUVER, "track, no threat: weave closer"),
        (9, Maneuver.S_MANEUVER, "no track: search"),
    )

    def _remember(self, situation: Situation) -> None:
        if self.rule(situation) == 7:
            self._cold_until_s = situation.time_s + self.config.open_range_s

    def rule(self, situation: Situation) -> int:
        s = situation
        if s.w_missile_warning:
            return 1
        if not s.f_inside_area:
            return 2
        if out_of_missiles(s):
            return 3
        if s.g_datalink_guidance:
            return 4
        if self.fire(s):
            return 5
        if s.time_s < self._cold_until_s:
            return 6
        if s.s_radar_track and self._threatened(s):
            return 7
        if s.s_radar_track:
            return 8
        return 9

    def fire(self, situation: Situation) -> bool:
        return self._looked_shot(situation)

    def _threatened(self, situation: Situation) -> bool:
        """Rule 7: a hot target between our R_ne and its R_max at us."""
        s = situation
        hot = target_aspect_rad(s) <= self.config.hot_aspect_rad  # False for NaN
        r_ne = shot_ranges_m(s)[1]
        return bool(hot and r_ne < s.delta_d_m <= threat_range_m(s))


_CLASSES: dict[str, type[Doctrine]] = {c.NAME: c for c in (Aggressive, Disciplined, Defensive)}


def make_doctrine(name: str, config: DoctrineConfig | None = None) -> Doctrine:
    """The doctrine called ``name``: one of :data:`DOCTRINES` or a member of the parametric
    family (:mod:`~bvr_nodes.core.tactics.doctrine_family`, ``test-0``); ``ValueError``
    otherwise."""
    from bvr_nodes.core.tactics import doctrine_family  # it builds on this module

    if doctrine_family.is_member(name):
        return doctrine_family.FamilyDoctrine(name, config)
    if name not in _CLASSES:
        raise ValueError(f"doctrine: {name!r} is not one of {DOCTRINES} or a family member "
                         f"({', '.join(doctrine_family.SETS)}-<i>)")
    return _CLASSES[name](config)
