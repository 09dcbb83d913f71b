"""Expert rule policy: each rule, their priority, and that it reads only the network's states."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.core.sensing.situation import Situation, assess
from bvr_nodes.core.tactics import expert
from bvr_nodes.core.tactics.maneuvers import Maneuver, ManeuverConfig, setpoint

pytestmark = pytest.mark.unit

TRACK = {"s_radar_track": True, "s_a": 0.0, "s_h": 0.0, "s_v": 0.0, "s_d": 0.6}


def choose(**kw) -> Maneuver:
    return expert.choose(Situation(**kw))


def test_each_rule():
    assert choose(w_missile_warning=True, **TRACK) is Maneuver.TAIL_ESCAPE
    assert choose(f_inside_area=False, **TRACK) is Maneuver.DIRECTIONAL_ATTACK
    assert choose(g_datalink_guidance=True, **TRACK) is Maneuver.OFFSET_GUIDANCE
    assert choose(l_launch_cue=True, **{**TRACK, "s_d": 0.3}) is Maneuver.WEAPON_LAUNCH
    assert choose(**TRACK) is Maneuver.CLIMBING_EXPANSION  # far track (60 km)
    assert choose(**{**TRACK, "s_d": 0.3, "s_h": 0.15}) is Maneuver.CLIMBING_EXPANSION
    assert choose(**{**TRACK, "s_d": 0.3}) is Maneuver.S_MANEUVER  # near, level, no shot
    assert choose(**{**TRACK, "s_d": 0.3, "s_h": -0.2}) is Maneuver.S_MANEUVER
    assert choose() is Maneuver.DIRECTIONAL_ATTACK  # no contact yet (or a kill): break through
    assert choose(c_contact=True) is Maneuver.S_MANEUVER  # contact lost: search
    assert choose(**{**TRACK, "s_d": math.nan}) is Maneuver.CLIMBING_EXPANSION


def test_priority_order():
    everything = {**TRACK, "w_missile_warning": True, "f_inside_area": False,
                  "g_datalink_guidance": True, "l_launch_cue": True}
    order = [Maneuver.TAIL_ESCAPE, Maneuver.DIRECTIONAL_ATTACK, Maneuver.OFFSET_GUIDANCE,
             Maneuver.WEAPON_LAUNCH]
    flags = ["w_missile_warning", "f_inside_area", "g_datalink_guidance", "l_launch_cue"]
    for want, flag in zip(order, flags, strict=True):
        assert choose(**everything) is want
        everything[flag] = flag == "f_inside_area"  # switch this rule's condition off


def test_rules_table_matches_rule_numbers():
    assert [r[0] for r in expert.RULES] == list(range(1, 9))
    states = {"W": "N", "F": "Y", "G": "N", "L": "N", "S": "N", "C": "Y"}
    assert expert.rule_from_states(states) == 8
    assert expert.maneuver_from_states(states) is expert.RULES[7][1]
    assert expert.rule_from_states({**states, "C": "N"}) == 7
    # A key of the paper's nine states (C unknown) reads as before C existed: the search.
    assert expert.rule_from_states({k: v for k, v in states.items() if k != "C"}) == 8


def test_policy_is_a_function_of_the_network_states_only():
    rng = np.random.default_rng(3)
    seen: dict[tuple, Maneuver] = {}
    rules = Counter()
    for _ in range(3000):
        s = expert.synthetic_situation(rng)
        key = tuple(fuzzy.hard_states(s).values())
        m = expert.choose(s)
        assert seen.setdefault(key, m) is m
        rules[expert.rule_from_states(fuzzy.hard_states(s))] += 1
    assert set(rules) == set(range(1, 9))  # the synthetic generator reaches every rule


def test_expert_flies_an_assessed_situation():
    # Track 60 km north-east, same altitude, no warning: climb and close on T_az.
    own = AircraftState(
        time_s=0.0, lat_rad=0.0, lon_rad=0.0, east_m=0.0, north_m=0.0, up_m=6000.0,
        altitude_m=6000.0, roll_rad=0.0, pitch_rad=0.0, heading_rad=0.0, u_mps=250.0,
        v_mps=0.0, w_mps=0.0, v_east_mps=0.0, v_north_mps=250.0, v_up_mps=0.0, p_radps=0.0,
        q_radps=0.0, r_radps=0.0, airspeed_mps=250.0, mach=0.8, load_factor_g=1.0,
        alpha_rad=0.03)
    d = 60_000.0 / math.sqrt(2.0)
    rep = SensorReport(radar_track=True, target_east_m=d, target_north_m=d, target_up_m=6000.0,
                       target_v_east_mps=-200.0, target_v_north_mps=-200.0,
                       target_v_up_mps=0.0, target_range_m=60_000.0,
                       target_bearing_rad=math.pi / 4.0, missiles_left=4)
    s = assess(own, rep)
    m = expert.choose(s)
    assert m is Maneuver.CLIMBING_EXPANSION
    sp = setpoint(m, s, ManeuverConfig())
    assert sp.heading_rad == pytest.approx(math.pi / 4.0) and sp.altitude_m == 8000.0
