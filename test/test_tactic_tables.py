"""The runtime tactic tables: same posterior as pgmpy, checked artifact, no pgmpy at run time."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bvr_nodes import orchestrator as orch
from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.bayes import TacticSelector
from bvr_nodes.core.tactics.tactic_tables import STATES, VARIABLES, TacticTables, runtime_path
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.models import model_path
from bvr_nodes.paths import share_path

pytestmark = [pytest.mark.unit, pytest.mark.slow]

NINE_PARENT_NETWORK = Path(__file__).parent / "data" / "nine_parent_network" / "network.bif"


@pytest.fixture(scope="module")
def selector() -> TacticSelector:
    rng = np.random.default_rng(11)
    sits = [expert.synthetic_situation(rng) for _ in range(3000)]
    return TacticSelector.fit(bayes.evidence_rows(sits), [expert.choose(s).value for s in sits])


@pytest.fixture(scope="module")
def saved(selector: TacticSelector, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return selector.save(tmp_path_factory.mktemp("net") / "tactics")


def _random_evidence(rng: np.random.Generator, kind: str) -> tuple[dict, dict]:
    """(hard, virtual): ``hard`` every variable hard, ``partial`` some left out, ``soft`` some
    as a likelihood (pgmpy's virtual evidence), some hard, some left out."""
    hard: dict[str, str] = {}
    virtual: dict[str, dict[str, float]] = {}
    for v in VARIABLES:
        states = STATES[v]
        r = rng.random()
        if kind == "hard" or (kind == "partial" and r < 0.6) or (kind == "soft" and r < 0.3):
            hard[v] = states[int(rng.integers(len(states)))]
        elif kind == "soft" and r < 0.8:
            # pgmpy wants each μ in [0, 1] (it adds 1 - μ); some exact zeros, never all.
            mu = rng.random(len(states))
            mu[rng.random(len(states)) < 0.2] = 0.0
            mu[int(rng.integers(len(states)))] = 1.0
            virtual[v] = dict(zip(states, mu.tolist()))
    return hard, virtual


@pytest.mark.parametrize("kind", ["hard", "partial", "soft"])
def test_runtime_posterior_equals_pgmpy_variable_elimination(selector, saved, kind: str) -> None:
    tables = TacticTables.load(saved["bif"])
    rng = np.random.default_rng({"hard": 1, "partial": 2, "soft": 3}[kind])
    for _ in range(100):
        hard, virtual = _random_evidence(rng, kind)
        want = selector.posterior_ve(hard, virtual)
        np.testing.assert_allclose(tables.posterior_array(hard, virtual), want, rtol=0,
                                   atol=1e-10)


def test_runtime_posterior_of_situations_equals_pgmpy(selector, saved) -> None:
    tables = TacticTables.load(saved["npz"])
    rng = np.random.default_rng(23)
    for _ in range(40):
        sit = expert.synthetic_situation(rng)
        for soft in (False, True):
            got = tables.posterior(sit, soft=soft)
            assert got == pytest.approx(selector.posterior(sit, soft=soft, exact_ve=True),
                                        abs=1e-10)
            assert got == selector.posterior(sit, soft=soft)  # one formula: bit-identical


def test_save_writes_the_runtime_file_and_every_path_finds_it(selector, saved) -> None:
    assert saved["npz"].name == "tactics.npz" and saved["npz"].is_file()
    for kind in ("bif", "xmlbif", "npz"):
        assert runtime_path(saved[kind]) == saved["npz"]
        tables = TacticTables.load(saved[kind])
        assert np.array_equal(tables.table, selector.tables.table)
        assert tables.metadata == selector.metadata and tables.metadata["data_size"] == 3000
        assert Tactician.from_network(saved[kind]).selector.metadata == selector.metadata


def test_the_shipped_runtime_file_is_the_shipped_network() -> None:
    tables = TacticTables.load(model_path("tactics.bif"))  # also checks the .bif hash
    reference = TacticSelector.load(model_path("tactics.bif")).tables
    assert np.array_equal(tables.table, reference.table)
    assert all(np.array_equal(a, b) for a, b in zip(tables.priors, reference.priors))


# --- corrupt or mismatched files -------------------------------------------------------------

def _copy_net(saved: dict[str, Path], tmp_path: Path) -> dict[str, Path]:
    out = {k: tmp_path / p.name for k, p in saved.items()}
    for k, p in saved.items():
        out[k].write_bytes(p.read_bytes())
    return out


def _rewrite(npz: Path, **changes: np.ndarray) -> None:
    with np.load(npz, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(changes)
    with open(npz, "wb") as fh:
        np.savez(fh, **arrays)


def _table(saved: dict[str, Path]) -> np.ndarray:
    with np.load(saved["npz"], allow_pickle=False) as data:
        return data["table"].copy()


def _column_off(saved: dict[str, Path]) -> np.ndarray:
    table = _table(saved)
    table[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, :] *= 2.0
    return table


def _nan(saved: dict[str, Path]) -> np.ndarray:
    table = _table(saved)
    table[1, 2, 0, 1, 0, 1, 0, 1, 0, 1, 3] = np.nan
    return table


def test_the_shipped_network_breaks_through_before_contact_and_after_a_kill() -> None:
    """Fig 15's sequence is in the shipped network: with no track, C tells the start of a round
    and the time after a kill (no live contact: directional attack) from a search for a lost
    track (S maneuver)."""
    tables = TacticTables.load(model_path("tactics.bif"))
    assert tables.variables == VARIABLES
    none = {"W": "N", "S": "N", "G": "N", "L": "N", "F": "Y"}
    assert tables.predict({**none, "C": "N"}).value == "directional_attack"
    assert tables.predict({**none, "C": "Y"}).value == "s_maneuver"
    # A warning before any contact is still the tail escape (the backoff pools C first).
    assert tables.predict({**none, "W": "Y", "C": "N"}).value == "tail_escape"


def test_a_network_of_the_papers_nine_parents_loads_and_ignores_c() -> None:
    old = TacticTables.load(str(NINE_PARENT_NETWORK))
    assert old.variables == VARIABLES[:-1] and old.table.ndim == len(VARIABLES)  # 9 + Maneuver
    none = {"W": "N", "S": "N", "G": "N", "L": "N", "F": "Y"}
    for c in ("Y", "N"):
        np.testing.assert_array_equal(old.posterior_array({**none, "C": c}),
                                      old.posterior_array(none))
    assert TacticSelector.load(str(NINE_PARENT_NETWORK)).variables \
        == old.variables


@pytest.mark.parametrize(("change", "message"), [
    (lambda s: {"table": _table(s)[..., :5]}, "table: shape"),
    (lambda s: {"table": _table(s).reshape(27, 128, 6)}, "table: shape"),
    (lambda s: {"table": _column_off(s)}, "1 columns do not sum to 1"),
    (lambda s: {"table": _nan(s)}, "non-finite"),
    (lambda s: {"prior_W": np.array([0.7, 0.7])}, "prior of W"),
    (lambda s: {"states_S_A": np.array(["N", "Z", "P"])}, "variable S_A: states"),
    (lambda s: {"states_Maneuver": np.array(list(STATES["Maneuver"][:5]))},
     "variable Maneuver: states"),
    (lambda s: {"format": np.array("something.else")}, "format"),
    (lambda s: {"table": _table(s).astype(np.int64)}, "dtype"),
])
def test_a_mismatched_runtime_file_is_a_clear_error(saved, tmp_path, change, message) -> None:
    net = _copy_net(saved, tmp_path)
    _rewrite(net["npz"], **change(saved))
    for path in (net["npz"], net["bif"]):
        with pytest.raises(ValueError, match=f"^{re.escape(str(net['npz']))}: .*{message}"):
            TacticTables.load(path)


@pytest.mark.parametrize("cut", [0.5, 0.99, 0.0])
def test_a_truncated_runtime_file_is_a_clear_error(saved, tmp_path, cut: float) -> None:
    net = _copy_net(saved, tmp_path)
    data = saved["npz"].read_bytes()
    net["npz"].write_bytes(data[:int(len(data) * cut)])
    with pytest.raises(ValueError, match=f"^{re.escape(str(net['npz']))}: cannot read"):
        TacticTables.load(net["bif"])


def test_a_missing_or_stale_runtime_file_is_a_clear_error(saved, tmp_path) -> None:
    net = _copy_net(saved, tmp_path)
    # Another network's .bif beside the old tables: the recorded hash no longer matches.
    net["bif"].write_bytes(net["bif"].read_bytes().replace(b"0.", b"0.0", 1))
    with pytest.raises(ValueError, match="stale"):
        TacticTables.load(net["bif"])
    TacticTables.load(net["xmlbif"])  # still the file it was written with
    net["npz"].unlink()
    with pytest.raises(ValueError, match=f"^{re.escape(str(net['npz']))}: missing"):
        TacticTables.load(net["xmlbif"])
    with pytest.raises(ValueError, match="expected a .bif, .xmlbif or .npz"):
        TacticTables.load(tmp_path / "tactics.pkl")


def test_other_fuzzy_parameters_in_the_metadata_are_refused(saved, tmp_path) -> None:
    net = _copy_net(saved, tmp_path)
    meta = json.loads(net["json"].read_text(encoding="utf-8"))
    meta["fuzzy"]["S_A"][0]["sigma"] = 0.123
    net["json"].write_text(json.dumps(meta), encoding="utf-8")
    with pytest.raises(ValueError, match="other fuzzy parameters"):
        TacticTables.load(net["bif"])
    with pytest.raises(ValueError, match="other fuzzy parameters"):
        TacticSelector.load(net["bif"])  # the same check, shared


def test_node_and_orchestrator_report_a_missing_runtime_file(saved, tmp_path) -> None:
    from bvr_nodes.nodes import tactics_node

    net = _copy_net(saved, tmp_path)
    net["npz"].unlink()
    with pytest.raises(ConfigError, match=r"^parameter network_path: .*tactics\.npz: missing"):
        tactics_node._load_network(str(net["bif"]))
    opts = orch.EngageOptions(scenario=share_path("config", "scenario_default.yaml"),
                              out=tmp_path / "run", actor_model="pid", network=str(net["bif"]))
    with pytest.raises(ConfigError, match=r"^--network: .*tactics\.npz does not exist"):
        orch.check_artifacts({"red": "bayes"}, opts)


# --- no pgmpy at run time --------------------------------------------------------------------

def test_tactics_node_and_runner_never_import_pgmpy_or_pandas() -> None:
    code = ("import sys, bvr_nodes.nodes.tactics_node as tn, bvr_nodes.core.simulation.runner; "
            "from bvr_nodes.core.tactics.tactics import Tactician; "
            "tn._load_network(tn.DEFAULT_NETWORK); Tactician.from_network(tn.DEFAULT_NETWORK); "
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('pgmpy', 'pandas')); "
            "print(bad); sys.exit(1 if bad else 0)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
