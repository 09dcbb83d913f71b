"""``bvr-make-dataset``: the expert dataset (paper section 2.3.2) from simulated 1v1 engagements.

Each engagement is flown by the in-process runner (:mod:`bvr_nodes.core.simulation.runner`), the same core
the node graph runs: both seats are :class:`~bvr_nodes.core.simulation.runner.TacticalPilot` s whose
maneuvers the **expert** chooses (:func:`~bvr_nodes.core.tactics.expert.choose`, through the usual
decision gate) and whose controller is the trained actor (``--controller actor``, default: the
shipped ``bvr_nodes/models/php_row.pt``) or the PID baseline (``--controller pid``, the
documented fallback while no actor ships or when it cannot fly). The expert labels and flies.

Geometry, drawn per engagement from its own seed (:class:`GeometryConfig`):

| quantity | distribution | default |
| --- | --- | --- |
| range between the aircraft | uniform | 40–100 km |
| line-of-sight bearing red → blue | uniform | 0–360° |
| midpoint offset from the map origin | uniform in a disc | radius 20 km |
| each nose off its line of sight to the other (aspect) | uniform ±``near_aspect_deg`` with probability ``p_near_aspect``, else uniform ±180° | ±60°, 0.7 |
| each altitude | uniform | 4000–10 000 m |
| each true airspeed | uniform | 220–320 m/s |
| operational-area radius (circle) | farther start point's distance from the origin + a uniform margin | margin 3–30 km |

The base scenario (weapons, sensors, rules, limits) is the package's default one, with
``max_time_s`` = ``--max-time-s``, the scenario seed = the engagement seed, and
``rules.out_of_area_grace_s`` = ``--out-of-area-grace-s`` and the drawn area radius: with the
default grace of 0 an aircraft leaving the area is out at once, and with the default 100 km
radius nobody leaves it (the expert always steers back towards the opponent or the
penetration point), so the expert's "outside the area → directional attack" rule would never
be seen in the data (a first 100-engagement run had no such row). With the area a few km
beyond the start points, a tail escape can carry an aircraft out and back.

One row per seat every ``--sample-every`` steps (default 5 = 1 s, the decision period):

| column | meaning |
| --- | --- |
| engagement, split | engagement id (0..N-1) and ``train`` / ``test`` |
| side, coalition | aircraft name and its coalition |
| step, time_s | agent step k and sim time (s) |
| s_a, s_h, s_v, s_d | the four scores (empty = unknown, no radar track) |
| S_A, S_H, S_V, S_D, W, S, G, F, L | fuzzy hard states (empty = unknown) |
| mu_<var>_<state> | membership degree of every state of every variable (empty = unknown) |
| expert_rule, expert_maneuver | the expert's rule number and maneuver for this situation (the label) |
| flown_maneuver | the maneuver actually flown (after the decision gate) |

Against opponents (``--opponents``, any tactic seats: the doctrine family's ``league-<i>``,
the named doctrines): engagement i is the labeller against opponent i mod N, the labeller red
in the first round of opponents and blue in the next, and only the labeller's rows are
written. The labeller then flies the maneuver library the AI flies (``--maneuver-config``,
``--disengage-when-empty``, ``--keep-in-area``), so the rows are the situations its own
policy meets against opponents that shoot and kill, the ones after a kill included.

Split: **by engagement** — a seeded permutation of the engagement ids, the first
``--test-fraction`` of them test, the rest train; no engagement has rows in both.

Outputs (``--out DIR``): ``dataset.csv`` (plain CSV, no pickle) and ``dataset.json`` (how it
was made: command line, seeds, controller, geometry, counts per split and maneuver, per
engagement outcome, split ids, the CSV's SHA-256).

Usage: ``bvr-make-dataset [--engagements 80] [--controller actor|pid] [--actor-path P]
[--seed 0] [--workers 2] [--max-time-s 300] [--sample-every 5] [--out out/tactics_dataset]``
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import sys
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.core.common.config import ConfigError, Scenario, load_scenario, to_dict
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.simulation.geometry import GeometryConfig, random_aircraft
from bvr_nodes.core.simulation.runner import (
    CONTROLLERS,
    Controller,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.tactics import expert
from bvr_nodes.core.tactics.doctrines import DoctrineConfig, keep_in_radius_m
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, ManeuverConfig, load_maneuver_config
from bvr_nodes.core.tactics.seats import POLICIES
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.models import default_actor_path

FORMAT = "bvr_nodes.expert_dataset"
VERSION = 1
SIDES: tuple[str, str] = ("red", "blue")
SCORE_COLUMNS: tuple[str, ...] = tuple(fuzzy.SOURCE_FIELD[v] for v in fuzzy.SCORE_VARIABLES)
DEGREE_COLUMNS: tuple[str, ...] = tuple(
    f"mu_{v}_{s}" for v in fuzzy.ALL_VARIABLES for s in fuzzy.STATES[v])
COLUMNS: tuple[str, ...] = (
    "engagement", "split", "side", "coalition", "step", "time_s", *SCORE_COLUMNS,
    *fuzzy.ALL_VARIABLES, *DEGREE_COLUMNS, "expert_rule", "expert_maneuver", "flown_maneuver")


@dataclass(frozen=True)
class EngagementSpec:
    """One engagement to fly: its id, seed and the scenario built from them."""

    engagement: int
    seed: int
    scenario: Scenario
    geometry: dict[str, float]


def engagement_specs(base: Scenario, n: int, seed: int, max_time_s: float,
                     out_of_area_grace_s: float,
                     geometry: GeometryConfig | None = None) -> list[EngagementSpec]:
    """``n`` seeded engagements: engagement i draws from ``SeedSequence([seed, i])``."""
    geometry = geometry or GeometryConfig()
    specs = []
    for i in range(n):
        ss = np.random.SeedSequence([seed, i])
        eng_seed = int(ss.generate_state(1)[0] & 0x7FFFFFFF)
        aircraft, drawn = random_aircraft(base, np.random.default_rng(ss), geometry)
        rules = dataclasses.replace(base.rules, out_of_area_grace_s=out_of_area_grace_s)
        if rules.area_shape == "circle":
            rules = dataclasses.replace(rules, area_radius_m=drawn["area_radius_m"])
        scenario = dataclasses.replace(base, aircraft=aircraft, seed=eng_seed,
                                       max_time_s=max_time_s, rules=rules)
        specs.append(EngagementSpec(i, eng_seed, scenario, drawn))
    return specs


def split_by_engagement(ids: Sequence[int], test_fraction: float, seed: int) -> dict[int, str]:
    """Engagement id → ``train`` / ``test``: a seeded permutation, the first
    ``round(test_fraction * n)`` (at least 1 of 2 or more) are test."""
    ids = sorted(ids)
    n_test = round(test_fraction * len(ids))
    if len(ids) >= 2 and test_fraction > 0.0:
        n_test = min(max(n_test, 1), len(ids) - 1)
    order = np.random.default_rng(np.random.SeedSequence([seed, 0x5B1])).permutation(len(ids))
    test = {ids[int(k)] for k in order[:n_test]}
    return {i: "test" if i in test else "train" for i in ids}


def _fmt(x: float) -> str:
    return "" if math.isnan(x) else f"{x:.6g}"


def situation_row(sit: Any) -> dict[str, str]:
    """Scores, hard states and membership degrees of a situation as CSV cells."""
    values = fuzzy.values_of(sit)
    row: dict[str, str] = {c: _fmt(float(getattr(sit, c))) for c in SCORE_COLUMNS}
    for v in fuzzy.ALL_VARIABLES:
        x = values[v]
        row[v] = fuzzy.state(v, x) or ""
        mu = fuzzy.degrees(v, x)
        for s in fuzzy.STATES[v]:
            row[f"mu_{v}_{s}"] = "" if mu is None else f"{mu[s]:.6g}"
    return row


# --------------------------------------------------------------------------- workers
_CONTROLLERS: dict[tuple[str, str | None], Controller] = {}
#: The tactician both seats fly with (its defaults: those of tactics_node).
_GATE = Tactician("expert")


def _worker_init(controller: str) -> None:
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    if controller == "actor":
        import torch

        # One small MLP per step: threads only add overhead (10x slower on a busy machine).
        torch.set_num_threads(1)


def _controller(kind: str, path: str | None) -> Controller:
    key = (kind, path)
    if key not in _CONTROLLERS:
        _CONTROLLERS[key] = make_controller(kind, path)
    return _CONTROLLERS[key]


@dataclass(frozen=True)
class Labeller:
    """Who labels and whom it flies against (module docstring).

    | field | default | meaning |
    | --- | --- | --- |
    | threat | ``ignore`` | the expert's threat variant (:data:`~bvr_nodes.core.tactics.expert.THREAT_VARIANTS`) |
    | opponents | () | opponent seats, cycled over the engagements; () = the expert on both seats, both labelled |
    | maneuvers | {} | :class:`~bvr_nodes.core.tactics.maneuvers.ManeuverConfig` keys of the labeller's library ({} = the defaults) |
    | disengage_when_empty | false | the labeller disengages when out of missiles |
    | keep_in_area | false | the labeller bends its headings away from the area's boundary |
    """

    threat: str = "ignore"
    opponents: tuple[str, ...] = ()
    maneuvers: dict[str, Any] = dataclasses.field(default_factory=dict)
    disengage_when_empty: bool = False
    keep_in_area: bool = False

    def sides(self, spec: EngagementSpec) -> dict[str, str]:
        """Aircraft name → its seat in ``spec`` (:data:`LABELLER` for the labeller's)."""
        names = [ac.name for ac in spec.scenario.aircraft]
        if not self.opponents:
            return dict.fromkeys(names, LABELLER)
        n = len(self.opponents)
        opponent = self.opponents[spec.engagement % n]
        labeller = names[(spec.engagement // n) % len(names)]
        return {name: LABELLER if name == labeller else opponent for name in names}


#: The labeller's seat in :meth:`Labeller.sides` (the expert that labels the rows).
LABELLER = "labeller"


def fly(spec: EngagementSpec, controller: str, actor_path: str | None,
        sample_every: int, labeller: Labeller | None = None
        ) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """Fly one engagement; its rows (without ``split``) and a summary for the sidecar: the
    labeller's seats fly (and label) the expert with its threat variant, the others fly
    their opponent seat (:class:`Labeller`)."""
    labeller = labeller or Labeller()
    threat = labeller.threat
    sides = labeller.sides(spec)
    area = DoctrineConfig(area_radius_m=keep_in_radius_m(spec.scenario.rules))
    config = ManeuverConfig.from_dict(labeller.maneuvers) if labeller.maneuvers else None
    pilots = {}
    for ac in spec.scenario.aircraft:
        # The PID has integrators: one per seat. The actor is stateless: one per process.
        ctrl = make_controller(controller) if controller == "pid" \
            else _controller(controller, actor_path)
        if sides[ac.name] == LABELLER:
            tactician = Tactician("expert", decision_period_s=_GATE.decision_period_s,
                                  hysteresis=_GATE.hysteresis, expert_threat=threat,
                                  config=config, doctrine_config=area,
                                  disengage_when_empty=labeller.disengage_when_empty,
                                  keep_in_area=labeller.keep_in_area)
        else:
            tactician = Tactician(sides[ac.name], doctrine_config=area)
        pilots[ac.name] = TacticalPilot(tactician, ctrl)
    result = run_engagement(spec.scenario, pilots, record=True)
    coalition = {a.name: a.coalition for a in spec.scenario.aircraft}
    rows: list[dict[str, str]] = []
    for rec in result.trace or ():
        if rec.step % sample_every:
            continue
        for name, sit in rec.situations.items():
            if sides[name] != LABELLER:
                continue
            row = situation_row(sit)
            states = {v: (row[v] or None) for v in fuzzy.ALL_VARIABLES}
            rule = expert.rule_from_states(states, threat)
            label = expert.maneuver_of_rule(rule).value
            row.update({"engagement": str(spec.engagement), "side": name,
                        "coalition": coalition[name], "step": str(rec.step),
                        "time_s": f"{rec.time_s:.1f}", "expert_rule": str(rule),
                        "expert_maneuver": label,
                        "flown_maneuver": rec.maneuvers[name].value})
            rows.append(row)
    kinds = Counter(e["kind"] for e in result.events)
    summary = {"engagement": spec.engagement, "seed": spec.seed, "steps": result.steps,
               "sim_time_s": round(result.sim_time_s, 1), "end_reason": result.end_reason,
               "outcome": result.outcome, "status": result.status, "rows": len(rows),
               "events": dict(sorted(kinds.items())), "seats": sides,
               "geometry": {k: round(v, 1) for k, v in spec.geometry.items()},
               "wall_time_s": round(result.wall_time_s, 2)}
    return rows, summary


def _fly_star(args: tuple) -> tuple[list[dict[str, str]], dict[str, Any]]:
    return fly(*args)


def generate(specs: Sequence[EngagementSpec], controller: str, actor_path: str | None,
             sample_every: int, workers: int, progress: bool = False,
             labeller: Labeller | None = None
             ) -> Iterable[tuple[list[dict[str, str]], dict[str, Any]]]:
    """Fly every engagement (in id order, ``workers`` processes); yields (rows, summary)."""
    jobs = [(s, controller, actor_path, sample_every, labeller) for s in specs]
    if workers <= 1:
        _worker_init(controller)
        for i, job in enumerate(jobs):
            out = _fly_star(job)
            if progress:
                _report(i + 1, len(jobs), out[1])
            yield out
        return
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(workers, initializer=_worker_init, initargs=(controller,)) as pool:
        for i, out in enumerate(pool.imap(_fly_star, jobs)):
            if progress:
                _report(i + 1, len(jobs), out[1])
            yield out


def _report(done: int, total: int, summary: dict[str, Any]) -> None:
    print(f"[{done}/{total}] engagement {summary['engagement']}: {summary['end_reason']} "
          f"{summary['outcome']} at {summary['sim_time_s']} s, {summary['rows']} rows",
          file=sys.stderr, flush=True)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a dataset CSV (strings; empty = unknown). The contact columns (C and its
    degrees) may be missing: a dataset written before C existed (a nine-parent fit)."""
    optional = {v for c in ("C", "T", "K") for v in (c, *(f"mu_{c}_{s}" for s in fuzzy.STATES[c]))}
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or ()) and c not in optional]
        if missing:
            raise ValueError(f"{path}: not an expert dataset, columns missing: {missing}")
        return list(reader)


def make_dataset(out_dir: str | Path, engagements: int, seed: int = 0, controller: str = "actor",
                 actor_path: str | None = None, workers: int = 2, max_time_s: float = 300.0,
                 sample_every: int = 5, test_fraction: float = 0.2,
                 out_of_area_grace_s: float = 60.0, scenario: str | None = None,
                 geometry: GeometryConfig | None = None, progress: bool = False,
                 command: str = "", labeller: Labeller | None = None) -> dict[str, Any]:
    """Fly, label, split and write ``dataset.csv`` + ``dataset.json``; returns the sidecar
    (``labeller``: who labels and against whom, :class:`Labeller`)."""
    labeller = labeller or Labeller()
    threat = labeller.threat
    if threat not in expert.THREAT_VARIANTS:
        raise ConfigError(f"--expert-threat: {threat!r} is not one of {expert.THREAT_VARIANTS}")
    bad = [o for o in labeller.opponents if o not in POLICIES]
    if bad:
        raise ConfigError(f"--opponents: {bad} are not tactic seats ({', '.join(POLICIES)})")
    if "bayes" in labeller.opponents:
        raise ConfigError("--opponents: bayes needs a network; use the rule seats")
    try:
        ManeuverConfig.from_dict(labeller.maneuvers)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"--maneuver-config: {exc}") from exc
    if controller not in CONTROLLERS:
        raise ConfigError(f"--controller: {controller!r} is not one of {CONTROLLERS}")
    if controller == "actor":
        actor_path = actor_path or default_actor_path()
        if not os.path.isfile(actor_path):
            raise ConfigError(f"--actor-path: no actor at {actor_path} (none ships yet?); "
                              "use --controller pid, the documented fallback")
    else:
        actor_path = None
    checks = [("--engagements", engagements, 1, 100_000), ("--sample-every", sample_every, 1, 3000),
              ("--workers", workers, 1, 64), ("--max-time-s", max_time_s, 1.0, 36_000.0),
              ("--test-fraction", test_fraction, 0.0, 0.9),
              ("--out-of-area-grace-s", out_of_area_grace_s, 0.0, 3600.0)]
    for flag, value, lo, hi in checks:
        if not lo <= value <= hi:
            raise ConfigError(f"{flag}: {value} is out of range [{lo}, {hi}]")
    if scenario is None:
        from bvr_nodes.paths import share_path

        base = load_scenario(share_path("config", "scenario_default.yaml"))
        scenario = "config/scenario_default.yaml (package default)"
    else:
        base = load_scenario(scenario)
    geometry = geometry or GeometryConfig()
    specs = engagement_specs(base, engagements, seed, max_time_s, out_of_area_grace_s, geometry)
    split = split_by_engagement([s.engagement for s in specs], test_fraction, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "dataset.csv"
    counts: dict[str, Counter] = {"train": Counter(), "test": Counter()}
    summaries = []
    t0 = time.perf_counter()
    sim_s = 0.0
    with open(csv_path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        for rows, summary in generate(specs, controller, actor_path, sample_every, workers,
                                      progress, labeller):
            part = split[summary["engagement"]]
            summary["split"] = part
            summaries.append(summary)
            sim_s += summary["sim_time_s"]
            for row in rows:
                row["split"] = part
                counts[part][row["expert_maneuver"]] += 1
            writer.writerows(rows)
    wall = time.perf_counter() - t0
    ends = Counter(s["end_reason"] for s in summaries)
    sidecar = {
        "format": FORMAT, "version": VERSION, "command": command,
        "csv": csv_path.name, "csv_sha256": _sha256(csv_path), "columns": list(COLUMNS),
        "seed": seed, "engagement_seeds": [s.seed for s in specs],
        "controller": {"kind": controller, "actor_path": actor_path,
                       "actor_sha256": _sha256(Path(actor_path)) if actor_path else None},
        "labeller": "expert", "expert_threat": threat, "tactics": {
            "policy": "expert", "decision_period_s": _GATE.decision_period_s,
            "hysteresis": _GATE.hysteresis, "opponents": list(labeller.opponents),
            "maneuver_config": dict(labeller.maneuvers),
            "disengage_when_empty": labeller.disengage_when_empty,
            "keep_in_area": labeller.keep_in_area},
        "scenario": scenario, "max_time_s": max_time_s,
        "out_of_area_grace_s": out_of_area_grace_s, "sample_every_steps": sample_every,
        "geometry": to_dict(geometry), "test_fraction": test_fraction,
        "engagements": len(specs),
        "split": {"train": sorted(i for i, p in split.items() if p == "train"),
                  "test": sorted(i for i, p in split.items() if p == "test")},
        "rows": {p: int(sum(c.values())) for p, c in counts.items()},
        "rows_total": int(sum(sum(c.values()) for c in counts.values())),
        "maneuvers": {p: {m: int(c.get(m, 0)) for m in MANEUVER_NAMES}
                      for p, c in counts.items()},
        "end_reasons": dict(sorted(ends.items())),
        "sim_time_s": round(sim_s, 1), "wall_time_s": round(wall, 1), "workers": workers,
        "per_engagement": summaries,
    }
    (out / "dataset.json").write_text(json.dumps(sidecar, indent=1, sort_keys=True) + "\n",
                                      encoding="utf-8")
    return sidecar


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-make-dataset``: 0 on success, 2 on a bad argument or missing actor."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engagements", type=int, default=80, help="engagements to fly")
    ap.add_argument("--controller", choices=CONTROLLERS, default="actor",
                    help="who flies the setpoints: the trained actor, or the PID fallback")
    ap.add_argument("--actor-path", default=None,
                    help="actor .pt for --controller actor (default: the shipped php_row.pt)")
    ap.add_argument("--seed", type=int, default=0, help="base seed (geometry, split)")
    ap.add_argument("--workers", type=int, default=2, help="processes (engagements in parallel)")
    ap.add_argument("--max-time-s", type=float, default=300.0, help="sim s per engagement")
    ap.add_argument("--sample-every", type=int, default=5, help="steps between rows (5 = 1 s)")
    ap.add_argument("--test-fraction", type=float, default=0.2, help="engagements held out")
    ap.add_argument("--out-of-area-grace-s", type=float, default=60.0,
                    help="rules.out_of_area_grace_s of the flown scenarios")
    ap.add_argument("--scenario", default=None, help="base scenario (default: the package's)")
    ap.add_argument("--out", default="out/tactics_dataset", help="output folder")
    ap.add_argument("--quiet", action="store_true", help="no per-engagement progress lines")
    ap.add_argument("--expert-threat", choices=expert.THREAT_VARIANTS, default="ignore",
                    help="how the expert (pilot and labeller) reads the threat parent T "
                    "(default ignore: the hand rules)")
    ap.add_argument("--opponents", default="", metavar="SEATS",
                    help="comma-separated opponent seats (league-0,... or the named "
                    "doctrines), cycled; only the labeller's rows are written (default: the "
                    "expert on both seats)")
    ap.add_argument("--maneuver-config", default=None, metavar="YAML",
                    help="ManeuverConfig keys the labeller flies (e.g. config/tactics_ai.yaml; "
                    "default: the library defaults)")
    ap.add_argument("--disengage-when-empty", action="store_true",
                    help="the labeller disengages when out of missiles")
    ap.add_argument("--keep-in-area", action="store_true",
                    help="the labeller keeps its headings inside the operational area")
    args = ap.parse_args(argv)
    command = " ".join(["bvr-make-dataset", *(sys.argv[1:] if argv is None else argv)])
    try:
        side = make_dataset(args.out, args.engagements, args.seed, args.controller,
                            args.actor_path, args.workers, args.max_time_s, args.sample_every,
                            args.test_fraction, args.out_of_area_grace_s, args.scenario,
                            progress=not args.quiet, command=command,
                            labeller=Labeller(
                                args.expert_threat,
                                tuple(o for o in args.opponents.split(",") if o),
                                (load_maneuver_config(args.maneuver_config)
                                 if args.maneuver_config else {}),
                                args.disengage_when_empty, args.keep_in_area))
    except (ConfigError, FileNotFoundError) as exc:
        print(f"bvr-make-dataset: {exc}", file=sys.stderr)
        return 2
    print(f"{side['rows_total']} rows ({side['rows']['train']} train, {side['rows']['test']} "
          f"test) from {side['engagements']} engagements ({side['sim_time_s']} sim s in "
          f"{side['wall_time_s']} s) -> {Path(args.out) / 'dataset.csv'}; "
          f"maneuvers (train) {side['maneuvers']['train']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
