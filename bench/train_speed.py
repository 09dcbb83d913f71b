"""Training throughput (env steps/s through the PPO loop) against the env's own stepping rate.

Side by side in one run, each measured on this machine now:

- **env alone**: one ``HeadingEnv`` on one core, stepped with small random actions (resets
  included), with phase 1's task (``php_row``, heading shaping 300): what one core simulates.
- **training, old settings**: ``bvr-train-actor`` as ``scripts/train_shipped_actor.sh`` runs it
  (``--num-envs 2 --vector sync --torch-threads 1``), rollouts and PPO updates.
- **training, new settings**: ``--vector workers --workers W --num-envs N`` (``training.vector``:
  W processes of N/W aircraft each, one batched forward pass per step), optionally on Ray.

Each training run keeps phase 1's schedule (``--total-timesteps 2000000``) and stops after
``--steps``; its rate is its steps over the loop's wall time (``progress.csv``: rollouts,
GAE, updates, logging, checkpoints; not the start-up). The figure of issue 29 is the new
settings' rate (target ≥ 3,000 steps/s on the 2-core machine) and its ratio to env alone.

    .venv/bin/python bench/train_speed.py [--steps 30000] [--num-envs 10] [--workers 2] [--ray]
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import tempfile
import time

import numpy as np

from bvr_nodes.training.env import HeadingEnv
from bvr_nodes.training.ppo import Args, env_config, train

PHASE1 = {"variant": "php_row", "total_timesteps": 2_000_000, "minibatch_size": 250,
          "init_logstd": -0.5, "heading_shaping": 300.0, "torch_threads": 1,
          "checkpoint_every": 10}


def env_steps_per_s(steps: int) -> float:
    env = HeadingEnv(env_config(Args(**PHASE1)))
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-0.2, 0.2, (steps, 4)).astype(np.float32)
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t)


def training_steps_per_s(steps: int, out_dir: str, name: str, **settings) -> tuple[float, float]:
    """(env steps/s of the loop, CPU seconds of this process and its children per wall second)."""
    cpu0 = _cpu_s()
    t = time.perf_counter()
    run_dir = train(Args(**PHASE1, stop_at_step=steps, out_dir=out_dir, run_name=name,
                         **settings))
    wall = time.perf_counter() - t
    with open(os.path.join(run_dir, "progress.csv"), encoding="utf-8") as fh:
        last = list(csv.DictReader(fh))[-1]
    return int(last["global_step"]) / float(last["wall_s"]), (_cpu_s() - cpu0) / wall


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # workers, once they have exited
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=30000, help="env steps of each training run")
    p.add_argument("--env-steps", type=int, default=10000, help="steps of the env-alone run")
    p.add_argument("--num-envs", type=int, default=10, help="envs of the new settings")
    p.add_argument("--workers", type=int, default=2, help="rollout workers of the new settings")
    p.add_argument("--ray", action="store_true", help="new settings' workers as Ray actors")
    p.add_argument("--skip-old", action="store_true", help="do not rerun the old settings")
    a = p.parse_args()
    env = env_steps_per_s(a.env_steps)
    new = {"num_envs": a.num_envs, "vector": "workers", "workers": a.workers, "ray": a.ray}
    with tempfile.TemporaryDirectory() as out:
        old_sps, old_cpu = (float("nan"),) * 2 if a.skip_old else training_steps_per_s(
            a.steps, out, "old", num_envs=2, vector="sync")
        new_sps, new_cpu = training_steps_per_s(a.steps, out, "new", **new)
    label = (f"--vector workers --workers {a.workers} --num-envs {a.num_envs}"
             + (" --ray" if a.ray else ""))
    print(f"env alone, one core:           {env:7.0f} steps/s")
    print(f"training, old settings:        {old_sps:7.0f} steps/s  ratio to env {old_sps / env:.2f}"
          f"  (--vector sync --num-envs 2; {old_cpu:.2f} cores busy)")
    print(f"training, new settings:        {new_sps:7.0f} steps/s  ratio to env {new_sps / env:.2f}"
          f"  ({label}; {new_cpu:.2f} cores busy)")
    print(f"new / old: {new_sps / old_sps:.2f}   target: new >= 3000 steps/s on 2 cores")


if __name__ == "__main__":
    main()
