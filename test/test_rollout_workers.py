"""Rollout workers (training.vector): several real JSBSim envs per worker process or Ray actor
step exactly as one SyncVectorEnv over all of them, and a PPO run on them learns the same: in
lockstep as the in-process trainer, stepped in groups as the same groups stepped in process."""

import csv
import functools

import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from bvr_nodes.training.env import EnvConfig, HeadingEnv
from bvr_nodes.training.ppo import Args, train
from bvr_nodes.training.vector import WorkerVectorEnv, join_infos

pytestmark = [pytest.mark.unit, pytest.mark.slow]

# Short polls and episodes, so that 300 steps see PHP hits, misses, truncations and resets.
CONFIG = EnvConfig(poll_steps=40, max_steps=120, heading_shaping=300.0)


def _fns(n):
    return [functools.partial(HeadingEnv, CONFIG) for _ in range(n)]


def _assert_same_info(a: dict, b: dict, path="info"):
    assert set(a) == set(b), path
    for key, value in a.items():
        if isinstance(value, dict):
            _assert_same_info(value, b[key], f"{path}.{key}")
        elif value.dtype == object:
            for x, y, present in zip(value, b[key], a[f"_{key}"]):
                if present:
                    np.testing.assert_array_equal(np.asarray(x), np.asarray(y), err_msg=key)
        else:
            np.testing.assert_array_equal(value, b[key], err_msg=f"{path}.{key}")


def _same_as_sync(envs):
    reference = SyncVectorEnv(_fns(envs.num_envs), autoreset_mode=AutoresetMode.SAME_STEP)
    try:
        rng = np.random.default_rng(3)
        obs_a, info_a = envs.reset(seed=11)
        obs_b, info_b = reference.reset(seed=11)
        np.testing.assert_array_equal(obs_a, obs_b)
        _assert_same_info(info_a, info_b)
        ended = 0
        envs.call("set_difficulty", 0.5)
        reference.call("set_difficulty", 0.5)
        for _ in range(300):
            action = rng.uniform(-0.3, 0.3, (envs.num_envs, 4)).astype(np.float32)
            a, b = envs.step(action), reference.step(action)
            for x, y in zip(a[:4], b[:4]):
                np.testing.assert_array_equal(x, y)
            _assert_same_info(a[4], b[4])
            ended += int(np.sum(a[2] | a[3]))
        assert ended >= envs.num_envs  # resets happened inside the workers
        assert envs.call("set_difficulty", 1.0) == (None,) * envs.num_envs
    finally:
        envs.close()
        reference.close()


def test_local_workers_step_as_one_sync_vector_env():
    _same_as_sync(WorkerVectorEnv(_fns(5), workers=2))  # uneven: 3 + 2


def test_grouped_workers_step_as_one_sync_vector_env():
    _same_as_sync(WorkerVectorEnv(_fns(6), workers=2, groups=2))  # 2 groups of 2 + 1 envs


def test_groups_step_apart():
    """One group's step in flight while the other is sent: each group gets its own results."""
    envs = WorkerVectorEnv(_fns(4), workers=2, groups=2)
    reference = WorkerVectorEnv(_fns(4), workers=2, groups=2, backend="inline")
    try:
        for e in (envs, reference):
            e.reset(seed=5)
        rng = np.random.default_rng(0)
        for _ in range(50):
            a0, a1 = rng.uniform(-0.3, 0.3, (2, 2, 4)).astype(np.float32)
            envs.step_async(0, a0)
            envs.step_async(1, a1)
            got0, got1 = envs.step_wait(0), envs.step_wait(1)
            reference.step_async(0, a0)
            want0 = reference.step_wait(0)
            reference.step_async(1, a1)
            want1 = reference.step_wait(1)
            for got, want in ((got0, want0), (got1, want1)):
                for x, y in zip(got[:4], want[:4]):
                    np.testing.assert_array_equal(x, y)
    finally:
        envs.close()
        reference.close()


def test_worker_rollout_records_what_the_learner_would():
    """A worker's rollout on the policy: replaying its actions in a SyncVectorEnv gives its
    observations, rewards and ends; the learner's policy gives its log-probs and values, and
    the value of every truncated episode's last state."""
    import torch

    from bvr_nodes.core.flight.policy import ActorCritic

    torch.manual_seed(0)
    agent = ActorCritic(hidden=128, init_logstd=-0.5)
    config = EnvConfig(heading_shaping=300.0, php=False, max_steps=60)  # truncations
    fns = [functools.partial(HeadingEnv, config) for _ in range(4)]
    envs = WorkerVectorEnv(fns, workers=2)
    reference = SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP)
    try:
        envs.reset(seed=3)
        batch = envs.rollout(150, agent.state_dict(), seed=0)
        obs, _ = reference.reset(seed=3)
        for t in range(150):
            np.testing.assert_array_equal(batch["obs"][t], obs)
            o, a = torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(batch["action"][t])
            with torch.no_grad():
                _, logp, _, value = agent.action_and_value(o, a)
            np.testing.assert_allclose(batch["logp"][t], logp.numpy(), rtol=1e-5, atol=1e-5)
            np.testing.assert_allclose(batch["value"][t], value.numpy(), rtol=1e-5, atol=1e-6)
            obs, rew, term, trunc, info = reference.step(batch["action"][t])
            for key, want in (("next_obs", obs), ("reward", rew), ("term", term),
                              ("trunc", trunc)):
                np.testing.assert_array_equal(batch[key][t], want, err_msg=key)
            end = np.stack([info["final_obs"][i] if trunc[i] else obs[i] for i in range(4)])
            with torch.no_grad():
                want = agent.value(torch.as_tensor(end, dtype=torch.float32)).numpy() * trunc
            np.testing.assert_allclose(batch["final_value"][t], want, rtol=1e-5, atol=1e-6)
        assert batch["trunc"].sum() >= 4 and len(batch["infos"]) == 150
        # Another rollout goes on from where this one stopped, with new draws.
        again = envs.rollout(5, agent.state_dict())
        np.testing.assert_array_equal(again["obs"][0], obs)
        assert not np.array_equal(again["action"][0], batch["action"][0])
    finally:
        envs.close()
        reference.close()


def test_join_infos_fills_what_a_worker_lacks():
    a = {"crash": np.array(["floor", None], dtype=object), "_crash": np.array([True, False])}
    b = {"php_hit": np.array([True]), "_php_hit": np.array([True])}
    out = join_infos([a, b], [2, 1])
    assert list(out["crash"]) == ["floor", None, None]
    assert list(out["_crash"]) == [True, False, False]
    assert list(out["php_hit"]) == [False, False, True]
    assert list(out["_php_hit"]) == [False, False, True]


def test_a_failing_worker_names_itself():
    unknown_model = functools.partial(HeadingEnv, EnvConfig(model="no_such_aircraft"))
    with pytest.raises(RuntimeError, match="rollout worker 1 failed"):
        WorkerVectorEnv(_fns(1) + [unknown_model], workers=2)


def _rows(run_dir):
    with open(f"{run_dir}/progress.csv") as fh:
        # sps and wall_s are timings; everything the learner computed must agree.
        return [{k: v for k, v in r.items() if k not in ("sps", "wall_s")}
                for r in csv.DictReader(fh)]


def _short_run(tmp_path, name, **kw):
    args = Args(total_timesteps=1200, buffer_size=400, minibatch_size=200, num_envs=4,
                out_dir=str(tmp_path), run_name=name, checkpoint_every=1, **kw)
    return _rows(train(args))


def test_ppo_on_workers_learns_as_in_process(tmp_path):
    sync = _short_run(tmp_path, "sync", vector="sync")
    lockstep = _short_run(tmp_path, "lockstep", vector="workers", workers=2,
                          worker_policy=False, rollout_groups=1)
    assert len(sync) == 3
    assert lockstep == sync
    # In two groups the learner samples each group's actions apart, and with the policy in the
    # workers each worker samples its own: other draws, so compare with the same computation
    # in this process.
    grouped = _short_run(tmp_path, "grouped", vector="workers", workers=2, worker_policy=False)
    assert grouped == _short_run(tmp_path, "grouped_inline", vector="inline", workers=2,
                                 worker_policy=False)
    in_workers = _short_run(tmp_path, "in_workers", vector="workers", workers=2)
    assert in_workers == _short_run(tmp_path, "in_workers_inline", vector="inline", workers=2)
    assert grouped != sync and in_workers != sync and in_workers != grouped


def test_ppo_on_ray_actors_learns_as_in_process(tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        on_ray = _short_run(tmp_path, "ray", vector="workers", workers=2, ray=True)
        _same_as_sync(WorkerVectorEnv(_fns(4), workers=2, backend="ray", groups=2))
    finally:
        ray.shutdown()
    assert on_ray == _short_run(tmp_path, "inline", vector="inline", workers=2)


def test_ray_flags_are_checked():
    with pytest.raises(ValueError, match="--ray runs --vector workers"):
        Args(ray=True, vector="sync")
    with pytest.raises(ValueError, match="--workers must lie"):
        Args(num_envs=2, workers=3)
    with pytest.raises(ValueError, match="--rollout-groups 2"):
        Args(num_envs=10, workers=6, rollout_groups=2, worker_policy=False)
    assert Args(num_envs=2, workers=2, worker_policy=False).groups() == 1
    assert Args(num_envs=20, worker_policy=False).groups() == 2 and Args(num_envs=20).groups() == 1
