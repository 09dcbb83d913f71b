"""The core World (real JSBSim F-16s, no ROS): stepping, time, crash detection with a reason."""

from __future__ import annotations

import dataclasses
import math

import pytest

from bvr_nodes.core.common.config import (
    ConfigError,
    LimitsConfig,
    Scenario,
    from_dict,
    load_scenario,
)
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, FRAMES_PER_STEP, SIM_RATE_HZ, Command
from bvr_nodes.core.simulation.world import World, limit_violation
from bvr_nodes.paths import share_path

pytestmark = pytest.mark.unit

LEVEL = Command(throttle=0.6)


def _one(**overrides) -> Scenario:
    ac = {"name": "red", "lat_deg": 30.0, "lon_deg": 120.0, "altitude_m": 9000.0,
          "heading_deg": 0.0, "speed_mps": 300.0, **overrides}
    return from_dict(Scenario, {"aircraft": [ac]})


@pytest.fixture(scope="module")
def default_world() -> World:
    return World(load_scenario(share_path("config", "scenario_default.yaml")))


def test_agent_step_is_12_frames_of_60_hz() -> None:
    assert (FRAMES_PER_STEP, SIM_RATE_HZ) == (12, 60.0)
    assert AGENT_DT_S == pytest.approx(0.2, abs=1e-15)


def test_steps_advance_time_by_0_2_s_for_every_aircraft(default_world: World) -> None:
    w = default_world
    w.reset()
    assert w.time_s == 0.0 and set(w.states) == {"red", "blue"}
    for k in range(1, 6):
        w.step({"red": LEVEL, "blue": LEVEL})
        assert w.step_count == k
        assert w.time_s == pytest.approx(0.2 * k, abs=1e-12)
        for state in w.states.values():  # JSBSim's own clock: 12 frames of 1/60 s per step
            assert state.time_s == pytest.approx(0.2 * k, abs=1e-9)
            assert state.is_finite()
    assert all(w.alive.values())


def test_initial_geometry_of_the_default_scenario(default_world: World) -> None:
    w = default_world
    w.reset()
    red, blue = w.states["red"], w.states["blue"]
    assert blue.east_m - red.east_m == pytest.approx(60_000.0, rel=0.01)
    assert abs(red.north_m - blue.north_m) < 1.0
    assert red.heading_rad == pytest.approx(math.pi / 2, abs=1e-6)
    assert blue.heading_rad == pytest.approx(3 * math.pi / 2, abs=1e-6)
    assert red.airspeed_mps == pytest.approx(300.0, abs=1.0)
    assert red.altitude_m == pytest.approx(9000.0, abs=1.0)


def test_trimmed_level_flight_holds_for_10_s() -> None:
    w = World(_one())
    start = w.states["red"]
    for _ in range(50):
        w.step({"red": w.aircraft["red"].command})  # the trim command
    end = w.states["red"]
    assert w.alive["red"]
    assert end.altitude_m == pytest.approx(start.altitude_m, abs=100.0)
    assert end.north_m == pytest.approx(3000.0, rel=0.1)  # ~300 m/s due north for 10 s
    assert abs(end.load_factor_g - 1.0) < 0.2


def test_full_nose_down_dive_hits_the_floor_with_a_reason() -> None:
    w = World(_one(altitude_m=2000.0, speed_mps=250.0))
    crash = []
    for _ in range(100):  # ~8 s are enough from 2 km
        crash = [e for e in w.step({"red": Command(elevator=-1.0, throttle=1.0)})
                 if e.kind == "crash"]
        if crash:
            break
    assert crash, f"no crash; altitude {w.states['red'].altitude_m:.0f} m"
    assert crash[0].aircraft == "red" and "below floor" in crash[0].detail["reason"]
    assert not w.alive["red"]
    frozen = w.states["red"]
    w.step({"red": LEVEL})  # a dead aircraft is not advanced any more
    assert w.states["red"] is frozen


def test_limit_violation_reasons() -> None:
    w = World(_one())
    ok = w.states["red"]
    limits = LimitsConfig()
    assert limit_violation(ok, limits) is None
    cases = {
        "non-finite": {"mach": math.nan},
        "below floor": {"altitude_m": 50.0},
        "above ceiling": {"altitude_m": 30000.0},
        "load factor": {"load_factor_g": -13.0},
        "Mach": {"mach": 3.0},
        "body rate": {"q_radps": 11.0},
    }
    for words, change in cases.items():
        reason = limit_violation(dataclasses.replace(ok, **change), limits)
        assert reason is not None and words in reason, (words, reason)


def test_unknown_model_is_a_config_error_naming_the_key() -> None:
    with pytest.raises(ConfigError, match=r"aircraft\[0\]\.model: unknown JSBSim"):
        World(_one(model="no_such_jet"))


def test_same_scenario_same_commands_same_states() -> None:
    a, b = World(_one()), World(_one())
    cmd = {"red": Command(aileron=0.3, elevator=0.2, throttle=0.8)}
    for _ in range(10):
        a.step(cmd)
        b.step(cmd)
    assert a.states["red"] == b.states["red"]


def test_bvr_fly_writes_the_plot_and_the_summary(tmp_path) -> None:
    import json

    from bvr_nodes.analysis import fly

    assert fly.main(["--seconds", "4", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / "flight.json").read_text())
    assert result["steps"] == 20 and set(result["aircraft"]) == {"red", "blue"}
    assert all(a["alive"] for a in result["aircraft"].values())
    assert (tmp_path / "flight.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert fly.main(["--scenario", str(tmp_path / "absent.yaml")]) == 2
