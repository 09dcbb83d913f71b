"""Offline training: Gymnasium env, PPO trainer, evaluation, expert dataset, BN fitting."""
