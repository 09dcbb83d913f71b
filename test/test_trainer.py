"""A short PPO run: finite losses, a checkpoint that resumes and an actor that reloads."""

import csv
import math

import numpy as np
import pytest
import torch

from bvr_nodes.core.flight.policy import ActorCritic, load_actor, save_actor
from bvr_nodes.training.ppo import Args, train
from bvr_nodes.training.train_actor import parse_args

pytestmark = pytest.mark.unit


def _rows(run_dir):
    with open(f"{run_dir}/progress.csv") as fh:
        return list(csv.DictReader(fh))


def test_short_run_resume_and_reload(tmp_path):
    args = Args(total_timesteps=1000, buffer_size=500, minibatch_size=250, num_envs=2,
                vector="sync", out_dir=str(tmp_path), run_name="smoke", checkpoint_every=1)
    run_dir = train(args)
    rows = _rows(run_dir)
    assert len(rows) == 2
    for row in rows:
        for k in ("pg_loss", "v_loss", "entropy", "approx_kl"):
            assert math.isfinite(float(row[k])), k
    actor = load_actor(f"{run_dir}/actor.pt")
    # Resume: doubling the budget continues from update 3, not from scratch.
    train(Args(**{**args.__dict__, "total_timesteps": 2000}))
    rows = _rows(run_dir)
    assert [int(r["update"]) for r in rows] == [1, 2, 3, 4]
    assert int(rows[-1]["global_step"]) == 2000
    again = load_actor(f"{run_dir}/actor.pt")
    obs = np.zeros(13, np.float32)
    assert np.all(np.isfinite(again.act_deterministic(obs)))
    assert not np.array_equal(actor.act_deterministic(obs), again.act_deterministic(obs))


def test_cli_flags_map_to_args():
    a = parse_args(["--variant", "no_roll", "--total-timesteps", "123", "--no-anneal-lr"])
    assert a.variant == "no_roll" and a.total_timesteps == 123 and a.anneal_lr is False


def test_ppo_starts_from_an_init_actor_and_warms_up_the_critic_only(tmp_path):
    """``--init-actor`` (how each phase of the shipped actor starts from the one before)."""
    torch.manual_seed(3)
    init = ActorCritic()
    save_actor(init, tmp_path / "init.pt", {"kind": "test"})
    args = Args(total_timesteps=1000, buffer_size=500, minibatch_size=250, num_envs=2,
                vector="sync", out_dir=str(tmp_path), run_name="ft", checkpoint_every=1,
                init_actor=str(tmp_path / "init.pt"), critic_warmup_updates=2)
    run_dir = train(args)
    tuned = load_actor(f"{run_dir}/actor.pt")
    obs = np.linspace(-1, 1, 13).astype(np.float32)
    # Both updates were critic warm-up: the policy mean is still the initial one.
    assert np.array_equal(tuned.act_deterministic(obs), init.act_deterministic(obs))
    assert not torch.equal(tuned.critic[0].weight, init.critic[0].weight)
