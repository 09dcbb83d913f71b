"""The seat registry is the single source of seats: the tactic layer, the tournament and the
``bvr-engage`` graph take theirs from :mod:`bvr_nodes.core.tactics.seats`."""

from __future__ import annotations

import pytest

from bvr_nodes import orchestrator as orch
from bvr_nodes.analysis import tournament
from bvr_nodes.core.tactics import doctrine_family, doctrines, seats, tactics
from bvr_nodes.orchestrator import graph

pytestmark = pytest.mark.unit


def test_every_seat_is_listed_once_with_its_kind() -> None:
    assert len(seats.SEATS) == len(set(seats.SEATS)) == len(seats.REGISTRY)
    assert seats.SEATS == (
        "bayes", "expert", *doctrines.DOCTRINES, *doctrine_family.MEMBERS,
        "human", "scripted", "external")
    kinds = {name: s.kind for name, s in seats.REGISTRY.items()}
    assert kinds["bayes"] == "network" and kinds["expert"] == "expert"
    assert all(kinds[d] == "doctrine" for d in doctrines.DOCTRINES)
    assert all(kinds[m] == "member" for m in doctrine_family.MEMBERS)
    assert {k: v for k, v in kinds.items() if k in seats.GRAPH_ONLY_SEATS} == {
        "human": "human", "scripted": "scripted", "external": "external"}
    assert seats.NETWORK_SEATS == ("bayes",)


def test_the_tactic_layer_and_the_tournament_fly_the_registrys_policies() -> None:
    assert tactics.POLICIES is seats.POLICIES
    assert tournament.SEATS is seats.POLICIES
    assert tournament.DEFAULT_SEATS == ("bayes", "expert", *doctrines.DOCTRINES)
    assert set(seats.POLICIES) == set(seats.SEATS) - set(seats.GRAPH_ONLY_SEATS)
    for name in seats.POLICIES:  # every policy but the network's flies without a file
        if name not in seats.NETWORK_SEATS:
            tactics.Tactician(name)
    for name in seats.GRAPH_ONLY_SEATS:
        with pytest.raises(ValueError, match="not one of"):
            tactics.Tactician(name)

def test_the_graph_takes_every_seat_of_the_registry() -> None:
    assert set(graph.SEATS) == set(seats.SEATS) and len(graph.SEATS) == len(seats.SEATS)
    assert orch.SEATS is graph.SEATS and orch.RED_SEAT == seats.RED_SEAT
    assert graph.DOCTRINE_SEATS == (*doctrines.DOCTRINES, *doctrine_family.MEMBERS)
    assert graph.SEAT_NODES == {s: seats.REGISTRY[s].nodes for s in seats.SEATS}
    assert set(graph.TACTICAL_SEATS) == {*seats.POLICIES, "external"}
    # A policy seat runs the tactic chain; a graph-only seat has no tactics node.
    for name, s in seats.REGISTRY.items():
        assert ("tactics_node" in s.nodes) == (not s.graph_only), name


def test_an_unknown_seat_is_named() -> None:
    assert seats.seat("test-0").kind == "member"
    with pytest.raises(ValueError, match="not one of"):
        seats.seat("nobody")
