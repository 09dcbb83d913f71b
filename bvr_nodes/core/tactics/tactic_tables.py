"""Runtime form of the fitted tactic network: numpy tables and the exact posterior, no pgmpy.

The head-to-head network of :mod:`bvr_nodes.core.tactics.bayes` is fully described by two things: the
Maneuver CPD and the priors of its independent root parents (the ten of :data:`VARIABLES`, or
the paper's nine of a network fitted before the contact parent C existed: :data:`LAYOUTS`;
evidence on a variable the network lacks is ignored). :class:`TacticTables` holds
exactly those and computes P(Maneuver | evidence) from them; this is what ``tactics_node`` and
the in-process runner decide with, so neither imports pgmpy or pandas (~410 MB RSS and ~3.6 s
of import per process). :class:`~bvr_nodes.core.tactics.bayes.TacticSelector` (fitting, pgmpy
``VariableElimination`` as the reference) builds one and delegates its fast path to it.

| array | shape | meaning |
| --- | --- | --- |
| ``table`` | (3, 3, 3, 2, 2, 2, 2, 2, 2, 2, 6) | P(Maneuver given x): the network's variables' axes in :data:`VARIABLES` order, Maneuver last, states in :data:`STATES` order; every column (last axis) sums to 1 |
| ``priors`` | one vector per parent | P(x_i) of each root, :data:`STATES` order, each sums to 1 |

Posterior (the parents are independent roots and Maneuver their only child):
P(M | e) = Σ_x Π_i q_i(x_i) · P(M | x), with q_i the one-hot state of a hard parent, its prior
for a missing one (summed out) and prior · μ normalised for a soft one (virtual evidence; a μ
that rules out every state falls back to the prior). Full hard evidence indexes one column.

File ``<stem>.npz`` (``np.savez``, no pickle), written by
:meth:`~bvr_nodes.core.tactics.bayes.TacticSelector.save` beside ``<stem>.bif`` / ``.xmlbif`` /
``.json``:

| key | content |
| --- | --- |
| ``format``, ``version`` | :data:`RUNTIME_FORMAT`, :data:`RUNTIME_VERSION` |
| ``variables`` | the network's parents, one of :data:`LAYOUTS` |
| ``states_<node>`` | the states of each root and of ``Maneuver``, in table order |
| ``table``, ``prior_<root>`` | the arrays above |
| ``sha256_bif``, ``sha256_xmlbif`` | hashes of the network files it was written with ('' if none) |

:meth:`TacticTables.load` checks all of it, plus the ``.json`` metadata's fuzzy parameters
(:func:`read_metadata`, shared with ``TacticSelector.load``); given the ``.bif`` / ``.xmlbif``
it reads the ``.npz`` beside it and checks that it was written from that very file, so a
refitted network with a stale runtime file is an error rather than a silent wrong decision.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, MANEUVERS, Maneuver

MANEUVER_NODE = "Maneuver"
VARIABLES = fuzzy.VARIABLES
STATES: dict[str, tuple[str, ...]] = {**fuzzy.STATES, MANEUVER_NODE: MANEUVER_NAMES}
#: Parent sets a network may have: the ten with C, the paper's nine, or eleven with the
#: threat parent T or the launch parent K.
LAYOUTS: tuple[tuple[str, ...], ...] = (VARIABLES, fuzzy.PAPER_VARIABLES,
                                        fuzzy.THREAT_VARIABLES, fuzzy.LAUNCH_VARIABLES)


def table_shape(variables: Sequence[str] = VARIABLES) -> tuple[int, ...]:
    """Shape of the Maneuver CPD over ``variables`` (Maneuver last)."""
    return tuple(len(STATES[v]) for v in (*variables, MANEUVER_NODE))


def check_layout(variables: Sequence[str]) -> tuple[str, ...]:
    """``variables`` as a tuple if it is one of :data:`LAYOUTS`, else ``ValueError``."""
    variables = tuple(variables)
    if variables not in LAYOUTS:
        raise ValueError(f"variables {list(variables)}, expected {list(VARIABLES)} "
                         f"(or the paper's nine, {list(fuzzy.PAPER_VARIABLES)}, or with T or K "
                         f"last, {list(fuzzy.THREAT_VARIABLES)})")
    return variables


TABLE_SHAPE: tuple[int, ...] = table_shape()
RUNTIME_FORMAT = "bvr_nodes.tactic_tables"
RUNTIME_VERSION = 1
RUNTIME_SUFFIX = ".npz"
NETWORK_SUFFIXES = (".bif", ".xmlbif", ".xml")
#: Keys of the metadata ``.json`` that describe the file, not the fit (dropped on loading).
DERIVED_METADATA_KEYS = ("format", "version", "pgmpy", "variables", "states", "fuzzy")
#: |column sum − 1| allowed: the BIF text round trip is exact, this leaves room for rounding.
SUM_TOLERANCE = 1e-6

Evidence = Mapping[str, str]
SoftEvidence = Mapping[str, Mapping[str, float]]


def evidence(situation: Situation, soft: bool = False) -> tuple[dict[str, str],
                                                                dict[str, dict[str, float]]]:
    """(hard evidence, virtual evidence) of ``situation``; unknown inputs appear in neither.

    ``soft=False``: every known variable as its hard state. ``soft=True``: the four scores as
    membership degrees (virtual evidence), the binaries stay hard (their triangular degrees
    of a 0/1 signal are crisp anyway).
    """
    values = fuzzy.values_of(situation)
    hard: dict[str, str] = {}
    virtual: dict[str, dict[str, float]] = {}
    for v, x in values.items():
        if math.isnan(x):
            continue  # Unknown: left out of the query, never a state.
        if soft and v in fuzzy.SCORE_SETS:
            mu = fuzzy.score_degrees(v, x)
            if mu is not None:
                virtual[v] = mu
        else:
            s = fuzzy.state(v, x)
            if s is not None:
                hard[v] = s
    return hard, virtual


def is_network_file(name: str | Path) -> bool:
    """Whether ``name`` names a fitted network by its suffix (``.bif``, ``.xmlbif``, ``.npz``):
    how a seat or an opponent given as a file is told from a policy name."""
    return Path(name).suffix.lower() in (*NETWORK_SUFFIXES, RUNTIME_SUFFIX)


def runtime_path(network_path: str | Path) -> Path:
    """The runtime ``.npz`` of a network path: beside a ``.bif``/``.xmlbif`` (same stem), or
    the path itself if it is one. ``ValueError`` for any other suffix."""
    path = Path(network_path)
    suffix = path.suffix.lower()
    if suffix == RUNTIME_SUFFIX:
        return path
    if suffix in NETWORK_SUFFIXES:
        return path.with_suffix(RUNTIME_SUFFIX)
    raise ValueError(f"{path}: expected a .bif, .xmlbif or {RUNTIME_SUFFIX} file")


def read_metadata(meta_path: str | Path) -> dict[str, Any]:
    """The fit's metadata from a network's ``.json`` ({} if there is none), derived keys dropped.

    ``ValueError`` naming the file if it is unreadable or was written for other fuzzy
    parameters than this code uses: a network fitted on another fuzzification would silently
    decide wrong.
    """
    meta_path = Path(meta_path)
    if not meta_path.exists():
        return {}
    try:
        metadata = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"{meta_path}: cannot read the metadata ({exc})") from exc
    if not isinstance(metadata, dict):  # a bad file, like the rest: callers catch ValueError
        raise ValueError(f"{meta_path}: the metadata is not a JSON object")  # noqa: TRY004
    current = fuzzy.parameters()
    fitted = metadata.get("fuzzy", current)
    # A network of the paper's nine parents records no C partition: compare what it has.
    if not isinstance(fitted, dict) or not set(fitted) <= set(current) \
            or not set(fuzzy.PAPER_VARIABLES) <= set(fitted) \
            or any(fitted[v] != current[v] for v in fitted):
        raise ValueError(f"{meta_path}: the network was fitted with other fuzzy "
                         f"parameters than this code uses")
    for key in DERIVED_METADATA_KEYS:
        metadata.pop(key, None)
    return metadata


def file_sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class TacticTables:
    """The fitted network as numpy tables (module docstring); argmax decides.

    | argument | meaning |
    | --- | --- |
    | table | Maneuver CPD, shape :func:`table_shape` of ``variables``, their axes then Maneuver |
    | priors | one prior vector per root, ``variables`` order |
    | metadata | the fit's metadata (data size, prior, accuracy, …) |
    | variables | the network's parents, one of :data:`LAYOUTS` (default all ten) |

    A wrong shape, a non-finite or negative entry, or a column / prior not summing to 1 raises
    ``ValueError`` saying which. Ties in the argmax go to the first maneuver in
    :data:`MANEUVER_NAMES` order.
    """

    def __init__(self, table: np.ndarray, priors: Sequence[np.ndarray],
                 metadata: Mapping[str, Any] | None = None,
                 variables: Sequence[str] = VARIABLES) -> None:
        self.variables = check_layout(variables)
        table = np.ascontiguousarray(table, dtype=float)
        shape = table_shape(self.variables)
        if table.shape != shape:
            raise ValueError(f"table: shape {table.shape}, expected {shape}")
        _check_distribution("table", table, axis=-1)
        if len(priors) != len(self.variables):
            raise ValueError(f"priors: {len(priors)} vectors, expected {len(self.variables)}")
        checked = []
        for v, p in zip(self.variables, priors):
            p = np.asarray(p, dtype=float)
            if p.shape != (len(STATES[v]),):
                raise ValueError(f"prior of {v}: shape {p.shape}, expected ({len(STATES[v])},)")
            _check_distribution(f"prior of {v}", p, axis=0)
            checked.append(p)
        self.table = table
        self.priors = checked
        self.metadata: dict[str, Any] = dict(metadata or {})
        self._index = {v: {s: i for i, s in enumerate(STATES[v])} for v in self.variables}

    # -- inference ---------------------------------------------------------------------------

    def posterior_array(self, evidence: Evidence,
                        virtual: SoftEvidence | None = None) -> np.ndarray:
        """Exact P(Maneuver | evidence); array in :data:`MANEUVER_NAMES` order.

        A variable absent from both mappings is summed out over its prior; evidence on a
        variable that is not a parent of this network is ignored.
        """
        index: list[int | slice] = []
        weights: list[np.ndarray] = []
        for i, v in enumerate(self.variables):
            s = evidence.get(v)
            if s is not None:
                try:
                    index.append(self._index[v][s])
                except KeyError:
                    raise ValueError(f"variable {v}: unknown state {s!r}") from None
                continue
            index.append(slice(None))
            w = self.priors[i]
            if virtual is not None and v in virtual:
                lik = np.array([virtual[v].get(st, 0.0) for st in STATES[v]], dtype=float)
                w = w * lik
            total = w.sum()
            # A likelihood that rules out every state carries no usable evidence: use the prior.
            weights.append(w / total if total > 0.0 else self.priors[i])
        sub = self.table[tuple(index)]
        for w in weights:  # sum out the leading axis: tensordot's sum, without its overhead
            sub = np.dot(w, sub.reshape(len(w), -1)).reshape(sub.shape[1:])
        if not weights:
            return sub.copy()
        return sub / sub.sum()

    def posterior(self, situation: Situation, soft: bool = False) -> dict[str, float]:
        """P(Maneuver | situation) by maneuver name (full, partial and, with ``soft``, soft
        evidence)."""
        hard, virtual = evidence(situation, soft)
        return dict(zip(MANEUVER_NAMES, self.posterior_array(hard, virtual).tolist()))

    def decide(self, situation: Situation, soft: bool = False) -> tuple[Maneuver, dict[str, float]]:
        """The most probable maneuver and the whole posterior."""
        hard, virtual = evidence(situation, soft)
        p = self.posterior_array(hard, virtual)
        return MANEUVERS[int(np.argmax(p))], dict(zip(MANEUVER_NAMES, p.tolist()))

    def predict(self, evidence: Evidence, virtual: SoftEvidence | None = None) -> Maneuver:
        """Argmax maneuver for explicit evidence (unknown = absent or ``None``)."""
        known = {v: s for v, s in evidence.items() if s is not None}
        return MANEUVERS[int(np.argmax(self.posterior_array(known, virtual)))]

    # -- artifact ----------------------------------------------------------------------------

    def save(self, path: str | Path, sources: Mapping[str, str | Path] | None = None) -> Path:
        """Write the ``.npz`` at ``path`` (module docstring); ``sources``: ``bif`` / ``xmlbif``
        → the network files it stands for, whose hashes it records. Returns the path."""
        path = Path(path)
        if path.suffix != RUNTIME_SUFFIX:
            raise ValueError(f"{path}: the runtime tables need a {RUNTIME_SUFFIX} name")
        sources = sources or {}
        arrays: dict[str, np.ndarray] = {
            "format": np.array(RUNTIME_FORMAT), "version": np.array(RUNTIME_VERSION),
            "variables": np.array(self.variables), "table": self.table,
            **{f"states_{v}": np.array(STATES[v]) for v in (*self.variables, MANEUVER_NODE)},
            **{f"prior_{v}": p for v, p in zip(self.variables, self.priors)},
            **{f"sha256_{k}": np.array(file_sha256(sources[k]) if k in sources else "")
               for k in ("bif", "xmlbif")},
        }
        path.parent.mkdir(parents=True, exist_ok=True)
        # Write then rename: an interrupted save never leaves a truncated file to load.
        tmp = path.with_name(path.name + ".tmp")
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> TacticTables:
        """Load the runtime tables of a network: ``path`` is the ``.npz`` itself or the
        ``.bif`` / ``.xmlbif`` it was written with (its ``.npz`` beside it, same stem); the
        ``.json`` metadata beside them is read if present.

        Raises ``ValueError`` naming the file for a missing, unreadable, stale or mismatched one.
        """
        path = Path(path)
        npz = runtime_path(path)
        if not npz.is_file():
            raise ValueError(f"{npz}: missing: the runtime tables of {path} (written by "
                             "TacticSelector.save / bvr-train-tactics beside the .bif)")
        try:
            with np.load(npz, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ValueError(f"{npz}: cannot read the runtime tables ({exc})") from exc
        try:
            table, priors, variables = _unpack(arrays)
            if path != npz:
                _check_source(arrays, path)
            tables = cls(table, priors, variables=variables)
        except ValueError as exc:
            raise ValueError(f"{npz}: {exc}") from exc
        tables.metadata = read_metadata(npz.with_suffix(".json"))
        return tables


def _check_distribution(name: str, values: np.ndarray, axis: int) -> None:
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name}: non-finite entries")
    if np.any(values < 0.0):
        raise ValueError(f"{name}: negative entries")
    err = np.abs(values.sum(axis=axis) - 1.0)
    if np.any(err > SUM_TOLERANCE):
        where = "columns do" if values.ndim > 1 else "entries do"
        raise ValueError(f"{name}: {int(np.sum(err > SUM_TOLERANCE))} {where} not sum to 1 "
                         f"(worst off by {float(err.max()):.3g})")


def _string(arrays: Mapping[str, np.ndarray], key: str) -> str:
    if key not in arrays:
        raise ValueError(f"no {key!r} entry")
    a = arrays[key]
    if a.shape != () or a.dtype.kind != "U":
        raise ValueError(f"{key!r}: expected a string")
    return str(a[()])


def _unpack(arrays: Mapping[str, np.ndarray]
            ) -> tuple[np.ndarray, list[np.ndarray], tuple[str, ...]]:
    """Check the file's format, variables and states; returns (table, priors, variables)."""
    if _string(arrays, "format") != RUNTIME_FORMAT:
        raise ValueError(f"format {_string(arrays, 'format')!r}, expected {RUNTIME_FORMAT!r}")
    version = arrays.get("version")
    if version is None or version.shape != () or int(version) != RUNTIME_VERSION:
        raise ValueError(f"version {version}, expected {RUNTIME_VERSION}")
    if arrays.get("variables") is None or arrays["variables"].ndim != 1:
        raise ValueError(f"variables {arrays.get('variables')}, expected {list(VARIABLES)}")
    variables = check_layout(arrays["variables"].tolist())
    for v in (*variables, MANEUVER_NODE):
        have = arrays.get(f"states_{v}")
        if have is None or have.tolist() != list(STATES[v]):
            raise ValueError(f"variable {v}: states {have}, expected {list(STATES[v])}")
    missing = [k for k in ("table", *(f"prior_{v}" for v in variables)) if k not in arrays]
    if missing:
        raise ValueError(f"no {missing} entries")
    for k in ("table", *(f"prior_{v}" for v in variables)):
        if arrays[k].dtype.kind != "f":
            raise ValueError(f"{k!r}: dtype {arrays[k].dtype}, expected float")
    return arrays["table"], [arrays[f"prior_{v}"] for v in variables], variables


def _check_source(arrays: Mapping[str, np.ndarray], network: Path) -> None:
    """The ``.npz`` must have been written from ``network`` (same bytes)."""
    kind = "bif" if network.suffix.lower() == ".bif" else "xmlbif"
    want = _string(arrays, f"sha256_{kind}")
    if not want:
        raise ValueError(f"records no .{kind} it was written from (load the {RUNTIME_SUFFIX} "
                         "itself, or save the network again)")
    if not network.is_file():
        raise ValueError(f"{network} does not exist")
    if want != file_sha256(network):
        raise ValueError(f"stale: written for another {network.name} than the one beside it "
                         "(save the network again to rewrite it)")
