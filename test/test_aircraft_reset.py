"""A reset in place starts exactly as a new aircraft would, and skipping the ground reactions in
the air changes nothing (real JSBSim).

``Aircraft.reset`` re-initialises its FDM rather than rebuilding it (4 ms saved per episode);
the training env's same-seed test and the graph-vs-runner parity test rely on the start not
depending on what flew before.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from bvr_nodes.core.common.frames import LocalTangentPlane
from bvr_nodes.core.flight.aircraft import (
    Aircraft,
    AircraftState,
    Command,
    InitialConditions,
    _state_values,
)

pytestmark = pytest.mark.unit

ALTITUDE = [f.name for f in fields(AircraftState)].index("altitude_m")


def _commands(n: int, seed: int, amplitude: float) -> list[Command]:
    rng = np.random.default_rng(seed)
    return [Command(*rng.uniform(-amplitude, amplitude, 3), float(rng.uniform()))
            for _ in range(n)]


def _fly(aircraft: Aircraft, ic: InitialConditions, commands: list[Command]) -> np.ndarray:
    states = [aircraft.reset(ic)] + [aircraft.step(c) for c in commands]
    return np.array([_state_values(s) for s in states])


@pytest.mark.parametrize("x", [
    InitialConditions(30.0, 120.0, 6000.0, 1.0, 250.0, None),
    InitialConditions(31.0, 119.0, 3500.0, 4.0, 330.0, 0.5),
])
def test_reset_after_a_flight_matches_a_new_aircraft(x: InitialConditions) -> None:
    plane = LocalTangentPlane(math.radians(30.0), math.radians(120.0))  # one map for both
    used = Aircraft(plane=plane)
    # Episode A: elsewhere, another fuel load, full-stick manoeuvres (it flies into the ground).
    _fly(used, InitialConditions(29.0, 121.0, 9000.0, 3.0, 320.0, 0.2), _commands(300, 2, 1.0))
    commands = _commands(200, 1, 0.5)
    after_a = _fly(used, x, commands)
    fresh = _fly(Aircraft(plane=plane), x, commands)
    np.testing.assert_array_equal(after_a, fresh)
    assert not np.array_equal(after_a[1:], after_a[:-1])  # it flew


def test_skipping_the_ground_reactions_in_the_air_changes_nothing() -> None:
    plane = LocalTangentPlane(math.radians(29.0), math.radians(121.0))
    ic = InitialConditions(29.0, 121.0, 9000.0, 3.0, 320.0, 0.2)
    commands = _commands(300, 2, 1.0)  # full stick, down into the ground
    skipping = Aircraft(plane=plane)
    skipped = _fly(skipping, ic, commands[:1])
    assert not skipping._ground_on
    skipped = np.vstack([skipped, [_state_values(skipping.step(c)) for c in commands[1:]]])
    always = Aircraft(plane=plane)
    always._ground_reactions = lambda on: None  # never switched off
    np.testing.assert_array_equal(skipped, _fly(always, ic, commands))
    assert skipped[:, ALTITUDE].min() < 0.0  # it reached the ground
