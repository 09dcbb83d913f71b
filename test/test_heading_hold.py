"""The shipped actor holds a constant heading on its setpoint (issue 28, case 6).

In-process (JSBSim + the shipped network, no ROS): level at 300 m/s, the heading setpoint held
for 700 steps, the error read over steps 400-700. Without the controller's heading trim
(:data:`~bvr_nodes.core.flight.policy.HEADING_TRIM_TIME_S`) the network settles off its
setpoint by an amount that depends on altitude: -1.8° at 4 km, +2.9° at 7 km, +4.7° at 9 km.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bvr_nodes.core.flight.aircraft import Aircraft, InitialConditions
from bvr_nodes.core.flight.observation import heading_error_rad
from bvr_nodes.core.flight.policy import ActorController
from bvr_nodes.models import default_actor_path

pytestmark = pytest.mark.unit

#: Steady-state heading error allowed (deg): the trim brings it under 0.1°.
STEADY_HEADING_ERROR_DEG = 0.5


@pytest.fixture(scope="module")
def actor() -> ActorController:
    return ActorController.from_file(default_actor_path())


def _steady_heading_error_deg(actor: ActorController, altitude_m: float,
                              heading_deg: float) -> float:
    ac = Aircraft()
    target = math.radians(heading_deg)
    s = ac.reset(InitialConditions(30.0, 120.0, altitude_m, target, 300.0))
    actor.reset()
    errors = []
    for k in range(700):
        s = ac.step(actor.act(s, target, altitude_m, 300.0, 0.5))
        if k >= 400:
            errors.append(math.degrees(heading_error_rad(target, s.heading_rad)))
    return float(np.mean(errors))


@pytest.mark.parametrize("altitude_m", [4000.0, 7000.0, 9000.0])
def test_a_constant_heading_is_held_without_steady_state_error(
        actor: ActorController, altitude_m: float) -> None:
    for heading_deg in (20.0, 300.0):
        error = _steady_heading_error_deg(actor, altitude_m, heading_deg)
        assert abs(error) <= STEADY_HEADING_ERROR_DEG, (altitude_m, heading_deg, error)


def test_the_trim_starts_from_zero_at_each_flight(actor: ActorController) -> None:
    _steady_heading_error_deg(actor, 9000.0, 20.0)
    assert actor.trim_rad != 0.0
    actor.reset()
    assert actor.trim_rad == 0.0
