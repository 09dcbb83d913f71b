"""``bvr-train-tactics``: fit the Bayesian tactic network on the expert dataset and score it.

Reads a dataset written by ``bvr-make-dataset`` (``dataset.csv`` + ``dataset.json``), fits a
:class:`~bvr_nodes.core.tactics.bayes.TacticSelector` (Bayesian estimation, Dirichlet prior
:class:`~bvr_nodes.core.tactics.bayes.PriorConfig`) on the **train** engagements and evaluates it on the
held-out **test** engagements against the expert's label:

| figure | evidence given to the network |
| --- | --- |
| ``full`` | every known hard state of the row (a missing track is already unknown) |
| ``track_missing`` | as ``full`` but the four scores S_A, S_H, S_V, S_D removed (unknown): the radar track's numbers lost while the binaries stay |
| ``soft`` | the scores as membership degrees (virtual evidence, the ``mu_*`` columns), the binaries hard |
| ``train_full`` | ``full`` on the training rows (for reference) |

Each figure: accuracy, per-class recall (NaN for a class without test rows), the confusion
matrix (rows: label, columns: network, :data:`~bvr_nodes.core.tactics.maneuvers.MANEUVER_NAMES` order)
and the posterior's calibration (:func:`calibration`: reliability bins of the top probability,
ECE, NLL). The label is the dataset's ``expert_maneuver`` column: the expert rules for a
``bvr-make-dataset`` dataset, the learnt teacher for a research teacher's one
(``experiments/teachers/``; its test rows come from rounds against opponents outside the
training set).

Outputs ``<out>.bif``, ``<out>.xmlbif``, ``<out>.json`` and the runtime tables ``<out>.npz``
(what ``tactics_node`` loads; default ``--out`` is the shipped ``bvr_nodes/models/tactics``);
the metadata holds the data size, the prior, ``accuracy`` (the three held-out accuracies),
``evaluation`` (everything above), the dataset's sidecar (without its per-engagement list) and
a BIF / XMLBIF / NPZ round-trip check (largest posterior difference on the test rows after
reloading each file). Beside the model the sidecar itself is copied as
``<out>_dataset.json``.

With ``--teacher teacher.json`` the labels are replaced by that teacher table's
(:mod:`~bvr_nodes.training.teacher_table`) before the fit: every row of a teacher's dataset
(the key needs its ``inside_r_ne`` column), or, for a ``bvr-make-dataset`` dataset, the rows of
the keys a table keyed on what the network sees decides. A subset of a learnt teacher's
overrides, fitted this way, is how each override is tried on its own.

Usage: ``bvr-train-tactics [--dataset out/tactics_dataset] [--out bvr_nodes/models/tactics]
[--prior backoff] [--seed 0] [--teacher teacher.json]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics import expert
from bvr_nodes.core.tactics.bayes import PriorConfig, TacticSelector
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, load_maneuver_config
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.models import model_path
from bvr_nodes.training.dataset import read_rows
from bvr_nodes.training.teacher_table import (
    load_teacher,
    parent_key,
    parent_overrides,
    row_key,
    teacher_label,
)

Hard = dict[str, str | None]
Soft = dict[str, dict[str, float]]
DEFAULT_OUT = model_path("tactics")
TARGET_ACCURACY = 0.90
#: ``--parents``: the network's layout by name (``auto``: as the dataset's columns say).
PARENTS: dict[str, tuple[str, ...]] = {"ten": fuzzy.VARIABLES, "nine": fuzzy.PAPER_VARIABLES,
                                       "threat": fuzzy.THREAT_VARIABLES,
                                       "launch": fuzzy.LAUNCH_VARIABLES}


def hard_evidence(row: Mapping[str, str]) -> Hard:
    """Hard state of every network variable from a CSV row (``None`` = unknown)."""
    return {v: (row.get(v) or None) for v in fuzzy.ALL_VARIABLES}


def soft_evidence(row: Mapping[str, str]) -> tuple[Hard, Soft]:
    """(hard binaries, score membership degrees) from a CSV row, as
    :meth:`TacticSelector.evidence` builds them with ``soft=True``."""
    hard: Hard = {v: (row.get(v) or None) for v in fuzzy.BINARY_VARIABLES}
    virtual: Soft = {}
    for v in fuzzy.SCORE_VARIABLES:
        cells = {s: row[f"mu_{v}_{s}"] for s in fuzzy.STATES[v]}
        if all(cells.values()):
            virtual[v] = {s: float(x) for s, x in cells.items()}
    return hard, virtual


def without_track(evidence: Hard) -> Hard:
    """The same evidence with the four scores unknown."""
    return {v: (None if v in fuzzy.SCORE_VARIABLES else s) for v, s in evidence.items()}


#: Equal-width bins of the top posterior probability in the reliability diagram.
CALIBRATION_BINS = 10


def calibration(top_p: np.ndarray, correct: np.ndarray, true_p: np.ndarray,
                bins: int = CALIBRATION_BINS) -> dict[str, Any]:
    """Reliability of the argmax: per bin of its probability, the mean probability against how
    often it was the label; the expected calibration error (ECE, bin-size weighted |gap|), the
    mean negative log-likelihood of the label and the Brier-style mean top probability.

    | key | meaning |
    | --- | --- |
    | bins | ``[lo, hi, n, mean top probability, accuracy]`` per non-empty bin |
    | ece | Σ n_b / n · abs(accuracy_b − confidence_b) |
    | nll | mean −ln P(label) (P floored at 1e-12) |
    | mean_confidence, accuracy | over all rows |
    """
    n = len(top_p)
    if n == 0:
        return {"bins": [], "ece": None, "nll": None, "mean_confidence": None, "accuracy": None}
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.digitize(top_p, edges[1:-1], right=True), 0, bins - 1)
    rows, ece = [], 0.0
    for b in range(bins):
        m = idx == b
        k = int(m.sum())
        if not k:
            continue
        conf, acc = float(top_p[m].mean()), float(correct[m].mean())
        ece += k / n * abs(acc - conf)
        rows.append([round(float(edges[b]), 2), round(float(edges[b + 1]), 2), k,
                     round(conf, 4), round(acc, 4)])
    return {"bins": rows, "ece": round(ece, 4),
            "nll": round(float(-np.log(np.maximum(true_p, 1e-12)).mean()), 4),
            "mean_confidence": round(float(top_p.mean()), 4),
            "accuracy": round(float(correct.mean()), 4)}


def score(selector: TacticSelector, evidence: Sequence[tuple[Hard, Soft | None]],
          labels: Sequence[str]) -> dict[str, Any]:
    """Accuracy, per-class recall (``None`` without support: JSON has no NaN), the confusion
    matrix (rows: true, columns: predicted) and the posterior's :func:`calibration`."""
    n = len(MANEUVER_NAMES)
    pos = {m: i for i, m in enumerate(MANEUVER_NAMES)}
    confusion = np.zeros((n, n), dtype=int)
    top, true_p = np.zeros(len(labels)), np.zeros(len(labels))
    correct = np.zeros(len(labels), dtype=bool)
    for i, ((hard, virtual), label) in enumerate(zip(evidence, labels)):
        known = {v: s for v, s in hard.items() if s is not None}
        p = selector.posterior_array(known, virtual)
        pred = int(np.argmax(p))  # ties: first in Table 1 order, as predict()
        confusion[pos[label], pred] += 1
        top[i], true_p[i], correct[i] = p[pred], p[pos[label]], pred == pos[label]
    total = int(confusion.sum())
    support = confusion.sum(axis=1)
    return {
        "n": total,
        "accuracy": float(np.trace(confusion) / total) if total else None,
        "recall": {m: (float(confusion[i, i] / support[i]) if support[i] else None)
                   for i, m in enumerate(MANEUVER_NAMES)},
        "support": {m: int(support[i]) for i, m in enumerate(MANEUVER_NAMES)},
        "confusion": confusion.tolist(),
        "labels": list(MANEUVER_NAMES),
        "calibration": calibration(top, correct, true_p),
    }


def round_trip(selector: TacticSelector, paths: Mapping[str, Path],
               evidence: Sequence[tuple[Hard, Soft | None]]) -> dict[str, float]:
    """Largest |posterior difference| after reloading each saved file, over ``evidence``."""
    out = {}
    for kind in ("bif", "xmlbif", "npz"):
        other = TacticTables.load(paths[kind]) if kind == "npz" \
            else TacticSelector.load(paths[kind])
        worst = 0.0
        for hard, virtual in evidence:
            known = {v: s for v, s in hard.items() if s is not None}
            a = selector.posterior_array(known, virtual)
            b = other.posterior_array(known, virtual)
            worst = max(worst, float(np.max(np.abs(a - b))))
        out[kind] = worst
    return out


def train(dataset_dir: str | Path, out: str | Path = DEFAULT_OUT,
          prior: PriorConfig | None = None, seed: int = 0, command: str = "",
          round_trip_rows: int = 2000, disengage_when_empty: bool | None = None,
          keep_in_area: bool | None = None,
          maneuvers: Mapping[str, Any] | None = None,
          teacher: Mapping[str, str] | None = None, parents: str = "auto",
          relabel_threat: str | None = None) -> dict[str, Any]:
    """Fit on the train split, evaluate on the test split, save; returns the metadata.
    ``parents``: the layout (:data:`PARENTS`); ``auto`` as the dataset's columns say.
    ``relabel_threat``: relabel every row with the expert rules of this threat variant
    (:data:`~bvr_nodes.core.tactics.expert.THREAT_VARIANTS`) from its hard states, before
    ``teacher``: one flown dataset then yields the network of each variant.
    ``teacher``: relabel every row with this teacher table (key → maneuver where it differs
    from the expert, :func:`~bvr_nodes.training.teacher_table.load_teacher`) before the fit:
    every row of a teacher's dataset (its rows carry ``inside_r_ne``), else the rows of the keys
    of a teacher keyed on what the network sees.
    ``maneuvers``: :class:`~bvr_nodes.core.tactics.maneuvers.ManeuverConfig` keys the network
    is to be flown with (metadata ``maneuvers``, read by the Tactician); ``None``: as the
    dataset's labels were flown (its sidecar's ``tactics.maneuver_config``), else the
    defaults. A dataset without the contact column C (written before C existed) fits the
    paper's nine parents."""
    dataset_dir = Path(dataset_dir)
    sidecar_path = dataset_dir / "dataset.json"
    try:
        sidecar = json.loads(sidecar_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"--dataset: cannot read {sidecar_path}: {exc}") from exc
    try:
        rows = read_rows(dataset_dir / sidecar.get("csv", "dataset.csv"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"--dataset: {exc}") from exc
    if relabel_threat is not None:
        if relabel_threat not in expert.THREAT_VARIANTS:
            raise ConfigError(f"--relabel-threat: {relabel_threat!r} is not one of "
                              f"{expert.THREAT_VARIANTS}")
        parent = expert.threat_parent(relabel_threat)
        if rows and parent is not None and parent not in rows[0]:
            raise ConfigError(f"--relabel-threat {relabel_threat}: {dataset_dir} has no "
                              f"{parent} column (a dataset written before {parent} existed)")
        for r in rows:
            r["expert_maneuver"] = expert.maneuver_from_states(hard_evidence(r),
                                                               relabel_threat).value
    if teacher is not None:
        if not rows or "inside_r_ne" in rows[0]:
            for r in rows:
                r["expert_maneuver"] = teacher_label(teacher, row_key(r))
        else:
            # A bvr-make-dataset dataset (expert labels, no R_ne flag): a teacher keyed on what
            # the network sees (both flag values alike, as the policy teacher writes) relabels
            # the rows of its keys; the other rows keep their labels.
            by_parent = parent_overrides(teacher)
            if by_parent is None:
                raise ConfigError(f"--teacher: {dataset_dir} has no inside_r_ne column, and the "
                                  "teacher decides some key differently inside and outside R_ne, "
                                  "so its rows' labels are unknown (a teacher's dataset has "
                                  "the column, bvr-make-dataset's has not)")
            for r in rows:
                key = parent_key(row_key({**r, "inside_r_ne": "0"}))
                if key in by_parent:
                    r["expert_maneuver"] = by_parent[key]
    train_rows = [r for r in rows if r["split"] == "train"]
    test_rows = [r for r in rows if r["split"] == "test"]
    if not train_rows or not test_rows:
        raise ConfigError(f"--dataset: needs train and test rows, got {len(train_rows)} train "
                          f"and {len(test_rows)} test")
    prior = prior or PriorConfig()
    t0 = time.perf_counter()
    train_ev = [hard_evidence(r) for r in train_rows]
    train_y = [r["expert_maneuver"] for r in train_rows]
    summary = {k: v for k, v in sidecar.items() if k != "per_engagement"}
    # A dataset written before the contact parent C existed has no C column: its labels never
    # saw C, so it fits the paper's nine-parent network (which loads and flies as it did).
    # ``auto``: the columns a dataset has say its layout: C and T (eleven), C (ten),
    # neither (nine).
    first = train_rows[0]
    if parents == "auto":
        variables = (fuzzy.PAPER_VARIABLES if "C" not in first
                     else fuzzy.THREAT_VARIABLES if first.get("T") else fuzzy.VARIABLES)
    else:
        if parents not in PARENTS:
            raise ConfigError(f"--parents: {parents!r} is not one of {tuple(PARENTS)}")
        variables = PARENTS[parents]
        missing = [v for v in variables if v not in first]
        if missing:
            raise ConfigError(f"--parents {parents}: {dataset_dir} has no {missing} column")
    selector = TacticSelector.fit(train_ev, train_y, prior, seed, metadata={
        "dataset": summary, "command": command}, variables=variables)
    fit_s = time.perf_counter() - t0

    test_y = [r["expert_maneuver"] for r in test_rows]
    full = [(hard_evidence(r), None) for r in test_rows]
    evaluation = {
        "full": score(selector, full, test_y),
        "track_missing": score(selector, [(without_track(h), None) for h, _ in full], test_y),
        "soft": score(selector, [soft_evidence(r) for r in test_rows], test_y),
        "train_full": score(selector, [(h, None) for h in train_ev], train_y),
    }
    no_track = [i for i, r in enumerate(test_rows) if r["S"] != fuzzy.YES]
    evaluation["test_rows_without_track"] = len(no_track)
    flown = maneuvers if maneuvers is not None else sidecar.get("tactics", {}).get(
        "maneuver_config")
    selector.metadata.update({
        "accuracy": {k: round(evaluation[k]["accuracy"], 4)
                     for k in ("full", "track_missing", "soft")},
        "target_accuracy": TARGET_ACCURACY,
        "ece": {k: evaluation[k]["calibration"]["ece"] for k in ("full", "soft")},
        # How the labels were flown: a network learnt with the disengage flies with it.
        # How the network is to be flown (Tactician reads these): as its labels were flown
        # (the dataset's sidecar), unless the command line says otherwise.
        "disengage_when_empty": bool(
            sidecar.get("tactics", {}).get("disengage_when_empty", False)
            if disengage_when_empty is None else disengage_when_empty),
        "keep_in_area": bool(sidecar.get("tactics", {}).get("keep_in_area", False)
                             if keep_in_area is None else keep_in_area),
        **({"maneuvers": dict(flown)} if flown else {}),
        **({"teacher_overrides": dict(sorted(teacher.items()))} if teacher is not None else {}),
        "evaluation": evaluation,
        "train_rows": len(train_rows), "test_rows": len(test_rows),
        "train_engagements": len({r["engagement"] for r in train_rows}),
        "test_engagements": len({r["engagement"] for r in test_rows}),
        "fit_time_s": round(fit_s, 2),
    })
    paths = selector.save(out)
    rng = np.random.default_rng(seed)
    probe = [full[int(i)] for i in rng.permutation(len(full))[:round_trip_rows]]
    probe += [soft_evidence(test_rows[int(i)]) for i in rng.permutation(len(full))[:200]]
    selector.metadata["round_trip_max_abs_diff"] = round_trip(selector, paths, probe)
    paths = selector.save(out)  # again, now with the round-trip figures in the metadata
    stem = Path(out)
    (stem.with_name(stem.name + "_dataset.json")).write_text(
        json.dumps(sidecar, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return selector.full_metadata()


def _table(ev: Mapping[str, Any]) -> str:
    head = "expert \\ network | " + " | ".join(ev["labels"])
    lines = [head]
    for m, row in zip(ev["labels"], ev["confusion"]):
        lines.append(f"{m} | " + " | ".join(str(x) for x in row))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-train-tactics``: 0 on success (target met or not), 2 on bad input."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default="out/tactics_dataset",
                    help="folder holding dataset.csv and dataset.json (bvr-make-dataset --out)")
    ap.add_argument("--out", default=DEFAULT_OUT, help="output stem (.bif/.xmlbif/.json/.npz)")
    ap.add_argument("--prior", default="backoff", choices=("backoff", "dirichlet", "BDeu", "K2"),
                    help="Dirichlet prior of the Bayesian estimation (PriorConfig)")
    ap.add_argument("--pseudo-count", type=float, default=1.0, help="PriorConfig.pseudo_count")
    ap.add_argument("--backoff-weight", type=float, default=1.0,
                    help="PriorConfig.backoff_weight")
    ap.add_argument("--seed", type=int, default=0, help="seed of the missing-value imputation")
    ap.add_argument("--disengage-when-empty", action=argparse.BooleanOptionalAction,
                    default=None, help="record that the network flies with the out-of-missiles "
                    "disengage (default: as the dataset's labels were flown)")
    ap.add_argument("--keep-in-area", action=argparse.BooleanOptionalAction, default=None,
                    help="record that the network flies with the area keep-in (default: as the "
                    "dataset's labels were flown)")
    ap.add_argument("--maneuver-config", default=None, metavar="YAML",
                    help="ManeuverConfig keys the network is to be flown with (recorded in its "
                    "metadata, as tactics_node's maneuver_config; default: as the dataset's "
                    "labels were flown, else the library defaults)")
    ap.add_argument("--teacher", default=None, metavar="JSON",
                    help="relabel the rows with this teacher table (a teacher.json, "
                    "bvr_nodes.training.teacher_table, or a subset of one) before the fit")
    ap.add_argument("--parents", default="auto", choices=("auto", *PARENTS),
                    help="the network's parents: ten (C), nine (the paper's), threat (ten + "
                    "T), launch (ten + K); default auto: as the dataset's columns say")
    ap.add_argument("--relabel-threat", default=None, choices=expert.THREAT_VARIANTS,
                    help="relabel every row with the expert rules of this threat variant "
                    "before the fit (one flown dataset, a network per variant)")
    args = ap.parse_args(argv)
    command = " ".join(["bvr-train-tactics", *(sys.argv[1:] if argv is None else argv)])
    try:
        prior = PriorConfig.from_dict({"prior_type": args.prior,
                                       "pseudo_count": args.pseudo_count,
                                       "backoff_weight": args.backoff_weight})
        maneuvers = None
        if args.maneuver_config is not None:
            try:
                maneuvers = load_maneuver_config(args.maneuver_config)
            except ConfigError as exc:
                raise ConfigError(f"--maneuver-config: {exc}") from exc
        teacher = None
        if args.teacher is not None:
            teacher = load_teacher(args.teacher)
        meta = train(args.dataset, args.out, prior, args.seed, command,
                     disengage_when_empty=args.disengage_when_empty,
                     keep_in_area=args.keep_in_area, maneuvers=maneuvers, teacher=teacher,
                     parents=args.parents, relabel_threat=args.relabel_threat)
    except ConfigError as exc:
        print(f"bvr-train-tactics: {exc}", file=sys.stderr)
        return 2
    ev = meta["evaluation"]
    print(f"fitted on {meta['train_rows']} rows ({meta['train_engagements']} engagements), "
          f"tested on {meta['test_rows']} rows ({meta['test_engagements']} engagements)")
    for k in ("full", "track_missing", "soft", "train_full"):
        print(f"accuracy {k}: {ev[k]['accuracy']:.4f}")
    print("recall (full): " + ", ".join(
        f"{m} {'-' if r is None else f'{r:.3f}'} (n={ev['full']['support'][m]})"
        for m, r in ev["full"]["recall"].items()))
    print(_table(ev["full"]))
    for k in ("full", "soft"):
        c = ev[k]["calibration"]
        print(f"calibration {k}: ECE {c['ece']}, mean top probability {c['mean_confidence']}, "
              f"NLL {c['nll']}")
    print(f"round trip max |dP|: {meta['round_trip_max_abs_diff']}")
    print(f"saved {args.out}.bif / .xmlbif / .json / .npz")
    if ev["full"]["accuracy"] < TARGET_ACCURACY:
        print(f"warning: held-out accuracy below the {TARGET_ACCURACY:.0%} target",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
