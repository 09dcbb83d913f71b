"""The seat registry, ROS-free: every seat an aircraft can take, and what each one is.

A seat is who flies an aircraft. ``bvr-engage --red`` / ``--blue``, ``bvr-tournament --seats``,
``tactics_node``'s ``policy`` and the in-process runner all take their names from here:
:data:`SEATS` is the one list, and the public names of the modules that use it are views of it
(``tactics.POLICIES``, ``tournament.SEATS``, ``orchestrator.SEATS``, ``DOCTRINE_SEATS``,
``SEAT_NODES``, ``TACTICAL_SEATS``). ``launch/engage.launch.py`` keeps its own literal
``SEAT_NODES`` (``ros2 launch`` may run it under a Python without the package's numpy);
``test/test_launch_file.py`` checks that it equals :func:`launch_seat_nodes`.

| seat | kind | flown by | needs the network | graph only |
| --- | --- | --- | --- | --- |
| ``bayes`` | ``network`` | the fitted Bayesian network (the AI under test) | yes | no |
| ``expert`` | ``expert`` | the expert rules the network was fitted to | no | no |
| ``aggressive``, ``disciplined``, ``defensive`` | ``doctrine`` | the rule doctrines of :mod:`~bvr_nodes.core.tactics.doctrines` | no | no |
| ``league-<i>``, ``validation-<i>``, ``test-<i>`` | ``member`` | the parametric doctrine family, :mod:`~bvr_nodes.core.tactics.doctrine_family` | no | no |
| ``human`` | ``human`` | a person at the keyboard (``teleop_node`` in the orchestrator's terminal) | no | yes |
| ``scripted`` | ``scripted`` | the PID autopilot and no tactics (holds its initial heading, altitude, speed) | no | yes |
| ``external`` | ``external`` | any ROS node the user starts, publishing ``<ac>/setpoint`` | no | yes |

*Graph only*: a seat of the ROS graph (``bvr-engage``), with no tactic policy: neither
``tactics_node``, :class:`~bvr_nodes.core.tactics.tactics.Tactician` nor ``bvr-tournament``
flies it. Every other seat is a tactic policy (:data:`POLICIES`), flown the same way by the
graph and by the in-process runner.

| name | what |
| --- | --- |
| ``Seat`` | one seat: name, kind, what flies it, its graph nodes, and its flags |
| ``REGISTRY`` | every :class:`Seat`, by name, in :data:`SEATS` order |
| ``SEATS`` | every seat name: the policies, then the graph-only seats |
| ``POLICIES`` | the seats with a tactic policy (``tactics_node`` ``policy``, the tournament's seats) |
| ``DOCTRINE_SEATS`` | the rule opponents: the named doctrines and the family's members |
| ``GRAPH_ONLY_SEATS``, ``TACTICAL_SEATS``, ``NETWORK_SEATS`` | seats by flag (see :class:`Seat`) |
| ``ENGAGE_SEATS`` | the seats ``bvr-engage`` takes, in the order its help lists them |
| ``ROUND_ROBIN_SEATS`` | ``bvr-tournament`` without ``--seats``: the AI, its teacher and the named doctrines |
| ``RED_SEAT`` | the red coalition's default seat (the AI under test) |
| ``seat``, ``seat_nodes``, ``launch_seat_nodes`` | one seat by name; seat → graph nodes; the same for the launch file |
"""

from __future__ import annotations

from dataclasses import dataclass

from bvr_nodes.core.tactics.doctrine_family import MEMBERS
from bvr_nodes.core.tactics.doctrines import DOCTRINES

#: The processes of a seat flown by a tactic layer, in start order.
_CREW = ("situation_node", "tactics_node", "actor_node")


@dataclass(frozen=True)
class Seat:
    """One seat.

    | field | meaning |
    | --- | --- |
    | name | the seat's name (``--blue``, ``--seats``, ``policy``) |
    | kind | ``network``, ``expert``, ``doctrine``, ``member``, ``human``, ``scripted`` or ``external`` |
    | flown_by | what decides its setpoints, in words |
    | nodes | its processes in the ``bvr-engage`` graph, in start order |
    | needs_network | it flies the fitted network (``--network``, ``network_path``) |
    | graph_only | no tactic policy: only the ROS graph flies it (module docstring) |
    | tactical | its actor flies ``<ac>/setpoint`` from a tactics layer (primed and waited for) |
    | terminal | it needs the orchestrator's foreground terminal (not in the launch file) |
    """

    name: str
    kind: str
    flown_by: str
    nodes: tuple[str, ...]
    needs_network: bool = False
    graph_only: bool = False
    tactical: bool = True
    terminal: bool = False


_SEATS: tuple[Seat, ...] = (
    Seat("bayes", "network", "the fitted Bayesian network (the AI under test)", _CREW,
         needs_network=True),
    Seat("expert", "expert", "the expert rules the network was fitted to", _CREW),
    *(Seat(d, "doctrine", f"the {d} rule doctrine", _CREW) for d in DOCTRINES),
    *(Seat(m, "member", f"the doctrine family's member {m}", _CREW) for m in MEMBERS),
    Seat("human", "human", "a person at the keyboard (teleop_node)", ("teleop_node",),
         graph_only=True, tactical=False, terminal=True),
    Seat("scripted", "scripted", "the PID autopilot, no tactics", ("actor_node",),
         graph_only=True, tactical=False),
    # The seat's setpoints come from any ROS node the user starts (docs: external seat).
    Seat("external", "external", "a ROS node the user starts", ("actor_node",),
         graph_only=True),
)

REGISTRY: dict[str, Seat] = {s.name: s for s in _SEATS}
SEATS: tuple[str, ...] = tuple(REGISTRY)
POLICIES: tuple[str, ...] = tuple(s.name for s in _SEATS if not s.graph_only)
#: Rule opponents nobody fitted the AI to, and the parametric family's members (``league-0``).
DOCTRINE_SEATS: tuple[str, ...] = tuple(s.name for s in _SEATS if s.kind in ("doctrine", "member"))
GRAPH_ONLY_SEATS: tuple[str, ...] = tuple(s.name for s in _SEATS if s.graph_only)
TACTICAL_SEATS: tuple[str, ...] = tuple(s.name for s in _SEATS if s.tactical)
NETWORK_SEATS: tuple[str, ...] = tuple(s.name for s in _SEATS if s.needs_network)
#: ``bvr-engage``'s seats: the expert (``--blue``'s default) first, then the AI, the rule
#: opponents, and the graph-only seats (the order of ``--help`` and of its errors).
ENGAGE_SEATS: tuple[str, ...] = ("expert", "bayes", *DOCTRINE_SEATS, "human", "scripted",
                                 "external")
ROUND_ROBIN_SEATS: tuple[str, ...] = tuple(s.name for s in _SEATS
                                           if s.kind in ("network", "expert", "doctrine"))
RED_SEAT = "bayes"


def seat(name: str) -> Seat:
    """The seat called ``name``; ``ValueError`` naming the seats if there is none."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"seat: {name!r} is not one of {SEATS}") from None


def seat_nodes() -> dict[str, tuple[str, ...]]:
    """Seat → its ``bvr-engage`` processes in start order, in :data:`ENGAGE_SEATS` order."""
    return {name: REGISTRY[name].nodes for name in ENGAGE_SEATS}


def launch_seat_nodes() -> dict[str, tuple[str, ...]]:
    """:func:`seat_nodes` without the seats that need a terminal: the launch file's graph."""
    return {name: nodes for name, nodes in seat_nodes().items() if not REGISTRY[name].terminal}
