"""Maneuver library: Table 1 headings, fallbacks, the S pattern, weapon launch, strict config."""

from __future__ import annotations

import math

import pytest
import yaml

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.maneuvers import (
    MANEUVER_NAMES,
    MANEUVERS,
    PURSUIT_SPEED_CAP_MPS,
    FlightSpec,
    Maneuver,
    ManeuverConfig,
    Setpoint,
    TrackMemory,
    penetration_bearing,
    s_pattern_offset,
    setpoint,
)

pytestmark = pytest.mark.unit

CFG = ManeuverConfig()
TWO_PI = 2.0 * math.pi


def sit(**kw) -> Situation:
    base = {"own_heading_rad": 1.2, "own_altitude_m": 7000.0, "own_east_m": 0.0,
            "own_north_m": -50_000.0, "v_a_mps": 260.0, "time_s": 0.0}
    base.update(kw)
    return Situation(**base)


def angle_close(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, TWO_PI)) < 1e-9


def test_six_maneuvers_in_table_order():
    assert MANEUVER_NAMES == ("directional_attack", "climbing_expansion", "tail_escape",
                              "offset_guidance", "s_maneuver", "weapon_launch")
    assert [Maneuver(n) for n in MANEUVER_NAMES] == list(MANEUVERS)


def test_directional_attack_flies_to_the_penetration_point():
    sp = setpoint(Maneuver.DIRECTIONAL_ATTACK, sit(), CFG)
    assert angle_close(sp.heading_rad, 0.0)  # point (0, 0) lies due north
    assert (sp.altitude_m, sp.speed_mps, sp.row, sp.fire) == (6000.0, 280.0, 0.8, False)
    west = setpoint("directional_attack", sit(own_east_m=10_000.0, own_north_m=0.0), CFG)
    assert angle_close(west.heading_rad, 1.5 * math.pi)
    at_point = sit(own_east_m=100.0, own_north_m=0.0)
    assert math.isnan(penetration_bearing(at_point, CFG))
    assert angle_close(setpoint("directional_attack", at_point, CFG).heading_rad, 1.2)


def test_climbing_expansion_closes_on_the_track_and_climbs():
    sp = setpoint(Maneuver.CLIMBING_EXPANSION, sit(target_bearing_rad=1.0), CFG)
    assert angle_close(sp.heading_rad, 1.0)
    assert sp.altitude_m == 8000.0 and sp.row == 0.5
    assert sp.altitude_m - CFG.directional_attack.altitude_m == 2000.0  # Table 1's step
    no_track = setpoint(Maneuver.CLIMBING_EXPANSION, sit(), CFG)
    assert angle_close(no_track.heading_rad, 0.0)  # falls back to P_az


def test_pursuit_outruns_a_track_that_runs_and_only_then():
    cfg = ManeuverConfig(pursuit_margin_mps=30.0)
    running = {"s_radar_track": True, "target_bearing_rad": 1.0, "v_t_mps": 306.0,
               "phi_t_rad": 0.2}
    for m in (Maneuver.S_MANEUVER, Maneuver.CLIMBING_EXPANSION):
        assert setpoint(m, sit(**running), cfg).speed_mps == pytest.approx(336.0)
        assert setpoint(m, sit(**running), CFG).speed_mps == 280.0  # margin 0: Table 1
        # Coming at us (abs phi_T >= 90 deg), slower than the spec, or no track: the spec.
        assert setpoint(m, sit(**{**running, "phi_t_rad": -2.5}), cfg).speed_mps == 280.0
        assert setpoint(m, sit(**{**running, "v_t_mps": 200.0}), cfg).speed_mps == 280.0
        assert setpoint(m, sit(**{**running, "s_radar_track": False}), cfg).speed_mps == 280.0
        assert setpoint(m, sit(**{**running, "v_t_mps": math.nan}), cfg).speed_mps == 280.0
        fast = sit(**{**running, "v_t_mps": 420.0})
        assert setpoint(m, fast, cfg).speed_mps == PURSUIT_SPEED_CAP_MPS
    # The other maneuvers keep their speeds.
    assert setpoint(Maneuver.DIRECTIONAL_ATTACK, sit(**running), cfg).speed_mps == 280.0
    assert setpoint(Maneuver.TAIL_ESCAPE, sit(**running), cfg).speed_mps == 300.0
    with pytest.raises(ValueError, match="pursuit_margin_mps"):
        ManeuverConfig.from_dict({"pursuit_margin_mps": -5.0})


def test_tail_escape_turns_away_from_the_missile():
    sp = setpoint(Maneuver.TAIL_ESCAPE, sit(missile_bearing_rad=0.5, target_bearing_rad=2.0),
                  CFG)
    assert angle_close(sp.heading_rad, 0.5 + math.pi)
    assert sp.speed_mps == 300.0 and sp.row == 0.0
    from_track = setpoint(Maneuver.TAIL_ESCAPE, sit(target_bearing_rad=2.0), CFG)
    assert angle_close(from_track.heading_rad, 2.0 + math.pi)
    blind = setpoint(Maneuver.TAIL_ESCAPE, sit(), CFG)
    assert angle_close(blind.heading_rad, 1.2)


def test_offset_guidance_cranks_pi_over_six():
    sp = setpoint(Maneuver.OFFSET_GUIDANCE, sit(guided_missile_bearing_rad=6.0), CFG)
    assert angle_close(sp.heading_rad, 6.0 + math.pi / 6.0)
    assert 0.0 <= sp.heading_rad < TWO_PI and sp.row == 0.8
    fallback = setpoint(Maneuver.OFFSET_GUIDANCE, sit(target_bearing_rad=0.3), CFG)
    assert angle_close(fallback.heading_rad, 0.3 + math.pi / 6.0)


def test_s_maneuver_alternates_about_its_base():
    a = CFG.s_amplitude_rad
    assert s_pattern_offset(0.0, CFG) == a and s_pattern_offset(29.9, CFG) == a
    assert s_pattern_offset(30.0, CFG) == -a and s_pattern_offset(59.9, CFG) == -a
    assert s_pattern_offset(60.0, CFG) == a and s_pattern_offset(-1.0, CFG) == -a
    t_az = 2.0
    left = setpoint(Maneuver.S_MANEUVER, sit(target_bearing_rad=t_az, time_s=10.0), CFG)
    right = setpoint(Maneuver.S_MANEUVER, sit(target_bearing_rad=t_az, time_s=40.0), CFG)
    assert angle_close(left.heading_rad, t_az + a) and angle_close(right.heading_rad, t_az - a)
    search = setpoint(Maneuver.S_MANEUVER, sit(time_s=40.0), CFG)  # no track → about P_az
    assert angle_close(search.heading_rad, -a)
    assert left.row == 0.3


def test_track_memory_keeps_the_last_bearing_for_search_memory_s():
    mem = TrackMemory()
    assert math.isnan(mem.bearing_rad(0.0, 30.0))  # nothing seen yet
    mem.observe(sit(s_radar_track=True, target_bearing_rad=2.5, time_s=100.0))
    mem.observe(sit(time_s=101.0))  # a situation without a track changes nothing
    assert mem.bearing_rad(130.0, 30.0) == 2.5
    assert math.isnan(mem.bearing_rad(130.2, 30.0))  # too old
    assert math.isnan(mem.bearing_rad(101.0, 0.0))  # memory off: Table 1
    assert math.isnan(mem.bearing_rad(5.0, 30.0))  # sim time went back: a new engagement
    mem.reset()
    assert math.isnan(mem.bearing_rad(101.0, 30.0))


def test_search_and_climb_steer_about_the_last_track_before_p_az():
    a, t_last = CFG.s_amplitude_rad, 2.0
    search = setpoint(Maneuver.S_MANEUVER, sit(time_s=40.0), CFG, t_last)
    assert angle_close(search.heading_rad, t_last - a)
    climb = setpoint(Maneuver.CLIMBING_EXPANSION, sit(), CFG, t_last)
    assert angle_close(climb.heading_rad, t_last)
    live = setpoint(Maneuver.S_MANEUVER, sit(target_bearing_rad=1.0, time_s=40.0), CFG, t_last)
    assert angle_close(live.heading_rad, 1.0 - a)  # a live track comes first
    assert angle_close(setpoint(Maneuver.S_MANEUVER, sit(time_s=40.0), CFG).heading_rad, -a)


def test_weapon_launch_holds_and_fires_on_the_cue():
    hold = sit(l_launch_cue=True, target_bearing_rad=0.1)
    sp = setpoint(Maneuver.WEAPON_LAUNCH, hold, CFG)
    assert angle_close(sp.heading_rad, 1.2)
    assert (sp.altitude_m, sp.speed_mps, sp.row, sp.fire) == (7000.0, 260.0, 1.0, True)
    assert not setpoint(Maneuver.WEAPON_LAUNCH, sit(l_launch_cue=False), CFG).fire
    # A missile already under datalink support: no ripple fire on the next step.
    busy = sit(l_launch_cue=True, g_datalink_guidance=True)
    assert not setpoint(Maneuver.WEAPON_LAUNCH, busy, CFG).fire
    for m in MANEUVERS[:-1]:
        assert not setpoint(m, hold, CFG).fire


def test_tail_escape_shoots_back_only_when_asked_and_free_to():
    cfg = ManeuverConfig(shoot_back=True)
    warned = sit(l_launch_cue=True, missile_bearing_rad=0.5, target_bearing_rad=0.4,
                 w_missile_warning=True)
    sp = setpoint(Maneuver.TAIL_ESCAPE, warned, cfg)
    assert sp.fire and angle_close(sp.heading_rad, 0.5 + math.pi)  # fires, still runs
    assert not setpoint(Maneuver.TAIL_ESCAPE, warned, CFG).fire  # Table 1: no shot
    busy = sit(l_launch_cue=True, g_datalink_guidance=True, missile_bearing_rad=0.5)
    assert not setpoint(Maneuver.TAIL_ESCAPE, busy, cfg).fire  # one shot at a time
    assert not setpoint(Maneuver.TAIL_ESCAPE, sit(missile_bearing_rad=0.5), cfg).fire
    # The zone: with shoot_back_zone 0 the track must be inside R_ne; none known here.
    assert not setpoint(Maneuver.TAIL_ESCAPE, warned,
                        ManeuverConfig(shoot_back=True, shoot_back_zone=0.0)).fire
    with pytest.raises(ValueError, match="shoot_back_zone"):
        ManeuverConfig.from_dict({"shoot_back": True, "shoot_back_zone": 1.5})


def test_every_setpoint_is_finite_even_with_nothing_known():
    for m in MANEUVERS:
        sp = setpoint(m, Situation(), CFG)
        assert all(math.isfinite(x) for x in sp.as_floats()), m
        assert 0.0 <= sp.heading_rad < TWO_PI and 0.0 <= sp.row <= 1.0


def test_setpoint_jointstate_round_trip():
    sp = Setpoint(1.0, 6000.0, 280.0, 0.8, True)
    assert Setpoint.field_names() == ("heading_rad", "altitude_m", "speed_mps", "row", "fire")
    assert Setpoint.from_floats(Setpoint.field_names(), sp.as_floats()) == sp
    with pytest.raises(ValueError, match="unknown"):
        Setpoint.from_floats(["yaw"], [0.0])
    with pytest.raises(ValueError, match="missing"):
        Setpoint.from_floats(["heading_rad"], [0.0])


def test_config_from_yaml_is_strict():
    text = """
    penetration_east_m: 20000.0
    climbing_expansion: {altitude_m: 4000.0, speed_mps: 200.0, row: 0.4}
    weapon_launch: {row: 0.9}
    s_period_s: 40.0
    """
    cfg = ManeuverConfig.from_dict(yaml.safe_load(text))
    assert cfg.penetration_east_m == 20000.0 and cfg.s_period_s == 40.0
    assert cfg.climbing_expansion == FlightSpec(4000.0, 200.0, 0.4)
    assert cfg.weapon_launch.row == 0.9
    assert cfg.tail_escape == CFG.tail_escape  # untouched keys keep their one default
    with pytest.raises(ConfigError, match="penetration_est_m: unknown key"):
        ManeuverConfig.from_dict({"penetration_est_m": 1.0})
    with pytest.raises(ConfigError, match=r"tail_escape\.altitude_m: required key is missing"):
        ManeuverConfig.from_dict({"tail_escape": {"speed_mps": 320.0, "row": 0.0}})
    with pytest.raises(ConfigError, match=r"s_maneuver\.row: 1.5 is out of range"):
        ManeuverConfig.from_dict({"s_maneuver": {"altitude_m": 6000.0, "speed_mps": 280.0,
                                                 "row": 1.5}})
    with pytest.raises(ConfigError, match="expected a number"):
        ManeuverConfig.from_dict({"s_period_s": "fast"})


def test_default_rows_order_stability_versus_agility():
    rows = {m: setpoint(m, sit(l_launch_cue=True), CFG).row for m in MANEUVERS}
    assert rows[Maneuver.WEAPON_LAUNCH] == 1.0 and rows[Maneuver.TAIL_ESCAPE] == 0.0
    assert rows[Maneuver.TAIL_ESCAPE] < rows[Maneuver.S_MANEUVER] \
        < rows[Maneuver.CLIMBING_EXPANSION] < rows[Maneuver.DIRECTIONAL_ATTACK]
