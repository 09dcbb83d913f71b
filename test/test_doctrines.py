"""The rule doctrines: scripted situations show where they differ; each flies a real round.

Scripted situations are built the way :func:`~bvr_nodes.core.sensing.situation.assess` would
report them (own aircraft at the origin heading east, the track due east); ranges are placed
relative to the launch zones the doctrines read (:func:`doctrines.shot_ranges_m`), so the
tests hold whatever the swept table says. The rounds fly the default scenario (60 km head-on)
with the PID controller against the expert.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bvr_nodes.core.common.config import Scenario, load_scenario
from bvr_nodes.core.common.frames import wrap_pi
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.simulation.runner import TacticalPilot, run_engagement
from bvr_nodes.core.tactics import bayes, doctrines, expert
from bvr_nodes.core.tactics.doctrines import DOCTRINES, DoctrineConfig
from bvr_nodes.core.tactics.maneuvers import MANEUVERS, Maneuver
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.paths import share_path

pytestmark = pytest.mark.unit

STEP_NS = 200_000_000
EAST = math.pi / 2.0
M = Maneuver


def _sit(d_m: float = 50_000.0, target_heading_deg: float = 270.0, track: bool = True,
         **fields: object) -> Situation:
    """Own F-16 at the origin, 8 km, 300 m/s, heading east; the track due east at ``d_m``,
    level, 280 m/s, heading ``target_heading_deg`` (270: nose on us); four missiles left."""
    psi_t = math.radians(target_heading_deg)
    phi_t = wrap_pi(EAST - psi_t)
    delta_phi = wrap_pi(phi_t - 0.0)
    nan = math.nan
    base = Situation(
        delta_d_m=d_m if track else nan, delta_h_m=0.0 if track else nan,
        phi_a_rad=0.0 if track else nan, phi_t_rad=phi_t if track else nan, v_a_mps=300.0,
        v_t_mps=280.0 if track else nan, s_d=min(d_m / 1e5, 1.0) if track else nan,
        s_h=0.0 if track else nan, s_v=-20.0 / 340.0 if track else nan,
        s_a=delta_phi / math.pi if track else nan, s_radar_track=track,
        delta_phi_rad=delta_phi if track else nan, own_heading_rad=EAST, own_altitude_m=8000.0,
        own_east_m=0.0, own_north_m=0.0, target_bearing_rad=EAST if track else nan,
        missiles_left=4)
    return dataclasses.replace(base, **fields)


def _ranges() -> tuple[float, float]:
    r_max, r_ne = doctrines.shot_ranges_m(_sit())
    assert math.isfinite(r_max) and 0.0 < r_ne < r_max
    return r_max, r_ne


def _decide(policy: str, *sits: Situation, **kwargs: object):
    """Decisions of a fresh tactician deciding every situation (no gate delay)."""
    t = Tactician(policy, decision_period_s=0.0, hysteresis=0.0, **kwargs)
    return [t.decide(s, round(s.time_s * 1e9)) for s in sits]


def test_aggressive_fires_at_a_range_where_the_disciplined_waits() -> None:
    r_max, r_ne = _ranges()
    between = _sit(0.5 * (r_max + r_ne), l_launch_cue=True)
    (agg,), (dis,), (dfn,) = (_decide(p, between) for p in DOCTRINES)
    assert agg.maneuver is M.WEAPON_LAUNCH and agg.setpoint.fire
    assert dis.maneuver is M.CLIMBING_EXPANSION and not dis.setpoint.fire  # commits, waits
    assert not dfn.setpoint.fire
    # Inside R_ne both disciplined doctrines shoot too.
    inside = _sit(0.8 * r_ne, l_launch_cue=True)
    for policy in ("disciplined", "defensive"):
        (d,) = _decide(policy, inside)
        assert d.maneuver is M.WEAPON_LAUNCH and d.setpoint.fire, policy


def test_aggressive_ripples_a_salvo_the_disciplined_one_shot_at_a_time() -> None:
    r_ne = _ranges()[1]
    d = 0.8 * r_ne
    # Launch, then the cue comes back (interval elapsed) while the first is still supported.
    seq = [_sit(d, l_launch_cue=True, time_s=0.0),
           _sit(d, l_launch_cue=False, g_datalink_guidance=True, missiles_left=3, time_s=0.2),
           _sit(d, l_launch_cue=True, g_datalink_guidance=True, missiles_left=3, time_s=2.0),
           _sit(d, l_launch_cue=False, g_datalink_guidance=True, missiles_left=2, time_s=2.2),
           _sit(d, l_launch_cue=True, g_datalink_guidance=True, missiles_left=2, time_s=4.0)]
    agg = [x.setpoint.fire for x in _decide("aggressive", *seq)]
    assert agg == [True, False, True, False, False]  # two, then it waits: salvo of 2
    dis = _decide("disciplined", *seq)
    assert [x.setpoint.fire for x in dis] == [True, False, False, False, False]
    # While its missile flies, the disciplined one cranks 50° off the missile; the aggressive
    # one keeps pressing nose on.
    assert dis[2].maneuver is M.OFFSET_GUIDANCE
    assert _decide("aggressive", *seq)[3].maneuver is M.CLIMBING_EXPANSION
    # Close in, the seeker goes active at once (no support left): the disciplined one still
    # looks before the next shot, the aggressive one shoots again.
    active = _sit(d, l_launch_cue=True, missiles_left=3, time_s=4.0)
    assert [x.setpoint.fire for x in _decide("disciplined", seq[0], seq[1], active)] \
        == [True, False, False]
    assert [x.setpoint.fire for x in _decide("aggressive", seq[0], seq[1], active)] \
        == [True, False, True]
    later = dataclasses.replace(active, time_s=DoctrineConfig().look_s + 1.0)
    assert _decide("disciplined", seq[0], seq[1], later)[-1].setpoint.fire


def test_disciplined_notches_then_drags_then_recommits() -> None:
    cfg = DoctrineConfig()
    m_az = math.radians(80.0)  # the missile comes from just left of the nose
    warned = {"w_missile_warning": True, "missile_bearing_rad": m_az}
    t_drag = cfg.notch_s + 1.0
    t_clear = t_drag + 1.0
    seq = [_sit(time_s=0.0, **warned), _sit(time_s=t_drag, **warned),
           _sit(time_s=t_clear), _sit(time_s=t_clear + cfg.recommit_s + 0.2)]
    notch, drag, cold, recommit = _decide("disciplined", *seq)
    assert notch.maneuver is drag.maneuver is cold.maneuver is M.TAIL_ESCAPE
    # Notch: beam the missile on the side nearer the nose (80° + 90° = 170°: 80° of turn,
    # where 350° would take 100°).
    assert notch.setpoint.heading_rad == pytest.approx(math.radians(170.0))
    assert drag.setpoint.heading_rad == pytest.approx(m_az + math.pi)  # cold on it
    assert recommit.maneuver is M.CLIMBING_EXPANSION
    # The others never beam: aggressive and defensive drag at once.
    for policy in ("aggressive", "defensive"):
        (d,) = _decide(policy, seq[0])
        assert d.maneuver is M.TAIL_ESCAPE
        assert d.setpoint.heading_rad == pytest.approx(m_az + math.pi), policy
    # With a missile of its own to support, the aggressive one presses through the warning.
    (d,) = _decide("aggressive", _sit(time_s=0.0, g_datalink_guidance=True, **warned))
    assert d.maneuver is M.CLIMBING_EXPANSION


def test_out_of_missiles_disengages_instead_of_weaving() -> None:
    empty = _sit(20_000.0, missiles_left=0)  # near, same height, armed opponent nose on
    assert expert.choose(empty) is M.S_MANEUVER  # the expert weaves toward it
    for policy in DOCTRINES:
        (d,) = _decide(policy, empty)
        assert d.maneuver is M.TAIL_ESCAPE, policy
        assert d.setpoint.heading_rad == pytest.approx(EAST + math.pi), policy  # away
    # The AI does so too when asked (the network cannot see missiles left).
    rng = np.random.default_rng(3)
    sits = [expert.synthetic_situation(rng) for _ in range(2000)]
    net = bayes.TacticSelector.fit(bayes.evidence_rows(sits),
                                   [expert.choose(s).value for s in sits])
    (plain,) = _decide("bayes", empty, selector=net)
    assert plain.maneuver is M.S_MANEUVER
    for policy, selector in (("bayes", net), ("expert", None)):
        (d,) = _decide(policy, empty, selector=selector, disengage_when_empty=True)
        assert d.maneuver is M.TAIL_ESCAPE and d.posterior["tail_escape"] == 1.0
        assert d.setpoint.heading_rad == pytest.approx(EAST + math.pi)
    # A network learnt with the disengage (its metadata says so) flies with it by default.
    net.metadata["disengage_when_empty"] = True
    (learnt,) = _decide("bayes", empty, selector=net)
    assert learnt.maneuver is M.TAIL_ESCAPE
    (forced_off,) = _decide("bayes", empty, selector=net, disengage_when_empty=False)
    assert forced_off.maneuver is M.S_MANEUVER
    # Its keep-in, likewise: 2 km inside a 50 km area, heading straight out (east), the
    # climbing expansion toward the track is bent inward; the expert's is not.
    edge = _sit(60_000.0, own_east_m=48_000.0, missiles_left=4)
    cfg = DoctrineConfig(area_radius_m=50_000.0)
    net.metadata["keep_in_area"] = True
    (kept,) = _decide("bayes", edge, selector=net, doctrine_config=cfg)
    (plain_expert,) = _decide("expert", edge, doctrine_config=cfg)
    assert plain_expert.setpoint.heading_rad == pytest.approx(EAST)
    assert kept.maneuver is plain_expert.maneuver
    assert kept.setpoint.heading_rad == pytest.approx(doctrines.keep_in(EAST, edge, cfg))
    assert abs(wrap_pi(kept.setpoint.heading_rad - EAST)) > math.radians(90.0)
    # A missile still under support is something to fight for: crank, not run.
    (d,) = _decide("defensive", dataclasses.replace(empty, g_datalink_guidance=True,
                                                   guided_missile_bearing_rad=EAST))
    assert d.maneuver is M.OFFSET_GUIDANCE


def test_defensive_keeps_range_from_a_hot_target() -> None:
    r_ne = _ranges()[1]
    threat = doctrines.threat_range_m(_sit())
    assert threat > r_ne
    d = 0.5 * (r_ne + threat)
    cfg = DoctrineConfig()
    hot = _sit(d, time_s=0.0)
    seq = [hot, _sit(track=False, time_s=cfg.open_range_s - 1.0),
           _sit(track=False, time_s=cfg.open_range_s + 1.0)]
    opened, still, search = _decide("defensive", *seq)
    assert opened.maneuver is M.TAIL_ESCAPE  # turns cold
    assert still.maneuver is M.TAIL_ESCAPE  # and stays cold though the track is gone
    assert search.maneuver is M.S_MANEUVER
    # A target flying away is no threat: it weaves closer (disciplined commits, aggressive
    # presses).
    cold_target = _sit(d, target_heading_deg=90.0)
    assert _decide("defensive", cold_target)[0].maneuver is M.S_MANEUVER
    assert _decide("disciplined", hot)[0].maneuver is M.CLIMBING_EXPANSION


def test_every_table1_maneuver_is_flown_by_some_doctrine() -> None:
    r_max = _ranges()[0]
    cases = [
        ("aggressive", _sit(track=False), M.DIRECTIONAL_ATTACK),
        ("defensive", _sit(f_inside_area=False), M.DIRECTIONAL_ATTACK),
        ("aggressive", _sit(1.2 * r_max), M.CLIMBING_EXPANSION),
        ("disciplined", _sit(w_missile_warning=True, missile_bearing_rad=EAST), M.TAIL_ESCAPE),
        ("disciplined", _sit(g_datalink_guidance=True, guided_missile_bearing_rad=EAST),
         M.OFFSET_GUIDANCE),
        ("defensive", _sit(1.2 * r_max, target_heading_deg=0.0), M.S_MANEUVER),
        ("disciplined", _sit(track=False), M.S_MANEUVER),
        ("aggressive", _sit(0.9 * r_max, l_launch_cue=True), M.WEAPON_LAUNCH),
    ]
    for policy, sit, want in cases:
        (d,) = _decide(policy, sit)
        assert d.maneuver is want, (policy, want)
        assert all(math.isfinite(v) for v in d.setpoint.as_floats())
    assert {want for _, _, want in cases} == set(MANEUVERS)
    # The crank of the disciplined doctrine is its own: 50° off the supported missile.
    (d,) = _decide("disciplined", cases[4][1])
    assert d.setpoint.heading_rad == pytest.approx(EAST + math.radians(50.0))


def test_headings_stay_inside_the_area() -> None:
    cfg = DoctrineConfig(area_radius_m=50_000.0, keep_in_margin_m=10_000.0)
    # 45 km east of the centre (halfway into the margin), running east from a track west.
    sit = _sit(30_000.0, own_east_m=45_000.0, target_bearing_rad=3 * EAST, missiles_left=0)
    (d,) = _decide("defensive", sit, doctrine_config=cfg)
    assert d.maneuver is M.TAIL_ESCAPE
    assert abs(wrap_pi(d.setpoint.heading_rad - EAST)) == pytest.approx(math.pi / 2.0)
    assert doctrines.keep_in(EAST, dataclasses.replace(sit, own_east_m=50_000.0), cfg) \
        == pytest.approx(3 * EAST)  # at the boundary: straight back in
    assert doctrines.keep_in(EAST, dataclasses.replace(sit, own_east_m=30_000.0), cfg) == EAST


def test_memory_restarts_with_a_new_engagement() -> None:
    warned = {"w_missile_warning": True, "missile_bearing_rad": EAST}
    t = Tactician("disciplined", decision_period_s=0.0, hysteresis=0.0)
    t.decide(_sit(time_s=0.0, **warned), 0)
    assert t.decide(_sit(time_s=1.0), 5 * STEP_NS).maneuver is M.TAIL_ESCAPE  # stays cold
    # A situation earlier than the last one is a new engagement: no warning remembered.
    assert t.decide(_sit(time_s=0.0), 0).maneuver is M.CLIMBING_EXPANSION


def _scenario(max_time_s: float) -> Scenario:
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    return dataclasses.replace(base, max_time_s=max_time_s)


@pytest.mark.parametrize("policy", DOCTRINES)
def test_a_real_round_against_the_expert(policy: str) -> None:
    scenario = _scenario(120.0)
    area = DoctrineConfig(area_radius_m=doctrines.keep_in_radius_m(scenario.rules))
    pilots = {"red": TacticalPilot(Tactician(policy, doctrine_config=area), PidAutopilot()),
              "blue": TacticalPilot(Tactician("expert"), PidAutopilot())}
    result = run_engagement(scenario, pilots, record=True)
    assert result.end_reason in ("outcome", "max_time")
    assert result.outcome is not None
    flown = {rec.maneuvers["red"] for rec in result.trace if "red" in rec.maneuvers}
    assert flown  # it flew, and every setpoint was finite
    assert all(all(math.isfinite(v) for v in rec.setpoints["red"].as_floats())
               for rec in result.trace if "red" in rec.setpoints)
