"""Fuzzification of the situation (paper section 2.3.3): scores → discrete states.

The Bayesian network is discrete, so each continuous score is mapped to fuzzy sets with
Gaussian membership functions and each binary signal to Y/N with triangular ones. Two outputs:

- **hard states**: the set of largest membership (the network's full evidence);
- **membership degrees**: μ of every set (the network's soft / virtual evidence).

Unknown input (NaN, e.g. no radar track) gives ``None``: no evidence, never a state.

Gaussian sets: μ(x) = exp(−(x − c)² / (2σ²)). The outer sets of each variable are *shoulders*
(μ = 1 beyond their centre), the usual closure of a fuzzy partition, so that a saturated score
(S_H = 1) is fully "P" instead of drifting towards zero membership of every set. Neighbouring
sets share σ, so the hard-state boundary is the midpoint of their centres, where both
memberships are about 0.5 (σ ≈ half the centre spacing / 1.18).

| variable | meaning | set | shape | centre c | σ | hard boundary (physical) |
| --- | --- | --- | --- | --- | --- | --- |
| S_A | angle advantage (situation) | P | right shoulder | +1.0 | 0.4 | S_A > +0.5 (offensive: abs φA + abs φT < 90°) |
| | | Z | Gaussian | 0.0 | 0.4 | |
| | | N | left shoulder | −1.0 | 0.4 | S_A < −0.5 (defensive: abs φA + abs φT > 270°) |
| S_H | ΔH / 10 km | P | right shoulder | +0.2 | 0.08 | S_H > +0.1 (target ≥ 1000 m above) |
| | | Z | Gaussian | 0.0 | 0.08 | |
| | | N | left shoulder | −0.2 | 0.08 | S_H < −0.1 (target ≥ 1000 m below) |
| S_V | (VT − VA) / 340 | P | right shoulder | +0.2 | 0.08 | S_V > +0.1 (target ≥ 34 m/s faster) |
| | | Z | Gaussian | 0.0 | 0.08 | |
| | | N | left shoulder | −0.2 | 0.08 | S_V < −0.1 (target ≥ 34 m/s slower) |
| S_D | ΔD / 100 km | L | right shoulder | 0.6 | 0.17 | S_D > 0.4 (range > 40 km) |
| | | S | left shoulder | 0.2 | 0.17 | S_D ≤ 0.4 |

Why these centres: the paper gives none. |ΔH| and |VT − VA| rarely exceed 3 km and 100 m/s, so
centres at ±1 would leave everything "Z"; the boundaries are set where the tactic changes
(1000 m of height, Mach 0.1 of speed, 40 km ≈ the AIM-120-class launch range at medium
altitude, a quarter of the angle-advantage span).

Binary signals W, S, G, F, L (the paper's list "W, S, G, V, F" has V for L) and C (contact, a
tenth parent that is not the paper's: :mod:`~bvr_nodes.core.sensing.situation`, deviations),
and the threat parents T (a shot believed in the air) and K (a launch known), of which a
network has at most one (the eleven-parent layouts):

| set | shape | μ(x) | hard state |
| --- | --- | --- | --- |
| Y | triangle, peak at 1, feet at 0 and 2 | clip(x, 0, 1) | Y if x ≥ 0.5 |
| N | triangle, peak at 0, feet at −1 and 1 | clip(1 − x, 0, 1) | N otherwise |
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from bvr_nodes.core.sensing.situation import Situation

#: What S_A is (:func:`bvr_nodes.core.sensing.situation.angle_advantage`), recorded with a network.
S_A_DEFINITION = "angle_advantage"

#: Network variables in canonical order: the four scores, then the binaries (C, then the
#: threat parents T and K last).
SCORE_VARIABLES: tuple[str, ...] = ("S_A", "S_H", "S_V", "S_D")
BINARY_VARIABLES: tuple[str, ...] = ("W", "S", "G", "F", "L", "C", "T", "K")
#: Every variable a network may have, in canonical order.
ALL_VARIABLES: tuple[str, ...] = SCORE_VARIABLES + BINARY_VARIABLES
#: The ten parents with contact C (no threat parent).
VARIABLES: tuple[str, ...] = ALL_VARIABLES[:10]
#: The paper's nine parents (no C, no threat parent).
PAPER_VARIABLES: tuple[str, ...] = VARIABLES[:-1]
#: The eleven parents with the threat parent T (the shot belief, :mod:`~bvr_nodes.core.sensing.threat`).
THREAT_VARIABLES: tuple[str, ...] = (*VARIABLES, "T")
#: The eleven parents with the launch parent K (a launch known: indicated, or a heard seeker).
LAUNCH_VARIABLES: tuple[str, ...] = (*VARIABLES, "K")

#: Situation field feeding each network variable.
SOURCE_FIELD: dict[str, str] = {
    "S_A": "s_a", "S_H": "s_h", "S_V": "s_v", "S_D": "s_d",
    "W": "w_missile_warning", "S": "s_radar_track", "G": "g_datalink_guidance",
    "F": "f_inside_area", "L": "l_launch_cue", "C": "c_contact", "T": "t_threat",
    "K": "k_launch_known",
}

_BINARY = frozenset(BINARY_VARIABLES)

YES, NO = "Y", "N"
BINARY_STATES: tuple[str, ...] = (YES, NO)


@dataclass(frozen=True, slots=True)
class GaussianSet:
    """One Gaussian fuzzy set; ``shoulder`` −1 / +1 makes μ = 1 left / right of the centre."""

    name: str
    centre: float
    sigma: float
    shoulder: int = 0

    def degree(self, x: float) -> float:
        if (self.shoulder < 0 and x <= self.centre) or (self.shoulder > 0 and x >= self.centre):
            return 1.0
        d = (x - self.centre) / self.sigma
        return math.exp(-0.5 * d * d)


#: The fuzzy partitions of the module table, states in the network's order.
SCORE_SETS: dict[str, tuple[GaussianSet, ...]] = {
    "S_A": (GaussianSet("P", 1.0, 0.4, +1), GaussianSet("Z", 0.0, 0.4),
            GaussianSet("N", -1.0, 0.4, -1)),
    "S_H": (GaussianSet("P", 0.2, 0.08, +1), GaussianSet("Z", 0.0, 0.08),
            GaussianSet("N", -0.2, 0.08, -1)),
    "S_V": (GaussianSet("P", 0.2, 0.08, +1), GaussianSet("Z", 0.0, 0.08),
            GaussianSet("N", -0.2, 0.08, -1)),
    "S_D": (GaussianSet("L", 0.6, 0.17, +1), GaussianSet("S", 0.2, 0.17, -1)),
}

#: States of every network variable, in the order the network and the fast path use.
STATES: dict[str, tuple[str, ...]] = {
    **{v: tuple(s.name for s in sets) for v, sets in SCORE_SETS.items()},
    **{v: BINARY_STATES for v in BINARY_VARIABLES},
}


def score_degrees(variable: str, x: float) -> dict[str, float] | None:
    """Membership degree of every set of score ``variable`` at ``x``; ``None`` for NaN."""
    if math.isnan(x):
        return None
    return {s.name: s.degree(x) for s in SCORE_SETS[variable]}


def binary_degrees(x: float) -> dict[str, float] | None:
    """Triangular Y/N degrees of a binary signal; ``None`` for NaN."""
    if math.isnan(x):
        return None
    return {YES: min(1.0, max(0.0, x)), NO: min(1.0, max(0.0, 1.0 - x))}


def score_state(variable: str, x: float) -> str | None:
    """Hard state (largest membership; ties → the first set) of score ``variable``."""
    if math.isnan(x):
        return None
    best, best_mu = "", -1.0
    for s in SCORE_SETS[variable]:
        mu = s.degree(x)
        if mu > best_mu:
            best, best_mu = s.name, mu
    return best


def binary_state(x: float) -> str | None:
    """Hard Y/N state of a binary signal (Y for x ≥ 0.5); ``None`` for NaN."""
    if math.isnan(x):
        return None
    return YES if x >= 0.5 else NO


def degrees(variable: str, x: float) -> dict[str, float] | None:
    """Membership degrees of any network variable at ``x``."""
    return binary_degrees(x) if variable in _BINARY else score_degrees(variable, x)


def state(variable: str, x: float) -> str | None:
    """Hard state of any network variable at ``x``."""
    return binary_state(x) if variable in _BINARY else score_state(variable, x)


def values_of(situation: Situation) -> dict[str, float]:
    """The crisp input of every network variable, as floats (NaN = unknown); a radar track is
    a contact (C = 1 whenever S = 1, as the sensors report it, also for a hand-built
    situation)."""
    values = {v: float(getattr(situation, SOURCE_FIELD[v])) for v in ALL_VARIABLES}
    if situation.s_radar_track:
        values["C"] = 1.0
    return values


def hard_states(situation: Situation) -> dict[str, str | None]:
    """Hard state of every network variable (``None`` where the input is unknown)."""
    return {v: state(v, x) for v, x in values_of(situation).items()}


def membership_degrees(situation: Situation) -> dict[str, dict[str, float] | None]:
    """Membership degrees of every network variable (``None`` where the input is unknown)."""
    return {v: degrees(v, x) for v, x in values_of(situation).items()}


def known(states: Mapping[str, str | None]) -> dict[str, str]:
    """Drop the unknown entries (``None``) of a hard-state mapping: the evidence to query."""
    return {v: s for v, s in states.items() if s is not None}


def parameters() -> dict[str, list[dict[str, float | str | int]]]:
    """The fuzzy partitions as plain data (written into the network's metadata file)."""
    out: dict[str, list[dict[str, float | str | int]]] = {
        v: [{"state": s.name, "centre": s.centre, "sigma": s.sigma, "shoulder": s.shoulder}
            for s in sets] for v, sets in SCORE_SETS.items()}
    for v in BINARY_VARIABLES:
        out[v] = [{"state": YES, "shape": "triangle", "peak": 1.0},
                  {"state": NO, "shape": "triangle", "peak": 0.0}]
    # What each score measures is part of the partition: a network fitted when S_A was the
    # relative heading Δφ / 180° has the same sets but must not load (it would read aspect
    # as heading difference).
    out["S_A"] = [{**d, "score": S_A_DEFINITION} for d in out["S_A"]]
    return out
