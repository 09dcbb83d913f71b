# The shipped PHP-ROW actor's training (bvr_nodes/models/php_row.pt), phase by phase: the ten
# runs that made it, with the settings each recorded (scripts/train_shipped_actor.sh is the
# same chain as shell commands). 10.7 M env steps.
#
#   .venv/bin/bvr-train-actor --recipe config/actor_recipe.yaml            # runs/php_row__seed1
#   .venv/bin/bvr-train-actor --recipe config/actor_recipe.yaml --seed 2   # a rerun, another seed
#
# Format (bvr_nodes/training/recipe.py): each phase changes the `args` it lists (bvr-train-actor
# flags with `_`) and keeps the rest from the phase before; `start` is scratch, continue (the
# previous checkpoint, its schedule now this phase's total_timesteps) or actor (the previous
# actor's policy mean, fresh critic and optimiser). The shipped actor was trained with
# num_envs 2 in one process (--vector sync); the recipe runs 20 aircraft on 2 worker processes,
# which changes the speed and the rollout's shape, not the PPO update (docs/training.md).
name: php_row
description: PHP-ROW heading/altitude/speed actor, the shipped php_row.pt's ten phases
evaluation_cases: 200
defaults:
  variant: php_row
  seed: 1
  num_envs: 20
  vector: workers
  workers: 2
  torch_threads: 1
  buffer_size: 5000
  minibatch_size: 250
  update_epochs: 4
  learning_rate: 0.0003
  anneal_lr: true
  gamma: 0.99
  gae_lambda: 0.95
  clip_coef: 0.2
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  hidden: 128
  normalize_reward: true
  checkpoint_every: 10
phases:
  - name: heading
    start: scratch
    why: turns first; the heading shaping gives the gradient the paper's narrow R_psi lacks
    args: {total_timesteps: 2000000, heading_shaping: 300.0, init_logstd: -0.5,
           curriculum_frac: 0.4}
  - name: altitude_shaping_100
    start: continue
    why: the altitude's shaping term, added once the turns are learned
    args: {total_timesteps: 3000000, altitude_shaping: 100.0, critic_warmup_updates: 0}
  - name: altitude_shaping_300
    start: continue
    why: the altitude's shaping term at the heading's weight
    args: {total_timesteps: 3600000, altitude_shaping: 300.0}
  - name: altitude_penalty_1
    start: actor
    why: a per-step altitude penalty, finer altitude error (250 m scale), moving targets
    args: {total_timesteps: 2000000, stop_at_step: 1200000, altitude_penalty: 1.0,
           critic_warmup_updates: 5, curriculum_frac: 0.0, dh_scale_m: 250.0,
           init_logstd: -1.6, segment_mix: "0.4,0.3,0.3"}
  - name: altitude_penalty_4
    start: actor
    why: altitude penalty 4 with a weaker heading shaping (100)
    args: {total_timesteps: 1500000, stop_at_step: 1200000, altitude_penalty: 4.0,
           heading_shaping: 100.0, learning_rate: 0.0002}
  - name: heading_shaping_300
    start: actor
    why: the heading shaping back at 300 under the altitude penalty
    args: {total_timesteps: 800000, stop_at_step: 400000, heading_shaping: 300.0,
           learning_rate: 0.0001}
  - name: speed_penalty_2
    start: actor
    why: a per-step speed penalty, so sustained turns stop bleeding speed
    args: {total_timesteps: 700000, stop_at_step: 0, speed_penalty: 2.0}
  - name: slow_starts
    start: actor
    why: starts from 120 m/s (slow, energy-depleted states) and speed penalty 4
    args: {total_timesteps: 1200000, init_speed_min: 120.0, speed_penalty: 4.0,
           heading_penalty: 0.0}
  - name: nonnegative_penalties
    start: actor
    why: the penalties' bound added back every step, so flying on beats being terminated
    args: {total_timesteps: 1200000, nonnegative_penalties: true}
  - name: long_orbits
    start: actor
    why: orbits of three polls, start fuel 70-100 %, heading penalty 1 (turn time priced)
    args: {total_timesteps: 1200000, orbit_polls: 3, init_fuel: "0.7,1.0", heading_penalty: 1.0}
