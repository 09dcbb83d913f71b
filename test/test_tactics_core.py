"""The ROS-free tactic layer: DecisionGate (period, hysteresis, Tail Escape) and Tactician."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.bayes import TacticSelector
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, Maneuver, ManeuverConfig, setpoint
from bvr_nodes.core.tactics.tactics import DecisionGate, Tactician

pytestmark = [pytest.mark.unit, pytest.mark.slow]

STEP = 200_000_000  # ns per agent step


def _post(best: str, p: float = 0.6, second: str | None = None, q: float = 0.0) -> dict:
    """A posterior with ``p`` on ``best``, ``q`` on ``second`` and the rest spread evenly."""
    rest = [m for m in MANEUVER_NAMES if m not in (best, second)]
    out = {m: (1.0 - p - q) / len(rest) for m in rest}
    out[best] = p
    if second is not None:
        out[second] = q
    return out


# --- DecisionGate ----------------------------------------------------------------------------

def test_gate_decides_at_the_period_with_hysteresis() -> None:
    gate = DecisionGate(period_ns=5 * STEP, hysteresis=0.1)
    da, ce = Maneuver.DIRECTIONAL_ATTACK.value, Maneuver.CLIMBING_EXPANSION.value
    assert gate.update(0, _post(da)) == (Maneuver.DIRECTIONAL_ATTACK, "first")
    # Between decisions a clearly better maneuver waits for the next decision.
    assert gate.update(1 * STEP, _post(ce, 0.9)) == (Maneuver.DIRECTIONAL_ATTACK, "hold")
    assert gate.update(4 * STEP, _post(ce, 0.9)) == (Maneuver.DIRECTIONAL_ATTACK, "hold")
    # At the decision: a margin of 0.05 is inside the hysteresis, so it keeps (and restarts
    # the period), ...
    assert gate.update(5 * STEP, _post(ce, 0.45, da, 0.40)) == (Maneuver.DIRECTIONAL_ATTACK,
                                                                  "keep")
    assert gate.update(9 * STEP, _post(ce, 0.9)) == (Maneuver.DIRECTIONAL_ATTACK, "hold")
    # ... a margin of 0.3 switches.
    assert gate.update(10 * STEP, _post(ce, 0.6, da, 0.3)) == (Maneuver.CLIMBING_EXPANSION,
                                                                 "switch")


def test_gate_tail_escape_preempts_and_leaves_only_at_a_decision() -> None:
    gate = DecisionGate(period_ns=5 * STEP, hysteresis=0.1)
    te, sm = Maneuver.TAIL_ESCAPE.value, Maneuver.S_MANEUVER.value
    gate.update(0, _post(sm))
    assert gate.update(STEP, _post(te, 0.4, sm, 0.35)) == (Maneuver.TAIL_ESCAPE, "preempt")
    assert gate.update(2 * STEP, _post(sm, 0.9)) == (Maneuver.TAIL_ESCAPE, "hold")
    assert gate.update(6 * STEP, _post(sm, 0.9)) == (Maneuver.S_MANEUVER, "switch")


def test_gate_period_zero_decides_every_step_and_restarts_on_a_time_jump() -> None:
    gate = DecisionGate(period_ns=0, hysteresis=0.0)
    da, wl = Maneuver.DIRECTIONAL_ATTACK.value, Maneuver.WEAPON_LAUNCH.value
    assert gate.update(10 * STEP, _post(da))[0] is Maneuver.DIRECTIONAL_ATTACK
    assert gate.update(11 * STEP, _post(wl)) == (Maneuver.WEAPON_LAUNCH, "switch")
    assert gate.update(0, _post(da, 0.3, wl, 0.29)) == (Maneuver.DIRECTIONAL_ATTACK, "restart")


def test_gate_ties_go_to_table_order_and_reset_starts_afresh() -> None:
    gate = DecisionGate(period_ns=5 * STEP, hysteresis=0.1)
    uniform = dict.fromkeys(MANEUVER_NAMES, 1.0 / 6.0)
    assert gate.update(0, uniform) == (Maneuver.DIRECTIONAL_ATTACK, "first")
    gate.reset()
    assert gate.current is None
    assert gate.update(STEP, _post(Maneuver.S_MANEUVER.value)) == (Maneuver.S_MANEUVER, "first")


def test_node_re_exports_the_core_gate() -> None:
    from bvr_nodes.nodes import tactics_node

    assert tactics_node.DecisionGate is DecisionGate


# --- Tactician -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def selector() -> TacticSelector:
    rng = np.random.default_rng(5)
    sits = [expert.synthetic_situation(rng) for _ in range(3000)]
    return TacticSelector.fit(bayes.evidence_rows(sits), [expert.choose(s).value for s in sits])


@pytest.fixture(scope="module")
def situations() -> list[Situation]:
    rng = np.random.default_rng(17)
    return [expert.synthetic_situation(rng) for _ in range(60)]


def test_expert_policy_is_one_hot_on_the_expert_choice(situations) -> None:
    tac = Tactician("expert", decision_period_s=0.0, hysteresis=0.0)
    for k, sit in enumerate(situations):
        post = tac.posterior(sit)
        assert list(post) == list(MANEUVER_NAMES)
        assert post[expert.choose(sit).value] == 1.0 and math.fsum(post.values()) == 1.0
        d = tac.decide(sit, k * STEP)
        # Period 0 and no hysteresis: every step flies the expert's choice.
        assert d.maneuver is expert.choose(sit)
        assert d.setpoint == setpoint(d.maneuver, sit, tac.config)


@pytest.mark.parametrize("soft", [False, True])
def test_bayes_policy_uses_the_network_posterior(selector, situations, soft: bool) -> None:
    config = ManeuverConfig(s_period_s=20.0)
    tac = Tactician("bayes", selector, soft_evidence=soft, config=config)
    for k, sit in enumerate(situations):
        d = tac.decide(sit, k * STEP)
        assert d.posterior == selector.posterior(sit, soft=soft)
        assert d.setpoint == setpoint(d.maneuver, sit, config)
    assert tac.current is d.maneuver


def test_decide_applies_the_gate_and_missiles_preempt() -> None:
    tac = Tactician("expert", decision_period_s=1.0, hysteresis=0.1)
    search = Situation(f_inside_area=True, c_contact=True, own_heading_rad=1.0,
                       own_altitude_m=6000.0, own_east_m=5000.0, own_north_m=0.0, v_a_mps=280.0)
    far = Situation(s_radar_track=True, s_d=0.8, s_h=0.0, s_v=0.0, s_a=0.0,
                    target_bearing_rad=0.5, own_heading_rad=1.0, own_altitude_m=6000.0,
                    own_east_m=5000.0, own_north_m=0.0, v_a_mps=280.0)
    warned = Situation(w_missile_warning=True, missile_bearing_rad=2.0, own_heading_rad=1.0,
                       own_altitude_m=6000.0, own_east_m=5000.0, own_north_m=0.0)
    d0 = tac.decide(search, 0)
    assert (d0.maneuver, d0.why, d0.changed) == (Maneuver.S_MANEUVER, "first", True)
    d1 = tac.decide(far, STEP)  # a track, but between decisions: hold
    assert (d1.maneuver, d1.why, d1.changed) == (Maneuver.S_MANEUVER, "hold", False)
    d2 = tac.decide(warned, 2 * STEP)  # a missile: Tail Escape at once
    assert (d2.maneuver, d2.why) == (Maneuver.TAIL_ESCAPE, "preempt")
    assert d2.setpoint.heading_rad == pytest.approx(2.0 + math.pi)
    d3 = tac.decide(far, 7 * STEP)
    assert (d3.maneuver, d3.why) == (Maneuver.CLIMBING_EXPANSION, "switch")
    tac.reset()
    assert tac.decide(far, 8 * STEP).why == "first"


def test_from_network_round_trip(selector, situations, tmp_path) -> None:
    paths = selector.save(tmp_path / "tactics")
    for kind in ("bif", "xmlbif"):
        tac = Tactician.from_network(paths[kind], soft_evidence=True)
        for sit in situations[:20]:
            got = tac.posterior(sit)
            want = selector.posterior(sit, soft=True)
            assert got == pytest.approx(want, abs=1e-12)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"policy": "fuzzy"}, "policy"),
    ({"policy": "bayes"}, "selector"),
    ({"policy": "expert", "decision_period_s": -1.0}, "decision_period_s"),
    ({"policy": "expert", "hysteresis": 1.5}, "hysteresis"),
])
def test_bad_arguments_name_themselves(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=f"^{name}:"):
        Tactician(**kwargs)


def test_core_tactics_and_runner_never_import_rclpy() -> None:
    code = ("import sys, bvr_nodes.core.tactics.tactics, bvr_nodes.core.simulation.runner, "
            "bvr_nodes.training.dataset, bvr_nodes.training.train_tactics; "
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces'"
            ", 'sensor_msgs')); print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_the_shipped_network_loads_scores_and_escapes_a_missile() -> None:
    from bvr_nodes.models import model_path

    tac = Tactician.from_network(model_path("tactics.bif"))
    meta = tac.selector.metadata
    assert meta["accuracy"]["full"] >= 0.90 and meta["data_size"] > 1000
    warned = Situation(w_missile_warning=True, s_radar_track=True, s_d=0.3, s_h=0.0, s_v=0.0,
                       s_a=0.0, missile_bearing_rad=1.0, own_heading_rad=1.0)
    assert tac.decide(warned, 0).maneuver is Maneuver.TAIL_ESCAPE


def test_the_shipped_network_flies_the_shipped_maneuver_config() -> None:
    """The network's ``maneuvers`` metadata is ``config/tactics_ai.yaml``, and the Tactician
    flies it (the held shot, the ±20° weave, the track memory)."""
    from bvr_nodes.core.tactics.maneuvers import load_maneuver_config
    from bvr_nodes.models import model_path
    from bvr_nodes.paths import share_path

    shipped = load_maneuver_config(share_path("config", "tactics_ai.yaml"))
    tac = Tactician.from_network(model_path("tactics.bif"))
    assert tac.selector.metadata["maneuvers"] == shipped
    assert tac.config == ManeuverConfig.from_dict(shipped)
    assert tac.config.search_memory_s > 0.0 and tac.config.fire_zone < 1.0


def test_fire_zone_holds_the_shot_until_the_range_is_inside_it() -> None:
    """``fire_zone`` 1 fires on the cue alone (the paper); below 1 the weapon launch also
    needs ΔD ≤ R_ne + fire_zone · (R_max − R_ne) of own shot, from the launch-zone table."""
    from bvr_nodes.core.tactics.maneuvers import shot_ranges_m

    cue = {"s_radar_track": True, "l_launch_cue": True, "own_heading_rad": 1.0,
           "own_altitude_m": 8000.0, "v_a_mps": 300.0, "phi_t_rad": math.pi}  # target nose on
    r_max, r_ne = shot_ranges_m(Situation(**cue, delta_d_m=30000.0))
    assert 0.0 < r_ne < r_max
    half = ManeuverConfig(fire_zone=0.5)
    mid = r_ne + 0.5 * (r_max - r_ne)
    for d, default_fires, half_fires in ((r_max - 100.0, True, False), (mid + 100.0, True, False),
                                         (mid - 100.0, True, True), (r_ne - 100.0, True, True)):
        s = Situation(**cue, delta_d_m=d)
        assert setpoint(Maneuver.WEAPON_LAUNCH, s, ManeuverConfig()).fire is default_fires, d
        assert setpoint(Maneuver.WEAPON_LAUNCH, s, half).fire is half_fires, d
    no_track = Situation(**{**cue, "s_radar_track": False}, delta_d_m=r_ne - 100.0)
    assert not setpoint(Maneuver.WEAPON_LAUNCH, no_track, half).fire
    with pytest.raises(ValueError, match="fire_zone"):
        ManeuverConfig.from_dict({"fire_zone": 1.5})


def test_escape_offset_turns_the_drag_into_a_beam_on_the_nearer_side() -> None:
    warned = {"w_missile_warning": True, "missile_bearing_rad": 0.0, "own_altitude_m": 6000.0,
              "v_a_mps": 300.0}
    drag = setpoint(Maneuver.TAIL_ESCAPE, Situation(**warned, own_heading_rad=2.0),
                    ManeuverConfig())
    assert drag.heading_rad == pytest.approx(math.pi)  # M_az + π (Table 1)
    beam = ManeuverConfig(escape_offset_rad=math.pi / 2.0)
    for own, expected in ((1.0, math.pi / 2.0), (5.0, 3.0 * math.pi / 2.0)):
        sp = setpoint(Maneuver.TAIL_ESCAPE, Situation(**warned, own_heading_rad=own), beam)
        assert sp.heading_rad == pytest.approx(expected), own
    # No missile bearing: away from the launcher's track, as without the offset.
    track = Situation(w_missile_warning=True, s_radar_track=True, target_bearing_rad=1.0,
                      own_heading_rad=0.0, own_altitude_m=6000.0, v_a_mps=300.0)
    assert setpoint(Maneuver.TAIL_ESCAPE, track, beam).heading_rad == pytest.approx(1.0 + math.pi)


def test_the_tactician_searches_about_the_last_track_for_search_memory_s() -> None:
    """A track lost at the radar's edge: the search stays about its bearing (T_last) for
    ``search_memory_s``, then falls back to the penetration point (Table 1); reset forgets."""
    own = {"f_inside_area": True, "c_contact": True, "own_heading_rad": 1.0,
           "own_altitude_m": 6000.0, "own_east_m": 0.0, "own_north_m": -50_000.0,
           "v_a_mps": 280.0}
    seen = Situation(**own, s_radar_track=True, s_d=0.9, s_h=0.0, s_v=0.0, s_a=0.0,
                     target_bearing_rad=2.0, time_s=0.0)
    a = ManeuverConfig().s_amplitude_rad
    for memory_s, base_at_20s in ((0.0, 0.0), (30.0, 2.0)):
        tac = Tactician("expert", config=ManeuverConfig(search_memory_s=memory_s),
                        decision_period_s=0.0)
        tac.decide(seen, 0)
        lost = tac.decide(Situation(**own, time_s=20.0), 100 * STEP)
        assert lost.maneuver is Maneuver.S_MANEUVER
        assert lost.setpoint.heading_rad == pytest.approx((base_at_20s + a) % (2 * math.pi))
        late = tac.decide(Situation(**own, time_s=31.0), 155 * STEP)
        assert late.setpoint.heading_rad == pytest.approx(-a % (2 * math.pi))  # P_az due north
    tac.decide(seen, 160 * STEP)
    tac.reset()
    assert tac.decide(Situation(**own, time_s=32.0), 0).setpoint.heading_rad == pytest.approx(
        -a % (2 * math.pi))
