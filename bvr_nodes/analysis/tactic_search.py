"""``bvr-search-tactics``: learn how the network reads a threat from outcomes, by paired tournaments.

The network's rows that a threat parent decides (T: a shot believed in the air; K: a launch
known, :mod:`~bvr_nodes.core.sensing.situation`) are where the expert's hand rules have
nothing to say. This search chooses them from outcomes: each candidate is a threat rule of
the expert (:data:`~bvr_nodes.core.tactics.expert.THREAT_VARIANTS`), turned into a network the
way the shipped one is made, and flown against the training opponents on the same
geometries as the incumbent, so that the rounds are exactly paired.

| step | what | output (``--out DIR``, per candidate ``C``) |
| --- | --- | --- |
| 1 | fly the candidate's rule against the opponents, with the AI's maneuver library, and label its own rows (``bvr-make-dataset --opponents``: the situations its policy meets, those after a kill included) | ``C/dataset/`` |
| 2 | fit the paper's network on them by pgmpy's Bayesian estimation, with the candidate's threat parent (``bvr-train-tactics --parents``) | ``C/tactics.*`` |
| 3 | fly the network against every opponent, ``--rounds`` per opponent, both colours (``bvr-tournament``; ``--ray`` runs the rounds on a Ray cluster) | ``C/rounds/`` |
| 4 | the paired effect of W − L per round over the incumbent (the first candidate), pooled and per opponent, 95 % intervals clustered by geometry | ``search.json``, ``search.md`` |

The candidate ``shipped`` is the network of ``--network`` as it is (steps 1–2 skipped): the
usual incumbent. The candidate ``outcomes`` learns from the outcomes of the others' flights
instead of taking one rule whole: its dataset pools the rows of every other candidate that
reads K or no threat parent (``ignore`` and the ``launch_`` rules), each engagement weighted
by how it ended for the labeller (:data:`OUTCOME_WEIGHTS`: a win counts twice, a draw once, a
loss not at all), and pgmpy's Bayesian estimation fits the eleven parents with K on them.
Where the rules agree the labels do too; where they differ, the posterior is the share of
their rows that ended well, so it spreads where the outcomes do not separate the rules.

The rule that picks the winner is fixed before the run (:func:`passes`): the pooled interval
lies above 0 and no opponent's interval lies below 0; of those that pass, the largest pooled
effect wins, else the incumbent stays. The winner is a proposal: what ships is
decided on the validation set, and the test set is flown once for what ships.

Every step is skipped when its output exists, so a stopped search resumes.

Usage: ``bvr-search-tactics --candidates shipped,launch_shoot_support_defend,...
[--opponents league] [--rounds 20] [--seed 7000] [--engagements 96] [--workers 2]
[--ray ADDRESS] [--out runs/tactic_search]``
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bvr_nodes.analysis.tournament import Settings, tournament
from bvr_nodes.analysis.tournament_tables import (
    paired_effect,
    read_results,
    seat_stats,
)
from bvr_nodes.core.common.config import ConfigError, load_scenario
from bvr_nodes.core.tactics import doctrine_family, expert
from bvr_nodes.core.tactics.maneuvers import load_maneuver_config
from bvr_nodes.core.tactics.seats import POLICIES
from bvr_nodes.models import model_path
from bvr_nodes.paths import share_path
from bvr_nodes.training import dataset, train_tactics

#: The candidate that is the ``--network`` as it is.
SHIPPED = "shipped"
#: The candidate fitted on the other candidates' rows, weighted by outcome (module docstring).
OUTCOMES = "outcomes"
#: How many times a dataset row counts in ``outcomes``, by the labeller's result.
OUTCOME_WEIGHTS: dict[str, int] = {"win": 2, "draw": 1, "loss": 0}


def parents_of(variant: str) -> str:
    """The ``--parents`` layout a variant's network needs (:data:`OUTCOMES`: ten + K)."""
    if variant == OUTCOMES:
        return "launch"
    return {None: "ten", "K": "launch", "T": "threat"}[expert.threat_parent(variant)]


def opponent_seats(text: str) -> tuple[str, ...]:
    """``league`` / ``validation`` / ``test``: every member of that set; else a comma-separated
    list of tactic seats. ``ValueError`` naming what is wrong."""
    if text in doctrine_family.SETS:
        return tuple(f"{text}-{i}" for i in range(doctrine_family.SETS[text][1]))
    seats = tuple(s for s in text.split(",") if s)
    bad = [s for s in seats if s not in POLICIES or s == "bayes"]
    if not seats or bad:
        raise ValueError(f"--opponents: {bad or text!r} are not rule seats or a set "
                         f"({', '.join(doctrine_family.SETS)})")
    return seats


@dataclass(frozen=True)
class Search:
    """One search's settings (the command line)."""

    candidates: tuple[str, ...]
    opponents: tuple[str, ...]
    rounds: int
    seed: int
    engagements: int
    dataset_seed: int
    maneuvers: dict[str, Any]
    maneuver_config: str
    network: str
    workers: int
    ray: str | None
    out: Path
    max_time_s: float | None = None  # None: 300 s a dataset engagement, the scenario's a round
    controller: str = "actor"


def pooled_sources(candidates: Sequence[str]) -> list[str]:
    """The candidates whose rows :data:`OUTCOMES` pools: those without T."""
    return [c for c in candidates
            if c not in (SHIPPED, OUTCOMES) and expert.threat_parent(c) != "T"]


def pool_by_outcome(sources: Sequence[Path], out: Path) -> dict[str, Any]:
    """Write ``out/dataset.csv`` + ``dataset.json``: the rows of the datasets ``sources``
    repeated :data:`OUTCOME_WEIGHTS` times by the labeller's result in their engagement;
    returns the sidecar (its ``pooled`` key: rows kept per source and result)."""
    out.mkdir(parents=True, exist_ok=True)
    kept: dict[str, dict[str, int]] = {}
    with open(out / "dataset.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=dataset.COLUMNS)
        writer.writeheader()
        for src in sources:
            side = json.loads((src / "dataset.json").read_text(encoding="utf-8"))
            result = {}
            for e in side["per_engagement"]:
                colour = next(c for c, seat in e["seats"].items() if seat == dataset.LABELLER)
                result[str(e["engagement"])] = e["outcome"][colour]
            counts = kept.setdefault(src.parent.name, {r: 0 for r in OUTCOME_WEIGHTS})
            for row in dataset.read_rows(src / side.get("csv", "dataset.csv")):
                r = result[row["engagement"]]
                counts[r] += 1
                row["engagement"] = f"{src.parent.name}:{row['engagement']}"
                writer.writerows([row] * OUTCOME_WEIGHTS[r])
    sidecar = {"csv": "dataset.csv", "labeller": "outcome-weighted pool",
               "weights": OUTCOME_WEIGHTS, "pooled": kept,
               "sources": [str(s) for s in sources]}
    (out / "dataset.json").write_text(json.dumps(sidecar, indent=1) + "\n", encoding="utf-8")
    return sidecar


def candidate_network(search: Search, c: str) -> str:
    """The network file candidate ``c`` is flown as: ``--network`` for :data:`SHIPPED`, else
    its own fit (steps 1–2, skipped when done)."""
    if c == SHIPPED:
        return search.network
    folder = search.out / c
    stem = folder / "tactics"
    if c == OUTCOMES and not (folder / "dataset" / "dataset.json").is_file():
        before = search.candidates[:search.candidates.index(OUTCOMES)]
        pool_by_outcome([search.out / s / "dataset" for s in pooled_sources(before)],
                        folder / "dataset")
    elif not (folder / "dataset" / "dataset.json").is_file():
        dataset.make_dataset(
            folder / "dataset", search.engagements, seed=search.dataset_seed,
            controller=search.controller, workers=search.workers,
            max_time_s=search.max_time_s or 300.0, labeller=dataset.Labeller(
                c, search.opponents, search.maneuvers, disengage_when_empty=True,
                keep_in_area=True),
            command=f"bvr-search-tactics candidate {c}")
    if not stem.with_suffix(".npz").is_file():
        train_tactics.train(folder / "dataset", stem, disengage_when_empty=True,
                            keep_in_area=True, maneuvers=search.maneuvers,
                            parents=parents_of(c),
                            command=f"bvr-search-tactics candidate {c}")
    return str(stem.with_suffix(".npz"))


def fly(search: Search, c: str, network: str) -> list[dict]:
    """Step 3: the candidate's rounds against every opponent (read back when flown)."""
    folder = search.out / c / "rounds"
    if not (folder / "results.json").is_file():
        scenario = share_path("config", "scenario_default.yaml")
        base = load_scenario(scenario)
        settings = Settings(base, search.max_time_s or base.max_time_s, controller=search.controller,
                            network=network, maneuver_config=search.maneuvers)
        tournament([network, *search.opponents], search.rounds, search.seed, settings,
                   str(scenario), folder, search.workers, search.ray, 0, progress=False,
                   focus=network)
    return read_results(folder)["rounds"]


def passes(effect: dict[str, tuple[int, float, float, float]]) -> bool:
    """The search's rule (module docstring): pooled interval above 0, none below 0."""
    return effect["all"][2] > 0.0 and all(hi >= 0.0 for _, _, _, hi in effect.values())


def run(search: Search) -> dict[str, Any]:
    """Every step for every candidate; writes and returns ``search.json``'s document."""
    search.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    incumbent: tuple[list[dict], str] | None = None
    for c in search.candidates:
        network = candidate_network(search, c)
        rounds = fly(search, c, network)
        stats = seat_stats(rounds, network)
        row: dict[str, Any] = {
            "candidate": c, "network": network, "rounds": stats.rounds,
            "wins": stats.wins, "draws": stats.draws, "losses": stats.losses,
            "net_per_round": round((stats.wins - stats.losses) / max(stats.rounds, 1), 4),
            "engagement_losses_per_round": round(sum(stats.destroyed) / max(stats.rounds, 1), 4),
            "missiles_per_round": round(sum(stats.launches) / max(stats.rounds, 1), 3)}
        if incumbent is None:
            incumbent = (rounds, network)
        else:
            effect = paired_effect(incumbent[0], incumbent[1], rounds, network)
            row["paired"] = {k: [n, round(m, 4), round(lo, 4), round(hi, 4)]
                             for k, (n, m, lo, hi) in effect.items()}
            row["passes"] = passes(effect)
        rows.append(row)
    winners = [r for r in rows[1:] if r["passes"]]
    chosen = max(winners, key=lambda r: r["paired"]["all"][1])["candidate"] if winners \
        else rows[0]["candidate"]
    doc = {"candidates": rows, "chosen": chosen, "opponents": list(search.opponents),
           "rounds_per_opponent": search.rounds, "seed": search.seed,
           "engagements": search.engagements, "dataset_seed": search.dataset_seed,
           "maneuver_config": search.maneuver_config, "maneuvers": search.maneuvers}
    (search.out / "search.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (search.out / "search.md").write_text(search_md(doc), encoding="utf-8")
    return doc


def search_md(doc: dict[str, Any]) -> str:
    """The candidates as a markdown table, the incumbent first, and the chosen one."""
    lines = ["| candidate | W/D/L | W − L / round | engagement losses / round | missiles / round "
             "| paired Δ (W − L) vs the first [95 %] | opponents with Δ < 0 (interval) | passes |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in doc["candidates"]:
        p = r.get("paired")
        delta = "-" if p is None else f"{p['all'][1]:+.3f} [{p['all'][2]:+.3f}, {p['all'][3]:+.3f}]"
        worse = "-" if p is None else ", ".join(
            k for k, v in sorted(p.items()) if k != "all" and v[3] < 0.0) or "none"
        lines.append(f"| {r['candidate']} | {r['wins']}/{r['draws']}/{r['losses']} | "
                     f"{r['net_per_round']:+.3f} | {r['engagement_losses_per_round']:.3f} | "
                     f"{r['missiles_per_round']:.2f} | {delta} | {worse} | "
                     f"{'-' if p is None else ('yes' if r['passes'] else 'no')} |")
    return "\n".join(lines) + f"\n\nChosen: {doc['chosen']}\n"


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-search-tactics``: 0 when the search ran, 2 on bad input."""
    ap = argparse.ArgumentParser(prog="bvr-search-tactics",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", required=True,
                    help=f"comma-separated: {SHIPPED} (the --network as it is), threat "
                    f"variants ({', '.join(expert.THREAT_VARIANTS)}) or {OUTCOMES} (the "
                    "others' rows weighted by outcome, after them); the first is the incumbent")
    ap.add_argument("--opponents", default="league",
                    help="a doctrine-family set (league, validation, test) or comma-separated "
                    "rule seats (default: league)")
    ap.add_argument("--rounds", type=int, default=20, help="rounds per opponent (default 20)")
    ap.add_argument("--seed", type=int, default=7000, help="first geometry seed (default 7000)")
    ap.add_argument("--engagements", type=int, default=96,
                    help="engagements of each candidate's dataset (default 96)")
    ap.add_argument("--dataset-seed", type=int, default=0, help="seed of those engagements")
    ap.add_argument("--maneuver-config", default=share_path("config", "tactics_ai.yaml"),
                    metavar="YAML", help="the AI's maneuver library (default: the shipped "
                    "config/tactics_ai.yaml)")
    ap.add_argument("--network", default=model_path("tactics.bif"),
                    help=f"the {SHIPPED} candidate's network (default: the shipped one)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="worker processes (default: the CPU count)")
    ap.add_argument("--ray", default=os.environ.get("RAY_ADDRESS"), metavar="ADDRESS",
                    help="fly the rounds as Ray tasks on this cluster ('local': start one; "
                    "default: $RAY_ADDRESS, else worker processes)")
    ap.add_argument("--max-time-s", type=float, default=None,
                    help="sim s of a dataset engagement and of a round (default: 300 s an "
                    "engagement, the scenario's a round)")
    ap.add_argument("--controller", choices=("actor", "pid"), default="actor",
                    help="what flies the setpoints (default: the trained actor)")
    ap.add_argument("--out", type=Path, default=Path("runs/tactic_search"), help="output folder")
    args = ap.parse_args(argv)
    try:
        candidates = tuple(c for c in args.candidates.split(",") if c)
        bad = [c for c in candidates
               if c not in (SHIPPED, OUTCOMES) and c not in expert.THREAT_VARIANTS]
        if len(candidates) < 2 or bad or len(set(candidates)) < len(candidates):
            raise ValueError(f"--candidates: need two or more distinct names of {SHIPPED}, "
                             f"{OUTCOMES} or {expert.THREAT_VARIANTS}, got {list(candidates)}")
        if OUTCOMES in candidates and not pooled_sources(
                candidates[:candidates.index(OUTCOMES)]):
            raise ValueError(f"--candidates: {OUTCOMES} needs ignore or a launch_ rule before it")
        if args.rounds < 1 or args.engagements < 1 or args.workers < 1:
            raise ValueError("--rounds, --engagements and --workers must be at least 1")
        if args.max_time_s is not None and not 1.0 <= args.max_time_s <= 36_000.0:
            raise ValueError(f"--max-time-s: {args.max_time_s} is out of range [1, 36000]")
        search = Search(candidates, opponent_seats(args.opponents), args.rounds, args.seed,
                        args.engagements, args.dataset_seed,
                        load_maneuver_config(args.maneuver_config), str(args.maneuver_config),
                        str(args.network), args.workers, args.ray, args.out,
                        args.max_time_s, args.controller)
    except (ValueError, ConfigError) as exc:
        print(f"bvr-search-tactics: {exc}", file=sys.stderr)
        return 2
    doc = run(search)
    print(search_md(doc), end="")
    print(f"search: {search.out / 'search.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
