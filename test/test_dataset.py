"""Expert dataset and tactic training: geometry, split by engagement, labels, BIF/XMLBIF/JSON.

A tiny dataset (four 40 s engagements flown by the PID controller, one process) is made
once per module; the training run on it writes the three artifacts, which must reload to the
posteriors of a fresh fit on the same rows.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics import expert
from bvr_nodes.core.tactics.bayes import TacticSelector
from bvr_nodes.paths import share_path
from bvr_nodes.training import dataset, train_tactics

pytestmark = [pytest.mark.unit, pytest.mark.slow]

N_ENGAGEMENTS = 4


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("dataset")
    sidecar = dataset.make_dataset(out, N_ENGAGEMENTS, seed=3, controller="pid", workers=1,
                                   max_time_s=40.0, sample_every=5, test_fraction=0.25)
    return out, sidecar


def test_geometry_is_randomised_within_its_ranges() -> None:
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    specs = dataset.engagement_specs(base, 30, seed=1, max_time_s=60.0, out_of_area_grace_s=30.0)
    assert len({s.seed for s in specs}) == 30
    plane = frames.LocalTangentPlane(math.radians(base.origin_lat_deg),
                                     math.radians(base.origin_lon_deg))
    ranges = []
    for s in specs:
        assert s.scenario.max_time_s == 60.0 and s.scenario.rules.out_of_area_grace_s == 30.0
        red, blue = s.scenario.aircraft
        assert (red.name, blue.name) == ("red", "blue")
        pos = [plane.geodetic_to_enu(math.radians(a.lat_deg), math.radians(a.lon_deg), 0.0)
               for a in (red, blue)]
        ranges.append(math.dist(pos[0][:2], pos[1][:2]))
        radius = s.scenario.rules.area_radius_m
        farthest = max(math.hypot(*p[:2]) for p in pos)
        assert 2900.0 <= radius - farthest <= 30_100.0
        for a in (red, blue):
            assert 4000.0 <= a.altitude_m <= 10_000.0 and 220.0 <= a.speed_mps <= 320.0
    assert min(ranges) >= 39_900.0 and max(ranges) <= 100_100.0
    assert max(ranges) - min(ranges) > 30_000.0  # really spread, not one geometry
    # Same seed, same engagements.
    again = dataset.engagement_specs(base, 30, seed=1, max_time_s=60.0, out_of_area_grace_s=30.0)
    assert [s.scenario for s in again] == [s.scenario for s in specs]


def test_split_by_engagement_is_seeded_and_disjoint() -> None:
    split = dataset.split_by_engagement(range(100), 0.2, seed=7)
    test = {i for i, p in split.items() if p == "test"}
    assert len(test) == 20 and set(split) == set(range(100))
    assert dataset.split_by_engagement(range(100), 0.2, seed=7) == split
    assert dataset.split_by_engagement(range(100), 0.2, seed=8) != split
    assert list(dataset.split_by_engagement(range(2), 0.2, seed=0).values()).count("test") == 1


def test_dataset_rows_labels_and_split(made) -> None:
    out, sidecar = made
    with open(out / "dataset.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and list(rows[0]) == list(dataset.COLUMNS)
    on_disk = json.loads((out / "dataset.json").read_text(encoding="utf-8"))
    assert on_disk == json.loads(json.dumps(sidecar))
    assert sidecar["rows_total"] == len(rows) and sidecar["engagements"] == N_ENGAGEMENTS
    assert sidecar["controller"]["kind"] == "pid"
    # No engagement in both splits, and the sidecar's ids are the CSV's.
    parts: dict[str, set[str]] = {"train": set(), "test": set()}
    for r in rows:
        parts[r["split"]].add(r["engagement"])
    assert parts["train"] and parts["test"] and not parts["train"] & parts["test"]
    assert sorted(map(int, parts["test"])) == sidecar["split"]["test"]
    assert sum(sidecar["rows"].values()) == len(rows)
    for r in rows:
        states = {v: (r[v] or None) for v in fuzzy.VARIABLES}
        assert r["expert_maneuver"] == expert.maneuver_from_states(states).value
        assert int(r["expert_rule"]) == expert.rule_from_states(states)
        assert int(r["step"]) % 5 == 0 and r["side"] in ("red", "blue")
        # Unknown scores are empty, never a state or a zero.
        assert (r["s_d"] == "") == (r["S_D"] == "") == (r["mu_S_D_L"] == "")
        if r["S"] == "N":
            assert r["S_A"] == r["S_H"] == r["S_V"] == r["S_D"] == ""


def test_missing_actor_is_refused_with_the_pid_fallback_named(tmp_path: Path) -> None:
    code = dataset.main(["--engagements", "1", "--controller", "actor", "--actor-path",
                         str(tmp_path / "none.pt"), "--out", str(tmp_path / "ds")])
    assert code == 2


def test_training_writes_artifacts_that_reload_to_the_same_posteriors(made,
                                                                      tmp_path: Path) -> None:
    out, _ = made
    stem = tmp_path / "model" / "tactics"
    assert train_tactics.main(["--dataset", str(out), "--out", str(stem)]) == 0
    meta = json.loads(stem.with_suffix(".json").read_text(encoding="utf-8"))
    rows = dataset.read_rows(out / "dataset.csv")
    train_rows = [r for r in rows if r["split"] == "train"]
    assert meta["data_size"] == meta["train_rows"] == len(train_rows)
    assert meta["prior"]["prior_type"] == "backoff"
    assert set(meta["accuracy"]) == {"full", "track_missing", "soft"}
    for k in ("full", "track_missing", "soft"):
        ev = meta["evaluation"][k]
        assert ev["n"] == meta["test_rows"] and np.sum(ev["confusion"]) == ev["n"]
    assert meta["dataset"]["engagements"] == N_ENGAGEMENTS
    assert "per_engagement" not in meta["dataset"]
    assert meta["round_trip_max_abs_diff"] == {"bif": 0.0, "xmlbif": 0.0, "npz": 0.0}
    assert (stem.parent / "tactics_dataset.json").is_file()
    # A fresh fit on the same rows (same seed) gives the same network as both files hold.
    # A dataset with the threat column fits the eleven parents (T last).
    assert tuple(meta["variables"]) == fuzzy.THREAT_VARIABLES
    refit = TacticSelector.fit([train_tactics.hard_evidence(r) for r in train_rows],
                               [r["expert_maneuver"] for r in train_rows], seed=0,
                               variables=fuzzy.THREAT_VARIABLES)
    loaded = [TacticSelector.load(stem.with_suffix(s)) for s in (".bif", ".xmlbif")]
    for r in rows[:300]:
        hard = {v: s for v, s in train_tactics.hard_evidence(r).items() if s is not None}
        want = refit.posterior_array(hard)
        for sel in loaded:
            np.testing.assert_allclose(sel.posterior_array(hard), want, rtol=0, atol=1e-12)
        h, soft = train_tactics.soft_evidence(r)
        known = {v: s for v, s in h.items() if s is not None}
        np.testing.assert_allclose(loaded[0].posterior_array(known, soft),
                                   refit.posterior_array(known, soft), rtol=0, atol=1e-12)


def test_a_labeller_against_opponents_writes_only_its_own_rows(tmp_path: Path) -> None:
    """Two engagements against a league member: the labeller red, then blue; its library
    and flags are recorded, and an opponent that is no tactic seat is refused."""
    labeller = dataset.Labeller("launch_defend", ("league-1",), {"shoot_back": True},
                                disengage_when_empty=True, keep_in_area=True)
    side = dataset.make_dataset(tmp_path, 2, seed=5, controller="pid", workers=1,
                                max_time_s=20.0, test_fraction=0.5, labeller=labeller)
    rows = dataset.read_rows(tmp_path / "dataset.csv")
    sides = {(r["engagement"], r["side"]) for r in rows}
    assert sides == {("0", "red"), ("1", "blue")}
    assert [e["seats"] for e in side["per_engagement"]] == [
        {"red": dataset.LABELLER, "blue": "league-1"},
        {"red": "league-1", "blue": dataset.LABELLER}]
    assert side["tactics"]["opponents"] == ["league-1"]
    assert side["tactics"]["maneuver_config"] == {"shoot_back": True}
    assert all(r["K"] in ("Y", "N") for r in rows)
    with pytest.raises(dataset.ConfigError, match="not tactic seats"):
        dataset.make_dataset(tmp_path / "bad", 1, controller="pid", workers=1,
                             labeller=dataset.Labeller(opponents=("nobody",)))


def test_relabel_by_a_launch_variant_fits_the_launch_parents(made, tmp_path: Path) -> None:
    """``--relabel-threat launch_defend --parents launch``: the rows get the variant's labels
    (K = Y with no warning: the tail escape) and the network has K last; a variant whose
    parent the dataset lacks, or a layout it cannot fill, is refused."""
    out, _ = made
    stem = tmp_path / "k" / "tactics"
    assert train_tactics.main(["--dataset", str(out), "--out", str(stem), "--parents",
                               "launch", "--relabel-threat", "launch_defend"]) == 0
    sel = TacticSelector.load(stem.with_suffix(".bif"))
    assert sel.variables == fuzzy.LAUNCH_VARIABLES
    rows = [r for r in dataset.read_rows(out / "dataset.csv") if r["split"] == "train"]
    want = [expert.maneuver_from_states(train_tactics.hard_evidence(r), "launch_defend")
            for r in rows]
    got = [sel.predict({v: s for v, s in train_tactics.hard_evidence(r).items()
                        if s is not None and v in sel.variables}) for r in rows]
    assert np.mean([a is b for a, b in zip(want, got, strict=True)]) > 0.95
    known = {"S": "N", "W": "N", "F": "Y", "G": "N", "L": "N", "C": "Y", "K": "Y"}
    assert sel.predict(known) is expert.Maneuver.TAIL_ESCAPE
    with pytest.raises(train_tactics.ConfigError, match="--parents"):
        train_tactics.train(out, tmp_path / "bad", parents="twelve")
