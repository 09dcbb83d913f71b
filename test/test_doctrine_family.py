"""The parametric doctrine family: three disjoint sets, opponents that shoot early, real rounds.

| test | checks |
| --- | --- |
| sets | deterministic, disjoint, sized as documented; the first two of each set shoot first / straight back |
| seats | every member is a policy, a tournament seat and a doctrine; a wrong name is refused |
| round | a first-track shooter fires at its first track inside its cap, in a real JSBSim round against the expert, and the tournament table shows who fired first |
| tables | intervals clustered by geometry are wider than the independent ones when the two colour games agree |
"""

from __future__ import annotations

import dataclasses

import pytest

from bvr_nodes.analysis import tournament, tournament_tables
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import doctrine_family as fam
from bvr_nodes.core.tactics.doctrines import make_doctrine
from bvr_nodes.core.tactics.tactics import POLICIES, Tactician
from bvr_nodes.paths import share_path

pytestmark = [pytest.mark.unit, pytest.mark.slow]


def test_sets_are_deterministic_disjoint_and_lead_with_early_shooters():
    seen = set()
    for name, (_seed, n) in fam.SETS.items():
        members = fam.set_params(name)
        assert len(members) == n
        fam.set_params.cache_clear()
        assert fam.set_params(name) == members  # the same draw from the same seed
        assert not seen & set(members)
        seen |= set(members)
        first, back = members[0], members[1]
        assert first.shot == "first_track" and 30e3 <= first.shot_cap_m <= 45e3
        assert first.on_warning == "beam_drag" and first.crank_deg >= 40.0
        assert back.shoot_back and back.shot == "r_max"
    assert len(fam.MEMBERS) == sum(n for _, n in fam.SETS.values())


def test_every_member_is_a_policy_a_seat_and_a_doctrine():
    for name in fam.MEMBERS:
        assert name in POLICIES and name in tournament.SEATS
        d = make_doctrine(name)
        assert isinstance(d, fam.FamilyDoctrine) and d.params == fam.member_params(name)
        assert Tactician(name).doctrine.NAME == name
    with pytest.raises(ValueError, match="family"):
        make_doctrine("test-99")
    with pytest.raises(ValueError, match="policy"):
        Tactician("league-x")


def test_a_first_track_shooter_fires_first_in_a_real_round(tmp_path):
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    settings = tournament.Settings(base, 120.0, controller="pid")
    doc = tournament.tournament(["expert", "test-0"], 2, 11, settings, "default", tmp_path,
                                workers=1, progress=False)
    cap = fam.member_params("test-0").shot_cap_m
    for r in doc["rounds"]:
        shooter = [c for c, s in r["seats"].items() if s == "test-0"][0]
        own = [x for x in r["launches"] if x["aircraft"] == shooter]
        assert own, "the first-track shooter fired"
        first = min(r["launches"], key=lambda x: x["time_s"])
        # Its own shot inside the cap, or straight back at a shot of the expert's.
        assert own[0]["range_m"] <= cap or first["aircraft"] != shooter
    stats = tournament_tables.seat_stats(doc["rounds"], "test-0")
    assert stats.rounds == 2 and len(stats.first_shot) == 2
    table = (tmp_path / "table.md").read_text(encoding="utf-8")
    assert "fired first [95 %]" in table and "missiles fired / round" in table
    # The same run against itself: every paired difference is zero; a seat it lacks, an error.
    assert tournament.main(["compare", str(tmp_path), "test-0", str(tmp_path), "test-0"]) == 0
    effect = tournament_tables.paired_effect(doc["rounds"], "test-0", doc["rounds"], "test-0")
    assert effect["all"] == (2, 0.0, 0.0, 0.0) and effect["expert"][0] == 2
    assert tournament.main(["compare", str(tmp_path), "test-0", str(tmp_path), "bayes"]) == 2


def test_clustered_intervals_count_the_geometry_once():
    # Ten geometries; both colour games of each agree: 5 won twice, 5 lost twice.
    score = [1.0, 1.0] * 5 + [-1.0, -1.0] * 5
    seeds = [g for g in range(10) for _ in range(2)]
    mean, var = tournament_tables.clustered_mean(score, seeds)
    _, lo_iid, hi_iid = tournament_tables.net_score(10, 0, 10)
    assert mean == 0.0
    assert 1.96 * var ** 0.5 > hi_iid  # twice the variance: 10 units, not 20
    wins = [float(s > 0) for s in score]
    p, lo, hi = tournament_tables.clustered_rate(wins, seeds)
    lo_i, hi_i = tournament_tables.wilson(10, 20)
    assert p == 0.5 and lo < lo_i and hi > hi_i
    # Independent games (each geometry split) give back the plain Wilson interval.
    split = [1.0, 0.0] * 10
    p, lo, hi = tournament_tables.clustered_rate(split, seeds)
    assert (lo, hi) == pytest.approx(tournament_tables.wilson(10, 20))


def test_a_member_flies_its_notch_low():
    d = fam.FamilyDoctrine("x", params=dataclasses.replace(fam.member_params("league-3"),
                                                          on_warning="notch"))
    sit = Situation(w_missile_warning=True, missile_bearing_rad=0.0, own_heading_rad=0.1,
                    own_altitude_m=8000.0, own_east_m=0.0, own_north_m=0.0, time_s=1.0)
    d.observe(sit)
    sp = d.setpoint(d.choose(sit), sit)
    assert d.rule(sit) == 2 and sp.altitude_m == fam.NOTCH_ALTITUDE_M
    assert sp.heading_rad == pytest.approx(1.5707963, abs=1e-6)  # the beam nearer the nose
