"""Training throughput (env steps/s through the PPO loop) against the env's own stepping rate.

Side by side in one run, each measured on this machine now:

- **env alone**: one ``HeadingEnv`` on one core, stepped with small random actions (resets
  included), with phase 1's task (``php_row``, heading shaping 300): what one core simulates.
- **training, the shipped actor's settings**: ``bvr-train-actor`` as ``scripts/train_shipped_actor.sh`` runs it
  (``--num-envs 2 --vector sync --torch-threads 1``), rollouts and PPO updates.
- **training, the recipe's settings**: ``--vector workers --workers W --num-envs N`` (``training.vector``:
  W processes of N/W aircraft each, each running the policy on its aircraft in one batched
  forward pass per step and sending whole rollouts), optionally on Ray.

Each training run keeps phase 1's schedule (``--total-timesteps 2000000``) and stops after
``--steps``; its rate is its steps over the loop's wall time (``progress.csv``: rollouts,
GAE, updates, logging, checkpoints; not the start-up). The figure of issue 29 is the recipe's
settings' rate (target ≥ 3,000 steps/s on the 2-core machine) and its ratio to env alone.

    .venv/bin/python bench/train_speed.py [--steps 30000] [--num-envs 20] [--workers 2] [--ray]
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import tempfile
import threading
import time

import numpy as np

from bvr_nodes.training.env import HeadingEnv
from bvr_nodes.training.ppo import Args, train
from bvr_nodes.training.ppo_args import env_config

PHASE1 = {"variant": "php_row", "total_timesteps": 2_000_000, "minibatch_size": 250,
          "init_logstd": -0.5, "heading_shaping": 300.0, "torch_threads": 1,
          "checkpoint_every": 10}


def env_steps_per_s(steps: int) -> tuple[float, float]:
    """(steps/s, CPU µs per step) of one env in this process."""
    env = HeadingEnv(env_config(Args(**PHASE1)))
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-0.2, 0.2, (steps, 4)).astype(np.float32)
    cpu = time.process_time()
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t), 1e6 * (time.process_time() - cpu) / steps


def training_steps_per_s(steps: int, out_dir: str, name: str,
                         **settings) -> tuple[float, float, float]:
    """(env steps/s, cores busy, CPU µs per env step) from the end of the first update to the
    end of the run: the start-up (imports, worker processes, JSBSim models) left out.

    CPU is this process's and its workers' (/proc, sampled every 0.2 s)."""
    progress = os.path.join(out_dir, name, "progress.csv")
    sampler = _DescendantCpu(progress)
    sampler.start()
    try:
        train(Args(**PHASE1, stop_at_step=steps, out_dir=out_dir, run_name=name, **settings))
    finally:
        sampler.stop()
    with open(progress, encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    first, last = rows[0], rows[-1]
    done = int(last["global_step"]) - int(first["global_step"])
    wall = float(last["wall_s"]) - float(first["wall_s"])
    cpu = sampler.cpu_s() - sampler.cpu_at_first_row
    return done / wall, cpu / (sampler.wall_at_end - sampler.wall_at_first_row), 1e6 * cpu / done


def _own_cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


class _DescendantCpu(threading.Thread):
    """CPU seconds of this process and its descendants (worker processes are the forkserver's
    children, so ``RUSAGE_CHILDREN`` never sees them): /proc sampled every 0.2 s, each
    process's last reading kept; also the CPU and time when ``progress`` gets its first row."""

    def __init__(self, progress: str) -> None:
        super().__init__(daemon=True)
        self._seen: dict[int, float] = {}
        self._halt = threading.Event()
        self._tick = os.sysconf("SC_CLK_TCK")
        self._progress = progress
        self.cpu_at_first_row = self.wall_at_first_row = self.wall_at_end = float("nan")

    def run(self) -> None:
        while not self._halt.wait(0.2):
            self._sample()
            if self.cpu_at_first_row != self.cpu_at_first_row and self._has_row():  # nan: not yet
                self.cpu_at_first_row, self.wall_at_first_row = self.cpu_s(), time.perf_counter()

    def _has_row(self) -> bool:
        try:
            with open(self._progress, encoding="utf-8") as fh:
                return sum(1 for _ in fh) >= 2
        except OSError:
            return False

    def stop(self) -> None:
        self._sample()
        self.wall_at_end = time.perf_counter()
        self._halt.set()
        self.join()

    def cpu_s(self) -> float:
        return _own_cpu_s() + sum(self._seen.values())

    def _sample(self) -> None:
        parent, cpu = {}, {}
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/stat", encoding="utf-8") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue  # exited meanwhile
            parent[int(entry)] = int(fields[1])
            cpu[int(entry)] = (int(fields[11]) + int(fields[12])) / self._tick
        me = os.getpid()
        for pid, seconds in cpu.items():
            p = parent.get(pid)
            while p and p != me:
                p = parent.get(p)
            if p == me:
                self._seen[pid] = seconds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=30000, help="env steps of each training run")
    p.add_argument("--env-steps", type=int, default=10000, help="steps of the env-alone run")
    p.add_argument("--num-envs", type=int, default=20, help="envs of the recipe's settings")
    p.add_argument("--workers", type=int, default=2, help="rollout workers of the recipe's settings")
    p.add_argument("--ray", action="store_true", help="the recipe's workers as Ray actors")
    p.add_argument("--no-worker-policy", dest="worker_policy", action="store_false",
                   help="the learner runs the policy each step (not the workers)")
    p.add_argument("--rollout-groups", type=int, default=0,
                   help="with --no-worker-policy: --rollout-groups (0: 2 where they fit)")
    p.add_argument("--skip-shipped", action="store_true",
                   help="do not measure the shipped actor's settings")
    a = p.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    env, env_us = env_steps_per_s(a.env_steps)
    recipe = {"num_envs": a.num_envs, "vector": "workers", "workers": a.workers, "ray": a.ray,
           "rollout_groups": a.rollout_groups, "worker_policy": a.worker_policy}
    with tempfile.TemporaryDirectory() as out:
        shipped = (float("nan"),) * 3 if a.skip_shipped else training_steps_per_s(
            a.steps, out, "shipped", num_envs=2, vector="sync")  # the loop before the workers
        sps, busy, us = training_steps_per_s(a.steps, out, "recipe", **recipe)
    label = (f"--vector workers --workers {a.workers} --num-envs {a.num_envs}"
             + (f" --no-worker-policy --rollout-groups {Args(**PHASE1, **recipe).groups()}"
                if not a.worker_policy else "") + (" --ray" if a.ray else ""))
    print(f"env alone, one core:      {env:7.0f} steps/s               CPU {env_us:4.0f} µs/step")
    print(f"training, shipped actor's: {shipped[0]:6.0f} steps/s  ratio {shipped[0] / env:.2f}  "
          f"CPU {shipped[2]:4.0f} µs/step, {shipped[1]:.2f} cores busy  "
          "(--vector sync --num-envs 2)")
    print(f"training, recipe's:       {sps:7.0f} steps/s  ratio {sps / env:.2f}  "
          f"CPU {us:4.0f} µs/step, {busy:.2f} cores busy  ({label})")
    print(f"recipe's / shipped actor's: {sps / shipped[0]:.2f}; target: the recipe's >= 3000 "
          f"steps/s on 2 cores, a ratio to env of {3000 / 4700:.2f} at the idle machine's 4,700")


if __name__ == "__main__":
    main()
