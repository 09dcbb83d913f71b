"""In-process engagement runner: the node graph's step, without ROS, for fast rounds.

Per agent step ``k`` (stamp ``k × 200 ms``), exactly the order of the lockstep graph:

| order | graph | here |
| --- | --- | --- |
| 1 | simulator publishes state k and sensors k | ``world.states[name]``, ``world.sensor_report(name)`` |
| 2 | situation_node: situation k | :func:`~bvr_nodes.core.sensing.situation.assess` |
| 3 | tactics_node: posterior, gate, setpoint k | :meth:`~bvr_nodes.core.tactics.tactics.Tactician.decide` |
| 4 | actor_node: command k (stamped k), fire = setpoint's | ``controller.act(...)`` |
| 5 | simulator: all commands k in (``Joy``: float32 axes) → ``world.step`` | :meth:`~bvr_nodes.core.flight.aircraft.Command.as_sent`, :meth:`~bvr_nodes.core.simulation.world.World.step` |

The engagement ends as the simulator node's does: an outcome is decided, ``max_steps``
(``ceil(max_time_s / 0.2 s)``) steps are flown, or nobody is flying. Aircraft without a pilot,
and dead aircraft, send nothing (the world holds their last command).

Pilots (one per seat, by aircraft name):

| pilot | flies with | decides with |
| --- | --- | --- |
| :class:`TacticalPilot` | a controller: the trained actor (:class:`~bvr_nodes.core.flight.policy.ActorController`) or the PID baseline (:class:`~bvr_nodes.core.flight.pid.PidAutopilot`) | a :class:`~bvr_nodes.core.tactics.tactics.Tactician` (``bayes``, ``expert`` or a doctrine) |
| :class:`~bvr_nodes.core.weapons.engagement.ScriptedPilot` | its own bank-to-turn law | its script (the target seat) |

Same scenario, same seed, same pilots → the same event log (the world, the actor and the
tactics are deterministic; sensor noise, if enabled, is drawn from the scenario seed).

Speed: nothing is copied per step; the recorded trace (``record=True``) only keeps references
to the frozen state / situation / setpoint objects each step creates anyway. A pilot step
costs about 90 µs (actor MLP ~50, assess ~9, tactics ~17) against the world's ~450 µs. Call
``torch.set_num_threads(1)`` in a process that flies the actor: one small MLP per step gains
nothing from threads, and on a busy 2-core machine they made it ten times slower.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from bvr_nodes.core.common.config import Scenario
from bvr_nodes.core.flight.aircraft import (
    AGENT_DT_S,
    FRAMES_PER_STEP,
    SIM_RATE_HZ,
    AircraftState,
    Command,
)
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.sensing.situation import Situation, assess
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.tactics.maneuvers import Maneuver, Setpoint
from bvr_nodes.core.tactics.tactics import NS_PER_S, Decision, Tactician
from bvr_nodes.core.weapons.engagement import ScriptedPilot
from bvr_nodes.models import default_actor_path

CONTROLLERS: tuple[str, ...] = ("actor", "pid")

#: Nanoseconds per agent step (the graph's stamps: step k is ``k * STEP_NS``).
STEP_NS = FRAMES_PER_STEP * NS_PER_S // int(SIM_RATE_HZ)


class Controller(Protocol):
    """What flies a setpoint: :class:`~bvr_nodes.core.flight.policy.ActorController`,
    :class:`~bvr_nodes.core.flight.pid.PidAutopilot`."""

    def reset(self) -> None: ...

    def act(self, state: AircraftState, heading_rad: float, altitude_m: float,
            speed_mps: float, row: float = 0.5) -> Command: ...


def make_controller(kind: str, actor_path: str | None = None) -> Controller:
    """``actor``: the trained actor at ``actor_path`` (default: the shipped PHP-ROW actor);
    ``pid``: the PID baseline. A missing or bad actor file raises
    :class:`~bvr_nodes.core.flight.policy.ModelLoadError`."""
    if kind == "pid":
        return PidAutopilot()
    if kind == "actor":
        from bvr_nodes.core.flight.policy import ActorController  # torch: only when an actor flies

        return ActorController.from_file(actor_path or default_actor_path())
    raise ValueError(f"controller: {kind!r} is not one of {CONTROLLERS}")


@dataclass(frozen=True, slots=True)
class PilotStep:
    """One pilot's output for one step.

    | field | meaning |
    | --- | --- |
    | command | stick and throttle for ``world.step`` |
    | fire | trigger pulled (``<ac>/control`` buttons[0]) |
    | situation | what the pilot assessed (``None`` for a scripted pilot) |
    | decision | the tactic layer's :class:`~bvr_nodes.core.tactics.tactics.Decision` (``None``: scripted) |
    """

    command: Command
    fire: bool
    situation: Situation | None = None
    decision: Decision | None = None


class Pilot(Protocol):
    """A seat of the runner."""

    def reset(self) -> None: ...

    def step(self, state: AircraftState, world: World, name: str, stamp_ns: int) -> PilotStep: ...


class TacticalPilot:
    """situation_node + tactics_node + actor_node of one aircraft, in-process.

    ``step``: ``assess(state, world.sensor_report(name))`` → ``tactician.decide`` →
    ``controller.act(state, heading, altitude, speed, row)``; fire is the setpoint's.
    """

    def __init__(self, tactician: Tactician, controller: Controller) -> None:
        self.tactician = tactician
        self.controller = controller

    def reset(self) -> None:
        self.tactician.reset()
        self.controller.reset()

    def step(self, state: AircraftState, world: World, name: str, stamp_ns: int) -> PilotStep:
        sit = assess(state, world.sensor_report(name))
        d = self.tactician.decide(sit, stamp_ns)
        sp = d.setpoint
        cmd = self.controller.act(state, sp.heading_rad, sp.altitude_m, sp.speed_mps, sp.row)
        return PilotStep(cmd, sp.fire, sit, d)


class ScriptedSeat:
    """A :class:`~bvr_nodes.core.weapons.engagement.ScriptedPilot` in a runner seat (no tactics)."""

    def __init__(self, pilot: ScriptedPilot) -> None:
        self.pilot = pilot

    def reset(self) -> None:
        """The script is stateless."""

    def step(self, state: AircraftState, world: World, name: str, stamp_ns: int) -> PilotStep:
        cmd, fire = self.pilot.command(state, world.sensor_report(name))
        return PilotStep(cmd, bool(fire))


@dataclass(slots=True)
class StepRecord:
    """What each seat saw and did at step ``step`` (``record=True``); keyed by aircraft name.

    | field | meaning |
    | --- | --- |
    | step, time_s | agent step k and its sim time (k × 0.2 s) |
    | states | state k of every aircraft (dead ones: their last state) |
    | situations, maneuvers, setpoints, posteriors | per tactical seat that flew this step |
    | commands, fire | per seat that flew this step (the command as sent: :meth:`~bvr_nodes.core.flight.aircraft.Command.as_sent`) |
    """

    step: int
    time_s: float
    states: dict[str, AircraftState]
    situations: dict[str, Situation] = field(default_factory=dict)
    maneuvers: dict[str, Maneuver] = field(default_factory=dict)
    setpoints: dict[str, Setpoint] = field(default_factory=dict)
    posteriors: dict[str, dict[str, float]] = field(default_factory=dict)
    commands: dict[str, Command] = field(default_factory=dict)
    fire: dict[str, bool] = field(default_factory=dict)


@dataclass
class EngagementResult:
    """The result of :func:`run_engagement`.

    | field | unit | meaning |
    | --- | --- | --- |
    | events | - | the world's event log, :meth:`~bvr_nodes.core.simulation.world.Event.as_dict` each |
    | outcome | - | coalition → ``win`` / ``loss`` / ``draw``; ``None`` if undecided |
    | end_reason | - | ``outcome``, ``max_time`` or ``all_down`` (as the simulator node says) |
    | status | - | aircraft → status (:mod:`~bvr_nodes.core.weapons.engagement`) |
    | steps, sim_time_s | -, s | agent steps flown and the sim time reached |
    | wall_time_s | s | wall time of the stepping loop (not the world's construction) |
    | real_time_factor | - | sim_time_s / wall_time_s |
    | final_states | - | every aircraft's last state |
    | trace | - | one :class:`StepRecord` per step flown (``record=True``), else ``None`` |
    """

    events: list[dict]
    outcome: dict[str, str] | None
    end_reason: str
    status: dict[str, str]
    steps: int
    sim_time_s: float
    wall_time_s: float
    final_states: dict[str, AircraftState]
    trace: list[StepRecord] | None = None

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0.0 else math.inf


def _seat(pilot: Pilot | ScriptedPilot) -> Pilot:
    return ScriptedSeat(pilot) if isinstance(pilot, ScriptedPilot) else pilot


def run_engagement(scenario: Scenario, pilots: dict[str, Pilot | ScriptedPilot],
                   max_steps: int | None = None, record: bool = False,
                   world: World | None = None,
                   observer: Callable[[World], None] | None = None) -> EngagementResult:
    """Fly ``scenario`` with ``pilots`` (aircraft name → pilot) to its end (module docstring).

    ``max_steps`` caps the steps below the scenario's ``max_time_s``; ``record`` keeps a
    per-step :class:`StepRecord` trace; ``world`` reuses a built world for ``scenario``
    (reset here), saving the JSBSim model loads between rounds; ``observer`` is called with
    the world after its reset and after every step (what the trace lacks, missiles included:
    :class:`~bvr_nodes.analysis.acmi.RunRecorder`'s ``sample`` for a Tacview file). Every
    pilot is reset first.
    """
    unknown = sorted(set(pilots) - {a.name for a in scenario.aircraft})
    if unknown:
        raise KeyError(f"pilots: unknown aircraft {unknown}")
    if world is None:
        world = World(scenario)
    elif world.scenario is not scenario:
        raise ValueError("world: built for another scenario")
    else:
        world.reset()
    seats = {n: _seat(p) for n, p in pilots.items()}
    for seat in seats.values():
        seat.reset()
    limit = math.ceil(scenario.max_time_s / AGENT_DT_S - 1e-9)
    if max_steps is not None:
        limit = min(limit, max_steps)
    order = [n for n in world.names if n in seats]  # scenario order, as the graph's topics
    states, alive = world.states, world.alive
    trace: list[StepRecord] | None = [] if record else None
    if observer is not None:
        observer(world)
    t0 = time.perf_counter()
    while True:
        reason = world.end_reason(limit)
        if reason:
            break
        stamp = world.step_count * STEP_NS
        commands: dict[str, Command] = {}
        fire: dict[str, bool] = {}
        rec = StepRecord(world.step_count, world.time_s, dict(states)) if record else None
        for name in order:
            if not alive[name]:
                continue
            out = seats[name].step(states[name], world, name, stamp)
            # What the graph's simulator flies: the command through <ac>/control's float32.
            commands[name] = out.command.as_sent()
            fire[name] = out.fire
            if rec is not None:
                rec.commands[name] = commands[name]
                rec.fire[name] = out.fire
                if out.decision is not None:
                    rec.situations[name] = out.situation
                    rec.maneuvers[name] = out.decision.maneuver
                    rec.setpoints[name] = out.decision.setpoint
                    rec.posteriors[name] = out.decision.posterior
        if rec is not None:
            trace.append(rec)
        world.step(commands, fire)
        if observer is not None:
            observer(world)
    wall = time.perf_counter() - t0
    return EngagementResult(
        events=[e.as_dict() for e in world.events], outcome=world.outcome, end_reason=reason,
        status=dict(world.status), steps=world.step_count, sim_time_s=world.time_s,
        wall_time_s=wall, final_states=dict(states), trace=trace)
