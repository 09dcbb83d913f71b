"""Run independent jobs in local worker processes (the default) or as Ray tasks.

One implementation for every fan-out of the project that flies many rounds: the research
tactic teachers' iterations (``experiments/teachers/``) and the tournament
(:mod:`bvr_nodes.analysis.tournament`). Results come back in job order whatever the backend,
so a run is a pure function of its jobs.

| backend | when | processes |
| --- | --- | --- |
| in this process | ``workers <= 1`` and no Ray | 1 |
| ``multiprocessing`` spawn pool | ``workers > 1`` and no Ray | ``workers`` fresh interpreters (no inherited torch / JSBSim threads or state) |
| Ray | ``ray_address`` set (``local``: start a local Ray with ``workers`` CPUs) | Ray's workers, one CPU per task |
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

J = TypeVar("J")
R = TypeVar("R")


def single_thread_torch() -> None:
    """One torch thread per process: one small MLP per step gains nothing from threads, and
    several workers on few cores would fight over them (runner docstring)."""
    import torch  # only where the actor flies

    torch.set_num_threads(1)


def map_jobs(fn: Callable[[J], R], jobs: Sequence[J], workers: int = 1,
             ray_address: str | None = None,
             progress: Callable[[R], None] = lambda _r: None) -> list[R]:
    """``[fn(j) for j in jobs]`` on the backend of the module table, in job order.

    ``fn`` must be a module-level function (it travels to the workers by name); ``progress``
    is called in this process with each result as it arrives. ``ImportError`` if Ray is asked
    for but not installed (``pip install -r requirements-ray.txt``).
    """
    if ray_address:
        return _map_ray(fn, jobs, ray_address, workers, progress)
    if workers <= 1:
        out = []
        for j in jobs:
            out.append(fn(j))
            progress(out[-1])
        return out
    results: list[Any] = [None] * len(jobs)
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(workers) as pool:
        for i, res in enumerate(pool.imap(fn, jobs, chunksize=1)):
            results[i] = res
            progress(res)
    return results


def _map_ray(fn: Callable[[J], R], jobs: Sequence[J], address: str, workers: int,
             progress: Callable[[R], None]) -> list[R]:
    import ray  # optional: requirements-ray.txt

    started = not ray.is_initialized()
    if started:
        if address == "local":
            ray.init(num_cpus=max(workers, 1), include_dashboard=False,
                     log_to_driver=False, configure_logging=False)
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
    try:
        task = ray.remote(num_cpus=1)(fn)
        pending = {task.remote(j): i for i, j in enumerate(jobs)}
        results: list[Any] = [None] * len(jobs)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                results[i] = ray.get(ref)
                progress(results[i])
        return results
    finally:
        if started:
            ray.shutdown()
