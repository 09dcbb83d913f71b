"""In-process runner: same seed → same event log; the graph's per-step order; an outcome.

Short engagements of the default scenario (60 km head-on, both launch at ~15 s) flown by the
PID controller (fast, and no trained actor is needed); the tactics are the expert's or a
network fitted on expert-labelled synthetic situations.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bvr_nodes.core.common.config import Scenario, load_scenario
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.simulation.runner import (
    STEP_NS,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.maneuvers import setpoint
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.core.weapons.engagement import ScriptedPilot
from bvr_nodes.paths import share_path

pytestmark = pytest.mark.unit


def _scenario(max_time_s: float, seed: int = 0) -> Scenario:
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    return dataclasses.replace(base, max_time_s=max_time_s, seed=seed)


def _pilots(policy: str = "expert", selector=None) -> dict[str, TacticalPilot]:
    return {n: TacticalPilot(Tactician(policy, selector), PidAutopilot()) for n in ("red", "blue")}


@pytest.fixture(scope="module")
def selector() -> bayes.TacticSelector:
    rng = np.random.default_rng(3)
    sits = [expert.synthetic_situation(rng) for _ in range(3000)]
    return bayes.TacticSelector.fit(bayes.evidence_rows(sits),
                                    [expert.choose(s).value for s in sits])


def test_same_seed_gives_identical_event_logs() -> None:
    scenario = _scenario(40.0)
    a = run_engagement(scenario, _pilots())
    # Fresh pilots, and a reused world (reset by the runner): still the same engagement.
    world = World(scenario)
    b = run_engagement(scenario, _pilots(), world=world)
    c = run_engagement(scenario, _pilots(), world=world)
    assert a.events == b.events == c.events
    assert [e["kind"] for e in a.events].count("launch") == 2  # both fire at ~15 s
    assert a.final_states == b.final_states == c.final_states
    assert a.steps == b.steps == 200


def test_runs_to_an_outcome_or_the_time_limit(selector) -> None:
    result = run_engagement(_scenario(30.0), _pilots("bayes", selector))
    assert result.end_reason in ("outcome", "max_time")
    assert result.outcome is not None  # the world decides a draw at max_time_s
    assert result.events[-1]["kind"] == "outcome"
    assert result.sim_time_s == pytest.approx(30.0)
    assert result.real_time_factor > 0.0
    assert result.trace is None


def test_trace_follows_the_graph_order() -> None:
    """State k + sensors k → situation k → tactic k → setpoint k → command k → step."""
    scenario = _scenario(25.0)
    result = run_engagement(scenario, _pilots(), record=True)
    trace = result.trace
    assert trace is not None and len(trace) == result.steps == 125
    config = Tactician("expert").config
    replay = {n: PidAutopilot() for n in ("red", "blue")}
    for k, rec in enumerate(trace):
        assert rec.step == k and rec.time_s == pytest.approx(k * 0.2)
        for name in ("red", "blue"):
            sit, sp = rec.situations[name], rec.setpoints[name]
            state = rec.states[name]
            assert sit.time_s == pytest.approx(k * STEP_NS / 1e9)
            assert sit.own_altitude_m == state.altitude_m  # assessed from state k itself
            assert sp == setpoint(rec.maneuvers[name], sit, config)
            assert rec.fire[name] == sp.fire
            # The command of step k is the controller's answer to state k and setpoint k, as
            # <ac>/control (float32 axes) delivers it to the graph's simulator.
            cmd = replay[name].act(state, sp.heading_rad, sp.altitude_m, sp.speed_mps, sp.row)
            assert cmd.as_sent() == rec.commands[name]
            assert math.fsum(rec.posteriors[name].values()) == pytest.approx(1.0)
    # Step k's states are what the world held before its step k: the next record moved on.
    assert trace[1].states["red"].time_s > trace[0].states["red"].time_s


def test_scripted_target_seat_and_max_steps() -> None:
    scenario = _scenario(60.0)
    pilots = {"red": TacticalPilot(Tactician("expert"), make_controller("pid")),
              "blue": ScriptedPilot(math.radians(270.0), 9000.0)}
    result = run_engagement(scenario, pilots, max_steps=50, record=True)
    assert result.steps == 50 and result.end_reason == "max_time"
    assert result.outcome is None  # cut before the scenario's time limit
    assert set(result.trace[0].situations) == {"red"}  # the scripted seat has no tactics
    assert set(result.trace[0].commands) == {"red", "blue"}


def test_bad_seats_are_refused() -> None:
    with pytest.raises(KeyError, match="green"):
        run_engagement(_scenario(1.0), {"green": _pilots()["red"]})
    with pytest.raises(ValueError, match="controller"):
        make_controller("joystick")
