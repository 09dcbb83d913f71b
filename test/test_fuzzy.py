"""Fuzzification: Gaussian and triangular memberships, hard states, NaN → no evidence."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation

pytestmark = pytest.mark.unit


def test_gaussian_degrees_and_shoulders():
    mu = fuzzy.score_degrees("S_H", 0.2)
    assert mu["P"] == 1.0
    assert mu["Z"] == pytest.approx(math.exp(-0.5 * (0.2 / 0.08) ** 2))
    assert mu["N"] == pytest.approx(math.exp(-0.5 * (0.4 / 0.08) ** 2))
    # Shoulder: a saturated score is fully P, not a vanishing Gaussian tail.
    assert fuzzy.score_degrees("S_H", 1.0)["P"] == 1.0
    assert fuzzy.score_degrees("S_H", -1.0)["N"] == 1.0
    assert fuzzy.score_degrees("S_H", 0.0) == pytest.approx(
        {"P": math.exp(-3.125), "Z": 1.0, "N": math.exp(-3.125)})
    assert fuzzy.score_degrees("S_D", 0.0)["S"] == 1.0
    assert fuzzy.score_degrees("S_D", 0.95)["L"] == 1.0


@pytest.mark.parametrize(("variable", "x", "expected"), [
    ("S_H", 0.099, "Z"), ("S_H", 0.101, "P"), ("S_H", -0.101, "N"), ("S_H", -0.099, "Z"),
    ("S_V", 0.099, "Z"), ("S_V", 0.101, "P"), ("S_V", -0.5, "N"),
    ("S_A", 0.49, "Z"), ("S_A", 0.51, "P"), ("S_A", -0.51, "N"), ("S_A", -1.0, "N"),
    ("S_D", 0.39, "S"), ("S_D", 0.41, "L"), ("S_D", 1.0, "L"), ("S_D", 0.0, "S"),
])
def test_hard_state_boundaries_are_the_crossover_points(variable, x, expected):
    assert fuzzy.score_state(variable, x) == expected
    mu = fuzzy.score_degrees(variable, x)
    assert max(mu, key=mu.get) == expected


def test_degrees_lie_in_unit_interval():
    for v in fuzzy.SCORE_VARIABLES:
        for x in np.linspace(-1.0, 1.0, 101):
            mu = fuzzy.score_degrees(v, float(x))
            assert tuple(mu) == fuzzy.STATES[v]
            assert all(0.0 <= m <= 1.0 for m in mu.values())
            assert max(mu.values()) > 0.3  # the partition covers the whole range


def test_triangular_binaries():
    assert fuzzy.binary_degrees(1.0) == {"Y": 1.0, "N": 0.0}
    assert fuzzy.binary_degrees(0.0) == {"Y": 0.0, "N": 1.0}
    assert fuzzy.binary_degrees(0.25) == {"Y": 0.25, "N": 0.75}
    assert fuzzy.binary_state(0.5) == "Y" and fuzzy.binary_state(0.49) == "N"
    assert fuzzy.binary_state(True) == "Y" and fuzzy.binary_state(False) == "N"


def test_nan_gives_no_state_and_no_degrees():
    assert fuzzy.score_state("S_A", math.nan) is None
    assert fuzzy.score_degrees("S_A", math.nan) is None
    assert fuzzy.binary_state(math.nan) is None
    assert fuzzy.binary_degrees(math.nan) is None


def test_situation_without_track():
    s = Situation(w_missile_warning=True, s_radar_track=False, f_inside_area=True)
    states = fuzzy.hard_states(s)
    assert tuple(states) == fuzzy.ALL_VARIABLES
    assert all(states[v] is None for v in fuzzy.SCORE_VARIABLES)
    assert states["W"] == "Y" and states["S"] == "N" and states["F"] == "Y"
    assert fuzzy.known(states) == {"W": "Y", "S": "N", "G": "N", "F": "Y", "L": "N", "C": "N",
                                   "T": "N", "K": "N"}
    degrees = fuzzy.membership_degrees(s)
    assert degrees["S_A"] is None and degrees["W"] == {"Y": 1.0, "N": 0.0}


def test_situation_with_track():
    s = Situation(s_a=0.9, s_h=-0.3, s_v=0.0, s_d=0.2, s_radar_track=True, l_launch_cue=True)
    assert fuzzy.hard_states(s) == {"S_A": "P", "S_H": "N", "S_V": "Z", "S_D": "S", "W": "N",
                                    "S": "Y", "G": "N", "F": "Y", "L": "Y", "C": "Y", "T": "N",
                                    "K": "N"}


def test_parameters_are_plain_data():
    p = fuzzy.parameters()
    assert set(p) == set(fuzzy.ALL_VARIABLES)
    assert json.loads(json.dumps(p)) == p
    assert [d["state"] for d in p["S_D"]] == ["L", "S"]
