"""The round as data: its settings, seats, processes and parameters (nothing starts here, no ROS).

What one round of ``bvr-engage`` is before anything runs: which seat flies each aircraft, the
scenario the simulator gets, the processes of the graph in start order, the endpoints that say
a node is up, the round's ROS 2 parameter file; and the two ways a round ends early.

| name | what |
| --- | --- |
| ``SEATS``, ``RED_SEAT`` | the seats ``--red`` / ``--blue`` take; the red coalition's default (the AI under test) |
| ``SEAT_NODES``, ``TACTICAL_SEATS`` | the nodes of each seat, in start order; the seats whose actor flies ``<ac>/setpoint`` |
| ``RECORDER_QUEUE_DEPTH`` | subscription depth of the recorder |
| ``EngageError``, ``Interrupted`` | a round cannot go on (a node failed); SIGINT / SIGTERM to the orchestrator |
| ``NodeDied``, ``NodeHung``, ``ForeignRound``, ``StartupTimeout`` | the kinds of ``EngageError``: a node exited; a node stopped answering past the grace period; another round shares the domain; a start-up wait ran out |
| ``EngageOptions`` | one round's settings (the command-line flags, resolved) |
| ``NodeSpec`` | one process of the graph |
| ``seats_of`` | aircraft name → seat |
| ``round_scenario`` | the scenario the simulator gets (seed, time limit, seats, random geometry; validated) |
| ``graph_nodes``, ``start_phases`` | every process of the round; the start order (the simulator last) |
| ``endpoints`` | the topics a node publishes and subscribes once it is up |
| ``base_parameters``, ``node_parameters`` | the package's ``config/`` parameters; the round's parameter file |
| ``check_artifacts`` | fail early on a missing or unloadable actor, network, runtime tables or JSBSim model, naming the flag |
"""

from __future__ import annotations

import dataclasses
import functools
import json
import secrets
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bvr_nodes.core.common.config import ConfigError, Scenario, from_dict
from bvr_nodes.core.simulation.geometry import GeometryConfig, place_formations, random_aircraft
from bvr_nodes.core.tactics import seats as _seats
from bvr_nodes.core.tactics.doctrines import keep_in_radius_m
from bvr_nodes.core.tactics.tactic_tables import runtime_path
from bvr_nodes.models import default_actor_path, model_path

#: Rule opponents nobody fitted the AI to (:mod:`bvr_nodes.core.tactics.doctrines`), and the
#: parametric family's league, validation and test members (``league-0``, ...).
#: The seats, their nodes and flags are the registry's (:mod:`bvr_nodes.core.tactics.seats`).
DOCTRINE_SEATS: tuple[str, ...] = _seats.DOCTRINE_SEATS
SEATS: tuple[str, ...] = _seats.ENGAGE_SEATS
#: The red coalition's seat (the AI under test).
RED_SEAT = _seats.RED_SEAT


#: Nodes of each seat, in start order.
SEAT_NODES: dict[str, tuple[str, ...]] = _seats.seat_nodes()
#: Seats whose actor flies ``<ac>/setpoint`` from a tactics layer (primed, waited for).
TACTICAL_SEATS: tuple[str, ...] = _seats.TACTICAL_SEATS
#: Subscription depth of the recorder: it is not in the lockstep loop and may fall behind a
#: fast graph; a deep queue buffers a whole engagement (3000 steps) instead of dropping.
RECORDER_QUEUE_DEPTH = 10000


class EngageError(RuntimeError):
    """A round cannot go on: a node failed (the message names it)."""


class Interrupted(RuntimeError):
    """SIGINT / SIGTERM to the orchestrator."""


class NodeDied(EngageError):
    """A node exited before the shutdown."""


class NodeHung(EngageError):
    """A node stopped answering for longer than the grace period (``--hang-grace``)."""


class ForeignRound(EngageError):
    """A node of another round is in this round's graph (two rounds on one domain)."""


class StartupTimeout(EngageError):
    """A start-up wait ran out of time."""


# --------------------------------------------------------------------------- configuration


def new_round_id() -> str:
    """A fresh round id: ``r`` and 8 hex digits. The letter first keeps YAML (the nodes'
    parameter files) from reading an id such as ``9287e101`` as a number."""
    return "r" + secrets.token_hex(4)

@dataclasses.dataclass(frozen=True)
class EngageOptions:
    """One round's settings (the command-line flags, resolved).

    | field | meaning |
    | --- | --- |
    | scenario | scenario YAML the round starts from |
    | out | output folder of the round |
    | seed | scenario seed of the round (``None``: the scenario's) |
    | max_time_s | time limit (``None``: the scenario's) |
    | fly_on_s | ``rules.fly_on_s``: flight after the outcome is decided (``None``: the scenario's) |
    | actor_model | ``actor_node`` model_path of the AI seats (``pid``: the PID baseline) |
    | network | tactic network of the ``bayes`` seats |
    | blue | blue seat, one of :data:`SEATS` |
    | red | red seat, one of :data:`SEATS` (default :data:`RED_SEAT`, the AI) |
    | record | run the recorder |
    | domain_id | ``ROS_DOMAIN_ID`` (``None``: probe a free one) |
    | startup_timeout_s | wall s for the graph to reach step 0 |
    | random_geometry | draw the start geometry from the round's seed (:mod:`bvr_nodes.core.simulation.geometry`) instead of the scenario's |
    | live | also start the live viewers (``tacview_node``, ``foxglove_node``) |
    | pace | lockstep: at most this multiple of real time (0: as fast as it goes) |
    | round_id | the round's id: every event of its simulator carries it (another round's are told apart) |
    | hang_grace_s | wall s an aircraft may go without answering a lockstep step before the round ends |
    | crew | the AI aircraft's situation, tactics and actor nodes in one ``crew_node`` process |
    """

    scenario: Path
    out: Path
    seed: int | None = None
    max_time_s: float | None = None
    fly_on_s: float | None = None
    actor_model: str = dataclasses.field(default_factory=default_actor_path)
    network: str = dataclasses.field(default_factory=lambda: model_path("tactics.bif"))
    blue: str = "expert"
    red: str = RED_SEAT
    record: bool = True
    domain_id: int | None = None
    startup_timeout_s: float = 120.0
    random_geometry: bool = False
    live: bool = False
    pace: float = 0.0
    round_id: str = dataclasses.field(default_factory=new_round_id)
    hang_grace_s: float = 30.0
    crew: bool = False


@dataclasses.dataclass(frozen=True)
class NodeSpec:
    """One process of the graph.

    | field | meaning |
    | --- | --- |
    | exe | executable name (console script, as ``ros2 run bvr_nodes <exe>``) |
    | namespace | ``""`` (root) or the aircraft name |
    | seat | the seat it serves (``""`` for the simulator and the recorder) |
    | foreground | inherits this terminal (the human seat's teleop) instead of a log file |
    | members | ``crew_node``: the per-aircraft nodes it hosts in its one process (``--crew``) |
    """

    exe: str
    namespace: str = ""
    seat: str = ""
    foreground: bool = False
    members: tuple[NodeSpec, ...] = ()

    @property
    def fqn(self) -> str:
        """Fully qualified node name (``/red/actor_node``), the key in ``params.yaml``."""
        return f"/{self.namespace}/{self.exe}" if self.namespace else f"/{self.exe}"

    @property
    def label(self) -> str:
        """``red/actor_node``: how messages name the node."""
        return self.fqn[1:]


def seats_of(scenario: dict[str, Any], blue: str, red: str = RED_SEAT) -> dict[str, str]:
    """Aircraft name → seat: the red coalition flies ``red`` (default :data:`RED_SEAT`), the
    blue ``blue``."""
    for flag, seat in (("--blue", blue), ("--red", red)):
        if seat not in SEATS:
            raise ConfigError(f"{flag}: {seat!r} is not one of {SEATS}")
    return {a["name"]: red if a.get("coalition", "red") == "red" else blue
            for a in scenario["aircraft"]}


def round_scenario(base: dict[str, Any], seats: dict[str, str], seed: int | None,
                   max_time_s: float | None, random_geometry: bool = False,
                   fly_on_s: float | None = None) -> dict[str, Any]:
    """The scenario the simulator gets: seed, time limit and ``rules.fly_on_s`` applied; a human seat makes its
    aircraft ``ai: false`` and the run ``realtime`` at ×1. With ``random_geometry`` the
    aircraft start where :func:`~bvr_nodes.core.simulation.geometry.random_aircraft` draws them from
    ``seed``, a team's formations where :func:`~bvr_nodes.core.simulation.geometry.place_formations`
    puts them (the circular area resized to hold them). Validated (``ConfigError``)."""
    from bvr_nodes.core.common.config import Scenario

    data = json.loads(json.dumps(base))  # a deep copy of plain YAML data
    if seed is not None:
        data["seed"] = int(seed)
    if max_time_s is not None:
        data["max_time_s"] = float(max_time_s)
    if fly_on_s is not None:
        data.setdefault("rules", {})["fly_on_s"] = float(fly_on_s)
    if random_geometry:
        if seed is None:
            raise ConfigError("--random-geometry needs a seed (--seed or the scenario's)")
        drawn_from = from_dict(Scenario, data)
        names = [a.name for a in drawn_from.aircraft]
        aircraft, drawn = random_aircraft(drawn_from, np.random.default_rng(int(seed)),
                                          GeometryConfig())
        if sorted(names) != ["blue", "red"]:  # a team: each coalition's formation
            try:
                aircraft, drawn["area_radius_m"] = place_formations(drawn_from, aircraft, drawn)
            except ValueError as exc:
                raise ConfigError(f"--random-geometry: {exc} (or aircraft exactly red and "
                                  f"blue, got {names})") from None
        placed = {a.name: a for a in aircraft}
        for a in data["aircraft"]:
            p = placed[a["name"]]
            a.update(lat_deg=p.lat_deg, lon_deg=p.lon_deg, altitude_m=p.altitude_m,
                     heading_deg=p.heading_deg, speed_mps=p.speed_mps)
        rules = data.setdefault("rules", {})
        if rules.get("area_shape", drawn_from.rules.area_shape) == "circle":
            rules["area_radius_m"] = round(drawn["area_radius_m"], 1)
    human = [n for n, s in seats.items() if s == "human"]
    for a in data["aircraft"]:
        a["ai"] = a["name"] not in human
    if human:
        data["mode"], data["realtime_factor"] = "realtime", 1.0
    from_dict(Scenario, data)  # raises ConfigError naming the key
    return data


#: The live viewers ``--live`` starts (no namespace; not waited for by the simulator).
LIVE_NODES: tuple[str, ...] = ("tacview_node", "foxglove_node")
#: Nodes that observe the graph: never in the simulator's ``wait_for_nodes``.
OBSERVERS: tuple[str, ...] = ("recorder_node", "teleop_node", *LIVE_NODES)


#: Seats whose nodes ``--crew`` runs in one ``crew_node`` process (the full chain).
CREW_SEATS = tuple(s for s in TACTICAL_SEATS if s != "external")


def graph_nodes(seats: dict[str, str], record: bool, live: bool = False,
                crew: bool = False) -> list[NodeSpec]:
    """Every process of the round, in start order (the simulator last). ``crew``: the
    situation, tactics and actor nodes of every :data:`CREW_SEATS` aircraft in one
    ``crew_node`` process (one Python and one torch instead of three per aircraft)."""
    nodes = [NodeSpec("recorder_node")] if record else []
    nodes += [NodeSpec(exe) for exe in LIVE_NODES] if live else []
    hosted: list[NodeSpec] = []
    for name, seat in seats.items():
        specs = [NodeSpec(exe, name, seat, foreground=exe == "teleop_node")
                 for exe in SEAT_NODES[seat]]
        if crew and seat in CREW_SEATS:
            hosted += specs
        else:
            nodes += specs
    if hosted:
        nodes.append(NodeSpec("crew_node", members=tuple(hosted)))
    return nodes + [NodeSpec("simulator_node")]


def expand(nodes: Iterable[NodeSpec]) -> list[NodeSpec]:
    """The ROS nodes of the processes ``nodes``: a crew's members in its place."""
    return [m for n in nodes for m in (n.members or (n,))]


def start_phases(nodes: list[NodeSpec]) -> list[list[NodeSpec]]:
    """The start order: every node but the simulator, then — once they are all up and the
    recorder has subscribed to every topic — the simulator.

    The simulator is the only source of step 0 (lockstep: it waits for the actors; realtime:
    for nobody). Started last, it finds every other participant up and matched with each
    other (tactics → actor, the recorder's subscriptions), so that only its own discovery by
    the others races its first publish.
    """
    return [[n for n in nodes if n.exe != "simulator_node"],
            [n for n in nodes if n.exe == "simulator_node"]]


def endpoints(spec: NodeSpec, seat_has_tactics: bool = True) -> dict[str, list[str]]:
    """The topics a node publishes (``pub``) and subscribes (``sub``) once it is up."""
    ns = f"/{spec.namespace}" if spec.namespace else ""
    rel = {
        "situation_node": (["situation"], ["state", "sensors"]),
        "tactics_node": (["setpoint", "tactic"], ["situation"]),
        "actor_node": (["control"], ["state"] + (["setpoint"] if seat_has_tactics else [])),
        "teleop_node": (["control"], ["state", "sensors"]),
    }
    if spec.exe in rel:
        pubs, subs = rel[spec.exe]
        return {"pub": [f"{ns}/{t}" for t in pubs], "sub": [f"{ns}/{t}" for t in subs]}
    if spec.exe == "simulator_node":
        return {"pub": ["/clock", "/engagement/events"], "sub": []}
    if spec.exe in LIVE_NODES:
        return {"pub": [], "sub": ["/engagement/events", "/visualization/markers"]}
    return {"pub": [], "sub": []}


def base_parameters(config_dir: Path | None) -> dict[str, dict[str, Any]]:
    """Node name → ``ros__parameters`` of every ROS 2 parameter file in ``config_dir``
    (files of another shape, such as scenarios, are skipped)."""
    params: dict[str, dict[str, Any]] = {}
    for path in sorted(config_dir.glob("*.yaml")) if config_dir else ():
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError):
            continue
        if not isinstance(data, dict):
            continue
        for key, body in data.items():
            if isinstance(body, dict) and isinstance(body.get("ros__parameters"), dict):
                params.setdefault(str(key).strip("/").split("/")[-1], {}).update(
                    body["ros__parameters"])
    return params


def node_parameters(nodes: Iterable[NodeSpec], scenario: dict[str, Any], opts: EngageOptions,
                    base: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The round's parameter file: fully qualified node name → ``{"ros__parameters": ...}``."""
    out = opts.out.resolve()
    run: dict[str, dict[str, Any]] = {
        "simulator_node": {"scenario": str(out / "scenario.yaml"), "mode": "",
                           # the recorder is already subscribed; wait for slow actor start-ups
                           "startup_timeout_s": float(opts.startup_timeout_s),
                           "round_id": opts.round_id},
        "recorder_node": {"bag_path": str(out / "bag"), "log_time": "clock_topic",
                          "queue_depth": RECORDER_QUEUE_DEPTH, "discovery_period_s": 0.1},
        "teleop_node": {"use_sim_time": True},
    }
    params = {}
    crews = [n for n in nodes if n.members]
    nodes = expand(nodes)
    for c in crews:  # the crew process builds these nodes, then they read their own
        params[c.fqn] = {"ros__parameters": {"aircraft": sorted({m.namespace
                                                                 for m in c.members})}}
    # The simulator waits for exactly this graph before step 0 (a hand-started graph gets the
    # full chain of every AI aircraft by default, see simulator_node).
    run["simulator_node"]["wait_for_nodes"] = ",".join(
        n.fqn for n in nodes if n.exe != "simulator_node" and n.exe not in OBSERVERS)
    if opts.pace:
        run["simulator_node"]["pace"] = float(opts.pace)
    for exe in LIVE_NODES:
        run[exe] = {"scenario": str(out / "scenario.yaml")}
    for n in nodes:
        values = {**base.get(n.exe, {}), **run.get(n.exe, {})}
        if n.exe == "tactics_node":
            values["policy"] = n.seat
            # The keep-in circle of the doctrines, and of a learnt network's keep-in and
            # disengage: this round's area.
            if n.seat in _seats.POLICIES:
                values["area_radius_m"] = float(keep_in_radius_m(
                    from_dict(Scenario, scenario).rules))
            if n.seat in _seats.NETWORK_SEATS:
                values["network_path"] = str(Path(opts.network).resolve())
        elif n.exe == "actor_node":
            model = "pid" if n.seat == "scripted" or opts.actor_model == "pid" \
                else str(Path(opts.actor_model).resolve())
            values["model_path"] = model
            if scenario.get("mode", "lockstep") == "lockstep":
                # Longer than the simulator's resend period, shorter than its lockstep
                # timeout: a lost setpoint is repaired by a resend, never flown around.
                values["setpoint_timeout_s"] = round(
                    0.75 * float(scenario.get("lockstep_timeout_s", 2.0)), 3)
        params[n.fqn] = {"ros__parameters": values}
    return params


@functools.lru_cache(maxsize=4)
def _load_actor_once(path: str, _mtime_ns: int) -> None:
    """Load an actor file once per version (``--rounds`` checks it for every round)."""
    from bvr_nodes.core.flight.policy import load_actor

    load_actor(path)


def check_artifacts(seats: dict[str, str], opts: EngageOptions,
                    scenario: dict[str, Any] | None = None) -> None:
    """Fail early (``ConfigError``) on a missing or unloadable actor or network, naming the
    flag, and on a JSBSim model of ``scenario`` that JSBSim does not have: each would
    otherwise stop a node only after the graph has started."""
    ai = [s for s in seats.values() if s in TACTICAL_SEATS]
    if ai and opts.actor_model != "pid" and not Path(opts.actor_model).is_file():
        raise ConfigError(f"--actor-model: {opts.actor_model} does not exist (train one with "
                          "bvr-train-actor, or fly the PID baseline with --actor-model pid)")
    if ai and opts.actor_model != "pid":
        from bvr_nodes.core.flight.policy import ModelLoadError

        try:  # what actor_node does at start-up: names, shapes, weights
            _load_actor_once(str(opts.actor_model), Path(opts.actor_model).stat().st_mtime_ns)
        except ModelLoadError as exc:
            raise ConfigError(f"--actor-model: {exc}") from None
    if scenario is not None:
        from bvr_nodes.core.flight.aircraft import available_models

        known = available_models()
        for i, a in enumerate(scenario.get("aircraft", [])):
            model = a.get("model", "f16")
            if model not in known:
                raise ConfigError(f"{opts.scenario}: aircraft[{i}].model: JSBSim has no "
                                  f"aircraft model {model!r} (this project flies 'f16')")
    if any(s in _seats.NETWORK_SEATS for s in seats.values()):
        if not Path(opts.network).is_file():
            raise ConfigError(f"--network: {opts.network} does not exist (fit one with "
                              "bvr-train-tactics)")
        # The tactics nodes decide on the runtime tables beside the network, not on the .bif.
        try:
            runtime = runtime_path(opts.network)
        except ValueError as exc:
            raise ConfigError(f"--network: {exc}") from exc
        if not runtime.is_file():
            raise ConfigError(f"--network: {runtime} does not exist (the runtime tables the "
                              "tactics nodes load; bvr-train-tactics writes them)")
