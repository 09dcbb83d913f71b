"""``bvr-tournament``: a round robin of tactic seats over random-geometry rounds, in-process.

Every pairing of two different seats plays ``--rounds`` rounds in the in-process runner
(:func:`~bvr_nodes.core.simulation.runner.run_engagement`: the graph's step without ROS).
Rounds come in pairs on one start geometry: game ``g`` of a pairing starts where
:func:`~bvr_nodes.core.simulation.geometry.random_scenario` puts red and blue for seed
``seed + g // 2`` (the start ``bvr-engage --random-geometry --seed <that seed>`` flies), the
first seat red in even games and blue in odd ones. So each geometry is flown with both colour
assignments, and every pairing meets the same geometries: a result is not a geometry artefact.

Seats (:data:`SEATS`, the tactic policies of the seat registry
:mod:`~bvr_nodes.core.tactics.seats`; each flies the same actor, sensors and setpoint
interface):

| seat | tactics |
| --- | --- |
| ``bayes`` | the AI: the fitted Bayesian network (``--network``) |
| ``expert`` | the expert rules the network was fitted to |
| ``aggressive``, ``disciplined``, ``defensive`` | the rule doctrines of :mod:`~bvr_nodes.core.tactics.doctrines` (operational area from the round's scenario) |
| ``league-<i>``, ``validation-<i>``, ``test-<i>`` | the parametric opponents that fight back, :mod:`~bvr_nodes.core.tactics.doctrine_family` (training league, validation set, test set) |
| a network file (``*.bif``, ``*.xmlbif``, ``*.npz``) | another fitted network, flown as its metadata says (maneuvers, disengage, keep-in): e.g. ``test/data/nine_parent_network/network.bif`` |

Rounds run in ``--workers`` processes (default: the CPU count), or as Ray tasks with ``--ray
ADDRESS`` (or ``RAY_ADDRESS``; ``--ray local`` starts a local Ray with ``--workers`` CPUs; Ray
is optional: ``pip install -r requirements-ray.txt``). A round is a pure function of its
spec, so either way the same seeds give byte-identical ``results.json`` and ``table.md``.

Outputs (``--out``):

| path | content |
| --- | --- |
| ``results.json`` | settings and every round: seeds, seats by colour, outcome, status, kills, losses by kind, launches (time, range), hits, misses with reasons, sim time (no wall time) |
| ``table.md`` | per pairing and seat: W/D/L, W − L per round, win rate, kills, engagement losses (destroyed by a missile), operator errors (crashes without a missile) per round, with 95 % intervals clustered by geometry (:mod:`~bvr_nodes.analysis.tournament_tables`); out of area, exchange ratio, missiles fired per round, who fired first, hit rate, mean launch range; per seat over all pairings; miss reasons |
| ``timing.json`` | wall time per round and in all, backend, workers (what differs between runs) |
| ``acmi/round_<i>.acmi`` | Tacview files of the first game of the first ``--acmi`` pairings |

Teams: a ``--scenario`` whose aircraft are not exactly ``red`` and ``blue`` (e.g.
``config/scenario_2v2.yaml``; coalitions ``red`` and ``blue``, any number of aircraft each)
flies NvM rounds: a seat flies every aircraft of its coalition, and the geometry of ``seed``
places each coalition's formation (:func:`~bvr_nodes.core.simulation.geometry.random_scenario`).
A team round's results.json entry differs in:

| field | team round |
| --- | --- |
| ``coalitions`` | aircraft → coalition |
| ``kills`` | coalition → hits its aircraft scored |
| ``losses`` | coalition → count of its aircraft by loss (destroyed, operator error, out of area) |
| ``aircraft_kills`` | aircraft → hits it scored |
| ``launches`` | each also with its ``target`` and ``duplicate``: fired at a target already under a friendly missile (:func:`duplicated_shots`) |

and ``table.md`` holds per-team tables (per pairing and per seat: W/D/L, W − L, kills and
losses per round, missiles fired per round, shots per kill, duplicated shots per round, hit
rate) and a per-aircraft one (:func:`~bvr_nodes.analysis.tournament_tables.team_table_md`).

Subcommands on finished runs: ``bvr-tournament summarize FOLDER`` prints a run's tables again
from its ``results.json`` (or ``results.json.gz``); ``bvr-tournament compare A SEAT_A B SEAT_B``
prints the paired effect of two runs on the same geometries; ``bvr-tournament pool OUT A B ...``
pools runs on consecutive seeds into one folder.

Exit status: 0 done; 2 bad arguments (a scenario the geometry cannot place included), a
missing model, or Ray asked for but not installed.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import io
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from bvr_nodes.analysis.tournament_tables import (  # noqa: F401  (the tables' public names)
    compare_main,
    net_score,
    pool_main,
    read_results,
    summarize_main,
    table_md,
    wilson,
)
from bvr_nodes.core.common.config import ConfigError, Scenario, load_scenario
from bvr_nodes.core.simulation.geometry import random_scenario
from bvr_nodes.core.simulation.runner import (
    CONTROLLERS,
    EngagementResult,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.tactics import seats as _seats
from bvr_nodes.core.tactics.doctrines import DoctrineConfig, keep_in_radius_m
from bvr_nodes.core.tactics.expert import THREAT_VARIANTS
from bvr_nodes.core.tactics.maneuvers import ManeuverConfig, load_maneuver_config
from bvr_nodes.core.tactics.tactic_tables import (
    TacticTables,
    file_sha256,
    is_network_file,
    runtime_path,
)
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.core.weapons.engagement import DESTROYED, OPERATOR_ERROR, OUT_OF_AREA
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.training.parallel import map_jobs, single_thread_torch

#: The named seats: the registry's tactic policies (:mod:`bvr_nodes.core.tactics.seats`).
SEATS: tuple[str, ...] = _seats.POLICIES
#: The round robin without ``--seats``: the AI, its teacher and the named doctrines.
DEFAULT_SEATS: tuple[str, ...] = _seats.ROUND_ROBIN_SEATS
FORMAT = "bvr_nodes.tournament"
VERSION = 1
RAY_HINT = "Ray is not installed: pip install -r requirements-ray.txt"
COLOURS = ("red", "blue")


# --------------------------------------------------------------------------- rounds

@dataclasses.dataclass(frozen=True)
class Settings:
    """What every round shares (picklable: it travels to the workers).

    | field | meaning |
    | --- | --- |
    | base | the scenario the rounds start from (geometry, seed and time limit replaced) |
    | max_time_s | time limit of a round (sim s) |
    | controller | ``actor`` (the trained actor) or ``pid`` (the PID baseline) |
    | actor_model | the actor's state_dict (``controller`` ``actor``) |
    | network | the ``bayes`` seat's network (``.bif`` with its ``.npz`` beside it, or the ``.npz``) |
    | disengage_when_empty | ``bayes`` / ``expert`` seats disengage when out of missiles |
    | expert_threat | ``expert`` seat: how the hand rules read the threat parent T (:data:`~bvr_nodes.core.tactics.expert.THREAT_VARIANTS`; ``--expert-threat``) |
    | maneuver_config | ``bayes`` seat: :class:`~bvr_nodes.core.tactics.maneuvers.ManeuverConfig` keys (``--maneuver-config``; the node's ``maneuver_config``); empty: the library defaults |
    """

    base: Scenario
    max_time_s: float
    controller: str = "actor"
    actor_model: str = dataclasses.field(default_factory=default_actor_path)
    network: str = dataclasses.field(default_factory=lambda: model_path("tactics.bif"))
    disengage_when_empty: bool = False
    maneuver_config: dict[str, Any] = dataclasses.field(default_factory=dict)
    expert_threat: str = "ignore"


@dataclasses.dataclass(frozen=True)
class RoundSpec:
    """One round: which pairing, which game of it, the geometry seed, seats by colour.

    | field | meaning |
    | --- | --- |
    | index | position in the tournament (results are in this order) |
    | pairing | the two seats, in :data:`SEATS` order |
    | game | game of the pairing: geometry ``seed + game // 2``, the first seat red when even |
    | seed | scenario seed = geometry seed |
    | seats | colour (aircraft name) → seat |
    | acmi | write a Tacview file of this round |
    """

    index: int
    pairing: tuple[str, str]
    game: int
    seed: int
    seats: dict[str, str]
    acmi: bool = False


def schedule(seats: Sequence[str], rounds: int, seed: int, acmi_pairings: int = 0,
             focus: str | None = None) -> list[RoundSpec]:
    """Every round of the round robin (module docstring), pairing by pairing; with ``focus``
    only the pairings of that seat (one seat against each of the others)."""
    # Named seats in SEATS order, then network files in the order given.
    order = sorted(dict.fromkeys(seats),
                   key=lambda s: (SEATS.index(s), 0) if s in SEATS else (len(SEATS),
                                                                      seats.index(s)))
    pairs = [(a, b) for a, b in itertools.combinations(order, 2) if focus in (None, a, b)]
    specs = []
    for p, (a, b) in enumerate(pairs):
        for g in range(rounds):
            red, blue = (a, b) if g % 2 == 0 else (b, a)
            specs.append(RoundSpec(len(specs), (a, b), g, seed + g // 2,
                                   {"red": red, "blue": blue}, g == 0 and p < acmi_pairings))
    return specs


@functools.cache
def _network(path: str) -> TacticTables:
    return TacticTables.load(path)


def make_pilot(seat: str, scenario: Scenario, settings: Settings) -> TacticalPilot:
    """The pilot of ``seat`` in ``scenario``: its tactician and a fresh controller."""
    area = DoctrineConfig(area_radius_m=keep_in_radius_m(scenario.rules))
    disengage = True if settings.disengage_when_empty else None  # None: as the network says
    if seat == "bayes":
        config = (ManeuverConfig.from_dict(settings.maneuver_config)
                  if settings.maneuver_config else None)
        tactician = Tactician("bayes", _network(settings.network), doctrine_config=area,
                              disengage_when_empty=disengage, config=config)
    elif seat == "expert":
        tactician = Tactician(seat, doctrine_config=area, disengage_when_empty=disengage,
                              expert_threat=settings.expert_threat)
    elif seat in SEATS:
        tactician = Tactician(seat, doctrine_config=area, disengage_when_empty=disengage)
    elif is_network_file(seat):
        tactician = Tactician("bayes", _network(seat), doctrine_config=area)
    else:
        raise ValueError(f"seat: {seat!r} is not one of {SEATS} or a network file")
    return TacticalPilot(tactician, make_controller(settings.controller, settings.actor_model))


def duplicated_shots(launches: Sequence[dict], ends: dict[int, float],
                     coalition: dict[str, str]) -> list[bool]:
    """Per launch (event order), whether it went to a target already under a friendly missile:
    one of the same coalition (the shooter's own included) launched at it before or in the
    same step and not yet ended (``ends``: missile id → time of its hit or miss)."""
    out = []
    for i, x in enumerate(launches):
        side = coalition[x["aircraft"]]
        out.append(any(
            coalition[y["aircraft"]] == side and y["target"] == x["target"]
            and ends.get(y["missile_id"], math.inf) > x["time_s"] for y in launches[:i]))
    return out


def _team_fields(spec: RoundSpec, result: EngagementResult, scenario: Scenario,
                 launches: list[dict], hits: list[dict]) -> dict[str, Any]:
    """A team round's per-coalition kills and losses and per-aircraft fields (module
    docstring, "Teams"); ``launches`` get their target and whether the shot was duplicated."""
    coalition = {a.name: a.coalition for a in scenario.aircraft}
    ends = {e["missile_id"]: e["time_s"] for e in result.events if e["kind"] in ("hit", "miss")}
    targets = {e["missile_id"]: e["target"] for e in result.events if e["kind"] == "launch"}
    for x in launches:
        x["target"] = targets[x["missile_id"]]
    for x, dup in zip(launches, duplicated_shots(launches, ends, coalition)):
        x["duplicate"] = dup
    status = result.status
    lost = (DESTROYED, OPERATOR_ERROR, OUT_OF_AREA)
    return {
        "coalitions": coalition,
        "kills": {c: sum(coalition[h["aircraft"]] == c for h in hits) for c in COLOURS},
        "losses": {c: {k: sum(coalition[n] == c and status[n] == k for n in status)
                       for k in lost} for c in COLOURS},
        "aircraft_kills": {n: sum(h["aircraft"] == n for h in hits) for n in coalition},
    }


def _summary(spec: RoundSpec, result: EngagementResult, drawn: dict,
             scenario: Scenario | None = None) -> dict[str, Any]:
    """What results.json keeps of a round (module docstring); ``scenario``: the round's, for a
    team round (aircraft other than exactly red and blue)."""
    events = result.events
    seat_of = {n: spec.seats[n] for n in spec.seats}
    if scenario is not None:
        seat_of = {a.name: spec.seats[a.coalition] for a in scenario.aircraft}
    launches = [{"aircraft": e["aircraft"], "seat": seat_of[e["aircraft"]],
                 "missile_id": e["missile_id"], "time_s": e["time_s"], "range_m": e["range_m"]}
                for e in events if e["kind"] == "launch"]
    hits = [{"aircraft": e["aircraft"], "seat": seat_of[e["aircraft"]],
             "missile_id": e["missile_id"], "target": e["target"], "time_s": e["time_s"],
             "time_of_flight_s": e.get("time_of_flight_s"),
             "miss_distance_m": e.get("miss_distance_m")}
            for e in events if e["kind"] == "hit"]
    misses = [{"aircraft": e["aircraft"], "seat": seat_of[e["aircraft"]],
               "missile_id": e["missile_id"], "time_s": e["time_s"], "reason": e["reason"]}
              for e in events if e["kind"] == "miss"]
    status = result.status
    team = {} if scenario is None else _team_fields(spec, result, scenario, launches, hits)
    return {
        "round": spec.index, "pairing": list(spec.pairing), "game": spec.game,
        "seed": spec.seed, "seats": dict(spec.seats),
        "geometry": {k: round(v, 3) for k, v in drawn.items()},
        "outcome": result.outcome, "end_reason": result.end_reason,
        "outcome_reason": next((e["reason"] for e in events if e["kind"] == "outcome"), ""),
        "status": dict(status),
        "kills": {n: sum(h["aircraft"] == n for h in hits) for n in COLOURS},
        "losses": {n: (status[n] if status[n] in (DESTROYED, OPERATOR_ERROR, OUT_OF_AREA)
                       else None) for n in COLOURS} if scenario is None else {},
        "launches": launches, "hits": hits, "misses": misses,
        "steps": result.steps, "sim_time_s": round(result.sim_time_s, 6),
        **team,
    }


def is_team(scenario: Scenario) -> bool:
    """A team round: the aircraft are not exactly ``red`` and ``blue`` (seats by coalition)."""
    return sorted(a.name for a in scenario.aircraft) != ["blue", "red"]


def round_start(seed: int, settings: Settings) -> tuple[Scenario, dict]:
    """The scenario a round of geometry ``seed`` flies (the drawn start, ``settings``' time
    limit) and what was drawn; scripts that fly a tournament's round on their own use it too."""
    scenario, drawn = random_scenario(settings.base, seed)
    return dataclasses.replace(scenario, max_time_s=settings.max_time_s), drawn


def play_round(spec: RoundSpec, settings: Settings) -> tuple[dict, float, str | None]:
    """Fly one round: (its summary, wall seconds, the Tacview text if ``spec.acmi``)."""
    t0 = time.perf_counter()
    if settings.controller == "actor":
        single_thread_torch()
    scenario, drawn = round_start(spec.seed, settings)
    # A seat flies every aircraft of its coalition (a 1v1's aircraft are its coalitions).
    pilots = {a.name: make_pilot(spec.seats[a.coalition], scenario, settings)
              for a in scenario.aircraft}
    acmi = None
    if spec.acmi:
        from bvr_nodes.analysis.acmi import RunRecorder, write_acmi
        from bvr_nodes.core.simulation.world import World

        world = World(scenario)
        title = (f"round {spec.index}: red {spec.seats['red']} vs blue {spec.seats['blue']}, "
                 f"seed {spec.seed}")
        recorder = RunRecorder(world, title)
        result = run_engagement(scenario, pilots, world=world,
                                observer=lambda _w: recorder.sample())
        buf = io.StringIO()
        write_acmi(recorder.record, buf)
        acmi = buf.getvalue()
    else:
        result = run_engagement(scenario, pilots)
    team = scenario if is_team(scenario) else None
    return _summary(spec, result, drawn, team), time.perf_counter() - t0, acmi


def _play_star(args: tuple[RoundSpec, Settings]) -> tuple[dict, float, str | None]:
    return play_round(*args)


# --------------------------------------------------------------------------- backends

def run_local(specs: Sequence[RoundSpec], settings: Settings, workers: int,
              progress: Callable[[], None] = lambda: None
              ) -> list[tuple[dict, float, str | None]]:
    """Every round in ``workers`` processes (in this one for 1), in ``specs`` order."""
    return map_jobs(_play_star, [(s, settings) for s in specs], workers,
                    progress=lambda _r: progress())


def run_ray(specs: Sequence[RoundSpec], settings: Settings, address: str, workers: int,
            progress: Callable[[], None] = lambda: None
            ) -> list[tuple[dict, float, str | None]]:
    """Every round as a Ray task on the cluster at ``address`` (``local``: a local Ray with
    ``workers`` CPUs), in ``specs`` order. ``ImportError`` if Ray is not installed."""
    return map_jobs(_play_star, [(s, settings) for s in specs], workers, address,
                    progress=lambda _r: progress())


# --------------------------------------------------------------------------- tables

# --------------------------------------------------------------------------- command line

def _settings_doc(settings: Settings, seats: Sequence[str], rounds: int, seed: int,
                  scenario_path: str) -> dict:
    doc = {"seats": list(seats), "rounds": rounds, "seed": seed,
           "max_time_s": settings.max_time_s, "controller": settings.controller,
           "scenario": scenario_path, "disengage_when_empty": settings.disengage_when_empty,
           "expert_threat": settings.expert_threat}
    if settings.controller == "actor":
        doc["actor_model"] = {"path": settings.actor_model,
                              "sha256": file_sha256(settings.actor_model)}
    if "bayes" in seats:
        doc["network"] = {"path": settings.network,
                          "sha256": file_sha256(runtime_path(settings.network))}
        if settings.maneuver_config:
            doc["maneuver_config"] = settings.maneuver_config
    return doc


def tournament(seats: Sequence[str], rounds: int, seed: int, settings: Settings,
               scenario_path: str, out: Path, workers: int, ray_address: str | None = None,
               acmi_pairings: int = 0, progress: bool = True, focus: str | None = None) -> dict:
    """Run the round robin and write ``out`` (module docstring); returns results.json's
    document. ``ImportError`` when ``ray_address`` is given and Ray is not installed."""
    specs = schedule(seats, rounds, seed, acmi_pairings, focus)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), desc="rounds", unit="round", file=sys.stderr)

    def tick() -> None:
        if bar is not None:
            bar.update(1)

    t0 = time.perf_counter()
    try:
        if ray_address:
            played = run_ray(specs, settings, ray_address, workers, tick)
        else:
            played = run_local(specs, settings, workers, tick)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    doc = {"format": FORMAT, "version": VERSION,
           "settings": _settings_doc(settings, [*(s for s in SEATS if s in seats),
                                                *(s for s in seats if s not in SEATS)],
                                     rounds, seed, scenario_path),
           "rounds": [p[0] for p in played]}
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    (out / "table.md").write_text(table_md(doc), encoding="utf-8")
    timing = {"backend": f"ray {ray_address}" if ray_address else "processes",
              "workers": workers, "wall_time_s": round(wall, 3),
              "rounds": [{"round": s.index, "wall_time_s": round(p[1], 3)}
                         for s, p in zip(specs, played)]}
    (out / "timing.json").write_text(json.dumps(timing, indent=1) + "\n", encoding="utf-8")
    for s, p in zip(specs, played):
        if p[2] is not None:
            (out / "acmi").mkdir(exist_ok=True)
            (out / "acmi" / f"round_{s.index:04d}.acmi").write_text(p[2], encoding="utf-8")
    return doc


def _seat_list(text: str) -> list[str]:
    seats = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in seats if s not in SEATS and not is_network_file(s)]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown seat {bad[0]!r} (known: {', '.join(SEATS)}, or a network file "
            ".bif / .xmlbif / .npz)")
    for s in seats:
        if is_network_file(s):
            try:
                _network(s)
            except ValueError as exc:
                raise argparse.ArgumentTypeError(f"seat {s!r}: {exc}") from None
    if len(set(seats)) < 2:
        raise argparse.ArgumentTypeError("needs at least two different seats")
    return seats


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog="bvr-tournament", description="Round robin of tactic seats over random-geometry "
        "rounds in the in-process runner, both colour assignments per geometry.")
    p.add_argument("--seats", type=_seat_list, default=list(DEFAULT_SEATS),
                   help=f"comma-separated seats (default: {','.join(DEFAULT_SEATS)}; also "
                   "the doctrine family's league-<i>, validation-<i>, test-<i>, or a network "
                   "file)")
    p.add_argument("--focus", default=None, help="only this seat's pairings (one seat against "
                   "each of the others, e.g. --focus bayes: Experiment 2)")
    p.add_argument("--rounds", type=int, default=20, help="rounds per pairing (default 20; "
                   "pairs of games share a geometry, colours swapped)")
    p.add_argument("--seed", type=int, default=0, help="first geometry seed (default 0)")
    p.add_argument("--max-time", type=float, default=None, dest="max_time_s",
                   help="time limit of a round in sim s (default: the scenario's)")
    p.add_argument("--scenario", type=Path, default=None,
                   help="scenario YAML (default: the package's config/scenario_default.yaml)")
    p.add_argument("--controller", choices=CONTROLLERS, default="actor",
                   help="what flies the setpoints (default: the trained actor)")
    p.add_argument("--actor-model", default=default_actor_path(),
                   help="actor state_dict (default: shipped php_row.pt)")
    p.add_argument("--network", default=model_path("tactics.bif"),
                   help="network of the bayes seat (default: shipped tactics.bif)")
    p.add_argument("--maneuver-config", type=Path, default=None, metavar="YAML",
                   help="ManeuverConfig keys of the bayes seat, as tactics_node's "
                   "maneuver_config (default: the library defaults)")
    p.add_argument("--disengage-when-empty", action="store_true",
                   help="bayes / expert seats disengage when out of missiles")
    p.add_argument("--expert-threat", choices=THREAT_VARIANTS, default="ignore",
                   help="how the expert seat reads the threat parent T (default ignore: the "
                   "hand rules)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="worker processes, or CPUs of --ray local (default: the CPU count)")
    p.add_argument("--ray", default=os.environ.get("RAY_ADDRESS"), metavar="ADDRESS",
                   help="run the rounds as Ray tasks on this cluster ('local': start one with "
                   "--workers CPUs; default: $RAY_ADDRESS, else worker processes)")
    p.add_argument("--acmi", type=int, default=3, metavar="N",
                   help="Tacview files of the first game of the first N pairings (default 3)")
    p.add_argument("--out", type=Path, default=None,
                   help="output folder (default: runs/tournament__s<seed>__<time>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if args.rounds < 1:
        p.error("--rounds must be at least 1")
    if args.focus is not None and args.focus not in args.seats:
        p.error(f"--focus {args.focus!r} is not one of the seats {args.seats}")
    if args.workers < 1:
        p.error("--workers must be at least 1")
    if args.max_time_s is not None and not args.max_time_s > 0.0:
        p.error("--max-time must be positive")
    return args


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-tournament`` (module docstring); ``bvr-tournament compare A SEAT_A
    B SEAT_B`` prints the paired effect between two runs on the same geometries
    (:func:`~bvr_nodes.analysis.tournament_tables.compare_main`), ``bvr-tournament summarize
    FOLDER`` the tables of a finished run (:func:`~bvr_nodes.analysis.tournament_tables.summarize_main`);
    ``bvr-tournament pool OUT A B ...`` pools runs on consecutive seeds into one folder
    (:func:`~bvr_nodes.analysis.tournament_tables.pool_main`)."""
    from bvr_nodes.paths import share_path

    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["compare"]:
        return compare_main(argv[1:])
    if argv[:1] == ["summarize"]:
        return summarize_main(argv[1:])
    if argv[:1] == ["pool"]:
        return pool_main(argv[1:])

    args = parse_args(argv)
    scenario_path = str(args.scenario or share_path("config", "scenario_default.yaml"))

    def fail(message: str) -> int:
        print(f"bvr-tournament: {message}", file=sys.stderr)
        return 2

    try:
        base = load_scenario(scenario_path)
    except ConfigError as exc:
        return fail(str(exc))
    try:
        random_scenario(base, args.seed)  # the rounds' geometry: red and blue, or two teams
    except ValueError as exc:
        return fail(f"--scenario {scenario_path}: {exc}")
    if args.controller == "actor" and not Path(args.actor_model).is_file():
        return fail(f"--actor-model: {args.actor_model} does not exist (or --controller pid)")
    if "bayes" in args.seats:
        try:
            if not runtime_path(args.network).is_file():
                return fail(f"--network: {runtime_path(args.network)} does not exist")
        except ValueError as exc:
            return fail(f"--network: {exc}")
    if args.ray:
        try:
            import ray  # noqa: F401  (optional dependency)
        except ImportError:
            return fail(RAY_HINT)
    maneuvers: dict[str, Any] = {}
    if args.maneuver_config is not None:
        try:
            maneuvers = load_maneuver_config(args.maneuver_config)  # here, not in every worker
        except ConfigError as exc:
            return fail(f"--maneuver-config: {exc}")
    settings = Settings(base, float(args.max_time_s or base.max_time_s), args.controller,
                        str(args.actor_model), str(args.network), args.disengage_when_empty,
                        maneuvers, args.expert_threat)
    out = args.out or Path("runs") / (
        f"tournament__s{args.seed}__{datetime.now().strftime('%Y%m%d-%H%M%S')}")
    doc = tournament(args.seats, args.rounds, args.seed, settings, scenario_path, out,
                     args.workers, args.ray, args.acmi, progress=not args.no_progress,
                     focus=args.focus)
    print(table_md(doc), end="")
    print(f"results: {out / 'results.json'}, table: {out / 'table.md'}")
    return 0


if __name__ == "__main__":
    # Run the importable module's main: the rounds' specs and functions must pickle by the
    # module's real name (worker processes and Ray tasks import it), not as __main__.
    import importlib

    sys.exit(importlib.import_module("bvr_nodes.analysis.tournament").main())
