"""Shipped trained artifacts: actors (``<variant>.pt`` + ``.json``) and the tactics network.

| file | what |
| --- | --- |
| ``php_row.pt`` | PHP-ROW actor (default of ``actor_node``) |
| ``ppo.pt`` | plain PPO actor (no PHP, ROW ≡ 1), 2.0 M steps (README, "Trained actors") |
| ``full_roll.pt`` | PHP, full roll restriction (ROW ≡ 1), 2.0 M steps |
| ``no_roll.pt`` | PHP, no roll restriction (ROW ≡ 0), 2.0 M steps |
| ``tactics.bif`` / ``.xmlbif`` | fitted Bayesian tactic network (pgmpy; fitting and reference) |
| ``tactics.npz`` | the same network as numpy tables: what ``tactics_node`` and the runner load |

Each ``.json`` beside a model records steps, wall time, seed, config and evaluation figures.
"""

from __future__ import annotations

import os

MODELS_DIR = os.path.dirname(os.path.abspath(__file__))


def model_path(name: str) -> str:
    """Path of a shipped artifact by file name."""
    return os.path.join(MODELS_DIR, name)


def default_actor_path() -> str:
    return model_path("php_row.pt")
