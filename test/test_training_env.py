"""The PHP-ROW training env: Gymnasium compliance, determinism, PHP and ROW semantics."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from bvr_nodes.core.flight.observation import OBS_NAMES
from bvr_nodes.training.env import VARIANTS, EnvConfig, HeadingEnv, step_reward

pytestmark = pytest.mark.unit


def test_check_env_passes():
    check_env(HeadingEnv(), skip_render_check=True)


def test_same_seed_same_trajectory():
    def rollout(seed):
        env = HeadingEnv()
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(seed)
        for _ in range(50):
            obs, *_ = env.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
            out.append(obs)
        return np.array(out)

    np.testing.assert_array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3), rollout(4))


def test_observation_layout_and_row():
    env = HeadingEnv()
    obs, info = env.reset(seed=0)
    assert obs.shape == (len(OBS_NAMES),) == (13,)
    assert obs[OBS_NAMES.index("row")] == pytest.approx(info["row"])
    assert 0.0 <= info["row"] <= 1.0
    fixed = HeadingEnv(VARIANTS["no_roll"])
    assert fixed.reset(seed=0)[1]["row"] == 0.0


def test_php_poll_ends_episode_when_heading_missed():
    env = HeadingEnv(EnvConfig(poll_steps=10))
    env.reset(seed=1)
    h0 = env.state.heading_rad
    env.set_target(h0 + math.pi, env.state.altitude_m, env.state.airspeed_mps)
    hold = np.array([0, 0, 0, 0.0], np.float32)
    for _ in range(10):
        _obs, _r, term, trunc, info = env.step(hold)
    assert term and info.get("php_miss") and not trunc


def test_php_poll_redraws_target_when_heading_reached():
    env = HeadingEnv(EnvConfig(poll_steps=5))
    env.reset(seed=2)
    env.set_target(env.state.heading_rad, env.state.altitude_m, env.state.airspeed_mps)
    old = env.target
    for _ in range(5):
        _, _, term, _, info = env.step(np.zeros(4, np.float32))
    assert not term and info.get("php_hit") and env.target != old


def test_no_php_never_polls_and_truncates_at_max_steps():
    env = HeadingEnv(EnvConfig(php=False, max_steps=30, poll_steps=5))
    env.reset(seed=0)
    env.set_target(env.state.heading_rad + math.pi, env.state.altitude_m, env.state.airspeed_mps)
    for _ in range(30):
        _, _, term, trunc, _info = env.step(np.zeros(4, np.float32))
        assert not term
    assert trunc


def test_reward_terms_at_perfect_tracking():
    env = HeadingEnv()
    env.reset(seed=0)
    s = env.state
    r = step_reward(s, s.heading_rad, s.altitude_m, s.airspeed_mps, row=1.0)
    assert r == pytest.approx(3.0 + math.exp(-(s.roll_rad / 0.3) ** 2), rel=1e-9)
    assert step_reward(s, s.heading_rad, s.altitude_m, s.airspeed_mps, 0.0) == pytest.approx(3.0)


def test_crash_is_terminated_with_penalty():
    env = HeadingEnv(EnvConfig(php=False))
    env.reset(seed=0, options={"row": 0.0})
    dive = np.array([0, -1, 0, 1], np.float32)
    for _ in range(1000):
        _, r, term, trunc, info = env.step(dive)
        if term:
            break
    assert term and "crash" in info and not trunc
    assert r < 3.0


def test_shaping_telescopes_to_potential_difference():
    """With γ = 1 the shaping terms of an episode sum to Φ(s_T) − Φ(s_0): no free reward."""
    w_psi, w_h = 50.0, 100.0
    plain = HeadingEnv(EnvConfig(php=False))
    shaped = HeadingEnv(EnvConfig(php=False, heading_shaping=w_psi, altitude_shaping=w_h,
                                  shaping_gamma=1.0))
    plain.reset(seed=3)
    shaped.reset(seed=3)
    for env in (plain, shaped):  # 90° right of the start heading, 500 m higher
        env.set_target(env.state.heading_rad + math.pi / 2, env.state.altitude_m + 500.0,
                       env.state.airspeed_mps)

    def phi(env):
        dpsi = abs(math.remainder(env.target[0] - env.state.heading_rad, 2 * math.pi))
        return -w_psi * dpsi / math.pi - w_h * abs(env.target[1] - env.state.altitude_m) / 1000

    phi0 = phi(shaped)
    extra = 0.0
    action = np.array([0.3, 0.2, 0.0, 0.6], np.float32)
    for _ in range(60):
        _, r_plain, *_ = plain.step(action)
        _, r_shaped, *_ = shaped.step(action)
        extra += r_shaped - r_plain
    assert extra == pytest.approx(phi(shaped) - phi0, abs=1e-6)
    assert abs(extra) > 1e-3  # heading and altitude changed, so the term did something


def test_heading_shaping_rejects_bad_values():
    with pytest.raises(ValueError, match="heading_shaping"):
        EnvConfig(heading_shaping=float("nan"))
    with pytest.raises(ValueError, match="altitude_shaping"):
        EnvConfig(altitude_shaping=-1.0)
    with pytest.raises(ValueError, match="shaping_gamma"):
        EnvConfig(shaping_gamma=0.0)


def test_penalties_and_their_nonnegative_form():
    """Each penalty costs what its formula says; with ``nonnegative_penalties`` the bound is
    added back, so no step's penalties sum below zero (flying on never loses to ending)."""
    kw = {"php": False, "altitude_penalty": 4.0, "speed_penalty": 4.0, "heading_penalty": 2.0}
    envs = [HeadingEnv(EnvConfig(**kw)), HeadingEnv(EnvConfig(**kw, nonnegative_penalties=True)),
            HeadingEnv(EnvConfig(php=False))]
    for env in envs:
        env.reset(seed=5)
        # 2 km below target (capped at 3 km), 90 m/s slow, 90° off.
        env.set_target(env.state.heading_rad + math.pi / 2, env.state.altitude_m + 2000.0,
                       env.state.airspeed_mps + 90.0)
    action = np.array([0.0, 0.0, 0.0, 0.6], np.float32)
    (plain_pen, plain_nonneg, paper) = (env.step(action)[1] for env in envs)
    s, (h, alt, v) = envs[0].state, envs[0].target
    want = (4.0 * min(abs(alt - s.altitude_m), 3000.0) / 1000.0
            + 4.0 * min(abs(v - s.airspeed_mps), 200.0) / 100.0
            + 2.0 * abs(math.remainder(h - s.heading_rad, 2 * math.pi)) / math.pi)
    assert paper - plain_pen == pytest.approx(want, rel=1e-6)
    bound = 4.0 * 3.0 + 4.0 * 2.0 + 2.0
    assert plain_nonneg - plain_pen == pytest.approx(bound)
    assert plain_nonneg >= paper  # the penalties' share is never negative
    with pytest.raises(ValueError, match="init_speed_mps"):
        EnvConfig(init_speed_mps=(300.0, 100.0))


def _orbit_env(orbit_polls: int, poll_steps: int = 250) -> HeadingEnv:
    """An env whose every target draw is an orbit, already flying one."""
    env = HeadingEnv(EnvConfig(segment_mix=(0.0, 0.0, 1.0), orbit_polls=orbit_polls,
                               poll_steps=poll_steps))
    env.reset(seed=4)
    env.target = env._draw_target(env.state.altitude_m)
    return env


def test_an_orbit_keeps_its_offset_from_the_nose():
    env = _orbit_env(1)
    assert env.segment == "orbit"
    offset = env._segment_param[0]
    assert math.radians(60.0) <= abs(offset) <= math.radians(150.0)
    for _ in range(40):
        env.step(np.array([0.5, -0.3, 0.0, 0.8], np.float32))
        # The heading target moves with the aircraft: the error stays the drawn offset.
        err = math.remainder(env.target[0] - env.state.heading_rad, 2.0 * math.pi)
        assert err == pytest.approx(offset, abs=1e-9)


@pytest.mark.parametrize("orbit_polls", [1, 3])
def test_an_orbit_lasts_orbit_polls_poll_periods(orbit_polls):
    env = _orbit_env(orbit_polls, poll_steps=20)
    offsets, redraws = [env._segment_param[0]], []
    for _ in range(3 * env.config.poll_steps + 1):
        _, _, terminated, truncated, _ = env.step(np.array([0.0, -0.1, 0.0, 0.8], np.float32))
        assert not (terminated or truncated)
        if env._segment_param[0] != offsets[-1]:
            offsets.append(env._segment_param[0])
            redraws.append(env.steps)
    poll = env.config.poll_steps
    assert redraws == list(range(orbit_polls * poll, 3 * poll + 1, orbit_polls * poll))


def test_a_waypoint_segment_steers_at_its_point():
    env = HeadingEnv(EnvConfig(segment_mix=(0.0, 1.0, 0.0)))
    env.reset(seed=2)
    env.target = env._draw_target(env.state.altitude_m)
    assert env.segment == "waypoint"
    east, north = env._segment_param
    env.step(np.zeros(4, np.float32))
    s = env.state
    assert env.target[0] == pytest.approx(math.atan2(east - s.east_m, north - s.north_m)
                                          % (2.0 * math.pi), abs=1e-9)


@pytest.mark.parametrize("bad", [0, -1, 1.5])
def test_bad_orbit_polls_is_refused(bad):
    with pytest.raises(ValueError, match="orbit_polls"):
        EnvConfig(orbit_polls=bad)


def test_trainer_flag_names_bad_orbit_polls():
    from bvr_nodes.training.ppo import Args
    with pytest.raises(ValueError, match="--orbit-polls"):
        Args(orbit_polls=0)
