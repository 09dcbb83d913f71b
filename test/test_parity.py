"""Parity: the in-process runner and the ROS graph fly the same engagement, bit for bit.

One seeded engagement of the default scenario (60 km head-on; seed 3: both fire at 0 s, inside
R_max of the launch-zone table, the seekers go active at 44.8 s, both missiles fall below the
speed floor at 75 s as both targets run, both fire again at 96.8 s, a draw at the 120 s limit)
is flown twice:

- by :func:`~bvr_nodes.core.simulation.runner.run_engagement` in this process, with the seats
  ``bvr-engage`` gives (red: Bayesian tactics, blue: the expert's; both on the shipped actor,
  or the PID baseline while none ships);
- by ``bvr-engage``: simulator, situation, tactics and actor nodes per aircraft and the
  recorder as separate processes over DDS in lockstep (its own free ``ROS_DOMAIN_ID``,
  localhost discovery, as in test_orchestrator.py).

What must be equal, with no tolerance: the world's event log (kind, time, aircraft and every
payload field, after the same JSON encoding the simulator node publishes with); the framing the
simulator adds around it (``start``: seed, mode, aircraft; ``end``: reason, survivors, steps,
sim time, no lockstep time-out, rejected or clamped command); and, from the bag, every
aircraft's ``<ac>/state`` and ``<ac>/control`` of every recorded step against the runner's trace.
Exact equality holds because both sides run the same core code on the same float64 inputs:
the nodes fly from ``<ac>/state`` (not the lossy ``odom``), the runner flies each command as
``<ac>/control``'s float32 delivers it (:meth:`~bvr_nodes.core.flight.aircraft.Command.as_sent`), and
an actor answers a resent state without stepping its controller again.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from engage_runs import actor_model, engage, network, read_bag

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.flight.aircraft import AGENT_DT_S
from bvr_nodes.core.simulation.runner import (
    EngagementResult,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.nodes import convert, share_path
from bvr_nodes.orchestrator import RED_SEAT, deterministic_events

pytestmark = [pytest.mark.graph, pytest.mark.slow]

SEED = 3
#: Two rounds of launches, with seekers, misses and the second salvo in flight at the limit.
MAX_TIME_S = 120.0
BLUE = "expert"  # bvr-engage's default blue seat


def _network():
    """The network as tactics_node loads it: its runtime tables where they exist (numpy only,
    the same arithmetic as the node), else the pgmpy network."""
    try:
        from bvr_nodes.core.tactics.tactic_tables import TacticTables
    except ImportError:
        from bvr_nodes.core.tactics.bayes import TacticSelector

        return TacticSelector.load(network())
    return TacticTables.load(network())


def _runner() -> EngagementResult:
    scenario = dataclasses.replace(load_scenario(share_path("config", "scenario_default.yaml")),
                                   seed=SEED, max_time_s=MAX_TIME_S)
    actor = actor_model()
    if actor != "pid":
        import torch

        torch.set_num_threads(1)  # as actor_node; the MLP's sums do not depend on it
    policy = {"red": RED_SEAT, "blue": BLUE}
    selector = _network()
    pilots = {a.name: TacticalPilot(
        Tactician(policy[a.coalition], selector if policy[a.coalition] == "bayes" else None),
        make_controller("pid" if actor == "pid" else "actor", None if actor == "pid" else actor))
        for a in scenario.aircraft}
    return run_engagement(scenario, pilots, record=True)


def _as_published(event: dict) -> dict:
    """An event as simulator_node's ``publish_event`` encodes it (numpy scalars as numbers)."""
    return json.loads(json.dumps(event, default=lambda o: o.item() if hasattr(o, "item")
                                 else str(o)))


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.fixture(scope="module")
def both(tmp_path_factory: pytest.TempPathFactory) -> tuple[EngagementResult, list[dict], Path]:
    out = tmp_path_factory.mktemp("parity") / "graph"
    proc = engage(out, "--seed", str(SEED), "--max-time", str(MAX_TIME_S), "--blue", BLUE)
    assert proc.returncode == 0, proc.stderr[-3000:]
    graph = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    return _runner(), graph, out / "bag"


def test_graph_event_log_equals_the_runners(both) -> None:
    runner, graph, _ = both
    events = deterministic_events(graph)
    start, world_events, end = events[0], events[1:-1], events[-1]
    assert start == {"time_s": 0.0, "kind": "start", "aircraft": ["red", "blue"],
                     "mode": "lockstep", "seed": SEED}
    ran = [_as_published(e) for e in runner.events]
    assert world_events == ran
    # A real engagement, on the step grid: launches, the missiles' flight, an outcome.
    kinds = [e["kind"] for e in ran]
    assert kinds.count("launch") >= 2 and {"hit", "miss"} & set(kinds) and "outcome" in kinds
    for e in events:
        k = e["time_s"] / AGENT_DT_S
        assert abs(k - round(k)) < 1e-9, e

    assert end["kind"] == "end" and end["time_s"] == runner.sim_time_s
    # Decided at the time limit (a missile of the loser still flew until then): max_time.
    assert end["reason"] == runner.end_reason in ("outcome", "max_time")
    assert end["alive"] == [n for n, s in runner.status.items() if s == "alive"]
    stats = end["stats"]
    assert stats["steps"] == runner.steps and stats["sim_time_s"] == runner.sim_time_s
    # A time-out, a rejected or clamped command would mean the graph flew something else.
    degraded = {k: v for k, v in stats.items() if "/" in k and v}
    assert not degraded, degraded


def test_graph_states_and_commands_equal_the_runners_bit_for_bit(both) -> None:
    runner, _, bag_path = both
    bag = read_bag(bag_path)
    by_stamp = {rec.step * convert.STEP_NS: rec for rec in runner.trace}
    last_ns = runner.steps * convert.STEP_NS
    for ac in ("red", "blue"):
        states = {t: m for t, m in bag[f"/{ac}/state"]}
        # The recorder may miss the first state or two (it matches late); never the end.
        assert len(states) >= 0.95 * (runner.steps + 1) and last_ns in states, ac
        for t, msg in states.items():
            want = by_stamp[t].states[ac] if t in by_stamp else runner.final_states[ac]
            got = convert.joint_state_to_state(msg)
            bad = [(f.name, getattr(got, f.name), getattr(want, f.name))
                   for f in dataclasses.fields(want)
                   if not _same(getattr(got, f.name), getattr(want, f.name))]
            assert not bad, (ac, t, bad[:4])
        controls = [(t, m) for t, m in bag[f"/{ac}/control"] if t in by_stamp]
        assert len(controls) >= 0.95 * runner.steps, ac
        for t, msg in controls:
            rec = by_stamp[t]
            if ac not in rec.commands:  # shot down: the graph's actor still answers
                continue
            assert [float(a) for a in msg.axes] == list(rec.commands[ac].as_tuple()), (ac, t)
            assert convert.joy_fire(msg) == rec.fire[ac], (ac, t)
