"""Threat awareness: the shot belief (pure), the radar warning receiver in the real world, the
expert's threat variants, and the fly-outs that choose the defence (real missile, real actor).

| test | checks |
| --- | --- |
| belief | exposure inside the emitter's range raises P(shot) at the unseen rate; outside it does not; an indicated launch is a certain shot until its time of flight ends; a heard seeker is certain; K (launch known) only on that evidence, never on assumed shots |
| world | an opponent whose radar holds us lights ``rwr_tracked`` with its bearing; a launch is indicated for the configured share (all, none) and the belief and K follow |
| expert | the variants put the threat rule before or after the support rule; ``ignore`` is the table; the ``launch_`` variants read K, not T |
| fly-outs | a drag begun at launch from 30 km defeats the shot; flying on at 15 km does not |
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from bvr_nodes.analysis import missile_defence
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.common.frames import bearing_of_enu_vector
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation, assess
from bvr_nodes.core.sensing.threat import ShotBelief, ThreatParams
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.tactics import expert
from bvr_nodes.core.weapons.engagement import hold_command
from bvr_nodes.models import default_actor_path
from bvr_nodes.paths import share_path

pytestmark = [pytest.mark.unit, pytest.mark.slow]

PARAMS = ThreatParams(shot_rate_per_s=0.25, launch_share=0.5, missile_speed_mps=1000.0,
                      memory_s=90.0, default_range_m=40_000.0, mwr_range_m=30_000.0)


def fly_belief(belief: ShotBelief, seconds: float, **obs) -> list[float]:
    out = []
    for k in range(int(seconds / 0.2)):
        t = belief._last_time_s + 0.2 if belief._last_time_s is not None else 0.0
        est = belief.update(t, **{"rwr_on": True, "emitter_range_m": 30_000.0,
                                  "threat_range_m": 40_000.0, "launch_indicated": False,
                                  "warned": False, **obs})
        out.append(est.shot_probability)
        assert k >= 0
    return out


def test_exposure_inside_range_raises_the_belief_at_the_unseen_rate():
    belief = ShotBelief(PARAMS)
    p = fly_belief(belief, 10.0)
    # 10 s of exposure at 0.25/s, half of the shots would have been indicated.
    want = 1.0 - math.exp(-0.25 * 0.5 * (10.0 - 0.2))
    assert p[-1] == pytest.approx(want, rel=1e-9)
    assert all(b >= a for a, b in zip(p, p[1:]))


def test_outside_its_range_or_without_rwr_nothing_accrues():
    belief = ShotBelief(PARAMS)
    assert max(fly_belief(belief, 10.0, threat_range_m=20_000.0)) == 0.0
    belief = ShotBelief(PARAMS)
    assert max(fly_belief(belief, 10.0, rwr_on=False)) == 0.0


def test_assumed_shots_leave_the_air_after_their_time_of_flight():
    belief = ShotBelief(PARAMS)
    fly_belief(belief, 5.0)
    # 30 km at 1000 m/s: an assumed shot is in the air 30 s at most.
    p = fly_belief(belief, 40.0, rwr_on=False)
    assert p[0] > 0.3 and p[-1] == 0.0


def test_an_indicated_launch_is_certain_until_its_time_of_flight_ends():
    belief = ShotBelief(PARAMS)
    est = belief.update(0.0, True, 30_000.0, 40_000.0, True, False)
    assert est.shot_probability == 1.0 and est.time_to_impact_s == pytest.approx(30.0)
    assert est.known_time_to_impact_s == pytest.approx(30.0)
    p = fly_belief(belief, 35.0, rwr_on=False)
    assert p[int(29.0 / 0.2) - 1] == 1.0 and p[-1] == 0.0
    assert math.isnan(belief.update(36.0, False, math.nan, math.nan, False,
                                    False).known_time_to_impact_s)


def test_assumed_shots_never_make_a_launch_known():
    belief = ShotBelief(PARAMS)
    fly_belief(belief, 30.0)  # long inside its range: the belief is near certain
    est = belief.update(30.2, True, 30_000.0, 40_000.0, False, False)
    assert est.shot_probability > 0.9 and math.isfinite(est.time_to_impact_s)
    assert math.isnan(est.known_time_to_impact_s)


def test_a_heard_seeker_is_certain():
    belief = ShotBelief(PARAMS)
    est = belief.update(0.0, False, math.nan, math.nan, False, True)
    assert est.shot_probability == 1.0 and math.isfinite(est.time_to_impact_s)
    assert est.known_time_to_impact_s == est.time_to_impact_s


def _two_ship(share: float, range_m: float = 30_000.0):
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    cell = missile_defence.Cell(range_m, 0.0, 7000.0, 7000.0, "hold", "launch")
    scenario = missile_defence.cell_scenario(base, cell)
    return dataclasses.replace(scenario, sensors=dataclasses.replace(
        scenario.sensors, rwr_launch_share=share))


@pytest.mark.parametrize("share", [1.0, 0.0])
def test_world_rwr_hears_the_opponent_radar_and_the_indicated_launch(share: float):
    world = World(_two_ship(share))
    rep = world.sensor_report("blue")
    red, blue = world.states["red"], world.states["blue"]
    assert rep.rwr_tracked and not rep.rwr_launch
    assert rep.rwr_bearing_rad == pytest.approx(
        bearing_of_enu_vector(red.east_m - blue.east_m, red.north_m - blue.north_m))
    hold = {n: hold_command(s, s.heading_rad, s.altitude_m, 280.0)
            for n, s in world.states.items()}
    world.step(hold, {"red": True})
    assert [e.kind for e in world.events] == ["launch"]
    rep = world.sensor_report("blue")
    assert rep.rwr_launch is (share == 1.0)
    assert rep.threat_shot_probability == 1.0 if share == 1.0 else \
        rep.threat_shot_probability < 0.5
    # A 30 km shot is due in 30 s (range / 1000 m/s): K waits for the horizon (25 s).
    assert math.isfinite(rep.threat_known_time_to_impact_s) is (share == 1.0)
    assert fuzzy.hard_states(assess(world.states["blue"], rep))["K"] == "N"
    for _ in range(int(5.0 / 0.2)):
        world.step(hold)
    rep = world.sensor_report("blue")
    assert fuzzy.hard_states(assess(world.states["blue"], rep))["K"] == (
        "Y" if share == 1.0 else "N")
    assert not rep.rwr_launch  # shown rwr_launch_hold_s (2 s)
    # Red hears blue's radar as well: blue flies nose on at it.
    assert world.sensor_report("red").rwr_tracked


def test_expert_threat_variants_order_the_threat_rule():
    base = {"W": "N", "F": "Y", "G": "Y", "L": "N", "S": "Y", "S_D": "L", "C": "Y", "T": "Y"}
    assert expert.rule_from_states(base) == 3  # ignore: the table
    assert expert.rule_from_states(base, "defend") == expert.THREAT_RULE
    assert expert.rule_from_states(base, "support_then_defend") == 3
    assert expert.rule_from_states(base, "shoot_support_defend") == 3
    free = {**base, "G": "N"}
    assert expert.rule_from_states(free, "support_then_defend") == expert.THREAT_RULE
    cue = {**free, "L": "Y"}
    assert expert.rule_from_states(cue, "support_then_defend") == expert.THREAT_RULE
    assert expert.rule_from_states(cue, "shoot_support_defend") == 4  # shoot first
    assert expert.rule_from_states(free, "shoot_support_defend") == expert.THREAT_RULE
    assert expert.maneuver_of_rule(expert.THREAT_RULE) is expert.Maneuver.TAIL_ESCAPE
    warned = {**base, "W": "Y"}
    assert all(expert.rule_from_states(warned, v) == 1 for v in expert.THREAT_VARIANTS)
    sit = Situation(s_radar_track=True, g_datalink_guidance=True, t_threat=True,
                    c_contact=True)
    assert fuzzy.hard_states(sit)["T"] == "Y"
    assert expert.choose(sit, "defend") is expert.Maneuver.TAIL_ESCAPE
    # The launch_ variants read K alone: T without K leaves the table, K without T defends.
    assert expert.choose(sit, "launch_defend") is expert.Maneuver.OFFSET_GUIDANCE
    known = dataclasses.replace(sit, t_threat=False, k_launch_known=True)
    assert expert.choose(known, "launch_defend") is expert.Maneuver.TAIL_ESCAPE
    assert expert.choose(known, "defend") is expert.Maneuver.OFFSET_GUIDANCE
    launch = {**base, "T": "N", "K": "Y"}
    for v in ("defend", "support_then_defend", "shoot_support_defend"):
        assert expert.rule_from_states(launch, f"launch_{v}") == expert.rule_from_states(
            {**base, "T": "Y"}, v)


def test_fly_outs_drag_at_launch_defeats_a_30_km_shot_holding_at_15_km_does_not():
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    actor = default_actor_path()
    drag = missile_defence.fly_cell(
        missile_defence.Cell(30_000.0, 0.0, 7000.0, 7000.0, "drag", "launch"), base, actor)
    hold = missile_defence.fly_cell(
        missile_defence.Cell(15_000.0, 0.0, 7000.0, 7000.0, "hold", "launch"), base, actor)
    assert drag["expected_kill"] == 0.0 and drag["end"] != "hit"
    assert hold["expected_kill"] > 0.5 and hold["end"] == "hit"
    assert not drag["target_crashed"] and not hold["target_crashed"]
    md = missile_defence.table_md([drag, hold])
    assert "| drag | launch |" in md and "| hold | - |" in md


def test_t_waits_for_a_believed_shot_due_within_the_horizon():
    from bvr_nodes.core.sensing.sensors import SensorReport
    from bvr_nodes.core.sensing.situation import THREAT_HORIZON_S

    world = World(_two_ship(1.0))
    own = world.states["blue"]
    far = SensorReport(threat_shot_probability=1.0,
                       threat_time_to_impact_s=THREAT_HORIZON_S + 10.0)
    due = dataclasses.replace(far, threat_time_to_impact_s=THREAT_HORIZON_S - 1.0)
    unlikely = dataclasses.replace(due, threat_shot_probability=0.4)
    assert [assess(own, r).t_threat for r in (far, due, unlikely)] == [False, True, False]
