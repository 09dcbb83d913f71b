"""Bayesian tactic selector: fit, full / partial / soft evidence, fast path == pgmpy, BIF I/O.

The network is fitted on expert-labelled synthetic situations (the real dataset comes from
simulated engagements and is built elsewhere).
"""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.bayes import MANEUVER_NODE, PriorConfig, TacticSelector
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, Maneuver

pytestmark = [pytest.mark.unit, pytest.mark.slow]

N_TRAIN = 6000


def labelled(n: int, seed: int) -> tuple[list[Situation], list[dict], list[str]]:
    rng = np.random.default_rng(seed)
    sits = [expert.synthetic_situation(rng) for _ in range(n)]
    return sits, bayes.evidence_rows(sits), [expert.choose(s).value for s in sits]


@pytest.fixture(scope="module")
def data():
    return labelled(N_TRAIN, seed=11)


@pytest.fixture(scope="module")
def selector(data) -> TacticSelector:
    _, rows, labels = data
    return TacticSelector.fit(rows, labels, seed=0)


@pytest.fixture(scope="module")
def probes() -> list[Situation]:
    rng = np.random.default_rng(99)
    return [expert.synthetic_situation(rng) for _ in range(40)]


def test_head_to_head_structure(selector):
    model = selector.model
    assert set(model.edges()) == {(v, MANEUVER_NODE) for v in fuzzy.VARIABLES}
    assert model.get_parents(MANEUVER_NODE) and not model.get_children(MANEUVER_NODE)
    cpd = model.get_cpds(MANEUVER_NODE)
    assert cpd.get_values().shape == (6, 3 ** 3 * 2 * 2 ** 6)
    assert set(cpd.state_names[MANEUVER_NODE]) == set(MANEUVER_NAMES)
    assert selector.metadata["data_size"] == N_TRAIN
    assert selector.metadata["prior"]["prior_type"] == "backoff"


def test_held_out_accuracy_against_the_expert(selector):
    _, rows, labels = labelled(3000, seed=12)
    report = selector.evaluate(rows, labels)
    assert report["accuracy"] >= 0.99
    assert all(r >= 0.97 for r in report["recall"].values())
    assert np.asarray(report["confusion"]).sum() == 3000


def test_incoming_missile_means_tail_escape(selector):
    # Full evidence: a missile on us while we also hold a shot and support a missile.
    s = Situation(s_a=-0.9, s_h=0.05, s_v=0.2, s_d=0.3, w_missile_warning=True,
                  s_radar_track=True, g_datalink_guidance=True, l_launch_cue=True)
    m, post = selector.decide(s)
    assert m is Maneuver.TAIL_ESCAPE and post["tail_escape"] > 0.9
    # Partial: a warning, nothing else known (no track).
    assert selector.decide(Situation(w_missile_warning=True))[0] is Maneuver.TAIL_ESCAPE
    assert selector.predict({"W": "Y"}) is Maneuver.TAIL_ESCAPE
    # Soft evidence.
    assert selector.decide(s, soft=True)[0] is Maneuver.TAIL_ESCAPE
    # The pgmpy reference agrees.
    assert max(selector.posterior(s, exact_ve=True).items(), key=lambda kv: kv[1])[0] \
        == "tail_escape"


def test_unseen_configuration_falls_back_sensibly(data, selector):
    # The backoff prior: a warning in a parent combination the data never showed still
    # means Tail Escape (a uniform prior would give a uniform column, argmax arbitrary).
    _, rows, _ = data
    seen = {tuple(r[v] for v in fuzzy.VARIABLES) for r in rows}
    unseen = None
    for combo in itertools.product(*(fuzzy.STATES[v] for v in fuzzy.VARIABLES)):
        ev = dict(zip(fuzzy.VARIABLES, combo, strict=True))
        if ev["W"] == "Y" and combo not in seen:
            unseen = ev
            break
    assert unseen is not None
    assert selector.predict(unseen) is Maneuver.TAIL_ESCAPE


def test_nan_evidence_is_left_out_not_a_state(selector):
    s = Situation(s_a=math.nan, s_h=0.0, s_v=0.0, s_d=0.3, s_radar_track=True)
    hard, virtual = selector.evidence(s)
    assert "S_A" not in hard and not virtual
    assert hard == {"S_H": "Z", "S_V": "Z", "S_D": "S", "W": "N", "S": "Y", "G": "N",
                    "F": "Y", "L": "N", "C": "Y", "T": "N", "K": "N"}
    p = selector.posterior_array(hard)
    # Left out = summed over the prior of S_A, which is neither of its states on its own.
    prior = selector.model.get_cpds("S_A")
    p_sa = dict(zip(prior.state_names["S_A"], prior.values.reshape(-1), strict=True))
    mixture = sum(p_sa[st] * selector.posterior_array({**hard, "S_A": st})
                  for st in fuzzy.STATES["S_A"])
    np.testing.assert_allclose(p, mixture, atol=1e-12)
    np.testing.assert_allclose(p, selector.posterior_ve(hard), atol=1e-12)
    # No track at all: the four scores are all left out, the query still answers.
    post = selector.posterior(Situation(s_radar_track=False))
    assert max(post, key=post.get) == "directional_attack"  # no contact yet: break through
    assert sum(post.values()) == pytest.approx(1.0)
    post = selector.posterior(Situation(s_radar_track=False, c_contact=True))
    assert max(post, key=post.get) == "s_maneuver"  # contact lost: search


def test_fast_path_equals_variable_elimination(selector, probes):
    rng = np.random.default_rng(5)
    for s in probes:
        for soft in (False, True):
            hard, virtual = selector.evidence(s, soft)
            np.testing.assert_allclose(selector.posterior_array(hard, virtual),
                                       selector.posterior_ve(hard, virtual), atol=1e-10)
        # Partial: drop a random subset of the known variables.
        hard, _ = selector.evidence(s)
        kept = {v: st for v, st in hard.items() if rng.random() < 0.5}
        np.testing.assert_allclose(selector.posterior_array(kept), selector.posterior_ve(kept),
                                   atol=1e-10)
    # After soft queries the cached pgmpy engine still answers the pristine network.
    np.testing.assert_allclose(selector.posterior_array({}), selector.posterior_ve({}),
                               atol=1e-10)


def test_soft_evidence_mixes_the_hard_posteriors(selector):
    # S_D = 0.40 sits on the L/S boundary: its virtual evidence weighs both states by
    # prior × membership, so the posterior is that mixture of the two hard posteriors.
    s = Situation(s_a=0.0, s_h=0.0, s_v=0.0, s_d=0.40, s_radar_track=True)
    hard, virtual = selector.evidence(s, soft=True)
    assert set(virtual) == {"S_A", "S_H", "S_V", "S_D"} and "S_D" not in hard
    assert 0.4 < virtual["S_D"]["L"] < 0.6 and 0.4 < virtual["S_D"]["S"] < 0.6
    base = {**hard, "S_A": "Z", "S_H": "Z", "S_V": "Z"}
    soft = selector.posterior_array(base, {"S_D": virtual["S_D"]})
    prior = selector.model.get_cpds("S_D")
    p_sd = dict(zip(prior.state_names["S_D"], prior.values.reshape(-1), strict=True))
    w = {st: p_sd[st] * virtual["S_D"][st] for st in ("L", "S")}
    total = sum(w.values())
    hard_post = {st: selector.posterior_array({**base, "S_D": st}) for st in w}
    mix = sum(w[st] / total * hard_post[st] for st in w)
    np.testing.assert_allclose(soft, mix, atol=1e-12)
    np.testing.assert_allclose(soft, selector.posterior_ve(base, {"S_D": virtual["S_D"]}),
                               atol=1e-10)
    # The boundary matters (far: climb and close; near: weave), and soft lies in between.
    assert np.argmax(hard_post["L"]) != np.argmax(hard_post["S"])
    assert soft.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("suffix", ["bif", "xmlbif"])
def test_file_round_trip_gives_the_same_posteriors(selector, probes, tmp_path, suffix):
    paths = selector.save(tmp_path / "tactics")
    assert {p.name for p in paths.values()} == {"tactics.bif", "tactics.xmlbif", "tactics.json",
                                                "tactics.npz"}
    meta = json.loads(paths["json"].read_text())
    assert meta["data_size"] == N_TRAIN and meta["prior"]["prior_type"] == "backoff"
    assert meta["states"][MANEUVER_NODE] == list(MANEUVER_NAMES)
    loaded = TacticSelector.load(paths[suffix])
    assert loaded.metadata["data_size"] == N_TRAIN
    for s in probes:
        for soft in (False, True):
            a = selector.posterior(s, soft=soft)
            b = loaded.posterior(s, soft=soft)
            assert a.keys() == b.keys()
            np.testing.assert_allclose(list(a.values()), list(b.values()), rtol=0, atol=1e-15)
    np.testing.assert_allclose(loaded.posterior_ve({"W": "Y"}), selector.posterior_ve({"W": "Y"}),
                               atol=1e-15)


def test_load_rejects_mismatched_or_corrupt_files(selector, tmp_path):
    paths = selector.save(tmp_path / "net")
    meta = json.loads(paths["json"].read_text())
    meta["fuzzy"]["S_D"][0]["centre"] = 0.5
    paths["json"].write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="other fuzzy parameters"):
        TacticSelector.load(paths["bif"])
    bad = tmp_path / "bad.bif"
    bad.write_text("network broken {\n")
    with pytest.raises(ValueError, match="bad.bif"):
        TacticSelector.load(bad)
    with pytest.raises(ValueError, match="expected a .bif"):
        TacticSelector.load(tmp_path / "net.pkl")


def test_other_dirichlet_priors_fit(data):
    _, rows, labels = data
    for prior in (PriorConfig(prior_type="dirichlet", pseudo_count=0.5),
                  PriorConfig(prior_type="BDeu"), PriorConfig(prior_type="K2")):
        sel = TacticSelector.fit(rows[:1500], labels[:1500], prior=prior)
        assert sel.predict({"W": "Y"}) is Maneuver.TAIL_ESCAPE
        assert sel.metadata["prior"]["prior_type"] == prior.prior_type
    assert PriorConfig.from_dict({"prior_type": "K2"}).prior_type == "K2"


def test_fit_rejects_bad_rows():
    with pytest.raises(ValueError, match="unknown states"):
        bayes.fit_network([{"S_A": "X"}], ["tail_escape"])
    with pytest.raises(ValueError, match="labels"):
        bayes.fit_network([{}], [])
    with pytest.raises(ValueError, match="not a valid Maneuver"):
        bayes.fit_network([{}], ["loop"])
