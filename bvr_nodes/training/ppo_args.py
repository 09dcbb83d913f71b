"""The PPO trainer's settings: :class:`Args` (every hyperparameter, one field a ``bvr-train-actor``
flag, the paper's Table 2 defaults) and the env task they make (:func:`env_config`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from bvr_nodes.training.env import VARIANTS, EnvConfig


@dataclass
class Args:
    """Hyperparameters; defaults are the paper's Table 2 where it gives one."""

    variant: str = "php_row"
    """task variant: php_row | ppo | no_php | full_roll | no_roll (see training.env.VARIANTS)"""
    total_timesteps: int = 5_000_000
    """environment steps over all envs"""
    seed: int = 1
    num_envs: int = 2
    """parallel environments (Table 2: env-num 2); with --vector workers each worker steps
    num_envs / workers of them and the policy runs once per step on all of them"""
    vector: str = "workers"
    """workers: --workers processes (or Ray actors), several envs each (training.vector);
    inline: the same envs, groups and order in this process (learns bit for bit as workers);
    async: gymnasium's AsyncVectorEnv, one subprocess per env; sync: all envs in this process"""
    workers: int = 2
    """rollout workers of --vector workers (at most --num-envs); one per core is the fastest"""
    worker_policy: bool = True
    """--vector workers / inline: each worker runs a copy of the policy (sent every update) on
    its envs and sends back whole rollouts, instead of the learner running it every step"""
    rollout_groups: int = 0
    """--vector workers / inline with --no-worker-policy: the envs step in this many groups,
    the policy running on one group while the workers step another (1: all at once); 0: 2
    where every worker then holds an env of each group, else 1"""
    ray: bool = False
    """run the rollout workers as Ray actors (one CPU each) instead of local processes; the
    learner stays this process (needs requirements-ray.txt)"""
    ray_address: str = ""
    """with --ray: the cluster to join (as ray.init's address: auto, host:6379 or
    ray://host:10001); empty: start a local Ray of --workers CPUs"""
    buffer_size: int = 5000
    """steps per rollout over all envs (Table 2: buffer-size 5000)"""
    minibatch_size: int = 2000
    update_epochs: int = 4
    learning_rate: float = 3e-4
    anneal_lr: bool = True
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_coef: float = 0.2
    ent_coef: float = 0.001
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    hidden: int = 128
    init_logstd: float = 0.0
    """initial log standard deviation of the Gaussian policy (the paper gives none)"""
    normalize_reward: bool = True
    out_dir: str = "runs"
    run_name: str = ""
    """default: <variant>__seed<seed>"""
    curriculum_frac: float = 0.4
    """fraction of total_timesteps over which the target-change difficulty rises from 0 to 1
    (heading ±30° → ±180°, altitude ±100 → ±2000 m, speed ±10 → ±120 m/s; 0 disables)"""
    stop_at_step: int = 0
    """end the run (checkpoint and actor saved) once this many steps are done, keeping the
    schedule of --total-timesteps (0: run to the end); how a phase of the shipped recipe that
    was taken from the middle of a run is reproduced"""
    checkpoint_every: int = 10
    """updates between checkpoints"""
    torch_threads: int = 1
    init_actor: str = ""
    """actor file to start the policy mean from (e.g. the phase before, as
    scripts/train_shipped_actor.sh does); its log-std is reset to --init-logstd, its critic is
    not used"""
    critic_warmup_updates: int = 0
    """first updates that train the critic only (the policy stays as initialised)"""
    heading_shaping: float = 0.0
    """weight w of the potential-based heading shaping term (0: the paper's reward only;
    see training.env and the README's deviations)"""
    altitude_shaping: float = 0.0
    """weight per km of altitude error of the potential-based altitude shaping term (0: off)"""
    altitude_penalty: float = 0.0
    """weight per km of the per-step altitude error penalty (0: the paper's reward only)"""
    speed_penalty: float = 0.0
    """weight per 100 m/s of the per-step speed error penalty (0: the paper's reward only)"""
    heading_penalty: float = 0.0
    """weight per π rad of the per-step heading error penalty (0: the paper's reward only)"""
    nonnegative_penalties: bool = False
    """add the per-step penalties' bound back every step (training.env): flying on is never
    worth less than being terminated"""
    init_speed_min: float = 200.0
    """lowest start speed in m/s (up to 340); below 200 the actor meets the slow, energy-depleted
    states a sustained turn leaves it in, and learns to recover from them"""
    init_fuel: str = ""
    """start fuel range "low,high" as fractions of the internal tanks (empty: JSBSim's own load,
    3,000 of the F-16's 6,972 lb; the mass then spans every load a sortie flies through)"""
    dh_scale_m: float = 1000.0
    """scale of the observed altitude error (core.observation); an --init-actor trained with
    another scale has its first layer's dh column rescaled so that it flies as before"""
    segment_mix: str = "1,0,0"
    """probabilities of the step, waypoint and orbit target segments (training.env; 1,0,0 is
    the paper's task)"""
    orbit_polls: int = 1
    """how many poll periods (250 steps each) an orbit segment lasts (training.env)"""

    recipe: str = ""
    """run this recipe file's phases end to end instead of one run (training.recipe); flags
    given with it override every phase, --out-dir names the recipe's folder"""

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ValueError(f"--variant must be one of {sorted(VARIANTS)}, got {self.variant!r}")
        if self.buffer_size % self.num_envs:
            raise ValueError("--buffer-size must be a multiple of --num-envs")
        if self.vector not in ("workers", "inline", "async", "sync"):
            raise ValueError(f"--vector must be workers, inline, async or sync, got "
                             f"{self.vector!r}")
        if self.vector in ("workers", "inline"):
            if not 1 <= self.workers <= self.num_envs:
                raise ValueError(f"--workers must lie in [1, --num-envs={self.num_envs}], "
                                 f"got {self.workers}")
            g = self.groups()
            if self.num_envs % g or self.num_envs // g < self.workers:
                raise ValueError(f"--rollout-groups {g}: --num-envs {self.num_envs} must split "
                                 f"into {g} equal groups of at least --workers {self.workers}")
        if (self.ray or self.ray_address) and self.vector != "workers":
            raise ValueError("--ray runs --vector workers, not --vector " + self.vector)
        if self.ray_address and not self.ray:
            raise ValueError("--ray-address is for --ray")
        try:
            mix = tuple(float(x) for x in self.segment_mix.split(","))
            EnvConfig(segment_mix=mix)
        except ValueError as exc:
            raise ValueError(f"--segment-mix {self.segment_mix!r}: {exc}") from None
        try:
            EnvConfig(init_fuel_fraction=self.fuel_range())
        except ValueError as exc:
            raise ValueError(f"--init-fuel {self.init_fuel!r}: {exc}") from None
        try:
            EnvConfig(orbit_polls=self.orbit_polls)
        except ValueError as exc:
            raise ValueError(f"--orbit-polls {self.orbit_polls!r}: {exc}") from None
        if not self.run_name:
            self.run_name = f"{self.variant}__seed{self.seed}"

    def fuel_range(self) -> tuple[float, float] | None:
        """``--init-fuel`` as a (low, high) range, or None for the model's own load."""
        if not self.init_fuel:
            return None
        parts = [float(x) for x in self.init_fuel.split(",")]
        if len(parts) != 2:
            raise ValueError("expected two fractions 'low,high'")
        return (parts[0], parts[1])

    def groups(self) -> int:
        """Env groups of ``--rollout-groups`` (its 0 resolved; 1 with --worker-policy)."""
        if self.worker_policy and self.vector in ("workers", "inline"):
            return 1
        if self.rollout_groups:
            return self.rollout_groups
        return 2 if self.num_envs % 2 == 0 and self.num_envs // 2 >= self.workers else 1

    @property
    def num_steps(self) -> int:
        return self.buffer_size // self.num_envs

    @property
    def num_updates(self) -> int:
        return max(1, self.total_timesteps // self.buffer_size)


def env_config(args: Args) -> EnvConfig:
    """The variant's task with the trainer's shaping weight and discount."""
    return dataclasses.replace(VARIANTS[args.variant], heading_shaping=args.heading_shaping,
                               altitude_shaping=args.altitude_shaping, shaping_gamma=args.gamma,
                               altitude_penalty=args.altitude_penalty, dh_scale_m=args.dh_scale_m,
                               speed_penalty=args.speed_penalty,
                               heading_penalty=args.heading_penalty,
                               nonnegative_penalties=args.nonnegative_penalties,
                               init_speed_mps=(args.init_speed_min,
                                               max(args.init_speed_min, 340.0)),
                               init_fuel_fraction=args.fuel_range(),
                               segment_mix=tuple(float(x) for x in args.segment_mix.split(",")),
                               orbit_polls=args.orbit_polls)
