"""Bayesian tactic selector (paper sections 2.3.2–2.3.3): situation → posterior over maneuvers.

Topology (head-to-head): the ten fuzzified situation variables (the paper's nine and the
contact C, a deviation: :mod:`~bvr_nodes.core.sensing.situation`) are independent root nodes and
all parents of the single child ``Maneuver``; a network fitted before C existed has the nine
and loads as it was (evidence on C is then ignored):

```
S_A  S_H  S_V  S_D  W  S  G  F  L  C
  \\    \\   |    |   |  |  |  /  /  /
   `-----`--+----+---+--+--+-'--'--'
                 Maneuver (6 states)
```

| node | states (network order) | source |
| --- | --- | --- |
| S_A, S_H, S_V | P, Z, N | Gaussian fuzzification of the scores (:mod:`bvr_nodes.core.sensing.fuzzy`) |
| S_D | L, S | Gaussian fuzzification of S_D |
| W, S, G, F, L, C | Y, N | triangular fuzzification of the binary signals |
| Maneuver | the six of :data:`~bvr_nodes.core.tactics.maneuvers.MANEUVER_NAMES` | expert label |

Fitting: pgmpy 1.1.2 ``DiscreteBayesianEstimator`` (Bayesian estimation) with a Dirichlet prior
(:class:`PriorConfig`). The Maneuver CPD has 3³·2·2⁶ = 3456 parent configurations (1728
without C), most never seen in a dataset; an unseen column is its prior. The default prior is
a Dirichlet whose pseudo counts follow a prediction from the same data (total weight 1 per
column: the nine paper parents pooled over C, else naive Bayes): an unseen column falls back
to what the parents say, a seen one is dominated by its counts. Uniform Dirichlet, BDeu and K2 are available. An unknown value in a training row
(no radar track → no scores) is imputed uniformly at random (seeded): the no-track rows then
teach the CPD that without a track the choice does not depend on the scores, instead of being
dropped from the Maneuver CPD as incomplete rows.

Inference — three kinds of evidence:

| evidence | from | meaning |
| --- | --- | --- |
| full (hard) | every variable's hard state | a CPD column |
| partial | a NaN input is *left out* of the query | that parent is summed out over its prior |
| soft | score membership degrees as pgmpy ``virtual_evidence`` | parent prior × likelihood μ |

Two exact implementations that must agree (a test checks it): pgmpy ``VariableElimination``
(:meth:`TacticSelector.posterior_ve`, the reference) and a numpy fast path
(:meth:`TacticSelector.posterior_array`, delegated to
:class:`~bvr_nodes.core.tactics.tactic_tables.TacticTables`). Because the parents are independent roots
and Maneuver is their only child, P(M | e) = Σ_x Π_i q_i(x_i) · P(M | x) with q_i the one-hot
state of a hard parent, its prior for a missing one, and prior·μ normalised for a soft one:
a direct index into the cached CPD tensor for full evidence, a few small tensor contractions
otherwise — microseconds instead of pgmpy's milliseconds.

Artifacts (:meth:`TacticSelector.save`):

| file | content | read by |
| --- | --- | --- |
| ``<stem>.bif``, ``<stem>.xmlbif`` | the network (exact round trip, no pickle) | :meth:`TacticSelector.load` (pgmpy) |
| ``<stem>.npz`` | runtime tables: Maneuver CPD, root priors, state names, hashes of the two above | :meth:`TacticTables.load <bvr_nodes.core.tactics.tactic_tables.TacticTables.load>` (numpy only): ``tactics_node``, the runner |
| ``<stem>.json`` | metadata: data size, prior, accuracy, fuzzy parameters, versions | both |

Loading checks the structure, the state sets and that the metadata's fuzzy parameters are the
ones this code uses (:func:`~bvr_nodes.core.tactics.tactic_tables.read_metadata`): a network fitted on
another fuzzification would silently decide wrong.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.common.config import from_dict
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, MANEUVERS, Maneuver
from bvr_nodes.core.tactics.tactic_tables import (
    LAYOUTS,
    MANEUVER_NODE,
    RUNTIME_SUFFIX,
    STATES,
    VARIABLES,
    Evidence,
    SoftEvidence,
    TacticTables,
    check_layout,
    read_metadata,
)
from bvr_nodes.core.tactics.tactic_tables import evidence as _evidence

with warnings.catch_warnings():
    # pgmpy 1.1.2 warns about its own deprecated modules on import; nothing for us to act on.
    warnings.simplefilter("ignore", FutureWarning)
    import pandas as pd
    from pgmpy import __version__ as PGMPY_VERSION
    from pgmpy.factors.discrete import TabularCPD
    from pgmpy.inference import VariableElimination
    from pgmpy.models import DiscreteBayesianNetwork
    from pgmpy.parameter_estimator import DiscreteBayesianEstimator

METADATA_FORMAT = "bvr_nodes.tactic_network"
METADATA_VERSION = 1


@dataclass(frozen=True)
class PriorConfig:
    """Dirichlet prior of the Bayesian estimation.

    | key | default | meaning |
    | --- | --- | --- |
    | prior_type | backoff | ``backoff``, ``dirichlet``, ``BDeu`` or ``K2`` (below) |
    | pseudo_count | 1.0 | α of every cell (``dirichlet``); of the root nodes' cells (``backoff``) |
    | backoff_weight | 1.0 | total α of one Maneuver column (``backoff``) |
    | equivalent_sample_size | 10.0 | total α per CPD (``BDeu``) |

    - ``backoff``: a Dirichlet whose pseudo counts in each Maneuver column are
      ``backoff_weight`` × a prediction of that column from the same data (empirical Bayes):
      the labels of the same nine paper parents pooled over C where the data shows them, else
      naive Bayes (:func:`backoff_columns`); a column seen n times is then n / (n + 1) data.
    - ``dirichlet``: ``pseudo_count`` in every cell; ``BDeu``: ``equivalent_sample_size``
      spread uniformly over the cells of a CPD; ``K2``: 1 in every cell.

    Why ``backoff`` is the default: of the 3456 parent configurations of Maneuver a dataset
    shows a few hundred; with a uniform prior an unseen one is a uniform column whose argmax is
    arbitrary (e.g. a missile warning in an unseen combination would not mean Tail Escape).
    The naive-Bayes pseudo counts make such a column fall back to what each parent says on its
    own, while every seen column is still dominated by its own counts.
    """

    prior_type: str = field(default="backoff",
                            metadata={"choices": ("backoff", "dirichlet", "BDeu", "K2")})
    pseudo_count: float = field(default=1.0, metadata={"lo": 1e-6, "hi": 1e6})
    backoff_weight: float = field(default=1.0, metadata={"lo": 1e-6, "hi": 1e6})
    equivalent_sample_size: float = field(default=10.0, metadata={"lo": 1e-6, "hi": 1e9})

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PriorConfig:
        return from_dict(cls, dict(data))


def network_structure(variables: Sequence[str] = VARIABLES) -> DiscreteBayesianNetwork:
    """The empty head-to-head network: every situation variable → Maneuver."""
    model = DiscreteBayesianNetwork([(v, MANEUVER_NODE) for v in check_layout(variables)])
    return model


def evidence_rows(situations: Sequence[Situation]) -> list[dict[str, str | None]]:
    """Hard states of each situation (``None`` where unknown): the rows of a training table."""
    return [fuzzy.hard_states(s) for s in situations]


def _training_frame(rows: Sequence[Mapping[str, str | None]], labels: Sequence[str],
                    rng: np.random.Generator,
                    variables: Sequence[str] = VARIABLES) -> pd.DataFrame:
    if len(rows) != len(labels):
        raise ValueError(f"{len(rows)} evidence rows but {len(labels)} labels")
    if not rows:
        raise ValueError("cannot fit a network on no data")
    columns: dict[str, np.ndarray] = {}
    for v in variables:
        states = STATES[v]
        col = np.array([r.get(v) for r in rows], dtype=object)
        missing = np.array([x is None or (isinstance(x, float) and math.isnan(x)) for x in col])
        bad = {x for x in col[~missing]} - set(states)
        if bad:
            raise ValueError(f"variable {v}: unknown states {sorted(map(str, bad))} "
                             f"(expected {states})")
        if missing.any():
            col[missing] = rng.choice(np.array(states, dtype=object), size=int(missing.sum()))
        columns[v] = col
    label_col = np.array([str(Maneuver(lab)) for lab in labels], dtype=object)
    columns[MANEUVER_NODE] = label_col
    return pd.DataFrame(columns)


def _codes(data: pd.DataFrame) -> tuple[list[str], np.ndarray, dict[str, np.ndarray]]:
    """(parents in sorted order, as pgmpy's estimator orders them; label indices; state
    indices per parent) of a training frame, in :data:`MANEUVER_NAMES` / :data:`STATES` order."""
    parents = sorted(v for v in data.columns if v != MANEUVER_NODE)
    y = data[MANEUVER_NODE].map({m: i for i, m in enumerate(MANEUVER_NAMES)}).to_numpy()
    x = {v: data[v].map({st: i for i, st in enumerate(STATES[v])}).to_numpy() for v in parents}
    return parents, y, x


def naive_bayes_columns(data: pd.DataFrame, alpha: float = 1.0) -> np.ndarray:
    """P_NB(Maneuver | parents) for every parent configuration, Laplace-smoothed by ``alpha``.

    Returned in pgmpy's column layout of the Maneuver CPD: shape (6, 3456), or (6, 1728)
    without C; parents in sorted order (as pgmpy's estimator orders them), the last parent
    varying fastest.
    """
    parents, y, x = _codes(data)
    n_m = len(MANEUVER_NAMES)
    class_counts = np.bincount(y, minlength=n_m).astype(float)
    log_p = np.log(class_counts + alpha) - np.log(class_counts.sum() + n_m * alpha)
    grid = log_p.reshape((n_m,) + (1,) * len(parents))
    for axis, v in enumerate(parents):
        k = len(STATES[v])
        counts = np.zeros((n_m, k))
        np.add.at(counts, (y, x[v]), 1.0)
        log_lik = np.log(counts + alpha) - np.log(class_counts[:, None] + k * alpha)
        shape = [1] * (len(parents) + 1)
        shape[0], shape[axis + 1] = n_m, k
        grid = grid + log_lik.reshape(shape)
    grid = np.exp(grid - grid.max(axis=0, keepdims=True))
    grid /= grid.sum(axis=0, keepdims=True)
    return grid.reshape(n_m, -1)


def backoff_columns(data: pd.DataFrame, alpha: float = 1.0) -> np.ndarray:
    """The ``backoff`` prior's columns (:class:`PriorConfig`), layout of
    :func:`naive_bayes_columns`: where the data shows the column's nine paper parents with
    either value of C, their pooled label frequencies; elsewhere the naive-Bayes prediction.

    Why C is pooled first: C is nearly a label on its own (no contact means the directional
    attack), so a naive-Bayes guess for a column the data never showed, a missile warning
    before any contact, would say "break through" where the same nine states with contact say
    "tail escape"; the paper's nine decide such a column as they did before C existed.
    """
    columns = naive_bayes_columns(data, alpha)
    parents, y, x = _codes(data)
    if "C" not in parents:
        return columns
    n_m = len(MANEUVER_NAMES)
    shape = tuple(len(STATES[v]) for v in parents)
    cell = np.ravel_multi_index([x[v] for v in parents], shape)
    counts = np.zeros((n_m, int(np.prod(shape))))
    np.add.at(counts, (y, cell), 1.0)
    pooled = counts.reshape(n_m, *shape).sum(axis=1 + parents.index("C"), keepdims=True)
    pooled = np.broadcast_to(pooled, (n_m, *shape)).reshape(n_m, -1)
    total = pooled.sum(axis=0)
    seen = total > 0.0
    columns[:, seen] = pooled[:, seen] / total[seen]
    return columns


def fit_network(rows: Sequence[Mapping[str, str | None]], labels: Sequence[str],
                prior: PriorConfig | None = None, seed: int = 0,
                variables: Sequence[str] = VARIABLES) -> DiscreteBayesianNetwork:
    """Fit the head-to-head network by Bayesian estimation with a Dirichlet prior.

    ``rows``: network variable → hard state (``None`` = unknown, imputed uniformly at random
    with ``seed``); ``labels``: maneuver names; ``variables``: the parents (one of
    :data:`~bvr_nodes.core.tactics.tactic_tables.LAYOUTS`; the paper's nine leave C out).
    Every state of every variable exists in the fitted CPDs whether or not the data shows it.
    """
    prior = prior or PriorConfig()
    variables = check_layout(variables)
    data = _training_frame(rows, labels, np.random.default_rng(seed), variables)
    state_names = {v: list(STATES[v]) for v in (*variables, MANEUVER_NODE)}
    if prior.prior_type == "backoff":
        pseudo: dict[str, np.ndarray] = {
            v: np.full((len(STATES[v]), 1), prior.pseudo_count) for v in variables}
        pseudo[MANEUVER_NODE] = prior.backoff_weight * backoff_columns(data)
        estimator = DiscreteBayesianEstimator(
            state_names=state_names, prior_type="dirichlet", pseudo_counts=pseudo)
    else:
        estimator = DiscreteBayesianEstimator(
            state_names=state_names,
            prior_type=prior.prior_type,
            pseudo_counts=prior.pseudo_count if prior.prior_type == "dirichlet" else None,
            equivalent_sample_size=prior.equivalent_sample_size,
        )
    model = network_structure(variables)
    model.fit(data, estimator=estimator)
    model.check_model()
    return model


def _reorder(values: np.ndarray, have: Sequence[str], want: Sequence[str], axis: int) -> np.ndarray:
    index = [list(have).index(s) for s in want]
    return np.take(values, index, axis=axis)


class TacticSelector:
    """Posterior over the six maneuvers from a :class:`Situation`; argmax decides.

    Ties in the argmax go to the first maneuver in :data:`MANEUVER_NAMES` order.
    """

    def __init__(self, model: DiscreteBayesianNetwork, metadata: Mapping[str, Any] | None = None):
        self.model = model
        self.variables = tuple(v for v in fuzzy.ALL_VARIABLES if v in set(model.nodes()))
        self._check_structure()
        # The runtime form owns the fast path; sharing its metadata dict keeps updates (e.g.
        # the training figures) in what save() writes to every artifact.
        self.tables = TacticTables(*self._cache_tables(), metadata, variables=self.variables)
        self.metadata: dict[str, Any] = self.tables.metadata
        self._ve = VariableElimination(model)

    # -- construction ------------------------------------------------------------------------

    @classmethod
    def fit(cls, rows: Sequence[Mapping[str, str | None]], labels: Sequence[str],
            prior: PriorConfig | None = None, seed: int = 0,
            metadata: Mapping[str, Any] | None = None,
            variables: Sequence[str] = VARIABLES) -> TacticSelector:
        """Fit (see :func:`fit_network`) and record data size and prior in the metadata."""
        prior = prior or PriorConfig()
        model = fit_network(rows, labels, prior, seed, variables)
        meta = {"data_size": len(rows), "prior": asdict(prior), "seed": seed,
                **dict(metadata or {})}
        return cls(model, meta)

    def _check_structure(self) -> None:
        want_edges = {(v, MANEUVER_NODE) for v in self.variables}
        if self.variables not in LAYOUTS \
                or set(self.model.nodes()) != set(self.variables) | {MANEUVER_NODE} \
                or set(self.model.edges()) != want_edges:
            raise ValueError(
                f"not the head-to-head tactic network: nodes {sorted(self.model.nodes())}, "
                f"edges {sorted(self.model.edges())}")
        self.model.check_model()
        for v in (*self.variables, MANEUVER_NODE):
            have = set(self.model.get_cpds(v).state_names[v])
            if have != set(STATES[v]):
                raise ValueError(f"variable {v}: states {sorted(have)}, expected {STATES[v]}")

    def _cache_tables(self) -> tuple[np.ndarray, list[np.ndarray]]:
        cpd = self.model.get_cpds(MANEUVER_NODE)
        values = np.asarray(cpd.values, dtype=float)  # axes: Maneuver, then cpd.variables[1:]
        order = list(cpd.variables)
        for axis, var in enumerate(order):
            values = _reorder(values, cpd.state_names[var], STATES[var], axis)
        # Canonical layout: VARIABLES axes in order, Maneuver last.
        perm = [order.index(v) for v in self.variables] + [0]
        table = np.ascontiguousarray(values.transpose(perm))
        priors = []
        for v in self.variables:
            root = self.model.get_cpds(v)
            p = _reorder(np.asarray(root.values, dtype=float).reshape(-1),
                         root.state_names[v], STATES[v], 0)
            priors.append(p / p.sum())
        return table, priors

    # -- evidence ----------------------------------------------------------------------------

    #: (hard evidence, virtual evidence) of a situation
    #: (:func:`~bvr_nodes.core.tactics.tactic_tables.evidence`).
    evidence = staticmethod(_evidence)

    # -- inference ---------------------------------------------------------------------------

    def posterior_array(self, evidence: Evidence,
                        virtual: SoftEvidence | None = None) -> np.ndarray:
        """Exact P(Maneuver | evidence), numpy fast path; array in :data:`MANEUVER_NAMES` order.

        A variable absent from both mappings is summed out over its prior; the formula lives
        in :class:`~bvr_nodes.core.tactics.tactic_tables.TacticTables` alone.
        """
        return self.tables.posterior_array(evidence, virtual)

    def posterior_ve(self, evidence: Evidence, virtual: SoftEvidence | None = None) -> np.ndarray:
        """Same posterior by pgmpy ``VariableElimination`` (the reference; ~ms per query)."""
        hard = {v: s for v, s in evidence.items() if s is not None and v in self.variables}
        virtual = {v: mu for v, mu in (virtual or {}).items() if v in self.variables}
        if virtual:
            cpds = [TabularCPD(v, len(STATES[v]),
                               [[float(mu.get(s, 0.0))] for s in STATES[v]],
                               state_names={v: list(STATES[v])})
                    for v, mu in virtual.items() if v not in hard]
            # pgmpy's virtual-evidence query rewires the inference object's model in place:
            # use a fresh one so later queries see the pristine network.
            q = VariableElimination(self.model).query(
                [MANEUVER_NODE], evidence=hard, virtual_evidence=cpds, show_progress=False)
        else:
            q = self._ve.query([MANEUVER_NODE], evidence=hard, show_progress=False)
        return _reorder(np.asarray(q.values, dtype=float), q.state_names[MANEUVER_NODE],
                        MANEUVER_NAMES, 0)

    def posterior(self, situation: Situation, soft: bool = False,
                  exact_ve: bool = False) -> dict[str, float]:
        """P(Maneuver | situation) by maneuver name (full, partial and, with ``soft``, soft
        evidence); ``exact_ve`` routes the query through pgmpy instead of the fast path."""
        hard, virtual = self.evidence(situation, soft)
        p = self.posterior_ve(hard, virtual) if exact_ve else self.posterior_array(hard, virtual)
        return dict(zip(MANEUVER_NAMES, p.tolist()))

    def decide(self, situation: Situation, soft: bool = False) -> tuple[Maneuver, dict[str, float]]:
        """The most probable maneuver and the whole posterior."""
        return self.tables.decide(situation, soft)

    def predict(self, evidence: Evidence, virtual: SoftEvidence | None = None) -> Maneuver:
        """Argmax maneuver for explicit evidence (unknown = absent or ``None``)."""
        return self.tables.predict(evidence, virtual)

    def evaluate(self, rows: Sequence[Mapping[str, str | None]],
                 labels: Sequence[str]) -> dict[str, Any]:
        """Accuracy, per-class recall and confusion matrix (rows: true, columns: predicted)."""
        n = len(MANEUVERS)
        confusion = np.zeros((n, n), dtype=int)
        pos = {m.value: i for i, m in enumerate(MANEUVERS)}
        for row, label in zip(rows, labels):
            pred = self.predict(row)
            confusion[pos[str(Maneuver(label))], pos[pred.value]] += 1
        total = int(confusion.sum())
        support = confusion.sum(axis=1)
        recall = {m: (float(confusion[i, i] / support[i]) if support[i] else math.nan)
                  for i, m in enumerate(MANEUVER_NAMES)}
        return {
            "n": total,
            "accuracy": float(np.trace(confusion) / total) if total else math.nan,
            "recall": recall,
            "confusion": confusion.tolist(),
            "labels": list(MANEUVER_NAMES),
        }

    # -- artifacts ---------------------------------------------------------------------------

    def full_metadata(self) -> dict[str, Any]:
        """Metadata as written next to the network."""
        return {
            "format": METADATA_FORMAT,
            "version": METADATA_VERSION,
            "pgmpy": PGMPY_VERSION,
            "variables": list(self.variables),
            "states": {v: list(STATES[v]) for v in (*self.variables, MANEUVER_NODE)},
            "fuzzy": {v: p for v, p in fuzzy.parameters().items() if v in self.variables},
            **self.metadata,
        }

    def save(self, stem: str | Path) -> dict[str, Path]:
        """Write ``<stem>.bif``, ``<stem>.xmlbif``, ``<stem>.json`` and the runtime
        ``<stem>.npz`` (:meth:`save_runtime`); returns the paths by kind."""
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        paths = {"bif": stem.with_name(stem.name + ".bif"),
                 "xmlbif": stem.with_name(stem.name + ".xmlbif"),
                 "json": stem.with_name(stem.name + ".json")}
        self.model.save(str(paths["bif"]), filetype="bif")
        self.model.save(str(paths["xmlbif"]), filetype="xmlbif")
        paths["json"].write_text(json.dumps(self.full_metadata(), indent=2, sort_keys=True) + "\n",
                                 encoding="utf-8")
        paths["npz"] = self.save_runtime(stem)
        return paths

    def save_runtime(self, stem: str | Path) -> Path:
        """Write only the runtime tables ``<stem>.npz``, recording the hashes of the
        ``<stem>.bif`` / ``<stem>.xmlbif`` beside it (those must be this network's files:
        the loader checks the ``.npz`` against them). Returns its path."""
        stem = Path(stem)
        sources = {k: stem.with_name(f"{stem.name}.{k}") for k in ("bif", "xmlbif")}
        return self.tables.save(stem.with_name(stem.name + RUNTIME_SUFFIX),
                                {k: p for k, p in sources.items() if p.is_file()})

    @classmethod
    def load(cls, path: str | Path) -> TacticSelector:
        """Load a ``.bif`` or ``.xmlbif`` network and its ``.json`` metadata beside it (if any).

        Raises ``ValueError`` naming the file for an unreadable or mismatched network.
        """
        path = Path(path)
        kinds = {".bif": "bif", ".xmlbif": "xmlbif", ".xml": "xmlbif"}
        filetype = kinds.get(path.suffix.lower())
        if filetype is None:
            raise ValueError(f"{path}: expected a .bif or .xmlbif file")
        try:
            model = DiscreteBayesianNetwork.load(str(path), filetype=filetype)
        except Exception as exc:  # pgmpy's readers raise many types on a bad file.
            raise ValueError(f"{path}: cannot read the network ({exc})") from exc
        metadata = read_metadata(path.with_suffix(".json"))
        try:
            return cls(model, metadata)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from exc
