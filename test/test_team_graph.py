"""A 2v2 round through the node graph (``bvr-engage --scenario config/scenario_2v2.yaml``):
the same nodes per aircraft in its namespace, the same event log as the in-process runner, a
``<ac>/tracks`` picture per aircraft in the bag, kills and statuses per aircraft in the
summary.

40 s of the 2v2: both blue aircraft fire at 0 s, each at the red aircraft facing it (the
sorting spreads them; before it, both fired at one), with the picture shared over the
datalink from 1 s on.
"""

from __future__ import annotations

import dataclasses
import json

import pytest
from engage_runs import actor_model, engage, network, read_bag

from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.runner import (
    EngagementResult,
    TacticalPilot,
    make_controller,
    run_engagement,
)
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.nodes import share_path
from bvr_nodes.orchestrator import RED_SEAT, deterministic_events

pytestmark = [pytest.mark.graph, pytest.mark.slow]

SEED = 0
MAX_TIME_S = 40.0
BLUE = "expert"
NAMES = ["red1", "red2", "blue1", "blue2"]


def _runner() -> EngagementResult:
    from bvr_nodes.core.tactics.tactic_tables import TacticTables

    scenario = dataclasses.replace(load_scenario(share_path("config", "scenario_2v2.yaml")),
                                   seed=SEED, max_time_s=MAX_TIME_S)
    actor = actor_model()
    if actor != "pid":
        import torch

        torch.set_num_threads(1)
    selector = TacticTables.load(network())
    policy = {"red": RED_SEAT, "blue": BLUE}
    pilots = {a.name: TacticalPilot(
        Tactician(policy[a.coalition], selector if policy[a.coalition] == "bayes" else None),
        make_controller("pid" if actor == "pid" else "actor", None if actor == "pid" else actor))
        for a in scenario.aircraft}
    return run_engagement(scenario, pilots)


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("team") / "graph"
    proc = engage(out, "--scenario", str(share_path("config", "scenario_2v2.yaml")),
                  "--seed", str(SEED), "--max-time", str(MAX_TIME_S), "--blue", BLUE)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, proc


def test_the_2v2_graph_flies_the_runners_event_log(run) -> None:
    out, _ = run
    graph = deterministic_events(
        [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()])
    runner = _runner()
    assert graph[0]["aircraft"] == NAMES
    published = [json.loads(json.dumps(e, default=lambda o: o.item())) for e in runner.events]
    assert graph[1:-1] == published
    launches = [(e["aircraft"], e["target"]) for e in published if e["kind"] == "launch"]
    assert ("blue1", "red1") in launches and ("blue2", "red2") in launches
    assert len({t for _, t in launches if _.startswith("blue")}) == 2  # spread, not doubled
    degraded = {k: v for k, v in graph[-1]["stats"].items() if "/" in k and v}
    assert not degraded, degraded


def test_every_aircraft_has_its_nodes_and_its_tracks(run) -> None:
    out, _ = run
    graph = json.loads((out / "graph.json").read_text())
    nodes = {n["node"] for n in graph["nodes"]}
    assert nodes == {"/recorder_node", "/simulator_node"} | {
        f"/{name}/{exe}" for name in NAMES
        for exe in ("situation_node", "tactics_node", "actor_node")}
    bag = read_bag(out / "bag")
    for name in NAMES:
        msgs = [json.loads(m.data) for _, m in bag[f"/{name}/tracks"]]
        assert len(msgs) > 100
        assert not any(o in m for m in map(json.dumps, msgs) for o in NAMES)
        sources = {t["source"] for m in msgs for t in m["tracks"]}
        assert "radar" in sources
        assert all(m["assigned"] in [t["track"] for t in m["tracks"]] or m["assigned"] is None
                   for m in msgs)


def test_the_summary_has_kills_and_statuses_per_aircraft_and_team(run) -> None:
    out, proc = run
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["kills"]) == set(summary["status"]) == set(NAMES)
    assert summary["missiles_fired"]["blue1"] >= 1 and summary["missiles_fired"]["blue2"] >= 1
    assert set(summary["teams"]) == {"red", "blue"}
    assert summary["teams"]["blue"]["aircraft"] == ["blue1", "blue2"]
    assert "blue1" in proc.stdout and "red2" in proc.stdout


def test_the_crew_layout_flies_the_same_round(run, tmp_path) -> None:
    out, _ = run
    crew = tmp_path / "crew"
    proc = engage(crew, "--scenario", str(share_path("config", "scenario_2v2.yaml")),
                  "--seed", str(SEED), "--max-time", str(MAX_TIME_S), "--blue", BLUE,
                  "--crew", "--no-record")
    assert proc.returncode == 0, proc.stderr[-3000:]

    def log(folder):
        return deterministic_events(
            [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()])[1:-1]

    assert log(crew) == log(out)
    summary = json.loads((crew / "summary.json").read_text())
    assert set(summary["peak_rss_mb"]) == {"/crew_node", "/simulator_node"}
    assert summary["actor_counters"].keys() == set(NAMES)  # each hosted actor reports
