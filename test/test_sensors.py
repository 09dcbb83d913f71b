"""Sensors: radar limits in body axes, no leak of the opponent's truth, noise, MWR, datalink."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bvr_nodes.core.common.config import Scenario, SensorsConfig, from_dict
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.sensors import SensorReport, line_of_sight_body, radar_track
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import hold_command

pytestmark = pytest.mark.unit

ALT_M = 10000.0
TARGET_FIELDS = [f for f in SensorReport.field_names() if f.startswith("target_")]


def two_ship(blue_east_m: float, blue_north_m: float = 0.0, blue_heading_deg: float = 270.0,
             **extra) -> Scenario:
    """red at the origin flying east; blue at the given ENU offset (approximately), 10 km."""
    lat0, lon0 = 30.0, 120.0
    dlat = math.degrees(blue_north_m / 6378137.0)
    dlon = math.degrees(blue_east_m / (6378137.0 * math.cos(math.radians(lat0))))
    return from_dict(Scenario, {"aircraft": [
        {"name": "red", "coalition": "red", "lat_deg": lat0, "lon_deg": lon0,
         "altitude_m": ALT_M, "heading_deg": 90.0, "speed_mps": 265.0},
        {"name": "blue", "coalition": "blue", "lat_deg": lat0 + dlat, "lon_deg": lon0 + dlon,
         "altitude_m": ALT_M, "heading_deg": blue_heading_deg, "speed_mps": 265.0}],
        "origin_lat_deg": lat0, "origin_lon_deg": lon0, **extra})


def step_level(world: World, steps: int, fire: dict | None = None) -> None:
    for _ in range(steps):
        world.step({n: hold_command(world.states[n], world.states[n].heading_rad, ALT_M, 265.0)
                    for n in world.names if world.alive[n]}, fire)


def state(roll=0.0, pitch=0.0, heading=0.0, east=0.0, north=0.0, up=ALT_M) -> AircraftState:
    """An AircraftState at an attitude (deg), for the pure sensor functions."""
    z = dict.fromkeys(f.name for f in dataclasses.fields(AircraftState))
    z = {k: 0.0 for k in z}
    z.update(roll_rad=math.radians(roll), pitch_rad=math.radians(pitch),
             heading_rad=math.radians(heading), east_m=east, north_m=north, up_m=up,
             altitude_m=up, airspeed_mps=265.0, mach=0.9, load_factor_g=1.0)
    return AircraftState(**z)


def test_opponent_outside_radar_limits_gives_nan_and_leaks_nothing():
    """Blue behind red (outside azimuth) or beyond radar range: red's report has no opponent
    position, and red's inputs (own state + report) are bit-identical whichever of these
    positions blue is in, step after step. The radar warning receiver and the shot belief
    are left out: they hear blue's radar, a real emission, where blue's nose points."""
    worlds = [World(two_ship(-30000.0, blue_heading_deg=90.0)),    # 30 km behind, same way
              World(two_ship(-20000.0, 15000.0, blue_heading_deg=0.0)),  # behind-left
              World(two_ship(95000.0))]                              # ahead, beyond 80 km
    for _ in range(5):
        inputs = []
        for w in worlds:
            rep = w.sensor_report("red")
            assert not rep.radar_track and not rep.launch_cue
            assert all(math.isnan(getattr(rep, f)) for f in TARGET_FIELDS)
            own = w.states["red"]
            radar_only = [v for f, v in zip(rep.field_names(), rep.as_floats())
                          if not f.startswith(("rwr_", "threat_"))]
            inputs.append(np.array([*dataclasses.astuple(own), *radar_only]))
        for other in inputs[1:]:
            assert np.array_equal(inputs[0], other, equal_nan=True)
        for w in worlds:
            step_level(w, 3)


def test_track_inside_limits_equals_truth_without_noise():
    world = World(two_ship(30000.0))
    rep, blue, red = world.sensor_report("red"), world.states["blue"], world.states["red"]
    assert rep.radar_track and rep.launch_cue
    assert (rep.target_east_m, rep.target_north_m, rep.target_up_m) == pytest.approx(
        (blue.east_m, blue.north_m, blue.up_m))
    assert (rep.target_v_east_mps, rep.target_v_north_mps) == pytest.approx(
        (blue.v_east_mps, blue.v_north_mps))
    d = np.array([blue.east_m - red.east_m, blue.north_m - red.north_m, blue.up_m - red.up_m])
    assert rep.target_range_m == pytest.approx(np.linalg.norm(d))
    assert rep.target_bearing_rad == pytest.approx(math.atan2(d[0], d[1]))
    assert rep.target_elevation_rad == pytest.approx(math.asin(d[2] / np.linalg.norm(d)))


@pytest.mark.parametrize(("own", "target_enu", "az_deg", "el_deg"), [
    (state(heading=0.0), (0.0, 10000.0, 0.0), 0.0, 0.0),
    (state(heading=0.0), (10000.0, 10000.0, 0.0), 45.0, 0.0),     # right of the nose
    (state(heading=90.0), (0.0, 10000.0, 0.0), -90.0, 0.0),       # facing east, target north
    (state(pitch=30.0), (0.0, 10000.0, 0.0), 0.0, -30.0),         # nose up: level target low
    (state(roll=90.0), (0.0, 10000.0, 10000.0), -45.0, 0.0),      # right bank: "up" is left
])
def test_line_of_sight_in_body_axes(own, target_enu, az_deg, el_deg):
    az, el = line_of_sight_body(own, *target_enu)
    assert (math.degrees(az), math.degrees(el)) == pytest.approx((az_deg, el_deg), abs=1e-6)


def test_radar_limits_are_relative_to_the_nose():
    cfg = SensorsConfig(radar_azimuth_deg=60.0, radar_elevation_deg=30.0)
    own = state(heading=0.0)

    def seen(own_state, e, n, u):
        return radar_track(own_state, state(east=e, north=n, up=ALT_M + u), "blue", cfg)

    assert seen(own, 10000.0 * math.sin(math.radians(50)), 10000.0 * math.cos(math.radians(50)), 0)
    assert not seen(own, 10000.0 * math.sin(math.radians(70)),
                    10000.0 * math.cos(math.radians(70)), 0)
    assert not seen(own, 0.0, 10000.0, 10000.0 * math.tan(math.radians(40)))   # 40 deg up
    assert seen(state(pitch=20.0), 0.0, 10000.0, 10000.0 * math.tan(math.radians(40)))
    assert not seen(own, 0.0, 81000.0, 0.0)                                     # out of range
    assert not seen(own, 0.0, -10000.0, 0.0)                                    # behind


def test_radar_noise_statistics_and_seeding():
    cfg = SensorsConfig(radar_range_sigma_m=100.0, radar_angle_sigma_deg=0.5,
                        radar_velocity_sigma_mps=10.0)
    own, tgt = state(), state(north=40000.0)
    rng = np.random.default_rng(1)
    tracks = [radar_track(own, tgt, "blue", cfg, rng) for _ in range(3000)]
    rng_err = np.array([t.range_m - 40000.0 for t in tracks])
    brg_err = np.array([math.remainder(t.bearing_rad, 2 * math.pi) for t in tracks])
    v_err = np.array([t.v_north_mps for t in tracks])
    assert np.std(rng_err) == pytest.approx(100.0, rel=0.1)
    assert np.std(brg_err) == pytest.approx(math.radians(0.5), rel=0.1)
    assert np.std(v_err) == pytest.approx(10.0, rel=0.1)
    assert abs(np.mean(rng_err)) < 10.0
    with pytest.raises(ValueError, match="random generator"):
        radar_track(own, tgt, "blue", cfg)
    # A world with noise: same seed, same reports; another seed, other reports.
    noisy = {"sensors": {"radar_range_sigma_m": 50.0, "radar_angle_sigma_deg": 0.2}}
    reps = []
    for seed in (3, 3, 4):
        w = World(two_ship(30000.0, seed=seed, **noisy))
        step_level(w, 3)
        reps.append(w.sensor_report("red").target_east_m)
    assert reps[0] == reps[1] != reps[2]


def test_missile_warning_and_datalink_signals():
    """Red fires at 25 km. Before the seeker goes active red's datalink supports the missile
    (G, G_az towards it) and blue hears nothing; once the seeker is on, blue's warning
    receiver gives the missile's bearing (W, M_az) and red's support ends (locked)."""
    world = World(two_ship(25000.0))
    step_level(world, 1, {"red": True})
    red, blue = world.sensor_report("red"), world.sensor_report("blue")
    assert red.missiles_left == 3 and red.datalink_active and not blue.mwr_warning
    assert red.guided_missile_bearing_rad == pytest.approx(math.radians(90.0), abs=0.02)
    assert math.isnan(blue.missile_bearing_rad)
    while not any(e.kind == "seeker_active" for e in world.events):
        step_level(world, 1)
        assert world.time_s < 30.0
    red, blue = world.sensor_report("red"), world.sensor_report("blue")
    assert blue.mwr_warning and not red.mwr_warning
    assert blue.missile_bearing_rad == pytest.approx(math.radians(270.0), abs=0.02)
    assert not red.datalink_active and math.isnan(red.guided_missile_bearing_rad)


def test_area_signal():
    """Blue starts 500 m inside a 30.5 km circle flying outwards: F drops while it still flies
    (a grace period is configured), red at the centre stays inside."""
    world = World(two_ship(30000.0, blue_heading_deg=90.0,
                           rules={"area_radius_m": 30500.0, "out_of_area_grace_s": 60.0}))
    assert world.sensor_report("blue").inside_area
    step_level(world, 15)
    assert not world.sensor_report("blue").inside_area and world.alive["blue"]
    assert world.sensor_report("red").inside_area
