"""Regression test of the shipped PHP-ROW actor on a seeded subset of the evaluation set.

The subset is 10 of the 200 evaluation cases (every 20th: heading changes spread over ±180°),
each flown for one 250-step PHP window.

- No crash on the subset.
- At least 7 of 10 heading targets reached (|Δψ| ≤ 10° at the end of the window); the shipped
  actor reaches all 200 of the full set (README, "Trained actors"), so 7 leaves room for a
  retrained actor that is good but not perfect while still failing one that does not turn.
"""

import os

import pytest

from bvr_nodes.core.flight.policy import ActorController, load_actor
from bvr_nodes.models import default_actor_path
from bvr_nodes.training.evaluate import evaluate, make_cases

pytestmark = pytest.mark.unit

MIN_SUCCESS = 0.7


@pytest.fixture(scope="module")
def subset_result():
    assert os.path.isfile(default_actor_path()), default_actor_path()
    load_actor(default_actor_path())
    cases = make_cases(200, 2025)[::20]
    return evaluate(ActorController.from_file(default_actor_path()), cases)


def test_php_row_flies_the_subset_without_crash(subset_result):
    assert subset_result["crash_rate"] == 0.0, subset_result


def test_php_row_reaches_headings(subset_result):
    assert subset_result["success_rate"] >= MIN_SUCCESS, subset_result
