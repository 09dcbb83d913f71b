"""Engagement rules: launch cue, operational area, aircraft status and the outcome.

The world calls these pure functions; they only report, never change state.

Aircraft status (``World.status``):

| status | how | counts as |
| --- | --- | --- |
| ``alive`` | still in the fight | - |
| ``destroyed`` | a missile's fuze fired within its lethal radius | engagement loss (paper Table 5) |
| ``operator error`` | crashed: left the flight envelope (:func:`~bvr_nodes.core.simulation.world.limit_violation`) | operator-error loss (paper Table 5) |
| ``out of area`` | outside the operational area longer than ``rules.out_of_area_grace_s`` | loss |

Outcome (``World.outcome``, per coalition ``win`` / ``loss`` / ``draw``), decided once:

| situation | result |
| --- | --- |
| one side has no aircraft in the fight and none of its missiles in flight | that side loses, the other wins |
| both sides are out (mutual kill, double crash) | draw |
| ``max_time_s`` reached | sides with no aircraft left lose; if several sides still fly, draw |
| ``team.end_when_spent``: every side still flying but at most one is out of missiles and disengaged | the flying sides draw (``... out of missiles and disengaged``) |

A side that is out but still has missiles in flight waits for them: they may still trade.
"""

from __future__ import annotations

import math

from bvr_nodes.core.common.config import RulesConfig
from bvr_nodes.core.common.frames import wrap_pi
from bvr_nodes.core.flight.aircraft import AircraftState, Command
from bvr_nodes.core.sensing.sensors import RadarTrack, SensorReport
from bvr_nodes.core.weapons.launch_zones import LaunchZones

ALIVE = "alive"
DESTROYED = "destroyed"
OPERATOR_ERROR = "operator error"
OUT_OF_AREA = "out of area"


def end_reason(outcome: dict[str, str] | None, outcome_reason: str, steps: int, max_steps: int,
               anyone_flying: bool, steps_since_outcome: int = 0, fly_on_steps: int = 0) -> str:
    """Why an engagement is over, or ``""``: the one rule the simulator node and the runner use.

    | reason | when |
    | --- | --- |
    | ``max_time`` | the time limit: ``max_steps`` flown, or an outcome decided by it (``timeout``) |
    | ``outcome`` | an outcome decided before the time limit (a kill, a crash, an exit), and ``fly_on_steps`` flown since (``rules.fly_on_s``) while anyone still flies |
    | ``all_down`` | nobody flies and nothing is decided yet |
    """
    if outcome is not None:
        if "timeout" in outcome_reason:
            return "max_time"
        if steps_since_outcome < fly_on_steps and steps < max_steps and anyone_flying:
            return ""
        return "outcome"
    if steps >= max_steps:
        return "max_time"
    if not anyone_flying:
        return "all_down"
    return ""


def launch_range_max_m(own: AircraftState, aspect_rad: float, rules: RulesConfig,
                       zones: LaunchZones) -> float:
    """The launch cue's largest range (m): ``rules.launch_cue_zone`` (``R_max`` or ``R_ne``)
    of the launch-zone table at own altitude and true airspeed and the target's aspect.

    ``aspect_rad``: 0 when the target's nose points at the shooter, pi when it shows its tail.
    """
    return zones.range_m(rules.launch_cue_zone, own.altitude_m, own.airspeed_mps, aspect_rad)


def target_aspect_rad(own: AircraftState, track: RadarTrack) -> float:
    """Aspect angle of the tracked target: angle between its velocity and the line to us."""
    de, dn = own.east_m - track.east_m, own.north_m - track.north_m
    du = own.up_m - track.up_m
    ve, vn, vu = track.v_east_mps, track.v_north_mps, track.v_up_mps
    den = math.sqrt((de * de + dn * dn + du * du) * (ve * ve + vn * vn + vu * vu))
    if den <= 0.0:
        return math.pi / 2.0  # a hovering target has no aspect; treat it as beam
    return math.acos(max(-1.0, min(1.0, (de * ve + dn * vn + du * vu) / den)))


def in_launch_envelope(own: AircraftState, track: RadarTrack | None, rules: RulesConfig,
                       zones: LaunchZones) -> bool:
    """The launch cue (L): a missile launched now at ``track`` is inside the launch zone.

    Uses the track only: within ``rules.launch_off_boresight_deg`` of the nose and at a range
    in ``[rules.launch_range_min_m, launch_range_max_m]``. Advice only: the world lets a
    pilot fire at any tracked target (:meth:`~bvr_nodes.core.simulation.world.World.step`).
    """
    if track is None:
        return False
    if track.off_boresight_rad > math.radians(rules.launch_off_boresight_deg):
        return False
    if track.range_m < rules.launch_range_min_m:
        return False
    return track.range_m <= launch_range_max_m(own, target_aspect_rad(own, track), rules, zones)


def inside_area(east_m: float, north_m: float, rules: RulesConfig) -> bool:
    """Whether an ENU position lies inside the operational area (circle or box about the origin)."""
    if rules.area_shape == "circle":
        return east_m * east_m + north_m * north_m <= rules.area_radius_m * rules.area_radius_m
    return abs(east_m) <= rules.area_half_east_m and abs(north_m) <= rules.area_half_north_m


def decide_outcome(status: dict[str, str], coalition: dict[str, str],
                   missiles_in_flight: dict[str, int], time_s: float,
                   max_time_s: float, spent: set[str] | frozenset[str] = frozenset()
                   ) -> tuple[dict[str, str], str] | None:
    """The outcome per coalition and its reason, or ``None`` while undecided (module table).

    ``missiles_in_flight`` counts missiles in flight per coalition; ``spent``: coalitions
    still flying that are out of missiles and disengaged (``team.end_when_spent``). When at
    most one flying coalition is not spent, and no downed side's missile is still in flight,
    it is decided: downed sides lose, the flying ones draw (reason ``... out of missiles and
    disengaged``), unless one side alone still flies (then the rule above: it wins).
    """
    sides = sorted(set(coalition.values()))
    flying = {s: any(status[n] == ALIVE for n in status if coalition[n] == s) for s in sides}
    out = [s for s in sides if not flying[s]]
    timeout = time_s >= max_time_s - 1e-9
    still = [s for s in sides if flying[s]]
    fighting = [s for s in still if s not in spent]
    if not out and not timeout and not (spent and len(fighting) <= 1):
        return None
    pending = [s for s in out if missiles_in_flight.get(s, 0) > 0]
    # A downed side's missile may still kill a flying one; with nobody flying it cannot
    # change anything (and the simulator stops when all are down, so decide now).
    if pending and still and not timeout:
        return None
    if spent and len(still) > 1 and len(fighting) <= 1 and not timeout:
        result = {s: "loss" if s in out else "draw" for s in sides}
        return result, f"{', '.join(sorted(set(spent) & set(still)))} out of missiles and disengaged"
    if len(still) == 1 and len(sides) > 1:
        result = {s: "win" if s in still else "loss" for s in sides}
        lost = ", ".join(f"{n} {status[n]}" for n in sorted(status) if status[n] != ALIVE)
        reason = f"{still[0]} wins: {lost}"
    elif not still:
        result = {s: "loss" if len(sides) == 1 else "draw" for s in sides}
        reason = "no aircraft left"
    else:
        result = {s: "draw" for s in sides}
        reason = "timeout"
    if timeout and still and reason != "timeout":
        reason += " (at timeout)"
    return result, reason


# --------------------------------------------------------------------------- scripted pilot
def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else min(x, hi)


def hold_command(state: AircraftState, bearing_rad: float, altitude_m: float, speed_mps: float,
                 bank_max_rad: float = math.radians(80.0), g_max: float = 6.0) -> Command:
    """Stick and throttle that fly an F-16 to a compass bearing, altitude and true airspeed.

    A bank-to-turn PD law on JSBSim's fly-by-wire stick: bank proportional to heading error
    (up to ``bank_max_rad``), stick back for the load factor that holds the flight-path angle
    in that bank (up to ``g_max``), throttle on airspeed (afterburner above 0.5). It exists so
    that tests, the bench and the ACMI demo can fly engagements without the trained actor.
    """
    e = wrap_pi(bearing_rad - state.heading_rad)
    phi_d = _clip(3.0 * e, -bank_max_rad, bank_max_rad)
    aileron = _clip(3.0 * (phi_d - state.roll_rad) - 0.8 * state.p_radps, -1.0, 1.0)
    gamma_d = _clip(0.003 * (altitude_m - state.altitude_m), -0.3, 0.3)
    gamma = math.asin(_clip(state.v_up_mps / max(state.airspeed_mps, 1.0), -1.0, 1.0))
    nz_d = _clip((math.cos(gamma) + 8.0 * (gamma_d - gamma)) / max(math.cos(state.roll_rad), 0.15),
                 -2.0, g_max)
    elevator = _clip(0.12 * (nz_d - 1.0) + 0.25 * (nz_d - state.load_factor_g), -1.0, 1.0)
    throttle = _clip(0.5 + 0.02 * (speed_mps - state.airspeed_mps), 0.0, 1.0)
    return Command(aileron=aileron, elevator=elevator, rudder=0.0, throttle=throttle)


class ScriptedPilot:
    """A simple BVR script flown from own state and own sensors only (never the opponent's truth).

    | situation | does |
    | --- | --- |
    | missile warning (W) | turns tail on the warned missile's bearing, full afterburner |
    | own missile needs support (G) | keeps the target 40 deg off the nose (offset guidance) |
    | radar track (S) | points at the track; on the launch cue (L) fires one missile at a time |
    | nothing | holds the initial heading |

    ``command(state, report) -> (Command, fire)``.
    """

    def __init__(self, heading_rad: float, altitude_m: float, speed_mps: float = 270.0,
                 offset_rad: float = math.radians(40.0)) -> None:
        self.heading_rad, self.altitude_m, self.speed_mps = heading_rad, altitude_m, speed_mps
        self.offset_rad = offset_rad

    def command(self, state: AircraftState, report: SensorReport) -> tuple[Command, bool]:
        if report.mwr_warning:
            away = (report.missile_bearing_rad + math.pi) % (2.0 * math.pi)
            return hold_command(state, away, self.altitude_m, 400.0), False
        if report.radar_track:
            bearing = report.target_bearing_rad
            if report.datalink_active:
                side = 1.0 if wrap_pi(state.heading_rad - bearing) >= 0.0 else -1.0
                bearing = bearing + side * self.offset_rad
                return hold_command(state, bearing, self.altitude_m, self.speed_mps), False
            return hold_command(state, bearing, self.altitude_m, self.speed_mps), report.launch_cue
        return hold_command(state, self.heading_rad, self.altitude_m, self.speed_mps), False
