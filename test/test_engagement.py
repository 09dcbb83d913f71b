"""Engagement rules: launch cue, area, launch rules, crash/kill/boundary/timeout, outcome."""

from __future__ import annotations

import json
import math

import pytest

from bvr_nodes.core.common.config import ConfigError, RulesConfig, Scenario, from_dict
from bvr_nodes.core.flight.aircraft import Command
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import (
    ALIVE,
    DESTROYED,
    OPERATOR_ERROR,
    decide_outcome,
    hold_command,
    inside_area,
)
from bvr_nodes.core.weapons.launch_zones import default_zones

pytestmark = pytest.mark.unit

ALT_M = 10000.0


def two_ship(blue_east_m: float, blue_heading_deg: float = 270.0, **extra) -> Scenario:
    """red at the origin flying east, blue ``blue_east_m`` east of it, 10 km, Mach 0.9."""
    dlon = math.degrees(blue_east_m / (6378137.0 * math.cos(math.radians(30.0))))
    side = {"lat_deg": 30.0, "altitude_m": ALT_M, "speed_mps": 265.0}
    return from_dict(Scenario, {"aircraft": [
        {"name": "red", "coalition": "red", "lon_deg": 120.0, "heading_deg": 90.0, **side},
        {"name": "blue", "coalition": "blue", "lon_deg": 120.0 + dlon,
         "heading_deg": blue_heading_deg, **side}], **extra})


def level(world: World) -> dict[str, Command]:
    return {n: hold_command(world.states[n], world.states[n].heading_rad, ALT_M, 265.0)
            for n in world.names if world.alive[n]}


def run(world: World, steps: int, fire=None, commands=None) -> list:
    for _ in range(steps):
        world.step(commands(world) if commands else level(world), fire)
        if world.outcome is not None:
            break
    return world.events


def test_launch_cue_reads_the_launch_zone_table(tmp_path):
    """Blue 24 / 30 km ahead, flying away (tail on): the cue is on iff the range is inside the
    table's zone at red's altitude and speed (R_max ~26 km here, R_ne ~18 km)."""
    zones = default_zones()
    for blue_east_m, zone in ((24000.0, "r_max"), (30000.0, "r_max"), (24000.0, "r_ne")):
        world = World(two_ship(blue_east_m, blue_heading_deg=90.0,
                               rules={"launch_cue_zone": zone}))
        red, rep = world.states["red"], world.sensor_report("red")
        r = zones.range_m(zone, red.altitude_m, red.airspeed_mps, math.pi)
        assert rep.radar_track and abs(rep.target_range_m - r) > 1000.0  # not a coin flip
        assert rep.launch_cue == (rep.target_range_m <= r), (blue_east_m, zone, r)
    assert world.zones is zones
    # The old formula's keys are refused, naming what replaces them.
    with pytest.raises(ConfigError, match=r"rules\.launch_range_head_on_m: removed key: .*"
                                          r"launch_cue_zone"):
        two_ship(30000.0, rules={"launch_range_head_on_m": 60000.0})
    with pytest.raises(ConfigError, match="rules.launch_cue_zone"):
        two_ship(30000.0, rules={"launch_cue_zone": "r_min"})
    with pytest.raises(ConfigError, match=r"rules\.launch_zones_file: cannot read launch-zone"):
        World(two_ship(30000.0, rules={"launch_zones_file": str(tmp_path / "absent.json")}))


def test_operational_area_shapes():
    circle = RulesConfig(area_shape="circle", area_radius_m=1000.0)
    assert inside_area(600.0, 700.0, circle) and not inside_area(800.0, 700.0, circle)
    box = RulesConfig(area_shape="box", area_half_east_m=1000.0, area_half_north_m=500.0)
    assert inside_area(-999.0, 499.0, box) and not inside_area(0.0, 501.0, box)
    with pytest.raises(ConfigError, match="rules.area_shape"):
        two_ship(30000.0, rules={"area_shape": "hexagon"})
    with pytest.raises(ConfigError, match="outside the operational area"):
        World(two_ship(30000.0, rules={"area_radius_m": 20000.0}))


def test_outcome_rules():
    side = {"r": "red", "b": "blue"}
    assert decide_outcome({"r": ALIVE, "b": ALIVE}, side, {}, 10.0, 600.0) is None
    # Blue is down but its missile still flies: wait for it.
    assert decide_outcome({"r": ALIVE, "b": DESTROYED}, side, {"blue": 1}, 10.0, 600.0) is None
    result, reason = decide_outcome({"r": ALIVE, "b": DESTROYED}, side, {}, 10.0, 600.0)
    assert result == {"red": "win", "blue": "loss"} and "b destroyed" in reason
    result, _ = decide_outcome({"r": DESTROYED, "b": OPERATOR_ERROR}, side, {}, 10.0, 600.0)
    assert result == {"red": "draw", "blue": "draw"}
    # Both down, a missile still in the air: nobody is left for it, so decide now (the
    # simulator stops when all are down; Experiment 2 found rounds ending undecided).
    result, reason = decide_outcome({"r": DESTROYED, "b": DESTROYED}, side, {"red": 1}, 10.0,
                                    600.0)
    assert result == {"red": "draw", "blue": "draw"} and reason == "no aircraft left"
    result, reason = decide_outcome({"r": ALIVE, "b": ALIVE}, side, {"red": 2}, 600.0, 600.0)
    assert result == {"red": "draw", "blue": "draw"} and reason == "timeout"
    result, _ = decide_outcome({"r": ALIVE, "b": DESTROYED}, side, {"blue": 1}, 600.0, 600.0)
    assert result == {"red": "win", "blue": "loss"}


def test_launch_needs_track_missiles_and_interval_not_the_zone():
    # Blue behind red: no track. A held trigger is refused once, on its rising edge.
    world = World(two_ship(-30000.0, blue_heading_deg=90.0))
    events = run(world, 5, fire={"red": True})
    assert [(e.kind, e.detail["reason"]) for e in events] == [("launch_denied", "no radar track")]
    # Blue tracked 45 km ahead flying away, far outside the zone: no cue, but the trigger
    # fires all the same (physics decides what the shot is worth).
    world = World(two_ship(45000.0, blue_heading_deg=90.0))
    assert world.sensor_report("red").radar_track and not world.sensor_report("red").launch_cue
    events = run(world, 1, fire={"red": True})
    assert [e.kind for e in events] == ["launch"] and world.bank.n == 1
    # In the envelope with the trigger held: one launch per interval until the rack is empty.
    world = World(two_ship(30000.0, rules={"missiles_per_aircraft": 2,
                                           "min_launch_interval_s": 2.0}))
    assert world.sensor_report("red").launch_cue
    events = run(world, 20, fire={"red": True})
    launches = [e for e in events if e.kind == "launch"]
    assert [e.time_s for e in launches] == pytest.approx([0.0, 2.0])
    assert [e.detail["missiles_left"] for e in launches] == [1, 0]
    assert world.sensor_report("red").missiles_left == 0
    assert not world.sensor_report("red").launch_cue
    assert not any(e.kind == "launch_denied" for e in events)  # held, never released
    run(world, 1, fire={"red": False})
    events = run(world, 1, fire={"red": True})
    assert events[-1].kind == "launch_denied" and events[-1].detail["reason"] == "no missiles left"
    with pytest.raises(KeyError, match="green"):
        world.step(None, {"green": True})


def test_crash_is_operator_error_and_decides_the_outcome():
    world = World(two_ship(60000.0, limits={"altitude_floor_m": 9900.0}))
    def dive(w: World) -> dict[str, Command]:
        return {"red": Command(elevator=-0.4, throttle=1.0)}

    events = run(world, 100, commands=dive)
    crash = next(e for e in events if e.kind == "crash")
    assert crash.aircraft == "red" and crash.detail["status"] == OPERATOR_ERROR
    assert world.status == {"red": OPERATOR_ERROR, "blue": ALIVE}
    assert world.outcome == {"red": "loss", "blue": "win"}
    assert events[-1].kind == "outcome" and events[-1].detail["status"]["red"] == OPERATOR_ERROR


def test_leaving_the_area_after_the_grace_time():
    world = World(two_ship(30000.0, blue_heading_deg=90.0,
                           rules={"area_radius_m": 30500.0, "out_of_area_grace_s": 2.0}))
    events = run(world, 100)
    out = next(e for e in events if e.kind == "out_of_area")
    assert out.aircraft == "blue" and world.status["blue"] == "out of area"
    # 500 m at 265 m/s, then 2 s of grace.
    assert 3.0 < out.time_s < 5.0
    assert world.outcome == {"red": "win", "blue": "loss"}


def test_timeout_is_a_draw():
    world = World(two_ship(60000.0, max_time_s=1.0))
    events = run(world, 10)
    assert world.time_s == pytest.approx(1.0)
    assert events[-1].kind == "outcome" and events[-1].detail["reason"] == "timeout"
    assert world.outcome == {"red": "draw", "blue": "draw"}


def test_mutual_kill_is_a_draw_and_events_are_json():
    world = World(two_ship(30000.0))
    events = run(world, 400, fire={"red": True, "blue": True})
    assert sorted(e.detail["target"] for e in events if e.kind == "hit") == ["blue", "red"]
    assert world.status == {"red": DESTROYED, "blue": DESTROYED}
    assert world.outcome == {"red": "draw", "blue": "draw"}
    assert [e.kind for e in events].count("outcome") == 1
    text = json.dumps([e.as_dict() for e in events])
    assert json.loads(text)[0]["kind"] == "launch"


def test_same_seed_same_engagement():
    noisy = {"sensors": {"radar_range_sigma_m": 30.0, "radar_angle_sigma_deg": 0.1,
                         "radar_velocity_sigma_mps": 3.0}, "seed": 11}
    logs = []
    for _ in range(2):
        world = World(two_ship(35000.0, **noisy))
        run(world, 300, fire={"red": True})
        logs.append([e.as_dict() for e in world.events])
    assert logs[0] == logs[1] and any(e["kind"] == "hit" for e in logs[0])
    world.reset()
    assert world.events == [] and world.outcome is None and world.bank.n == 0
    assert world.missiles_left == {"red": 4, "blue": 4}


def test_contact_is_the_radars_memory_until_an_own_missile_hits():
    # Beyond radar range (80 km): no contact at the start.
    far = World(two_ship(90000.0))
    assert not far.sensor_report("red").radar_track and not far.sensor_report("red").contact
    # Head-on at 35 km: tracked, so in contact; it stays after the track is lost (red turns
    # away from blue) ...
    world = World(two_ship(35000.0))
    assert world.sensor_report("red").contact and world.sensor_report("blue").contact
    away = {"red": lambda w: hold_command(w.states["red"], math.radians(270.0), ALT_M, 265.0),
            "blue": lambda w: hold_command(w.states["blue"], math.radians(90.0), ALT_M, 265.0)}
    run(world, 150, commands=lambda w: {n: f(w) for n, f in away.items()})
    report = world.sensor_report("red")
    assert not report.radar_track and report.contact
    # ... and ends when an own missile reports its hit: the opponent is known to be down.
    world = World(two_ship(30000.0))
    events = run(world, 400, fire={"red": True})
    assert [e.detail["target"] for e in events if e.kind == "hit"] == ["blue"]
    assert not world.sensor_report("red").contact


def test_fly_on_keeps_the_survivor_flying_after_the_outcome():
    # The same one-sided kill; with rules.fly_on_s the round goes on 10 s, the outcome stands.
    ends = {}
    for fly_on in (0.0, 10.0):
        world = World(two_ship(30000.0, rules={"fly_on_s": fly_on}))
        steps = 0
        while not world.end_reason(4000):
            world.step(level(world), {"red": True})
            steps += 1
        assert world.outcome == {"red": "win", "blue": "loss"}
        assert [e.kind for e in world.events].count("outcome") == 1
        ends[fly_on] = (world.outcome_step, steps)
    assert ends[0.0][1] == ends[0.0][0]
    assert ends[10.0] == (ends[0.0][0], ends[0.0][0] + 50)
