"""PHP-ROW PPO trainer (paper Algorithm 1, Table 2), CleanRL-style: read it top to bottom.

``Args`` (:mod:`~bvr_nodes.training.ppo_args`) holds every hyperparameter (Table 2 defaults); :func:`train` runs the loop with envs in
rollout worker processes or Ray actors, several per worker (:mod:`bvr_nodes.training.vector`;
in this process with ``--vector sync``), TensorBoard + CSV logs, a tqdm bar with steps/s,
periodic checkpoints and exact resume. The envs step in two groups where they split
(:func:`rollout_schedule`): the policy samples one group's actions while the workers step the
other, which changes the order of the random draws and nothing else; ``--vector sync`` and
``--rollout-groups 1`` are the plain loop, bit for bit as before the workers existed.

Run layout: ``<out_dir>/<run_name>/`` holds ``config.json``, ``progress.csv``, ``tb/``,
``checkpoint.pt`` (everything needed to resume) and ``actor.pt`` + ``actor.json`` (the
deployable ``state_dict`` and its metadata).
"""

from __future__ import annotations

import collections
import csv
import dataclasses
import functools
import json
import os
import random
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.wrappers.vector import NormalizeReward, RecordEpisodeStatistics
from torch import nn
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from bvr_nodes.core.flight.policy import ActorCritic, actor_dh_scale_m, load_actor, save_actor
from bvr_nodes.training.env import HeadingEnv
from bvr_nodes.training.ppo_args import Args, env_config
from bvr_nodes.training.vector import WorkerVectorEnv, init_ray, join_steps


def make_envs(args: Args) -> gym.vector.VectorEnv:
    """The training envs with episode statistics and (by default) reward normalisation.

    With ``--ray``, Ray must be initialised first (``training.vector.init_ray``)."""
    # A partial of the class pickles by name, so it travels to worker processes and Ray actors.
    fns = [functools.partial(HeadingEnv, env_config(args)) for _ in range(args.num_envs)]
    mode = gym.vector.AutoresetMode.SAME_STEP
    if args.vector in ("workers", "inline"):
        backend = "inline" if args.vector == "inline" else "ray" if args.ray else "local"
        source = WorkerVectorEnv(fns, args.workers, backend, args.groups())
    elif args.vector == "async":
        source = gym.vector.AsyncVectorEnv(fns, autoreset_mode=mode, context="forkserver")
    else:
        source = gym.vector.SyncVectorEnv(fns, autoreset_mode=mode)
    envs = RecordEpisodeStatistics(SteppedVectorEnv(source))
    if args.normalize_reward:
        envs = NormalizeReward(envs, gamma=args.gamma)
    return envs


class SteppedVectorEnv(gym.vector.VectorEnv):
    """The envs as the wrappers see them: ``step`` returns the step ``feed`` handed in.

    The trainer steps ``source`` group by group (``step_async`` / ``step_wait``, one group for a
    gymnasium vector env) and feeds each whole step back through the wrappers, which thus see
    every env's step of one time at once, as if ``source`` had been stepped in one call.
    """

    def __init__(self, source: gym.vector.VectorEnv) -> None:
        self.source = source
        self.num_envs = source.num_envs
        self.single_observation_space = source.single_observation_space
        self.single_action_space = source.single_action_space
        self.observation_space = source.observation_space
        self.action_space = source.action_space
        self.metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}
        #: each group's envs; ``source`` steps them apart when it can (training.vector)
        self.group_slices = getattr(source, "group_slices", [slice(0, source.num_envs)])
        self._fed: tuple | None = None
        self._actions = None
        self.closed = False

    def step_async(self, group: int, actions: np.ndarray) -> None:
        if hasattr(self.source, "group_slices"):
            self.source.step_async(group, actions)
        else:
            self._actions = actions

    def step_wait(self, group: int) -> tuple:
        if hasattr(self.source, "group_slices"):
            return self.source.step_wait(group)
        return self.source.step(self._actions)

    def feed(self, result: tuple) -> None:
        self._fed = result

    def step(self, actions):
        if self._fed is None:
            raise RuntimeError("SteppedVectorEnv.step before feed: step the source first")
        result, self._fed = self._fed, None
        return result

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self.source.reset(seed=seed, options=options)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        return self.source.call(name, *args, **kwargs)

    def close_extras(self, **kwargs: Any) -> None:
        self.source.close()


def _final_info_counts(info: dict) -> dict[str, int]:
    """Count PHP hits, PHP misses and crashes reported this step (live and finished envs)."""
    out = {}
    final = info.get("final_info") or {}
    for key in ("php_hit", "php_miss", "crash"):
        out[key] = sum(int(np.sum(d[f"_{key}"])) for d in (info, final) if key in d)
    return out


def tally_episodes(info: dict, counts: dict[str, int], returns: list[float],
                   lengths: list[int]) -> None:
    """Add one vector step to an update's tallies: the PHP hits, misses and crashes it
    reports (:func:`_final_info_counts`) and the return and length of each episode it ended
    (``RecordEpisodeStatistics``)."""
    for k, v in _final_info_counts(info).items():
        counts[k] += v
    if "episode" in info:
        mask = info["_episode"]
        returns += list(info["episode"]["r"][mask])
        lengths += list(info["episode"]["l"][mask])


def train(args: Args) -> str:
    """Run (or resume) training; returns the run directory."""
    run_dir = os.path.join(args.out_dir, args.run_name)
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, "config.json"), "w", encoding="utf-8") as fh:
        json.dump({"args": dataclasses.asdict(args),
                   "env": dataclasses.asdict(env_config(args))}, fh, indent=2, default=str)

    torch.set_num_threads(args.torch_threads)
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)

    ray_started = init_ray(args.ray_address, args.workers) if args.ray else False
    try:
        envs = make_envs(args)
        try:
            _run(args, envs, run_dir)
        finally:
            envs.close()
    finally:
        if ray_started:
            import ray

            ray.shutdown()
    return run_dir


def _run(args: Args, envs: gym.vector.VectorEnv, run_dir: str) -> None:
    """The PPO loop of :func:`train` (Algorithm 1) on ``envs``, resuming from the checkpoint."""
    ckpt_path = os.path.join(run_dir, "checkpoint.pt")
    agent = ActorCritic(hidden=args.hidden, init_logstd=args.init_logstd)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    start_update, global_step, wall_before = 1, 0, 0.0
    if args.init_actor and not os.path.isfile(ckpt_path):
        init = load_actor(args.init_actor)
        agent.actor_mean.load_state_dict(init.actor_mean.state_dict())
        old_scale = actor_dh_scale_m(args.init_actor)
        if old_scale != args.dh_scale_m:
            with torch.no_grad():  # W·(ΔH/new) = (W·new/old)·(ΔH/new) = W·(ΔH/old)
                agent.actor_mean[0].weight[:, 0] *= args.dh_scale_m / old_scale
        print(f"policy mean initialised from {args.init_actor} (dh scale {old_scale:g} m → "
              f"{args.dh_scale_m:g} m)")
    if os.path.isfile(ckpt_path):
        ckpt = torch.load(ckpt_path, map_location="cpu", weights_only=False)
        agent.load_state_dict(ckpt["model"])
        optimizer.load_state_dict(ckpt["optimizer"])
        start_update, global_step = ckpt["update"] + 1, ckpt["global_step"]
        wall_before = ckpt["wall_s"]
        if args.normalize_reward and "return_rms" in ckpt:
            envs.return_rms = ckpt["return_rms"]
        torch.set_rng_state(ckpt["torch_rng"])
        np.random.set_state(ckpt["numpy_rng"])
        print(f"resumed {run_dir} at update {start_update}, step {global_step}")

    n, e = args.num_steps, args.num_envs
    obs_buf = torch.zeros((n, e, envs.single_observation_space.shape[0]))
    act_buf = torch.zeros((n, e, envs.single_action_space.shape[0]))
    logp_buf = torch.zeros((n, e))
    rew_buf = torch.zeros((n, e))
    done_buf = torch.zeros((n, e))
    val_buf = torch.zeros((n, e))

    csv_path = os.path.join(run_dir, "progress.csv")
    new_csv = not os.path.isfile(csv_path)
    csv_fh = open(csv_path, "a", newline="", encoding="utf-8")  # noqa: SIM115 (closed at the end)
    fields = ["update", "global_step", "wall_s", "difficulty", "sps", "lr", "episodes", "ep_return",
              "ep_length", "php_hits_per_episode", "crash_rate", "php_miss_rate", "pg_loss",
              "v_loss", "entropy", "approx_kl", "clipfrac"]
    csv_w = csv.DictWriter(csv_fh, fieldnames=fields)
    if new_csv:
        csv_w.writeheader()
    writer = SummaryWriter(os.path.join(run_dir, "tb"))

    raw = envs.unwrapped
    first = True  # the workers' samplers are seeded at the first rollout after a (re)start
    next_obs, _ = envs.reset(seed=args.seed + 1000 * start_update)
    next_obs = torch.as_tensor(next_obs, dtype=torch.float32)
    next_done = torch.zeros(e)
    t0 = time.time()
    bar = tqdm(total=args.num_updates * args.buffer_size, initial=global_step, unit="step",
               desc=args.run_name, mininterval=5.0, smoothing=0.05)
    for update in range(start_update, args.num_updates + 1):
        if 0 < args.stop_at_step <= global_step:
            break  # resumed after its stop (a recipe phase killed before it was marked done)
        frac = 1.0 - (update - 1.0) / args.num_updates
        lr = frac * args.learning_rate if args.anneal_lr else args.learning_rate
        optimizer.param_groups[0]["lr"] = lr
        difficulty = curriculum(args, global_step)
        envs.unwrapped.call("set_difficulty", difficulty)
        ep_returns, ep_lengths = [], []
        counts = {"php_hit": 0, "php_miss": 0, "crash": 0}

        if args.worker_policy and hasattr(raw.source, "rollout"):
            # The workers run the policy themselves and send whole rollouts back; each step
            # then goes through the wrappers as one batch, as below.
            batch = raw.source.rollout(n, agent.state_dict(),
                                       args.seed + 1000 * start_update if first else None)
            first = False
            global_step += n * e
            obs_buf[:] = torch.as_tensor(batch["obs"])
            act_buf[:] = torch.as_tensor(batch["action"])
            logp_buf[:] = torch.as_tensor(batch["logp"])
            val_buf[:] = torch.as_tensor(batch["value"])
            ended = np.logical_or(batch["term"], batch["trunc"])
            done_buf[0] = next_done
            done_buf[1:] = torch.as_tensor(ended[:-1], dtype=torch.float32)
            for step in range(n):
                raw.feed((batch["next_obs"][step], batch["reward"][step], batch["term"][step],
                          batch["trunc"][step], batch["infos"][step]))
                _, reward, term, trunc, info = envs.step(None)
                # Truncated episodes are cut, not ended: bootstrap from the final observation.
                rew_buf[step] = (torch.as_tensor(reward, dtype=torch.float32) + args.gamma
                                 * torch.as_tensor(batch["final_value"][step]))
                tally_episodes(info, counts, ep_returns, ep_lengths)
            next_obs = torch.as_tensor(batch["next_obs"][-1], dtype=torch.float32)
            next_done = torch.as_tensor(ended[-1], dtype=torch.float32)
        else:
            parts: list = []  # the groups' results of the step being received
            for kind, group, step in rollout_schedule(n, len(raw.group_slices)):
                sl = raw.group_slices[group]
                if kind == "send":
                    global_step += e // len(raw.group_slices)
                    obs_buf[step, sl] = next_obs[sl]
                    done_buf[step, sl] = next_done[sl]
                    with torch.no_grad():
                        action, logp, _, value = agent.action_and_value(next_obs[sl])
                    val_buf[step, sl] = value
                    act_buf[step, sl] = action
                    logp_buf[step, sl] = logp
                    raw.step_async(group, action.numpy())
                    continue
                part = raw.step_wait(group)
                next_obs[sl] = torch.as_tensor(part[0], dtype=torch.float32)
                next_done[sl] = torch.as_tensor(np.logical_or(part[2], part[3]), dtype=torch.float32)
                parts.append(part)
                if len(parts) < len(raw.group_slices):
                    continue
                # The whole step through the wrappers as one batch: the statistics and the reward
                # normaliser see it as if all envs had stepped at once.
                raw.feed(join_steps(parts) if len(parts) > 1 else parts[0])
                parts.clear()
                obs, reward, term, trunc, info = envs.step(None)
                reward = torch.as_tensor(reward, dtype=torch.float32)
                # Truncated episodes are cut, not ended: bootstrap from the final observation.
                if np.any(trunc):
                    final_obs = np.stack([info["final_obs"][i] if trunc[i] else obs[i]
                                          for i in range(e)]).astype(np.float32)
                    with torch.no_grad():
                        v_final = agent.value(torch.as_tensor(final_obs))
                    reward = reward + args.gamma * v_final * torch.as_tensor(trunc, dtype=torch.float32)
                rew_buf[step] = reward
                tally_episodes(info, counts, ep_returns, ep_lengths)

        with torch.no_grad():
            next_value = agent.value(next_obs)
            adv = torch.zeros_like(rew_buf)
            last = torch.zeros(e)
            for t in reversed(range(n)):
                not_done = 1.0 - (next_done if t == n - 1 else done_buf[t + 1])
                nv = next_value if t == n - 1 else val_buf[t + 1]
                delta = rew_buf[t] + args.gamma * nv * not_done - val_buf[t]
                last = delta + args.gamma * args.gae_lambda * not_done * last
                adv[t] = last
            ret = adv + val_buf

        b_obs = obs_buf.reshape(-1, obs_buf.shape[-1])
        b_act = act_buf.reshape(-1, act_buf.shape[-1])
        b_logp, b_adv, b_ret = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1)
        clipfracs, approx_kl = [], torch.tensor(0.0)
        for _epoch in range(args.update_epochs):
            perm = torch.randperm(args.buffer_size)
            for start in range(0, args.buffer_size, args.minibatch_size):
                mb = perm[start:start + args.minibatch_size]
                _, new_logp, entropy, new_v = agent.action_and_value(b_obs[mb], b_act[mb])
                log_ratio = new_logp - b_logp[mb]
                ratio = log_ratio.exp()
                with torch.no_grad():
                    approx_kl = ((ratio - 1) - log_ratio).mean()
                    clipfracs.append(((ratio - 1.0).abs() > args.clip_coef).float().mean().item())
                mb_adv = b_adv[mb]
                mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(-mb_adv * ratio,
                                    -mb_adv * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()
                v_loss = 0.5 * ((new_v - b_ret[mb]) ** 2).mean()
                ent = entropy.mean()
                if update <= args.critic_warmup_updates:
                    loss = args.vf_coef * v_loss  # A fresh critic's advantages are noise.
                else:
                    loss = pg_loss - args.ent_coef * ent + args.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()

        wall = wall_before + time.time() - t0
        bar.update(args.buffer_size)
        n_eps = len(ep_returns)
        row = {
            "update": update, "global_step": global_step, "wall_s": round(wall, 1),
            "difficulty": round(difficulty, 3),
            "sps": round(bar.format_dict["rate"] or 0.0, 1), "lr": lr, "episodes": n_eps,
            "ep_return": float(np.mean(ep_returns)) if n_eps else float("nan"),
            "ep_length": float(np.mean(ep_lengths)) if n_eps else float("nan"),
            "php_hits_per_episode": counts["php_hit"] / max(n_eps, 1),
            "crash_rate": counts["crash"] / max(n_eps, 1),
            "php_miss_rate": counts["php_miss"] / max(n_eps, 1),
            "pg_loss": pg_loss.item(), "v_loss": v_loss.item(), "entropy": ent.item(),
            "approx_kl": approx_kl.item(), "clipfrac": float(np.mean(clipfracs)),
        }
        csv_w.writerow(row)
        csv_fh.flush()
        for k in ("ep_return", "ep_length", "php_hits_per_episode", "crash_rate", "php_miss_rate",
                  "sps", "lr", "difficulty"):
            writer.add_scalar(f"charts/{k}", row[k], global_step)
        for k in ("pg_loss", "v_loss", "entropy", "approx_kl", "clipfrac"):
            writer.add_scalar(f"losses/{k}", row[k], global_step)
        bar.set_postfix(ret=f"{row['ep_return']:.0f}", len=f"{row['ep_length']:.0f}",
                        crash=f"{row['crash_rate']:.2f}")

        stop = 0 < args.stop_at_step <= global_step
        if update % args.checkpoint_every == 0 or update == args.num_updates or stop:
            _checkpoint(ckpt_path, agent, optimizer, update, global_step, wall, envs, args)
            save_actor(agent, os.path.join(run_dir, "actor.pt"), {
                "variant": args.variant, "env": dataclasses.asdict(env_config(args)),
                "global_step": global_step, "wall_s": round(wall, 1), "seed": args.seed,
                "args": dataclasses.asdict(args)})
        if stop:
            break
    bar.close()
    csv_fh.close()
    writer.close()


def rollout_schedule(num_steps: int, groups: int) -> list[tuple[str, int, int]]:
    """The order of one rollout's ("send" | "receive", group, step) events.

    A group's actions are sent as soon as its observations are in; with several groups, one
    group's step is in flight while the policy runs on the next, so the learner and the
    workers work at the same time. With one group: send, receive, send, ... (lockstep).
    """
    events, in_flight = [], collections.deque()
    for step in range(num_steps):
        for group in range(groups):
            events.append(("send", group, step))
            in_flight.append((group, step))
            if len(in_flight) > 1 or groups == 1:
                events.append(("receive", *in_flight.popleft()))
    events += [("receive", *x) for x in in_flight]
    return events


def curriculum(args: Args, global_step: int) -> float:
    """Target-change difficulty at ``global_step``: linear from 0 to 1, then 1."""
    if args.curriculum_frac <= 0.0:
        return 1.0
    return min(global_step / (args.curriculum_frac * args.total_timesteps), 1.0)


def _checkpoint(path, agent, optimizer, update, global_step, wall, envs, args) -> None:
    state = {"model": agent.state_dict(), "optimizer": optimizer.state_dict(), "update": update,
             "global_step": global_step, "wall_s": wall, "torch_rng": torch.get_rng_state(),
             "numpy_rng": np.random.get_state(), "args": dataclasses.asdict(args)}
    if args.normalize_reward:
        state["return_rms"] = envs.return_rms
    tmp = path + ".tmp"
    torch.save(state, tmp)
    os.replace(tmp, path)  # Atomic: a kill mid-save never leaves a broken checkpoint.
