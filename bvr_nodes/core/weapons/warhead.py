"""The warhead: the kill probability of a miss distance and the seeded draw that decides it."""

from __future__ import annotations

import numpy as np

from bvr_nodes.core.common.config import WeaponsConfig


def kill_probability(miss_distance_m: float, cfg: WeaponsConfig) -> float:
    """Probability that the warhead kills at a closest approach of ``miss_distance_m``.

    | miss distance | pk |
    | --- | --- |
    | <= ``lethal_radius_m`` | 1 |
    | between | falls linearly from 1 to 0 |
    | >= ``fuze_radius_m`` | 0 (the fuze does not function) |
    """
    if miss_distance_m <= cfg.lethal_radius_m:
        return 1.0
    if miss_distance_m >= cfg.fuze_radius_m:
        return 0.0
    return (cfg.fuze_radius_m - miss_distance_m) / (cfg.fuze_radius_m - cfg.lethal_radius_m)


def survival_draw(seed: int, missile_id: int) -> float:
    """The uniform draw in [0, 1) that decides a fuzed missile's kill (kill iff draw < pk).

    Seeded from the scenario seed and the missile id only, so that the outcome of a missile
    does not depend on how many other draws the run made before it (lockstep graph and
    in-process runner agree bit for bit, ``test/test_parity.py``).
    """
    return float(np.random.default_rng((seed, missile_id)).random())
