"""Behaviour-cloning warm start: labels invert to_command, the clone learns, PPO starts from it."""

import numpy as np
import pytest
import torch

from bvr_nodes.core.flight.aircraft import Command
from bvr_nodes.core.flight.policy import ActorCritic, load_actor, save_actor, to_command
from bvr_nodes.training.env import VARIANTS
from bvr_nodes.training.imitation import collect, fit, normalised_action
from bvr_nodes.training.ppo import Args, train

pytestmark = [pytest.mark.unit, pytest.mark.slow]


def test_normalised_action_inverts_to_command():
    cmd = Command(0.25, -0.5, 0.1, 0.8)
    assert to_command(normalised_action(cmd)).as_tuple() == pytest.approx(cmd.as_tuple())


def test_clone_fits_pid_labels_better_than_untrained():
    obs, labels, stats = collect(VARIANTS["php_row"], 3000, seed=1, progress=False)
    assert obs.shape == (3000, 13) and labels.shape == (3000, 4)
    assert np.all(np.abs(labels) <= 1.0) and stats["episodes"] >= 1
    torch.manual_seed(0)
    model = ActorCritic()
    with torch.no_grad():
        before = ((model.actor_mean(torch.as_tensor(obs)) - torch.as_tensor(labels)) ** 2).mean()
    losses = fit(model, obs, labels, epochs=60, batch=256, seed=0)
    assert losses["holdout_mse"] < 0.5 * before.item(), (losses, before.item())


def test_ppo_starts_from_the_clone_and_warms_up_the_critic_only(tmp_path):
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
