"""The team layer in the core (real JSBSim F-16s, no ROS): several radar contacts, the
coalition datalink, the target sorting, wingman fire discipline and the team outcome."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from bvr_nodes.core.common.config import ConfigError, Scenario, from_dict, load_scenario
from bvr_nodes.core.common.team import TeamConfig
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, Command
from bvr_nodes.core.sensing.datalink import DATALINK, RADAR
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import decide_outcome
from bvr_nodes.nodes import share_path

pytestmark = pytest.mark.unit

LEVEL = Command(throttle=0.6)
KM_LAT = 1.0 / 111.2  # deg of latitude per km
KM_LON = 1.0 / 96.4  # deg of longitude per km at 30 N


def _ac(name: str, side: str, east_km: float, north_km: float, heading: float) -> dict:
    return {"name": name, "coalition": side, "lat_deg": 30.0 + north_km * KM_LAT,
            "lon_deg": 120.0 + east_km * KM_LON, "altitude_m": 9000.0,
            "heading_deg": heading, "speed_mps": 300.0}


def _scenario(aircraft: list[dict], team: dict | None = None, **extra) -> Scenario:
    return from_dict(Scenario, {"aircraft": aircraft, "team": team or {}, **extra})


def _fly(world: World, steps: int) -> None:
    for _ in range(steps):
        world.step(dict.fromkeys(world.names, LEVEL))


def test_the_radar_holds_every_opponent_inside_its_limits() -> None:
    # red at the origin facing east; blue1 and blue2 30 km ahead, 5 km apart; blue3 behind.
    w = World(_scenario([_ac("red", "red", 0, 0, 90), _ac("blue1", "blue", 30, 2.5, 270),
                         _ac("blue2", "blue", 30, -2.5, 270),
                         _ac("blue3", "blue", -30, 0, 90)]))
    picture = w.picture("red")
    assert [p.target for p in picture] == ["blue1", "blue2"]
    assert all(p.source == RADAR and p.age_s == 0.0 for p in picture)
    assert [p.number for p in picture] == [1, 2]
    # The sorting takes one of them as the report's target; the report knows no names.
    report = w.sensor_report("red")
    assert report.radar_track and w.assigned("red").target in ("blue1", "blue2")
    assert report.target_range_m == pytest.approx(w.assigned("red").track.range_m)


def test_a_wingman_sees_what_the_other_tracks_only_after_the_latency_and_within_range() -> None:
    # blue2 faces away from red (no own track); blue1 faces red and tracks it.
    aircraft = [_ac("red", "red", 0, 0, 90), _ac("blue1", "blue", 40, 0, 270),
                _ac("blue2", "blue", 45, 3, 90)]
    w = World(_scenario(aircraft, {"datalink_latency_s": 1.0}))
    delay = round(1.0 / AGENT_DT_S)
    assert [p.target for p in w.picture("blue1")] == ["red"]
    for k in range(delay):
        assert w.picture("blue2") == (), f"step {k}: shared before the latency"
        _fly(w, 1)
    (shared,) = w.picture("blue2")
    assert shared.source == DATALINK and shared.age_s == pytest.approx(1.0)
    assert shared.number == w.picture("blue1")[0].number  # one coalition track number
    # The shared track is blue1's measurement of a second ago, dead-reckoned: not red's truth
    # (red flies level and straight here, so it is close to it).
    red = w.states["red"]
    assert shared.track.east_m == pytest.approx(red.east_m, abs=200.0)
    report = w.sensor_report("blue2")
    assert not report.radar_track and not report.launch_cue
    assert math.isfinite(report.target_range_m)  # the assigned target is the shared track
    # Out of datalink range: nothing arrives.
    far = World(_scenario(aircraft, {"datalink_range_m": 1000.0}))
    _fly(far, delay + 2)
    assert far.picture("blue2") == ()
    assert math.isnan(far.sensor_report("blue2").target_range_m)


def test_the_tracks_report_names_no_opponent() -> None:
    w = World(_scenario([_ac("red", "red", 0, 0, 90), _ac("blue1", "blue", 30, 2.5, 270),
                         _ac("blue2", "blue", 30, -2.5, 270)]))
    text = json.dumps(w.tracks_report("red"))
    assert "blue" not in text
    report = json.loads(text)
    assert report["assigned"] in (1, 2) and len(report["tracks"]) == 2
    assert {t["source"] for t in report["tracks"]} == {"radar"}


def test_sorting_spreads_a_line_over_the_opposing_line() -> None:
    w = World(load_scenario(share_path("config", "scenario_4v4.yaml")))
    for side in ("red", "blue"):
        targets = [w.assigned(n).target for n in w.members[side]]
        assert len(set(targets)) == 4, f"{side}: {targets}"
    # Abreast lines 60 km apart: each takes the one facing it.
    assert [w.assigned(n).target for n in w.members["blue"]] == ["red1", "red2", "red3", "red4"]


def _entering(period_s: float) -> tuple[World, list[tuple[float, str | None]]]:
    """red (radar 80 km) holds blue1 50 km ahead, flying away; blue2 and blue3 close head-on
    from 84 km and enter the radar at about 6.7 s: nose-on, they outscore the cold blue1.
    red2, 20 km behind and facing away, only has red's tracks (a coalition to sort)."""
    w = World(_scenario([_ac("red", "red", 0, 0, 90), _ac("red2", "red", -20, 0, 270),
                         _ac("blue1", "blue", 50, 0, 90),
                         _ac("blue2", "blue", 84, 2, 270), _ac("blue3", "blue", 84, -2, 270)],
                        {"sort_period_s": period_s, "keep_target_bonus": 0.0}))
    seen = []
    for _ in range(round(12.0 / AGENT_DT_S)):
        _fly(w, 1)
        a = w.assigned("red")
        seen.append((round(w.time_s, 6), None if a is None else a.target))
    return w, seen


def test_the_sorting_runs_at_its_period_and_holds_its_assignment_between() -> None:
    _, every_step = _entering(AGENT_DT_S)
    entry = next(t for t, target in every_step if target != "blue1")
    assert 6.0 < entry < 8.0, every_step
    # Sorted each step, red turns to a nose-on newcomer at once; with a 10 s period it keeps
    # blue1 (still in its picture) until the sorting at 10 s.
    w, held = _entering(10.0)
    assert all(target == "blue1" for t, target in held if t < 10.0 - 1e-9), held
    assert dict(held)[10.0] in ("blue2", "blue3")
    assert {p.target for p in w.picture("red")} == {"blue1", "blue2", "blue3"}


def test_a_stale_assignment_is_sorted_again_at_once() -> None:
    # Without blue1, red (and red2, facing away) have no target until blue2 and blue3 enter:
    # the sorting of 0 s is stale then, and red's first track is sorted on the step it appears.
    w = World(_scenario([_ac("red", "red", 0, 0, 90), _ac("red2", "red", -20, 0, 270),
                         _ac("blue2", "blue", 84, 2, 270),
                         _ac("blue3", "blue", 84, -2, 270)], {"sort_period_s": 30.0}))
    assert w.assigned("red") is None
    while not w.picture("red"):
        _fly(w, 1)
    assert 6.0 < w.time_s < 8.0
    assert w.assigned("red") is not None and w.assigned("red").source == RADAR


def _two_on_one(team: dict) -> World:
    # blue1 and blue2 side by side, both tracking red 30 km ahead; no launch interval issue.
    return World(_scenario([_ac("red", "red", 0, 0, 90), _ac("blue1", "blue", 30, 1, 270),
                            _ac("blue2", "blue", 30, -1, 270)], team))


def test_no_second_missile_at_a_target_under_a_wingmans_supported_shot() -> None:
    w = _two_on_one({})
    assert w.assigned("blue1").target == w.assigned("blue2").target == "red"
    events = w.step(dict.fromkeys(w.names, LEVEL), fire={"blue1": True, "blue2": True})
    launches = [e for e in events if e.kind == "launch"]
    denied = [e for e in events if e.kind == "launch_denied"]
    assert [e.aircraft for e in launches] == ["blue1"]
    assert [(e.aircraft, e.detail["reason"]) for e in denied] == [
        ("blue2", "target under a wingman's shot")]
    assert not w.sensor_report("blue2").launch_cue
    assert w.tracks_report("blue2")["tracks"][0]["wingman_shot"]
    # Its own follow-up shot is its own business (as in a 1v1).
    _fly(w, round(w.scenario.rules.min_launch_interval_s / AGENT_DT_S))
    events = w.step(dict.fromkeys(w.names, LEVEL), fire={"blue1": True, "blue2": False})
    assert [e.aircraft for e in events if e.kind == "launch"] == ["blue1"]


def test_a_doctrine_that_allows_it_fires_both() -> None:
    w = _two_on_one({"wingman_shots_on_supported": True})
    events = w.step(dict.fromkeys(w.names, LEVEL), fire={"blue1": True, "blue2": True})
    assert [e.aircraft for e in events if e.kind == "launch"] == ["blue1", "blue2"]


def test_unknown_or_bad_team_keys_are_errors_naming_them() -> None:
    with pytest.raises(ConfigError, match=r"team\.datalink_rang: unknown key"):
        _scenario([_ac("red", "red", 0, 0, 90)], {"datalink_rang": 1.0})
    with pytest.raises(ConfigError, match=r"team\.datalink_latency_s: -1.0 is out of range"):
        _scenario([_ac("red", "red", 0, 0, 90)], {"datalink_latency_s": -1.0})
    with pytest.raises(ConfigError, match=r"team\.end_when_spent: expected true/false"):
        _scenario([_ac("red", "red", 0, 0, 90)], {"end_when_spent": "yes"})
    assert load_scenario(share_path("config", "scenario_default.yaml")).team == TeamConfig()


def test_out_of_missiles_and_disengaged_decides_a_team_round() -> None:
    aircraft = [_ac("red1", "red", -40, 1, 270), _ac("red2", "red", -40, -1, 270),
                _ac("blue1", "blue", 40, 1, 90), _ac("blue2", "blue", 40, -1, 90)]
    rules = {"missiles_per_aircraft": 0}
    w = World(_scenario(aircraft, {"end_when_spent": True}, rules=rules))
    events = w.step(dict.fromkeys(w.names, LEVEL))
    (outcome,) = [e for e in events if e.kind == "outcome"]
    assert outcome.detail["result"] == {"red": "draw", "blue": "draw"}
    assert outcome.detail["reason"] == "blue, red out of missiles and disengaged"
    assert outcome.detail["kills"] == dict.fromkeys(w.names, 0)
    # Off (the default): the round goes on.
    w = World(_scenario(aircraft, rules=rules))
    _fly(w, 5)
    assert w.outcome is None
    # Within reach of an armed opponent a spent side is not disengaged.
    assert decide_outcome({"a": "alive", "b": "alive"}, {"a": "red", "b": "blue"}, {}, 10.0,
                          600.0, set()) is None
    result, reason = decide_outcome({"a": "alive", "b": "alive"}, {"a": "red", "b": "blue"}, {},
                                    10.0, 600.0, {"blue"})
    assert result == {"red": "draw", "blue": "draw"} and "blue out of missiles" in reason


def test_a_1v1_outcome_event_carries_no_team_fields() -> None:
    sc = load_scenario(share_path("config", "scenario_default.yaml"))
    w = World(dataclasses.replace(sc, max_time_s=0.4))
    _fly(w, 2)
    (outcome,) = [e for e in w.events if e.kind == "outcome"]
    assert set(outcome.detail) == {"result", "reason", "status"}


def test_crew_runs_every_ai_chain_in_one_process_with_the_same_node_names(tmp_path) -> None:
    from pathlib import Path

    from bvr_nodes.orchestrator.graph import EngageOptions, graph_nodes, node_parameters

    seats = {"red1": "bayes", "red2": "bayes", "blue1": "expert", "blue2": "scripted"}
    split = graph_nodes(seats, record=False)
    crew = graph_nodes(seats, record=False, crew=True)
    assert [n.exe for n in crew] == ["actor_node", "crew_node", "simulator_node"]
    (host,) = [n for n in crew if n.members]
    assert {m.fqn for m in host.members} == {n.fqn for n in split if n.seat in
                                             ("bayes", "expert")}
    opts = EngageOptions(scenario=Path("s.yaml"), out=tmp_path)
    scenario = {"aircraft": [_ac(n, "red" if n.startswith("red") else "blue", 0, 0, 0)
                             for n in seats]}
    a, b = (node_parameters(x, scenario, opts, {}) for x in (split, crew))
    assert b.pop("/crew_node") == {"ros__parameters": {"aircraft": ["blue1", "red1", "red2"]}}
    waits = [set(x.pop("/simulator_node")["ros__parameters"].pop("wait_for_nodes").split(","))
             for x in (a, b)]
    assert waits[0] == waits[1]  # the simulator waits for the same nodes
    assert a == b  # every hosted node reads the parameters it read as a process


# ---------------------------------------------------------------- random team geometry

def _enu(scenario: Scenario) -> dict[str, tuple[float, float]]:
    from bvr_nodes.core.common import frames

    plane = frames.LocalTangentPlane(math.radians(scenario.origin_lat_deg),
                                     math.radians(scenario.origin_lon_deg))
    return {a.name: plane.geodetic_to_enu(math.radians(a.lat_deg), math.radians(a.lon_deg),
                                          0.0)[:2] for a in scenario.aircraft}


def test_the_1v1_random_geometry_draws_what_it_always_drew() -> None:
    from bvr_nodes.core.simulation.geometry import random_scenario

    base = load_scenario(share_path("config", "scenario_default.yaml"))
    # Pinned from the draw before teams (commit 3f36067), to the last bit.
    pinned = {0: (30.079468710195343, 119.60183386409288, 245.71522477497314,
                  120.40651453723017, 65550.1),
              41: (29.97974411565062, 120.4355349395031, 222.37737382806216,
                   119.43368305787293, 67421.1)}
    for seed, (lat, lon, heading, blue_lon, radius) in pinned.items():
        sc, _ = random_scenario(base, seed)
        red, blue = sc.aircraft
        assert (red.lat_deg, red.lon_deg, red.heading_deg) == (lat, lon, heading)
        assert blue.lon_deg == blue_lon and sc.rules.area_radius_m == radius


@pytest.mark.parametrize("file", ["scenario_2v2.yaml", "scenario_4v4.yaml"])
def test_a_random_geometry_places_each_coalitions_formation(file: str) -> None:
    import yaml

    from bvr_nodes.core.simulation.geometry import random_scenario
    from bvr_nodes.orchestrator import round_scenario

    path = share_path("config", file)
    base = load_scenario(path)
    one = load_scenario(share_path("config", "scenario_default.yaml"))
    at0 = _enu(base)
    for seed in range(4):
        sc, drawn = random_scenario(base, seed)
        points = _enu(random_scenario(one, seed)[0])  # the 1v1's two points, same seed
        at = _enu(sc)
        for side in ("red", "blue"):
            members = [a for a in sc.aircraft if a.coalition == side]
            names = [a.name for a in members]
            # The centroid on the drawn point, the headings and the speed the draw's.
            ce = sum(at[n][0] for n in names) / len(names)
            cn = sum(at[n][1] for n in names) / len(names)
            assert math.dist((ce, cn), points[side]) < 5.0, (seed, side)  # lat/lon drop the height
            assert {round(a.heading_deg, 6) for a in members} == {
                round(drawn[f"{side}_heading_deg"], 6)}
            assert {a.speed_mps for a in members} == {drawn[f"{side}_speed_mps"]}
            # The formation's shape is the scenario's (distances between wingmen kept).
            for a in names:
                for b in names:
                    assert math.dist(at[a], at[b]) == pytest.approx(
                        math.dist(at0[a], at0[b]), abs=5.0)
        far = max(math.hypot(*p) for p in at.values())
        assert far < sc.rules.area_radius_m <= far + 30000.0 + 0.1
        World(sc)  # every aircraft starts inside the area
        # bvr-engage --random-geometry starts the same team.
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
        assert from_dict(Scenario, round_scenario(raw, {}, seed, None,
                                                  random_geometry=True)) == sc


def test_a_random_geometry_needs_coalitions_red_and_blue() -> None:
    from bvr_nodes.core.simulation.geometry import random_scenario

    # Coalitions are red or blue (config.py); a scenario may still lack one of them.
    odd = _scenario([_ac("red1", "red", 0, 0, 90), _ac("red2", "red", 30, 0, 270)])
    with pytest.raises(ValueError, match=r"coalitions red and blue, got \['red'\]"):
        random_scenario(odd, 0)
