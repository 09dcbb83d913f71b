"""Rollout workers that each step several environments: local processes or Ray actors.

The trainer's envs as one :class:`gymnasium.vector.VectorEnv` whose sub-environments are
spread over ``W`` workers, ``k`` per worker. Each worker holds its envs in
one :class:`~gymnasium.vector.SyncVectorEnv` per group (below), so autoreset (``SAME_STEP``),
``final_obs`` / ``final_info`` and the info masks are gymnasium's own; this module only carries
batches to and from the workers and joins them. The learner runs the policy once per group and
step on all its workers' observations (one batched forward pass), while the workers step their
JSBSim aircraft in parallel.

Why not :class:`~gymnasium.vector.AsyncVectorEnv`: it runs exactly one env per process, so the
per-step cost of a pipe round trip and of the learner's forward pass is paid per aircraft; a
``SyncVectorEnv`` nested in it collides with its info masks (``_key`` from both levels) and its
worker's autoreset, which expects scalar ``terminated``.

| backend | workers are | started by |
| --- | --- | --- |
| ``local`` (default) | ``multiprocessing`` forkserver processes (fresh interpreters: no inherited torch threads) | this process; closed with it |
| ``ray`` | Ray actors, one CPU each, anywhere in the cluster | ``ray.init(address)``: a local Ray of ``W`` CPUs when the address is empty |
| ``inline`` | :class:`EnvWorker` objects in this process (no parallelism) | this process: the same computation in the same order, to check the others against |

**Groups.** The envs are split into ``groups`` (the trainer uses 2) and every worker holds its share
of each group. :meth:`WorkerVectorEnv.step_async` / :meth:`~WorkerVectorEnv.step_wait` step one
group, so the trainer runs the policy on one group's observations while the workers step the
other: neither the learner nor the workers wait for each other, and both cores stay busy
(``training.ppo``). The envs are numbered group by group: group ``g`` is envs
``[g·N/G, (g+1)·N/G)``, so :meth:`~WorkerVectorEnv.step`, all groups at once, returns what a
``SyncVectorEnv`` of the same ``N`` envs returns. Sub-environment ``i`` is seeded ``seed + i``
at a seeded reset, as in ``SyncVectorEnv``, so the workers step exactly as one ``SyncVectorEnv``
of all the envs (``test/test_rollout_workers.py``).
"""

from __future__ import annotations

import multiprocessing
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

EnvFactory = Callable[[], gym.Env]
BACKENDS = ("local", "ray", "inline")


class EnvWorker:
    """A worker's envs, one ``SyncVectorEnv`` per group; what a worker process or Ray actor
    holds."""

    def __init__(self, env_fns_by_group: Sequence[Sequence[EnvFactory]]) -> None:
        self.groups = [SyncVectorEnv(list(fns), autoreset_mode=AutoresetMode.SAME_STEP)
                       for fns in env_fns_by_group]
        self._obs: list = [None] * len(self.groups)  # each group's latest observations
        self._policy = None
        self._sampler = None

    def spaces(self) -> tuple[gym.Space, gym.Space]:
        return self.groups[0].single_observation_space, self.groups[0].single_action_space

    def reset(self, seeds: Sequence[int | None], options: dict | None) -> list:
        """Reset every group, group ``g`` from ``seeds[g]`` (its first env's seed)."""
        out = [envs.reset(seed=seed, options=options) for envs, seed in zip(self.groups, seeds)]
        self._obs = [o for o, _ in out]
        return out

    def step(self, group: int, actions: np.ndarray) -> tuple:
        result = self.groups[group].step(actions)
        self._obs[group] = result[0]
        return result

    def rollout(self, num_steps: int, policy: dict, seed: int | None) -> dict:
        """``num_steps`` steps of this worker's envs (all groups as one batch) on ``policy``
        (an :class:`~bvr_nodes.core.flight.policy.ActorCritic` state_dict), sampling with this
        worker's own generator (re-seeded with ``seed`` unless None): what the learner's loop
        records per step, as arrays ``[step, env, ...]`` and a list of per-step infos.

        The action is drawn as ``ActorCritic.action_and_value`` draws it (a Gaussian of the
        policy's mean and log-std, ``torch.normal``), from a generator of its own so that a
        worker's draws do not depend on which process it shares (``inline``)."""
        import torch
        from torch.distributions import Normal

        from bvr_nodes.core.flight.policy import ActorCritic

        torch.set_num_threads(1)  # one small MLP per step; the workers fill the cores
        if self._policy is None:
            # Its random init is overwritten at once; fork_rng keeps it from drawing on the
            # process's generator, which the learner's minibatches use when inline.
            with torch.random.fork_rng(devices=[]):
                self._policy = ActorCritic(hidden=policy["critic.0.weight"].shape[0])
        self._policy.load_state_dict(policy)
        if seed is not None or self._sampler is None:
            self._sampler = torch.Generator().manual_seed(0 if seed is None else seed)
        agent, envs = self._policy, self.groups
        rec: dict[str, list] = {k: [] for k in ("obs", "action", "logp", "value", "next_obs",
                                                "reward", "term", "trunc", "final_value",
                                                "infos")}
        for _ in range(num_steps):
            obs = torch.as_tensor(np.concatenate(self._obs), dtype=torch.float32)
            with torch.no_grad():
                mean = agent.actor_mean(obs)
                std = agent.actor_logstd.expand_as(mean).exp()
                action = torch.normal(mean, std, generator=self._sampler)
                logp = Normal(mean, std).log_prob(action).sum(-1)
                value = agent.value(obs)
            bounds = np.cumsum([0] + [e.num_envs for e in envs])
            parts = [self.step(g, action[bounds[g]:bounds[g + 1]].numpy())
                     for g in range(len(envs))]
            next_obs, rew, term, trunc = (np.concatenate([p[j] for p in parts]) for j in range(4))
            info = join_infos([p[4] for p in parts], [e.num_envs for e in envs])
            final_value = np.zeros(len(trunc), dtype=np.float32)
            if np.any(trunc):  # bootstrapped by the learner: the value of the cut episode's end
                final_obs = np.stack([info["final_obs"][i] if trunc[i] else next_obs[i]
                                      for i in range(len(trunc))]).astype(np.float32)
                with torch.no_grad():
                    final_value = agent.value(torch.as_tensor(final_obs)).numpy() * trunc
            for k, v in (("obs", obs.numpy()), ("action", action.numpy()), ("logp", logp.numpy()),
                         ("value", value.numpy()), ("next_obs", next_obs), ("reward", rew),
                         ("term", term), ("trunc", trunc), ("final_value", final_value),
                         ("infos", info)):
                rec[k].append(v)
        return {k: (v if k == "infos" else np.stack(v)) for k, v in rec.items()}

    def call(self, name: str, args: tuple, kwargs: dict) -> list[tuple]:
        return [envs.call(name, *args, **kwargs) for envs in self.groups]

    def close(self) -> None:
        for envs in self.groups:
            envs.close()


def _serve(conn, env_fns_by_group: Sequence[Sequence[EnvFactory]]) -> None:
    """A local worker process: run :class:`EnvWorker` methods by name, in the order they come,
    until ``close``."""
    try:
        worker = EnvWorker(env_fns_by_group)
        conn.send(("ok", worker.spaces()))
    except Exception:  # noqa: BLE001 (sent to the learner, which raises it)
        conn.send(("error", traceback.format_exc()))
        return
    while True:
        method, args = conn.recv()
        try:
            conn.send(("ok", getattr(worker, method)(*args)))
        except Exception:  # noqa: BLE001
            conn.send(("error", traceback.format_exc()))
        if method == "close":
            return


class _LocalWorker:
    """Handle on one worker process: ``submit`` method calls, then collect each ``result`` in
    the same order."""

    def __init__(self, ctx, env_fns_by_group: Sequence[Sequence[EnvFactory]], index: int) -> None:
        self._conn, child = ctx.Pipe()
        self.index = index
        self.process = ctx.Process(target=_serve, args=(child, env_fns_by_group), daemon=True,
                                   name=f"rollout-worker-{index}")
        self.process.start()
        child.close()

    def submit(self, method: str, *args: Any) -> None:
        self._conn.send((method, args))

    def result(self) -> Any:
        try:
            status, value = self._conn.recv()
        except EOFError:
            raise RuntimeError(f"rollout worker {self.index} died (exit code "
                               f"{self.process.exitcode})") from None
        if status == "error":
            raise RuntimeError(f"rollout worker {self.index} failed:\n{value}")
        return value

    def kill(self) -> None:
        self._conn.close()
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()


class _RayWorker:
    """Handle on one Ray actor holding an :class:`EnvWorker` (an actor runs one caller's calls
    in the order they were made)."""

    def __init__(self, actor_class, env_fns_by_group: Sequence[Sequence[EnvFactory]],
                 index: int) -> None:
        self.index = index
        self.actor = actor_class.remote(env_fns_by_group)
        self._refs = deque([self.actor.spaces.remote()])

    def submit(self, method: str, *args: Any) -> None:
        self._refs.append(getattr(self.actor, method).remote(*args))

    def result(self) -> Any:
        import ray

        return ray.get(self._refs.popleft())

    def kill(self) -> None:
        import ray

        ray.kill(self.actor)


class _InlineWorker:
    """An :class:`EnvWorker` in this process: a call runs when its result is collected."""

    def __init__(self, env_fns_by_group: Sequence[Sequence[EnvFactory]], index: int) -> None:
        self.index = index
        self.worker = EnvWorker(env_fns_by_group)
        self._calls: deque = deque([("spaces", ())])

    def submit(self, method: str, *args: Any) -> None:
        self._calls.append((method, args))

    def result(self) -> Any:
        method, args = self._calls.popleft()
        return getattr(self.worker, method)(*args)

    def kill(self) -> None:
        pass


def init_ray(address: str, num_cpus: int) -> bool:
    """Connect to Ray at ``address`` (empty: start a local Ray of ``num_cpus`` CPUs).

    Returns whether this call started it (then the caller shuts it down). ``ImportError`` names
    the requirements file when Ray is not installed.
    """
    try:
        import ray
    except ImportError as exc:
        raise ImportError("--ray needs Ray: pip install -r requirements-ray.txt") from exc
    if ray.is_initialized():
        return False
    if address:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    else:
        ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
    return True


class WorkerVectorEnv(gym.vector.VectorEnv):
    """``len(env_fns)`` environments stepped by ``workers`` workers in ``groups`` groups
    (module docstring).

    ``env_fns`` are numbered group by group; each group's share is split over the workers in
    order, as evenly as it goes. Each must pickle (a module-level function or a
    ``functools.partial`` of a class). ``backend='ray'`` needs Ray initialised
    (:func:`init_ray`).
    """

    def __init__(self, env_fns: Sequence[EnvFactory], workers: int = 2,
                 backend: str = "local", groups: int = 1) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        n = len(env_fns)
        if groups < 1 or n % groups:
            raise ValueError(f"{n} envs do not split into {groups} equal groups")
        if not 1 <= workers <= n // groups:
            raise ValueError(f"workers must lie in [1, {n // groups}] (one env of each group "
                             f"each at least), got {workers}")
        self.num_envs = n
        size = n // groups
        #: group g's envs are [g * size, (g + 1) * size): ``step_wait(g)`` returns them
        self.group_slices = [slice(g * size, (g + 1) * size) for g in range(groups)]
        # _shares[w][g]: the slice of group g's envs (numbered within the group) worker w holds
        self._shares = [[slice(int(c[0]), int(c[-1]) + 1) for _ in range(groups)]
                        for c in np.array_split(np.arange(size), workers)]
        fns = [[list(env_fns[g * size:(g + 1) * size][share[g]]) for g in range(groups)]
               for share in self._shares]
        if backend == "local":
            ctx = multiprocessing.get_context("forkserver")
            self._workers: list = [_LocalWorker(ctx, f, i) for i, f in enumerate(fns)]
        elif backend == "ray":
            import ray

            actor_class = ray.remote(num_cpus=1)(EnvWorker)
            self._workers = [_RayWorker(actor_class, f, i) for i, f in enumerate(fns)]
        else:
            self._workers = [_InlineWorker(f, i) for i, f in enumerate(fns)]
        try:
            spaces = [w.result() for w in self._workers]
        except BaseException:
            self._kill()
            raise
        self.single_observation_space, self.single_action_space = spaces[0]
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
        self.backend = backend
        self.closed = False

    @property
    def groups(self) -> int:
        return len(self.group_slices)

    def _gather(self) -> list:
        """The next result of every worker, in worker order."""
        return [w.result() for w in self._workers]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        for w, share in zip(self._workers, self._shares):
            w.submit("reset", [None if seed is None else seed + g.start + s.start
                               for g, s in zip(self.group_slices, share)], options)
        per_worker = self._gather()
        parts = [[r[g] for r in per_worker] for g in range(self.groups)]
        obs = np.concatenate([o for part in parts for o, _ in part])
        return obs, join_infos([i for part in parts for _, i in part], self._sizes_all())

    def step_async(self, group: int, actions) -> None:
        """Send group ``group``'s actions (``num_envs / groups`` rows) to the workers."""
        actions = np.asarray(actions)
        for w, share in zip(self._workers, self._shares):
            w.submit("step", group, actions[share[group]])

    def step_wait(self, group: int) -> tuple:
        """Group ``group``'s step results, (obs, rewards, terminations, truncations, infos), in
        the order the groups were sent."""
        results = self._gather()
        obs, rew, term, trunc = (np.concatenate([r[j] for r in results]) for j in range(4))
        return obs, rew, term, trunc, join_infos([r[4] for r in results], self._sizes(group))

    def step(self, actions):
        actions = np.asarray(actions)
        for g, sl in enumerate(self.group_slices):
            self.step_async(g, actions[sl])
        parts = [self.step_wait(g) for g in range(self.groups)]
        return join_steps(parts)

    def rollout(self, num_steps: int, policy: dict, seed: int | None = None) -> dict:
        """Every worker's :meth:`EnvWorker.rollout` at once (worker ``w`` re-seeded with
        ``seed + w`` unless None), joined in env order: arrays ``[step, env, ...]`` and the
        per-step infos. Needs one group: the workers then wait for nothing in a rollout."""
        if self.groups != 1:
            raise ValueError("rollout needs the envs in one group")
        for i, w in enumerate(self._workers):
            w.submit("rollout", num_steps, policy, None if seed is None else seed + i)
        parts = self._gather()
        out = {k: np.concatenate([p[k] for p in parts], axis=1)
               for k in parts[0] if k != "infos"}
        out["infos"] = [join_infos([p["infos"][t] for p in parts], self._sizes(0))
                        for t in range(num_steps)]
        return out

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        for w in self._workers:
            w.submit("call", name, args, kwargs)
        per_worker = self._gather()
        return tuple(v for g in range(self.groups) for r in per_worker for v in r[g])

    def _sizes(self, group: int) -> list[int]:
        return [share[group].stop - share[group].start for share in self._shares]

    def _sizes_all(self) -> list[int]:
        return [n for g in range(self.groups) for n in self._sizes(g)]

    def close_extras(self, **kwargs: Any) -> None:
        try:
            for w in self._workers:
                w.submit("close")
            self._gather()
        finally:
            self._kill()

    def _kill(self) -> None:
        for w in self._workers:
            w.kill()


def join_steps(parts: Sequence[tuple]) -> tuple:
    """One step's results from its groups' (``step_wait``), in group order."""
    obs, rew, term, trunc = (np.concatenate([p[j] for p in parts]) for j in range(4))
    return obs, rew, term, trunc, join_infos([p[4] for p in parts],
                                             [len(p[1]) for p in parts])


def join_infos(infos: Sequence[dict], sizes: Sequence[int]) -> dict:
    """One vector info dict from the workers' (as a ``SyncVectorEnv`` over all envs builds it).

    Each key's array is the workers' arrays end to end, its ``_key`` mask likewise; a worker
    without the key contributes zeros (``None`` for object arrays) and a False mask.
    """
    every = dict.fromkeys(k for info in infos for k in info)
    keys = [k for k in every if not (k.startswith("_") and k[1:] in every)]
    out: dict = {}
    for key in keys:
        parts = [info.get(key) for info in infos]
        if any(isinstance(p, dict) for p in parts):
            out[key] = join_infos([p or {} for p in parts], sizes)
        else:
            template = next(p for p in parts if p is not None)
            out[key] = np.concatenate([p if p is not None else _blank(template, n)
                                       for p, n in zip(parts, sizes)])
        out[f"_{key}"] = np.concatenate([info.get(f"_{key}", np.zeros(n, dtype=np.bool_))
                                         for info, n in zip(infos, sizes)])
    return out


def _blank(template: np.ndarray, n: int) -> np.ndarray:
    if template.dtype == object:
        return np.full(n, None, dtype=object)
    return np.zeros((n, *template.shape[1:]), dtype=template.dtype)
