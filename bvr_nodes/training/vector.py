"""Rollout workers that each step several environments: local processes or Ray actors.

The trainer's envs as one :class:`gymnasium.vector.VectorEnv` whose sub-environments are
spread over ``W`` workers, ``k`` per worker. Each worker holds a gymnasium
:class:`~gymnasium.vector.SyncVectorEnv` of its ``k`` envs, so autoreset (``SAME_STEP``),
``final_obs`` / ``final_info`` and the info masks are gymnasium's own; this module only carries
batches to and from the workers and joins them. The learner then runs the policy once per step
on all ``W·k`` observations (one batched forward pass), while the workers step their JSBSim
aircraft in parallel.

Why not :class:`~gymnasium.vector.AsyncVectorEnv`: it runs exactly one env per process, so the
per-step cost of a pipe round trip and of the learner's forward pass is paid per aircraft; a
``SyncVectorEnv`` nested in it collides with its info masks (``_key`` from both levels) and its
worker's autoreset, which expects scalar ``terminated``.

| backend | workers are | started by |
| --- | --- | --- |
| ``local`` (default) | ``multiprocessing`` forkserver processes (fresh interpreters: no inherited torch threads) | this process; closed with it |
| ``ray`` | Ray actors, one CPU each, anywhere in the cluster | ``ray.init(address)``: a local Ray of ``W`` CPUs when the address is empty |

Sub-environment ``i`` (counted over all workers) is seeded ``seed + i`` at a seeded reset, as
in ``SyncVectorEnv``, so ``W`` workers of ``k`` envs step exactly as one ``SyncVectorEnv`` of
``W·k`` (``test/test_rollout_workers.py``).
"""

from __future__ import annotations

import multiprocessing
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from gymnasium.vector.utils import batch_space

EnvFactory = Callable[[], gym.Env]
BACKENDS = ("local", "ray")


class EnvWorker:
    """``k`` environments in one ``SyncVectorEnv``; what a worker process or Ray actor holds."""

    def __init__(self, env_fns: Sequence[EnvFactory]) -> None:
        self.envs = SyncVectorEnv(list(env_fns), autoreset_mode=AutoresetMode.SAME_STEP)

    def spaces(self) -> tuple[gym.Space, gym.Space]:
        return self.envs.single_observation_space, self.envs.single_action_space

    def reset(self, seed: int | None, options: dict | None) -> tuple[np.ndarray, dict]:
        return self.envs.reset(seed=seed, options=options)

    def step(self, actions: np.ndarray) -> tuple:
        return self.envs.step(actions)

    def call(self, name: str, args: tuple, kwargs: dict) -> tuple:
        return self.envs.call(name, *args, **kwargs)

    def close(self) -> None:
        self.envs.close()


def _serve(conn, env_fns: Sequence[EnvFactory]) -> None:
    """A local worker process: run :class:`EnvWorker` methods by name until ``close``."""
    try:
        worker = EnvWorker(env_fns)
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
    """Handle on one worker process: ``submit`` a method call, then collect its ``result``."""

    def __init__(self, ctx, env_fns: Sequence[EnvFactory], index: int) -> None:
        self._conn, child = ctx.Pipe()
        self.index = index
        self.process = ctx.Process(target=_serve, args=(child, list(env_fns)), daemon=True,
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
    """Handle on one Ray actor holding an :class:`EnvWorker`."""

    def __init__(self, actor_class, env_fns: Sequence[EnvFactory], index: int) -> None:
        self.index = index
        self.actor = actor_class.remote(list(env_fns))
        self._ref = self.actor.spaces.remote()

    def submit(self, method: str, *args: Any) -> None:
        self._ref = getattr(self.actor, method).remote(*args)

    def result(self) -> Any:
        import ray

        return ray.get(self._ref)

    def kill(self) -> None:
        import ray

        ray.kill(self.actor)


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
    """``len(env_fns)`` environments stepped by ``workers`` workers (module docstring).

    ``env_fns`` are split over the workers in order, as evenly as they go; each must pickle
    (a module-level function or a ``functools.partial`` of a class). ``backend='ray'`` needs
    Ray initialised (:func:`init_ray`).
    """

    def __init__(self, env_fns: Sequence[EnvFactory], workers: int = 2,
                 backend: str = "local") -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        if not 1 <= workers <= len(env_fns):
            raise ValueError(f"workers must lie in [1, {len(env_fns)}] (one env each at least), "
                             f"got {workers}")
        self.num_envs = len(env_fns)
        chunks = np.array_split(np.arange(self.num_envs), workers)
        self._slices = [slice(int(c[0]), int(c[-1]) + 1) for c in chunks]
        if backend == "local":
            ctx = multiprocessing.get_context("forkserver")
            self._workers = [_LocalWorker(ctx, env_fns[s], i) for i, s in enumerate(self._slices)]
        else:
            import ray

            actor_class = ray.remote(num_cpus=1)(EnvWorker)
            self._workers = [_RayWorker(actor_class, env_fns[s], i)
                             for i, s in enumerate(self._slices)]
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

    def _all(self, method: str, per_worker_args: Sequence[tuple]) -> list:
        """Call ``method`` on every worker at once, then gather in worker order."""
        for w, args in zip(self._workers, per_worker_args):
            w.submit(method, *args)
        return [w.result() for w in self._workers]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        results = self._all("reset", [(None if seed is None else seed + s.start, options)
                                      for s in self._slices])
        obs = np.concatenate([r[0] for r in results])
        return obs, join_infos([r[1] for r in results], self._sizes())

    def step(self, actions):
        actions = np.asarray(actions)
        results = self._all("step", [(actions[s],) for s in self._slices])
        obs, rew, term, trunc = (np.concatenate([r[j] for r in results]) for j in range(4))
        return obs, rew, term, trunc, join_infos([r[4] for r in results], self._sizes())

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        return tuple(v for r in self._all("call", [(name, args, kwargs)] * len(self._workers))
                     for v in r)

    def _sizes(self) -> list[int]:
        return [s.stop - s.start for s in self._slices]

    def close_extras(self, **kwargs: Any) -> None:
        try:
            self._all("close", [()] * len(self._workers))
        finally:
            self._kill()

    def _kill(self) -> None:
        for w in self._workers:
            w.kill()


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
