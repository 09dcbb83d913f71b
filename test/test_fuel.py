"""Fuel: the load an aircraft starts with, and what happens when it burns out (real JSBSim).

JSBSim's F-16 loads 3,000 lb of its 6,972 lb internal capacity; at that load the paper's 600 s
Experiment 1 flamed out at step ~1,600 (``core.flight.aircraft``).
"""

from __future__ import annotations

import math

import pytest

from bvr_nodes.core.flight.aircraft import LB_TO_KG, Aircraft, Command, InitialConditions
from bvr_nodes.training.env import EnvConfig, HeadingEnv
from bvr_nodes.training.ppo import Args

pytestmark = pytest.mark.unit

F16_INTERNAL_LBS = 2 * 3486.0
F16_MODEL_LOAD_LBS = 3000.0


def _ic(fuel_fraction: float | None = 1.0) -> InitialConditions:
    return InitialConditions(30.0, 120.0, 6000.0, 0.0, 250.0, fuel_fraction)


@pytest.fixture(scope="module")
def jet() -> Aircraft:
    return Aircraft()


def test_default_start_is_full_internal_fuel(jet: Aircraft) -> None:
    state = jet.reset(InitialConditions(30.0, 120.0, 6000.0, 0.0, 250.0))
    assert state.fuel_kg == pytest.approx(F16_INTERNAL_LBS * LB_TO_KG)
    assert jet.fuel_capacity_kg == pytest.approx(F16_INTERNAL_LBS * LB_TO_KG)


@pytest.mark.parametrize(("fraction", "lbs"), [
    (None, F16_MODEL_LOAD_LBS), (0.5, F16_INTERNAL_LBS / 2), (0.0, 0.0)])
def test_fuel_fraction_sets_the_load_and_the_weight(jet: Aircraft, fraction, lbs: float) -> None:
    state = jet.reset(_ic(fraction))
    assert state.fuel_kg == pytest.approx(lbs * LB_TO_KG)
    loaded = jet.fdm["inertia/weight-lbs"]
    jet.reset(_ic(0.0))
    assert loaded - jet.fdm["inertia/weight-lbs"] == pytest.approx(lbs, abs=1.0)


@pytest.mark.parametrize("fraction", [-0.1, 1.01, math.nan])
def test_bad_fuel_fraction_is_refused(jet: Aircraft, fraction: float) -> None:
    with pytest.raises(ValueError, match="fuel_fraction"):
        jet.reset(_ic(fraction))


def test_fuel_burns_and_a_dry_engine_gives_no_thrust(jet: Aircraft) -> None:
    state = jet.reset(_ic(0.01))  # ~32 kg: seconds of afterburner
    burner = Command(throttle=1.0)
    start = state.fuel_kg
    for _ in range(10):
        state = jet.step(burner)
    assert 0.0 < state.fuel_kg < start
    for _ in range(300):
        state = jet.step(burner)
    assert state.fuel_kg == 0.0
    assert jet.fdm["propulsion/engine/thrust-lbs"] == 0.0


def test_training_env_draws_its_start_fuel() -> None:
    env = HeadingEnv(EnvConfig(init_fuel_fraction=(0.2, 0.3)))
    loads = set()
    for seed in range(4):
        env.reset(seed=seed)
        loads.add(round(env.state.fuel_kg, 3))
        assert 0.2 * F16_INTERNAL_LBS * LB_TO_KG <= env.state.fuel_kg <= 0.3 * F16_INTERNAL_LBS * LB_TO_KG
    assert len(loads) == 4
    env = HeadingEnv()  # default: the model's own load (what the shipped actor trained on)
    env.reset(seed=0)
    assert env.state.fuel_kg == pytest.approx(F16_MODEL_LOAD_LBS * LB_TO_KG)


@pytest.mark.parametrize("bad", [(0.5, 0.2), (-0.1, 0.5), (0.5, 1.2)])
def test_env_refuses_a_bad_fuel_range(bad: tuple[float, float]) -> None:
    with pytest.raises(ValueError, match="init_fuel_fraction"):
        EnvConfig(init_fuel_fraction=bad)


@pytest.mark.parametrize("bad", ["0.5", "a,b", "0.9,0.1"])
def test_trainer_flag_names_a_bad_fuel_range(bad: str) -> None:
    with pytest.raises(ValueError, match="--init-fuel"):
        Args(init_fuel=bad)
    assert Args(init_fuel="0.2,1").fuel_range() == (0.2, 1.0)
