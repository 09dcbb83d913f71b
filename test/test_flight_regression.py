"""The shipped actor keeps flying: Experiment 1, the orbits and the altitude steps (issue 10).

In-process, about a second each: the same functions ``bvr-eval-actor`` reports
(:func:`bvr_nodes.training.evaluate.flight_checks`). The bounds are the shipped actor's own
figures (``bvr_nodes/models/php_row.json``, ``evaluation.flight_checks``) with a margin, so a
change that makes it fly worse fails here; where they are looser than the issue's targets the
README says so.
"""

from __future__ import annotations

import numpy as np
import pytest

from bvr_nodes.core.flight.policy import ActorController
from bvr_nodes.models import default_actor_path
from bvr_nodes.training import evaluate

pytestmark = pytest.mark.unit

#: Bounds for the shipped actor (its measured figures, rounded up, plus a margin).
#: The shipped actor (ten phases, long orbits), full internal fuel: Experiment 1 lowest
#: 6.05–6.07 km, mean error 48–52 m (the issue's targets, 3 km and 150 m: met); orbits
#: 5 / 12 / 82 m (the issue's 150 m: met; results/flight/); steps
#: 10 / 0 / −9 m.
EXP1_MIN_ALTITUDE_M = 5800.0
EXP1_MEAN_ALTITUDE_ERROR_M = 150.0
ORBIT_LOSS_M = {3000.0: 60.0, 6000.0: 60.0, 9000.0: 150.0}
ALTITUDE_STEP_M = 40.0
#: Fig 11's 90° level turns: 43 / 50–53 steps left / right (the issue's 40: not met).
LEVEL_TURN_SETTLE_STEPS = 55.0


@pytest.fixture(scope="module")
def actor() -> ActorController:
    return ActorController.from_file(default_actor_path())


@pytest.mark.parametrize("row", [0.0, 0.5, 1.0])
def test_experiment1_flies_all_3000_steps(actor: ActorController, row: float) -> None:
    e = evaluate.experiment1(actor, row)
    assert not e["crashed"] and e["steps"] == 3000, e["steps"]
    assert e["min_altitude_m"] >= EXP1_MIN_ALTITUDE_M, e["min_altitude_m"]
    assert e["mean_altitude_error_m"] <= EXP1_MEAN_ALTITUDE_ERROR_M, e["mean_altitude_error_m"]


@pytest.mark.parametrize("altitude_m", evaluate.ORBIT_ALTITUDES_M)
def test_a_sustained_turn_holds_altitude(actor: ActorController, altitude_m: float) -> None:
    o = evaluate.orbit(actor, altitude_m)
    assert not o["crashed"]
    assert o["altitude_loss_m"] <= ORBIT_LOSS_M[altitude_m], o


def test_altitude_steps_settle_on_the_setpoint(actor: ActorController) -> None:
    offsets = evaluate.altitude_steps(actor)
    assert all(abs(x) <= ALTITUDE_STEP_M for x in offsets), offsets


def test_level_turns_settle(actor: ActorController) -> None:
    turns = evaluate.level_turns(actor)
    assert not turns["crashed"]
    assert turns["settle_steps_mean"] <= LEVEL_TURN_SETTLE_STEPS, turns


def test_rolls_in_level_flight_count_rolls_that_start_level() -> None:
    deg = np.radians
    # A turn that is still banked 60° when the heading comes within 5°, rolls out, flies level,
    # then rolls to 40° once and back: one roll in level flight, not two.
    err = deg(np.array([90, 40, 4, 2, 1, 1, 1, 1, 1, 1], dtype=float))
    roll = deg(np.array([0, 70, 60, 20, 5, 5, 40, 40, 5, 5], dtype=float))
    assert evaluate.rolls_in_level_flight(err, roll) == 1
    assert evaluate.rolls_in_level_flight(err, deg(np.full(10, 5.0))) == 0
    assert evaluate.rolls_in_level_flight(np.full(10, deg(20.0)), roll) == 0  # never level
