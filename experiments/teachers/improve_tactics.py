"""``experiments.teachers.improve_tactics``: a tactic teacher stronger than the hand rules, learnt from outcomes.

The expert rules (:mod:`~bvr_nodes.core.tactics.expert`) label the first dataset; a network
fitted to them can only copy them. This command improves the *teacher* by outcome-driven
iteration, and fits the paper's network (same structure, Bayesian Dirichlet estimation by
:func:`bvr_nodes.training.train_tactics.train`) to what the teacher became:

| step | what |
| --- | --- |
| 0 | teacher T₀ = the expert rules; network N₀ = ``--start`` (the network fitted to the expert dataset) |
| 1 | fly ``--rounds`` random-geometry rounds (worker processes, or Ray with ``--ray``): the learner seat flies N_i and *explores*: at a decision, with probability ``--epsilon`` it flies a random other maneuver for ``--hold-s`` |
| 2 | every second of the learner's flight is a sample: its teacher key (below), the maneuver flown, and the return G = ±0.5^((t_end − t) / ``--half-life-s``) of the round's outcome (+ won, − lost or crashed or left the area, 0 draw), minus ``--miss-cost`` × 0.5^((t_miss − t) / half-life) for each of its later missiles that missed (a wasted shot costs, even in a draw) |
| 3 | Q(key, maneuver) = mean return, over rounds; T_i+1(key) = the maneuver of highest Q where it beats T_i(key) by more than ``--z`` standard errors, both seen in ≥ ``--min-rounds`` rounds; elsewhere T_i+1 = T_i |
| 4 | relabel every sample of all iterations with T_i+1 and fit N_i+1 on them |

The teacher key is the network's ten hard states **plus one thing the network does not see**:
whether the track is inside the no-escape range R_ne of the launch-zone table
(:func:`~bvr_nodes.core.tactics.doctrines.shot_ranges_m`). The teacher can therefore learn to
hold its fire until R_ne, and the network's posterior for a configuration is a real
distribution: how often the teacher chose each maneuver when the network saw that evidence
(its calibration is measured on held-out rows, ``bvr-train-tactics``).

Opponents of the learner (``--opponents``, cycled over the rounds): ``expert``, ``aggressive``
and ``self`` (N_i, greedy) by default. ``disciplined`` and ``defensive`` are held out: after the
last iteration ``--holdout-rounds`` rounds per held-out opponent are flown by the final network
(greedy) and become the dataset's **test** split, labelled by the final teacher.

Outputs (``--out DIR``):

| path | content |
| --- | --- |
| ``iter_<i>/network.*`` | N_i+1 (``.bif``, ``.xmlbif``, ``.npz``, ``.json``) |
| ``iter_<i>/rounds.json.gz``, ``holdout_rounds.json.gz`` | every round's samples: a rerun with the same settings reads them back instead of flying (resume) |
| ``iter_<i>/report.json`` | the learner's W/D/L per opponent in the rounds of iteration i, the teacher's changes (key, old → new, Q and standard errors) |
| ``teacher.json`` | the final teacher table: key → maneuver, where it differs from the expert |
| ``dataset/dataset.csv``, ``dataset/dataset.json`` | the final dataset in ``bvr-make-dataset``'s format, label column ``expert_maneuver`` = the teacher's label; fit the shipped network from it with ``bvr-train-tactics --dataset DIR/dataset`` |

Usage: ``.venv/bin/python -m experiments.teachers.improve_tactics [--start bvr_nodes/models/tactics.bif] [--iterations 3]
[--rounds 300] [--workers 2] [--ray ADDRESS] [--out runs/improve_tactics]``
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import gzip
import json
import math
import os
import shutil
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.common.config import ConfigError, Scenario, load_scenario
from bvr_nodes.core.flight.aircraft import AGENT_DT_S
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.simulation.geometry import random_scenario
from bvr_nodes.core.simulation.runner import TacticalPilot, make_controller, run_engagement
from bvr_nodes.core.tactics import doctrines
from bvr_nodes.core.tactics.doctrines import DoctrineConfig, keep_in_radius_m
from bvr_nodes.core.tactics.maneuvers import MANEUVERS, Maneuver
from bvr_nodes.core.tactics.tactic_tables import TacticTables, is_network_file
from bvr_nodes.core.tactics.tactics import NS_PER_S, Decision, Tactician
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.training import dataset as ds
from bvr_nodes.training.parallel import map_jobs, single_thread_torch
from bvr_nodes.training.teacher_table import (  # the key and the table, shared with bvr-train-tactics
    expert_label,
    inside_no_escape,
    parent_key,
    row_key,
    save_teacher,
    teacher_key,
    teacher_label,
)

TRAIN_OPPONENTS: tuple[str, ...] = ("expert", "aggressive", "self")
HOLDOUT_OPPONENTS: tuple[str, ...] = ("disciplined", "defensive")
OPPONENTS: tuple[str, ...] = ("expert", "self", *doctrines.DOCTRINES)
#: Extra column of the teacher's dataset: the key feature the network does not see.
EXTRA_COLUMNS: tuple[str, ...] = ("inside_r_ne", "return")



# --------------------------------------------------------------------------- exploring seat

class ExploringTactician(Tactician):
    """The ``bayes`` policy with option exploration, logging one sample per ``sample_s``.

    At each decision (every ``decision_period_s``) it starts, with probability ``epsilon``, an
    option: a uniformly drawn maneuver other than the one flown, held for ``hold_s`` whatever
    the gate says (Tail Escape included: whether it pays is what is being measured). Samples
    are taken only while the network decides (not while out of missiles, when the disengage
    flies): ``(key, maneuver flown, time_s, exploring, dataset row)``. ``keys_seen`` holds the
    :func:`parent_key` of every situation it decided on (every step, not only the samples):
    a round that never met a key is flown the same by a policy that differs only there.

    ``overrides`` (parent key → maneuver; the policy teacher's candidate tables) replace the
    network's posterior by that maneuver's one-hot wherever the situation's parent key is
    listed, as a network fitted to those labels decides.
    """

    def __init__(self, selector: TacticTables, *, epsilon: float, hold_s: float, seed: int,
                 sample_s: float = 1.0, branch: tuple[float, str] | None = None,
                 overrides: Mapping[str, str] | None = None, **kwargs: Any) -> None:
        super().__init__("bayes", selector, **kwargs)
        self.overrides = {k: Maneuver(m) for k, m in (overrides or {}).items()}
        self.keys_seen: set[str] = set()
        self.epsilon, self.hold_ns = float(epsilon), round(hold_s * NS_PER_S)
        # A forced option (the rollout teacher's branch): maneuver, from this sim time, hold_s.
        self._branch = (None if branch is None
                        else (round(branch[0] * NS_PER_S), Maneuver(branch[1])))
        self.sample_ns = round(sample_s * NS_PER_S)
        self.rng = np.random.default_rng(seed)
        self.samples: list[tuple[str, str, float, bool, dict[str, str]]] = []
        self._option: tuple[Maneuver, int] | None = None
        self._next_check_ns = self._next_sample_ns = -1
        self._flown: Maneuver | None = None

    def reset(self) -> None:
        super().reset()
        self._option, self._flown = None, None
        self._next_check_ns = self._next_sample_ns = -1
        self.keys_seen = set()

    def posterior(self, situation: Situation) -> dict[str, float]:
        if not self.overrides or self._disengages(situation):
            return super().posterior(situation)
        m = self.overrides.get(parent_key(teacher_key(fuzzy.hard_states(situation), False)))
        if m is None:
            return super().posterior(situation)
        return {n.value: float(n is m) for n in MANEUVERS}

    def decide(self, situation: Situation, stamp_ns: int) -> Decision:
        empty = self._disengages(situation)
        if not empty:
            self.keys_seen.add(parent_key(teacher_key(fuzzy.hard_states(situation), False)))
        d = super().decide(situation, stamp_ns)
        if self._option is not None and (stamp_ns >= self._option[1] or empty):
            self._option = None
        if self._branch is not None and stamp_ns >= self._branch[0] and not empty:
            self._option = (self._branch[1], stamp_ns + self.hold_ns)
            self._branch = None
        if self._option is None and not empty and stamp_ns >= self._next_check_ns:
            self._next_check_ns = stamp_ns + self.gate.period_ns
            if self.rng.random() < self.epsilon:
                others = [m for m in MANEUVERS if m is not d.maneuver]
                self._option = (others[int(self.rng.integers(len(others)))],
                                stamp_ns + self.hold_ns)
        if self._option is not None:
            m = self._option[0]
            d = Decision(m, "explore", m is not self._flown, d.posterior,
                         self.maneuver_setpoint(m, situation))
        self._flown = d.maneuver
        if not empty and stamp_ns >= self._next_sample_ns:
            self._next_sample_ns = stamp_ns + self.sample_ns
            row = ds.situation_row(situation)
            row["inside_r_ne"] = "1" if inside_no_escape(situation) else "0"
            self.samples.append((row_key(row), d.maneuver.value, situation.time_s,
                                 self._option is not None, row))
        return d


# --------------------------------------------------------------------------- rounds

@dataclass(frozen=True)
class RoundJob:
    """One round of an iteration (picklable: it travels to the workers).

    | field | meaning |
    | --- | --- |
    | index | round id, unique over the run (the dataset's ``engagement``) |
    | seed | geometry and scenario seed (:func:`~bvr_nodes.core.simulation.geometry.random_scenario`) |
    | learner | the learner's colour (``red`` / ``blue``) |
    | opponent | :data:`OPPONENTS` entry (``self`` = the learner's network, greedy) or the path of a fitted network (:func:`~bvr_nodes.core.tactics.tactic_tables.is_network_file`: a past policy, flown as its metadata says) |
    | network | the learner's network (``.bif`` with its ``.npz``, or the ``.npz``) |
    | epsilon, hold_s | exploration (0: greedy, the held-out rounds) |
    | base, max_time_s, actor_model | scenario, time limit, actor |
    | keep_in_area | the learner (and ``self``) bend headings away from the area's boundary, as the shipped AI flies (:class:`~bvr_nodes.core.tactics.tactics.Tactician`) |
    | branch | ``(time_s, maneuver)``: from that sim time the learner flies that maneuver for ``hold_s``, then its network again (the rollout teacher's branches; ``None``: no branch) |
    | overrides | ``((parent key, maneuver), ...)``: the learner decides these keys so (:class:`ExploringTactician`; the policy teacher's candidates) |
    | opponent_network | the network ``self`` flies (``None``: the learner's; the policy teacher's check of its fitted network keeps ``self`` on the start network) |
    """

    index: int
    seed: int
    learner: str
    opponent: str
    network: str
    epsilon: float
    hold_s: float
    base: Scenario
    max_time_s: float
    actor_model: str
    keep_in_area: bool = True
    branch: tuple[float, str] | None = None
    overrides: tuple[tuple[str, str], ...] = ()
    opponent_network: str | None = None


@functools.cache
def _tables(path: str) -> TacticTables:
    return TacticTables.load(path)


@functools.cache
def _controller(path: str):
    return make_controller("actor", path)  # stateless MLP: one per process serves both seats


def play(job: RoundJob) -> dict[str, Any]:
    """Fly one round; the learner's samples and the outcome from its side."""
    single_thread_torch()
    scenario, _drawn = random_scenario(job.base, job.seed)
    scenario = dataclasses.replace(scenario, max_time_s=job.max_time_s)
    area = DoctrineConfig(area_radius_m=keep_in_radius_m(scenario.rules))
    learner = ExploringTactician(_tables(job.network), epsilon=job.epsilon, hold_s=job.hold_s,
                                 seed=job.seed * 7919 + job.index, doctrine_config=area,
                                 disengage_when_empty=True, keep_in_area=job.keep_in_area,
                                 branch=job.branch, overrides=dict(job.overrides))
    if job.opponent == "self":
        other = Tactician("bayes", _tables(job.opponent_network or job.network),
                          doctrine_config=area,
                          disengage_when_empty=True, keep_in_area=job.keep_in_area)
    elif is_network_file(job.opponent):
        # A past policy: its maneuvers, disengage and keep-in as its metadata records.
        other = Tactician("bayes", _tables(job.opponent), doctrine_config=area)
    else:
        other = Tactician(job.opponent, doctrine_config=area, disengage_when_empty=True)
    opp_colour = "blue" if job.learner == "red" else "red"
    ctrl = _controller(job.actor_model)
    result = run_engagement(scenario, {job.learner: TacticalPilot(learner, ctrl),
                                       opp_colour: TacticalPilot(other, ctrl)})
    coalition = {a.name: a.coalition for a in scenario.aircraft}
    verdict = (result.outcome or {}).get(coalition[job.learner], "draw")
    misses = [float(e["time_s"]) for e in result.events
              if e["kind"] == "miss" and e.get("aircraft") == job.learner]
    return {"index": job.index, "seed": job.seed, "opponent": job.opponent,
            "learner": job.learner, "verdict": verdict, "end_time_s": result.sim_time_s,
            "status": dict(result.status), "miss_times_s": misses, "samples": learner.samples,
            "keys_seen": sorted(learner.keys_seen)}


SIGN = {"win": 1.0, "loss": -1.0, "draw": 0.0}


def returns(round_result: Mapping[str, Any], half_life_s: float,
            miss_cost: float = 0.0) -> list[float]:
    """G of each sample: the outcome's sign discounted by the time to the round's end, minus
    ``miss_cost`` for each own missile that missed later (discounted the same way)."""
    s, t_end = SIGN[round_result["verdict"]], float(round_result["end_time_s"])
    misses = round_result.get("miss_times_s", ()) if miss_cost else ()
    out = []
    for _k, _m, t, _x, _r in round_result["samples"]:
        g = s * 0.5 ** ((t_end - t) / half_life_s)
        g -= miss_cost * sum(0.5 ** ((tm - t) / half_life_s) for tm in misses if tm >= t)
        out.append(g)
    return out


# --------------------------------------------------------------------------- teacher update

@dataclass(frozen=True)
class QStat:
    """Return of one (key, maneuver) over the rounds it was flown in."""

    mean: float
    se: float
    rounds: int
    samples: int


def q_stats(results: Sequence[Mapping[str, Any]], half_life_s: float, miss_cost: float = 0.0
            ) -> dict[str, dict[str, QStat]]:
    """key → maneuver → :class:`QStat`; the per-round mean return is the unit (samples of one
    round are not independent)."""
    per: dict[tuple[str, str], list[float]] = defaultdict(list)
    counts: Counter = Counter()
    for r in results:
        by_round: dict[tuple[str, str], list[float]] = defaultdict(list)
        for (key, m, _t, _x, _row), g in zip(r["samples"], returns(r, half_life_s, miss_cost)):
            by_round[(key, m)].append(g)
        for km, gs in by_round.items():
            per[km].append(float(np.mean(gs)))
            counts[km] += len(gs)
    out: dict[str, dict[str, QStat]] = defaultdict(dict)
    for (key, m), means in per.items():
        n = len(means)
        se = float(np.std(means, ddof=1) / math.sqrt(n)) if n > 1 else math.inf
        out[key][m] = QStat(float(np.mean(means)), se, n, counts[(key, m)])
    return dict(out)


def improve_teacher(teacher: Mapping[str, str], stats: Mapping[str, Mapping[str, QStat]],
                    min_rounds: int, z: float) -> tuple[dict[str, str], list[dict[str, Any]]]:
    """T_i+1 from T_i (``teacher``: key → maneuver where it differs from the expert) and the
    iteration's Q statistics (module table, step 3); returns it and the changes made."""
    new = dict(teacher)
    changes = []
    for key, per_m in sorted(stats.items()):
        inc = teacher.get(key, expert_label(key))
        seen = {m: q for m, q in per_m.items() if q.rounds >= min_rounds}
        if inc not in seen or len(seen) < 2:
            continue
        best = max(seen, key=lambda m: seen[m].mean)
        qb, qi = seen[best], seen[inc]
        if best != inc and qb.mean - qi.mean > z * math.hypot(qb.se, qi.se):
            new[key] = best
            changes.append({"key": key, "from": inc, "to": best,
                            "q": {m: round(q.mean, 4) for m, q in per_m.items()},
                            "se": {m: round(q.se, 4) for m, q in per_m.items()},
                            "rounds": {m: q.rounds for m, q in per_m.items()}})
    return {k: v for k, v in new.items() if v != expert_label(k)}, changes



def check_ranges(checks: Sequence[tuple[str, float, float, float]]) -> None:
    """:class:`ConfigError` for the first ``(flag, value, low, high)`` out of its range."""
    for flag, value, lo, hi in checks:
        if not lo <= value <= hi:
            raise ConfigError(f"{flag}: {value} is out of range [{lo}, {hi}]")


def check_seats(start: str, opponents: Sequence[str]) -> None:
    """:class:`ConfigError` for an unknown opponent, an opponent network that does not load,
    or a missing start network."""
    for o in opponents:
        if is_network_file(o):
            try:
                _tables(o)
            except ValueError as exc:
                raise ConfigError(f"opponent {o!r}: {exc}") from exc
        elif o not in OPPONENTS:
            raise ConfigError(f"opponent {o!r} is not one of {OPPONENTS} or a network file "
                              "(.bif, .xmlbif, .npz)")
    if not os.path.isfile(start):
        raise ConfigError(f"--start: no network at {start}")


def load_base_scenario(scenario: str | None) -> Scenario:
    """The scenario the rounds' geometry is drawn around (``None``: the package's default)."""
    if scenario is None:
        from bvr_nodes.paths import share_path

        return load_scenario(share_path("config", "scenario_default.yaml"))
    return load_scenario(scenario)


def teacher_inputs(start: str, seats: Sequence[str], fit_dataset: str | None,
                   actor_model: str | None, scenario: str | None
                   ) -> tuple[str, Scenario, dict[str, Any]]:
    """What the lookahead and policy teachers check and load first: the seats, a
    ``--fit-dataset`` folder, the actor (default: the shipped one), the base scenario and the
    maneuver parameters the ``--start`` network is flown with (its metadata)."""
    check_seats(start, seats)
    if fit_dataset is not None and not os.path.isfile(os.path.join(fit_dataset, "dataset.json")):
        raise ConfigError(f"--fit-dataset: no dataset.json in {fit_dataset}")
    base = load_base_scenario(scenario)
    try:
        flies = dict(_tables(str(start)).metadata.get("maneuvers") or {})
    except ValueError as exc:
        raise ConfigError(f"--start: {exc}") from exc
    return actor_model or default_actor_path(), base, flies



# --------------------------------------------------------------------------- dataset

DATASET_COLUMNS: tuple[str, ...] = (*ds.COLUMNS, *EXTRA_COLUMNS)


def write_dataset(out_dir: Path, train: Sequence[Mapping[str, Any]],
                  test: Sequence[Mapping[str, Any]], teacher: Mapping[str, str],
                  half_life_s: float, miss_cost: float,
                  sidecar: Mapping[str, Any],
                  maneuvers: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The rounds' samples as a ``bvr-make-dataset`` dataset labelled by ``teacher``; its
    ``tactics`` say how the learner flew (``maneuver_config``: its maneuver parameters, which
    ``bvr-train-tactics`` records with the network fitted to it)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "dataset.csv"
    counts: dict[str, Counter] = {"train": Counter(), "test": Counter()}
    with open(csv_path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=DATASET_COLUMNS)
        writer.writeheader()
        for part, results in (("train", train), ("test", test)):
            for r in results:
                for (key, m, t, _x, row), g in zip(r["samples"],
                                                   returns(r, half_life_s, miss_cost)):
                    label = teacher_label(teacher, key)
                    counts[part][label] += 1
                    writer.writerow({**row, "engagement": str(r["index"]), "split": part,
                                     "side": r["learner"], "coalition": r["learner"],
                                     "step": str(round(t / AGENT_DT_S)), "time_s": f"{t:.1f}",
                                     "expert_rule": "0", "expert_maneuver": label,
                                     "flown_maneuver": m, "return": f"{g:.6g}"})
    doc = {**sidecar, "format": ds.FORMAT, "version": ds.VERSION, "csv": csv_path.name,
           "csv_sha256": ds._sha256(csv_path), "columns": list(DATASET_COLUMNS),
           "labeller": "outcome_teacher",
           "tactics": {"policy": "bayes", "disengage_when_empty": True, "keep_in_area": True,
                       "decision_period_s": ds._GATE.decision_period_s,
                       "hysteresis": ds._GATE.hysteresis,
                       **({"maneuver_config": dict(maneuvers)} if maneuvers else {})},
           "rows": {p: int(sum(c.values())) for p, c in counts.items()},
           "maneuvers": {p: dict(sorted(c.items())) for p, c in counts.items()},
           "split": {"train": sorted(r["index"] for r in train),
                     "test": sorted(r["index"] for r in test)}}
    (out_dir / "dataset.json").write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n",
                                          encoding="utf-8")
    return doc


# --------------------------------------------------------------------------- iterations

def record(results: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """The learner's W/D/L per opponent."""
    out: dict[str, Counter] = defaultdict(Counter)
    for r in results:
        out[r["opponent"]][r["verdict"]] += 1
    return {o: {v: int(c.get(v, 0)) for v in ("win", "draw", "loss")} for o, c in sorted(out.items())}


def _jobs(first_index: int, n: int, seed: int, opponents: Sequence[str], network: str,
          epsilon: float, hold_s: float, base: Scenario, max_time_s: float,
          actor_model: str) -> list[RoundJob]:
    # Pairs of rounds share a geometry with the colours swapped, as in the tournament.
    return [RoundJob(first_index + g, seed + g // 2, "red" if g % 2 == 0 else "blue",
                     opponents[(g // 2) % len(opponents)], network, epsilon, hold_s, base,
                     max_time_s, actor_model) for g in range(n)]


def _bar(total: int, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="round", file=sys.stderr, leave=False)


def _fly(jobs: Sequence[RoundJob], workers: int, ray: str | None, desc: str,
         progress: bool) -> list[dict[str, Any]]:
    bar = _bar(len(jobs), desc) if progress else None
    try:
        return map_jobs(play, jobs, workers, ray, lambda _r: bar.update(1) if bar else None)
    finally:
        if bar is not None:
            bar.close()


def _npz(network: str) -> Path:
    """The runtime tables the learner flies (what a cached round depends on)."""
    from bvr_nodes.core.tactics.tactic_tables import runtime_path

    return Path(runtime_path(network))


def _resume_or_fly(cache: Path, jobs: Sequence[RoundJob], workers: int, ray: str | None,
                   desc: str, progress: bool) -> list[dict[str, Any]]:
    """The rounds of ``jobs``: read back from ``cache`` when an earlier run of the same
    settings flew them (a rerun resumes after the last finished iteration), else flown and
    written there."""
    # What the rounds depend on: the jobs, the network's and the actor's content, the scenario.
    digest = functools.cache(ds._sha256)
    scenarios = {id(j.base): j.base for j in jobs}.values()
    key = {"jobs": [[j.index, j.seed, j.learner, j.opponent, digest(_npz(j.network)),
                     j.epsilon, j.hold_s, j.max_time_s, digest(Path(j.actor_model))]
                    + ([] if not j.keep_in_area else ["keep_in"])
                    + ([] if j.branch is None else ["branch", *j.branch])
                    + ([] if not j.overrides else ["overrides", *map(list, j.overrides)])
                    + ([] if j.opponent_network is None
                       else ["opponent", digest(_npz(j.opponent_network))])
                    + ([digest(_npz(j.opponent))] if is_network_file(j.opponent) else [])
                    for j in jobs],
           # The scenario's content, not its path: a field added or a default changed (session
           # 6: full fuel) changes every round, and a cache keyed on the path reused stale ones.
           "scenario": [json.loads(json.dumps(dataclasses.asdict(b), default=str))
                        for b in scenarios],
           "learner_samples": "v2"}
    if cache.is_file():
        try:
            with gzip.open(cache, "rt", encoding="utf-8") as fh:
                doc = json.load(fh)
            if doc.get("key") == json.loads(json.dumps(key)):
                return [{**r, "samples": [tuple(x) for x in r["samples"]]}
                        for r in doc["results"]]
        except (OSError, ValueError, KeyError):
            pass  # unreadable or partial: fly again
    results = _fly(jobs, workers, ray, desc, progress)
    cache.parent.mkdir(parents=True, exist_ok=True)
    tmp = cache.with_suffix(".tmp")
    with gzip.open(tmp, "wt", encoding="utf-8") as fh:
        json.dump({"key": key, "results": results}, fh)
    os.replace(tmp, cache)
    return results


def improve(out: str | Path, start: str, iterations: int = 3, rounds: int = 300,
            holdout_rounds: int = 50, opponents: Sequence[str] = TRAIN_OPPONENTS,
            holdout: Sequence[str] = HOLDOUT_OPPONENTS, epsilon: float = 0.08,
            hold_s: float = 10.0, half_life_s: float = 90.0, miss_cost: float = 0.1,
            min_rounds: int = 8,
            z: float = 1.0, seed: int = 10_000, workers: int = 2, ray: str | None = None,
            max_time_s: float = 600.0, scenario: str | None = None,
            actor_model: str | None = None, progress: bool = False,
            command: str = "") -> dict[str, Any]:
    """Run the iterations of the module table; returns the summary written to ``summary.json``."""
    from bvr_nodes.training.train_tactics import train  # pgmpy: only here

    check_ranges((("--iterations", iterations, 1, 50), ("--rounds", rounds, 2, 100_000),
                  ("--holdout-rounds", holdout_rounds, 2, 100_000),
                  ("--epsilon", epsilon, 0.0, 1.0), ("--hold-s", hold_s, 0.2, 600.0),
                  ("--half-life-s", half_life_s, 1.0, 3600.0),
                  ("--miss-cost", miss_cost, 0.0, 10.0),
                  ("--min-rounds", min_rounds, 2, 100_000), ("--z", z, 0.0, 10.0),
                  ("--workers", workers, 1, 256)))
    check_seats(start, (*opponents, *holdout))
    actor_model = actor_model or default_actor_path()
    base = load_base_scenario(scenario)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    network, teacher = str(start), {}
    # The learner flies as the start network says (its metadata), and so does every refit.
    try:
        flies = dict(_tables(str(start)).metadata.get("maneuvers") or {})
    except ValueError as exc:
        raise ConfigError(f"--start: {exc}") from exc
    every: list[dict[str, Any]] = []
    history = []
    settings = {"command": command, "start": str(start), "opponents": list(opponents),
                "holdout": list(holdout), "epsilon": epsilon, "hold_s": hold_s,
                "half_life_s": half_life_s, "miss_cost": miss_cost, "min_rounds": min_rounds, "z": z, "seed": seed,
                "rounds": rounds, "iterations": iterations, "holdout_rounds": holdout_rounds,
                "max_time_s": max_time_s, "actor_model": actor_model, "maneuver_config": flies,
                "scenario": scenario or "config/scenario_default.yaml (package default)"}
    for i in range(iterations):
        jobs = _jobs(len(every), rounds, seed + i * rounds, opponents, network, epsilon,
                     hold_s, base, max_time_s, actor_model)
        ti = time.perf_counter()
        results = _resume_or_fly(out / f"iter_{i}" / "rounds.json.gz", jobs, workers,
                                 ray, f"iteration {i}", progress)
        every.extend(results)
        stats = q_stats(results, half_life_s, miss_cost)
        teacher, changes = improve_teacher(teacher, stats, min_rounds, z)
        it_dir = out / f"iter_{i}"
        # The iteration's fit: every sample so far; a by-round fifth as its test split.
        test = [r for r in every if r["index"] % 5 == 0]
        train_part = [r for r in every if r["index"] % 5 != 0]
        write_dataset(it_dir / "dataset", train_part, test, teacher, half_life_s, miss_cost,
                      {"settings": settings, "iteration": i}, flies)
        train(it_dir / "dataset", it_dir / "network", command=command)
        network = str(it_dir / "network.bif")
        rep = {"iteration": i, "record": record(results), "changes": changes,
               "teacher_overrides": len(teacher), "keys_seen": len(stats),
               "samples": sum(len(r["samples"]) for r in results),
               "wall_time_s": round(time.perf_counter() - ti, 1)}
        (it_dir / "report.json").write_text(json.dumps(rep, indent=1) + "\n", encoding="utf-8")
        history.append({k: rep[k] for k in ("iteration", "record", "teacher_overrides",
                                            "keys_seen", "samples", "wall_time_s")}
                       | {"changes": len(changes)})
        if progress:
            print(f"iteration {i}: {rep['record']}, {len(changes)} teacher changes, "
                  f"{len(teacher)} overrides", file=sys.stderr, flush=True)
    hold_jobs = []
    for k, opp in enumerate(holdout):
        hold_jobs += _jobs(len(every) + len(hold_jobs), holdout_rounds,
                           seed + 500_000 + k * holdout_rounds, [opp], network, 0.0, hold_s,
                           base, max_time_s, actor_model)
    held = _resume_or_fly(out / "holdout_rounds.json.gz", hold_jobs, workers, ray,
                          "held-out rounds", progress)
    summary = {"settings": settings, "iterations": history, "holdout_record": record(held),
               "teacher_overrides": len(teacher), "wall_time_s": round(time.perf_counter() - t0, 1)}
    write_dataset(out / "dataset", every, held, teacher, half_life_s, miss_cost,
                  {"settings": settings, "summary": summary}, flies)
    save_teacher(out / "teacher.json", teacher)
    shutil.copyfile(out / "dataset" / "dataset.json", out / "dataset_summary.json")
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="experiments.teachers.improve_tactics", description=__doc__.split("\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--start", default=model_path("tactics.bif"),
                   help="network N0 the learner starts from (fitted to the expert dataset)")
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument("--rounds", type=int, default=300, help="rounds per iteration")
    p.add_argument("--holdout-rounds", type=int, default=50,
                   help="greedy rounds of the final network per held-out opponent (test split)")
    p.add_argument("--opponents", default=",".join(TRAIN_OPPONENTS),
                   help=f"training opponents, cycled (of {','.join(OPPONENTS)})")
    p.add_argument("--holdout", default=",".join(HOLDOUT_OPPONENTS), help="held-out opponents")
    p.add_argument("--epsilon", type=float, default=0.08,
                   help="probability per decision of starting an exploration option")
    p.add_argument("--hold-s", type=float, default=10.0, help="length of an option (sim s)")
    p.add_argument("--half-life-s", type=float, default=90.0,
                   help="discount of the outcome by time to the round's end")
    p.add_argument("--miss-cost", type=float, default=0.1,
                   help="return lost per own missile that misses (a wasted shot)")
    p.add_argument("--min-rounds", type=int, default=8,
                   help="rounds a (key, maneuver) needs before it can change the teacher")
    p.add_argument("--z", type=float, default=1.0,
                   help="standard errors by which a maneuver must beat the teacher's")
    add_round_arguments(p, seed=10_000, out="runs/improve_tactics")
    return p.parse_args(argv)


def add_round_arguments(p: argparse.ArgumentParser, seed: int, out: str) -> None:
    """The arguments of how and where the rounds are flown (both teachers' commands)."""
    p.add_argument("--seed", type=int, default=seed, help="first geometry seed")
    p.add_argument("--max-time", dest="max_time_s", type=float, default=600.0)
    p.add_argument("--scenario", default=None, help="scenario YAML (default: the package's)")
    p.add_argument("--actor-model", default=None, help="actor (default: shipped php_row.pt)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--ray", default=os.environ.get("RAY_ADDRESS"),
                   help="run the rounds as Ray tasks on this cluster ('local': start one)")
    p.add_argument("--out", default=out)
    p.add_argument("--no-progress", action="store_true")


def add_teacher_arguments(p: argparse.ArgumentParser, opponents: Sequence[str],
                          own_rounds: str) -> None:
    """``--opponents``, ``--holdout`` and ``--fit-dataset`` of the lookahead and policy
    teachers (``own_rounds``: what they fit on without ``--fit-dataset``)."""
    p.add_argument("--opponents", default=",".join(opponents),
                   help=f"training opponents (of {','.join(OPPONENTS)})")
    p.add_argument("--holdout", default=",".join(HOLDOUT_OPPONENTS),
                   help="opponents of the test split's rounds")
    p.add_argument("--fit-dataset", default=None, metavar="DIR",
                   help="fit the network on this improve_tactics dataset, relabelled by "
                   f"the teacher (default: {own_rounds})")


def run_command(prog: str, run: Callable[[], dict[str, Any]]) -> dict[str, Any] | None:
    """``run()``'s summary, or ``None`` after a one-line error on stderr (bad input, no Ray)."""
    try:
        return run()
    except (ConfigError, ValueError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
    except ImportError as exc:
        print(f"{prog}: --ray needs Ray ({exc}); pip install -r requirements-ray.txt",
              file=sys.stderr)
    return None


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    summary = run_command("experiments.teachers.improve_tactics", lambda: improve(
        args.out, args.start, iterations=args.iterations, rounds=args.rounds,
        holdout_rounds=args.holdout_rounds,
        opponents=[o for o in args.opponents.split(",") if o],
        holdout=[o for o in args.holdout.split(",") if o], epsilon=args.epsilon,
        hold_s=args.hold_s, half_life_s=args.half_life_s, miss_cost=args.miss_cost,
        min_rounds=args.min_rounds, z=args.z, seed=args.seed, workers=args.workers,
        ray=args.ray, max_time_s=args.max_time_s, scenario=args.scenario,
        actor_model=args.actor_model, progress=not args.no_progress,
        command="python -m experiments.teachers.improve_tactics " + " ".join(sys.argv[1:] if argv is None else argv)))
    if summary is None:
        return 2
    print(json.dumps({k: summary[k] for k in ("iterations", "holdout_record", "wall_time_s")},
                     indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
