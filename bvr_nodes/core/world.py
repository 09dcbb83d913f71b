"""The world: several aircraft stepped together at 60 Hz, 12 frames per 0.2 s agent step.

After every agent step each live aircraft is checked against the scenario's
:class:`~bvr_nodes.core.config.LimitsConfig`; a violation removes it with a reason and an
event. Checks only report; :meth:`World.step` is the one place that changes state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from bvr_nodes.core import frames
from bvr_nodes.core.aircraft import (
    AGENT_DT_S,
    FRAMES_PER_STEP,
    Aircraft,
    AircraftState,
    Command,
    InitialConditions,
)
from bvr_nodes.core.config import ConfigError, LimitsConfig, Scenario


def limit_violation(state: AircraftState, limits: LimitsConfig) -> str | None:
    """Why ``state`` counts as crashed / out of envelope, or ``None`` if it is fine."""
    if not state.is_finite():
        return "non-finite state"
    if state.altitude_m < limits.altitude_floor_m:
        return f"altitude {state.altitude_m:.0f} m below floor {limits.altitude_floor_m:.0f} m"
    if state.altitude_m > limits.altitude_ceiling_m:
        return f"altitude {state.altitude_m:.0f} m above ceiling {limits.altitude_ceiling_m:.0f} m"
    if abs(state.load_factor_g) > limits.max_load_factor_g:
        return f"load factor {state.load_factor_g:.1f} g beyond {limits.max_load_factor_g:.1f} g"
    if state.mach > limits.max_mach:
        return f"Mach {state.mach:.2f} beyond {limits.max_mach:.2f}"
    rate = max(abs(state.p_radps), abs(state.q_radps), abs(state.r_radps))
    if rate > limits.max_rate_radps:
        return f"body rate {rate:.1f} rad/s beyond {limits.max_rate_radps:.1f} rad/s"
    return None


@dataclass
class Event:
    """Something that happened in the world, for the event log and ``/engagement/events``."""

    time_s: float
    kind: str
    aircraft: str
    detail: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"time_s": round(self.time_s, 6), "kind": self.kind, "aircraft": self.aircraft,
                **self.detail}


class World:
    """Aircraft of a scenario, stepped in lockstep.

    ``states`` always holds the last state of every aircraft (dead ones keep their last state);
    ``alive`` says which are still flying; ``events`` is the log of the whole run.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.plane = frames.LocalTangentPlane(
            math.radians(scenario.origin_lat_deg), math.radians(scenario.origin_lon_deg))
        self.aircraft: dict[str, Aircraft] = {}
        for i, ac in enumerate(scenario.aircraft):
            try:
                self.aircraft[ac.name] = Aircraft(ac.model, self.plane)
            except ValueError as exc:
                raise ConfigError(f"aircraft[{i}].model: {exc}") from exc
        self.states: dict[str, AircraftState] = {}
        self.alive: dict[str, bool] = {}
        self.events: list[Event] = []
        self.step_count = 0
        self.reset()

    @property
    def time_s(self) -> float:
        return self.step_count * AGENT_DT_S

    def reset(self) -> dict[str, AircraftState]:
        """Every aircraft back to its scenario initial conditions, trimmed."""
        self.events.clear()
        self.step_count = 0
        for ac in self.scenario.aircraft:
            ic = InitialConditions(ac.lat_deg, ac.lon_deg, ac.altitude_m,
                                   math.radians(ac.heading_deg) % (2 * math.pi), ac.speed_mps)
            self.states[ac.name] = self.aircraft[ac.name].reset(ic)
            self.alive[ac.name] = True
        return dict(self.states)

    def step(self, commands: dict[str, Command] | None = None) -> list[Event]:
        """Advance one agent step (12 frames). Missing commands hold the previous one.

        Returns the events of this step (also appended to :attr:`events`).
        """
        commands = commands or {}
        live = [(n, a) for n, a in self.aircraft.items() if self.alive[n]]
        for name, ac in live:
            cmd = commands.get(name)
            if cmd is not None:
                ac.apply(cmd)
        for name, ac in live:
            ac.advance(FRAMES_PER_STEP)
        self.step_count += 1
        new_events: list[Event] = []
        limits = self.scenario.limits
        for name, ac in live:
            state = ac.read_state()
            self.states[name] = state
            reason = limit_violation(state, limits)
            if reason is not None:
                self.alive[name] = False
                new_events.append(Event(self.time_s, "crash", name, {"reason": reason}))
        self.events.extend(new_events)
        return new_events
