"""Training-env throughput vs raw JSBSim 12-frame stepping, side by side in one run.

Raw: a bare ``FGFDMExec`` F-16 at 60 Hz, 12 ``run()`` calls per agent step, a constant command,
all JSBSim models on. ``Aircraft`` skips JSBSim's ground reactions in the air (a fifth to a
quarter of a frame; trajectories bit-identical), so the bench also prints raw JSBSim without
them: the env's ratio to that is a lower bound on its efficiency for the same JSBSim work (the
env's random-command flights cost ~15 % more per frame than raw's constant command).
Env: ``HeadingEnv.step`` with random actions, including resets (episodes end on PHP misses and
crashes, every ~215 steps; each reset re-initialises the FDM in place and trims it, the trim
being nearly all of it). Target: env ≥ 0.8 × raw.

    .venv/bin/python bench/env_speed.py [--steps 20000]
"""

from __future__ import annotations

import argparse
import time

import jsbsim
import numpy as np

from bvr_nodes.training.env import HeadingEnv


def raw_steps_per_s(steps: int, ground_reactions: bool = True) -> float:
    f = jsbsim.FGFDMExec(None)
    f.set_debug_level(0)
    f.load_model("f16")
    f.set_dt(1 / 60)
    f["ic/h-sl-ft"] = 20000
    f["ic/vt-fps"] = 984.0
    f.run_ic()
    f["propulsion/set-running"] = -1
    f["fcs/throttle-cmd-norm"] = 0.6
    f["simulation/models/FGGroundReactions/enabled"] = float(ground_reactions)
    t = time.perf_counter()
    for _ in range(steps):
        for _ in range(12):
            f.run()
    return steps / (time.perf_counter() - t)


def env_steps_per_s(steps: int) -> tuple[float, int, float]:
    """(steps/s including resets, resets, seconds spent in the resets)."""
    env = HeadingEnv()
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    actions = rng.uniform(-0.2, 0.2, (steps, 4)).astype(np.float32)
    resets, reset_s = 0, 0.0
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            t_reset = time.perf_counter()
            env.reset()
            reset_s += time.perf_counter() - t_reset
            resets += 1
    return steps / (time.perf_counter() - t), resets, reset_s


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    raws, raws_air, envs = [], [], []
    for _ in range(a.repeats):  # interleaved, so machine noise hits both alike
        raws.append(raw_steps_per_s(a.steps))
        raws_air.append(raw_steps_per_s(a.steps, ground_reactions=False))
        envs.append(env_steps_per_s(a.steps))
    raw, raw_air = max(raws), max(raws_air)
    env, resets, reset_s = max(envs)
    stepping = a.steps / (a.steps / env - reset_s)
    print(f"raw JSBSim 12-frame steps/s: {raw:8.0f}  (without ground reactions: {raw_air:.0f})")
    print(f"HeadingEnv steps/s:          {env:8.0f}  ({resets} resets in {a.steps} steps, "
          f"{1e3 * reset_s / max(1, resets):.1f} ms each: reset in place + trim)")
    print(f"ratio env/raw:               {env / raw:8.2f}  (target >= 0.8; "
          f"{env / raw_air:.2f} of raw without ground reactions)")
    print(f"  stepping alone (resets' time taken out): {stepping / raw:.2f} "
          f"({stepping / raw_air:.2f}); the resets are "
          f"{100 * reset_s * env / a.steps:.0f} % of the env's time")


if __name__ == "__main__":
    main()
