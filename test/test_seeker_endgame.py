"""Seeker and end game: the Doppler notch (lock lost, reacquired) and the kill draw (pk).

Real JSBSim F-16s in the World, the shipped missile model; the target is scripted: the PID
autopilot holding a heading relative to the missile's bearing (a beam is 90 deg off it), or
:func:`~bvr_nodes.core.weapons.engagement.hold_command` for a hard break.
"""

from __future__ import annotations

import math

import pytest

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import ConfigError, Scenario, WeaponsConfig, from_dict
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import hold_command
from bvr_nodes.core.weapons.warhead import kill_probability, survival_draw

pytestmark = pytest.mark.unit

SPEED_MPS = 280.0


def head_on(range_m: float, red_alt_m: float, blue_alt_m: float, **extra) -> Scenario:
    """red flying east towards blue, blue flying west towards red, ``range_m`` apart."""
    dlon = math.degrees(range_m / (6378137.0 * math.cos(math.radians(30.0))))
    side = {"lat_deg": 30.0, "speed_mps": SPEED_MPS}
    return from_dict(Scenario, {"aircraft": [
        {"name": "red", "coalition": "red", "lon_deg": 120.0 - dlon / 2, "heading_deg": 90.0,
         "altitude_m": red_alt_m, **side},
        {"name": "blue", "coalition": "blue", "lon_deg": 120.0 + dlon / 2,
         "heading_deg": 270.0, "altitude_m": blue_alt_m, **side}], **extra})


def fly(world: World, blue_offset_deg, max_time_s: float = 100.0) -> list:
    """Red fires once at t = 0 and flies on east (keeping blue on its radar). Blue, flown by
    the PID autopilot at its altitude, holds the missile's bearing plus
    ``blue_offset_deg(world)`` degrees (90: beaming it), or flies on west where that is None.
    Returns the events until the missile is resolved (datalink chatter left out)."""
    pid, alt = PidAutopilot(), {n: s.altitude_m for n, s in world.states.items()}
    fired = False
    while world.time_s < max_time_s:
        blue = world.states["blue"]
        cmds = {"red": hold_command(world.states["red"], math.radians(90.0), alt["red"],
                                    SPEED_MPS)}
        offset = blue_offset_deg(world)
        heading = math.radians(270.0)
        if offset is not None and world.missiles:
            m = world.missiles[0]
            heading = frames.bearing_of_enu_vector(m.east_m - blue.east_m,
                                                   m.north_m - blue.north_m) + math.radians(offset)
        if world.alive["blue"]:
            cmds["blue"] = pid.act(blue, heading, alt["blue"], SPEED_MPS)
        world.step(cmds, {"red": not fired})
        fired = True
        if world.bank.n == 0:
            break
    return [e for e in world.events if e.kind not in ("datalink_lost", "datalink_resumed")]


def kinds(events: list) -> list[str]:
    return [e.kind for e in events]


def test_beaming_below_the_missile_defeats_a_shot_the_straight_target_does_not():
    """Red at 9 km fires at blue 25 km away and 6 km below (look-down, ~-14 deg). Flying on
    hot, blue is hit. Beaming the missile from launch (heading 90 deg off its bearing,
    through the PID autopilot), its velocity along the missile's line of sight stays inside
    the 30 m/s gate: the seeker's lock is lost in the notch and the missile flies past."""
    straight = fly(World(head_on(25000.0, 9000.0, 3000.0)), lambda w: None)
    assert kinds(straight) == ["launch", "seeker_active", "hit", "outcome"]

    world = World(head_on(25000.0, 9000.0, 3000.0))
    beaming = fly(world, lambda w: 90.0)
    k = kinds(beaming)
    assert "hit" not in k and world.alive["blue"]
    miss = next(e for e in beaming if e.kind == "miss")
    assert miss.detail["reason"] == "notch", miss.detail
    # The guidance still took it close (datalink): it is the seeker that lost it.
    assert miss.detail["miss_distance_m"] < world.scenario.weapons.fuze_radius_m
    assert k.index("seeker_active") < k.index("seeker_notched") < k.index("miss")


def test_notched_lock_is_reacquired_when_the_target_leaves_the_notch():
    """The same beam, until the seeker loses the lock; then blue turns 45 deg towards the
    missile: its radial speed leaves the gate, the still-searching seeker (target inside
    range, gimbal and search cone) locks again and the missile hits."""
    def offset(world: World) -> float:
        return 45.0 if any(e.kind == "seeker_notched" for e in world.events) else 90.0

    world = World(head_on(25000.0, 9000.0, 3000.0))
    k = kinds(fly(world, offset))
    assert k.index("seeker_notched") < k.index("seeker_lock") < k.index("hit"), k
    assert world.status["blue"] == "destroyed"


def test_the_notch_needs_look_down_and_can_be_switched_off():
    """Beaming at the same altitude (line of sight level, target against the sky) does not
    notch by default; a zero gate switches the notch off even when looking down."""
    level = fly(World(head_on(25000.0, 6000.0, 6000.0)), lambda w: 90.0)
    assert "seeker_notched" not in kinds(level) and "hit" in kinds(level)
    off = fly(World(head_on(25000.0, 9000.0, 3000.0, weapons={"notch_gate_mps": 0.0})),
              lambda w: 90.0)
    assert "seeker_notched" not in kinds(off) and "hit" in kinds(off)


def test_kill_probability_by_miss_distance():
    cfg = WeaponsConfig()  # lethal 8 m, fuze 15 m
    assert kill_probability(0.0, cfg) == 1.0
    assert kill_probability(cfg.lethal_radius_m, cfg) == 1.0
    mid = (cfg.lethal_radius_m + cfg.fuze_radius_m) / 2.0
    assert kill_probability(mid, cfg) == pytest.approx(0.5)
    assert kill_probability(cfg.fuze_radius_m, cfg) == 0.0
    assert kill_probability(cfg.fuze_radius_m + 1.0, cfg) == 0.0
    sharp = WeaponsConfig(lethal_radius_m=15.0, fuze_radius_m=15.0)
    assert kill_probability(14.9, sharp) == 1.0 and kill_probability(15.1, sharp) == 0.0
    with pytest.raises(ConfigError, match="lethal_radius_m"):
        WeaponsConfig(lethal_radius_m=20.0)
    assert survival_draw(3, 7) == survival_draw(3, 7) != survival_draw(4, 7)


def _break_shot(seed: int, weapons: dict) -> list:
    """A 30 km head-on shot at 6 km; blue breaks north at 9 g ~4 s before impact (the
    missile's end game cannot quite follow: a miss distance of metres)."""
    world = World(head_on(30000.0, 6000.0, 6000.0, seed=seed, weapons=weapons))
    fired = False
    while world.time_s < 60.0 and (not fired or world.bank.n):
        cmds = {"red": hold_command(world.states["red"], math.radians(90.0), 6000.0, SPEED_MPS)}
        if world.alive["blue"]:
            bearing = 270.0 if world.time_s < 25.0 else 0.0
            cmds["blue"] = hold_command(world.states["blue"], math.radians(bearing), 6000.0,
                                        SPEED_MPS, g_max=9.0)
        world.step(cmds, {"red": not fired})
        fired = True
    return [e.as_dict() for e in world.events if e.kind in ("hit", "miss")]


def test_kill_draw_is_seeded_and_decides_marginal_misses():
    """The break gives a miss distance d0 of metres (read with a wide fuze). With the lethal
    and fuze radii at d0 / 2 and 3 d0 / 2 (pk ~0.5): the same seed gives the same outcome,
    and over a dozen seeds some shots kill and some fuze with the target surviving."""
    wide = _break_shot(0, {"lethal_radius_m": 0.0, "fuze_radius_m": 100.0})
    d0 = wide[0]["miss_distance_m"]
    assert 1.0 < d0 < 50.0, wide
    weapons = {"lethal_radius_m": d0 / 2.0, "fuze_radius_m": 1.5 * d0}
    runs = {seed: _break_shot(seed, weapons) for seed in range(12)}
    assert _break_shot(5, weapons) == runs[5]
    outcomes = {seed: (r[0]["kind"], r[0].get("reason", "")) for seed, r in runs.items()}
    assert {k for k, _ in outcomes.values()} == {"hit", "miss"}, outcomes
    for seed, (kind, reason) in outcomes.items():
        pk = runs[seed][0]["pk"]
        assert 0.2 < pk < 0.8
        assert kind == "hit" or reason == f"fuzed, target survived (pk {pk:.2f})"
        assert (kind == "hit") == (survival_draw(seed, runs[seed][0]["missile_id"]) < pk)
