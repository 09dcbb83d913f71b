"""Tacview ACMI export, read back with the independent parser ``pyacmi``."""

from __future__ import annotations

import math

import pytest
from pyacmi.acmi import Acmi

from bvr_nodes.analysis.acmi import (
    RunRecord,
    RunRecorder,
    aircraft_object_id,
    main,
    missile_object_id,
    write_acmi,
)
from bvr_nodes.core.common.config import Scenario, from_dict
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import hold_command

pytestmark = pytest.mark.unit

ALT_M = 10000.0


def scenario(range_m: float = 25000.0) -> Scenario:
    dlon = math.degrees(range_m / (6378137.0 * math.cos(math.radians(30.0))))
    side = {"lat_deg": 30.0, "altitude_m": ALT_M, "speed_mps": 265.0}
    return from_dict(Scenario, {"aircraft": [
        {"name": "red", "coalition": "red", "lon_deg": 120.0 - dlon / 2, "heading_deg": 90.0,
         **side},
        {"name": "blue", "coalition": "blue", "lon_deg": 120.0 + dlon / 2,
         "heading_deg": 270.0, **side}]})


@pytest.fixture(scope="module")
def engagement(tmp_path_factory):
    """Red shoots blue head-on from 25 km; the run is recorded, exported and parsed back.

    Returns (world, truth, parsed, path, record): ``truth[t][object id] = (lon, lat, alt)`` is
    taken from the world independently of the recorder."""
    world = World(scenario())
    recorder = RunRecorder(world, title="test, engagement")
    truth: dict[float, dict[str, tuple]] = {}

    def note():
        row = {}
        for i, n in enumerate(world.names):
            if world.alive[n]:
                s = world.states[n]
                row[f"{aircraft_object_id(i):x}"] = (math.degrees(s.lon_rad),
                                                     math.degrees(s.lat_rad), s.altitude_m)
        for m in world.missiles:
            lat, lon, alt = world.plane.enu_to_geodetic(m.east_m, m.north_m, m.up_m)
            row[f"{missile_object_id(m.missile_id):x}"] = (math.degrees(lon), math.degrees(lat),
                                                           alt)
        truth[round(world.time_s, 2)] = row

    recorder.sample()
    note()
    fired = False
    while world.outcome is None and world.time_s < 60.0:
        world.step({n: hold_command(world.states[n], math.radians(90.0 if n == "red" else 270.0),
                                    ALT_M, 265.0) for n in world.names if world.alive[n]},
                   {"red": not fired})
        fired = True
        recorder.sample()
        note()
    path = tmp_path_factory.mktemp("acmi") / "run.acmi"
    write_acmi(recorder.record, path)
    parsed = Acmi()
    parsed.load_acmi(str(path))
    return world, truth, parsed, path, recorder.record


def test_objects_types_and_coalitions(engagement):
    _, _, acmi, _, _ = engagement
    planes = {o.id: o for o in acmi.objects.values() if o.is_plane}
    missiles = [o for o in acmi.objects.values() if o.is_missile]
    assert sorted(o.coalition() for o in planes.values()) == ["Blue", "Red"]
    assert {o.id: o.get_value("CallSign") for o in planes.values()} == {"101": "red",
                                                                      "102": "blue"}
    assert len(missiles) == 1
    missile = missiles[0]
    assert missile.coalition() == "Red" and missile.parent() == "101"
    assert missile.name == "AIM-120C"
    assert acmi.file_version == 2.2 and acmi.reference_longitude == 120.0


def test_removal_on_death(engagement):
    world, _, acmi, _, _ = engagement
    hit = next(e for e in world.events if e.kind == "hit")
    assert acmi.objects["102"].removed_at == pytest.approx(hit.time_s)
    assert acmi.objects["1001"].removed_at == pytest.approx(hit.time_s)
    assert acmi.objects["101"].removed_at is None  # red survives


def test_tracks_match_the_world(engagement):
    _, truth, acmi, _, _ = engagement
    checked = 0
    for t, row in truth.items():
        for oid, (lon, lat, alt) in row.items():
            obj = acmi.objects[oid]
            assert obj.longitude(t) == pytest.approx(lon, abs=2e-7)
            assert obj.latitude(t) == pytest.approx(lat, abs=2e-7)
            assert obj.altitude(t) == pytest.approx(alt, abs=0.06)
            checked += 1
    assert checked > 150
    # Attitude: the aircraft fly level towards each other, the missile along its course.
    assert acmi.objects["101"].yaw(5.0) == pytest.approx(90.0, abs=2.0)
    assert acmi.objects["102"].yaw(5.0) == pytest.approx(270.0, abs=2.0)
    assert acmi.objects["1001"].yaw(5.0) == pytest.approx(90.0, abs=3.0)


def test_events_are_written(engagement):
    _, _, _, path, _ = engagement
    text = path.read_text(encoding="utf-8")
    assert "0,Event=Destroyed|102|1001|" in text
    assert "0,Event=Message|101|1001|red launches missile 1 at blue" in text
    assert "0,Event=Bookmark|outcome: blue loss; red win" in text
    assert "0,Title=test; engagement" in text  # commas would split an ACMI record


def test_record_round_trip(engagement, tmp_path):
    *_, path, record = engagement
    record.save(tmp_path / "run.json")
    write_acmi(RunRecord.load(tmp_path / "run.json"), tmp_path / "again.acmi")
    assert (tmp_path / "again.acmi").read_text() == path.read_text()


def test_cli_flies_a_scenario_file(tmp_path, capsys):
    yaml_text = (
        "aircraft:\n"
        "  - {name: red, coalition: red, lat_deg: 30.0, lon_deg: 119.8, altitude_m: 8000,"
        " heading_deg: 90, speed_mps: 250}\n"
        "  - {name: blue, coalition: blue, lat_deg: 30.0, lon_deg: 120.2, altitude_m: 8000,"
        " heading_deg: 270, speed_mps: 250}\n")
    (tmp_path / "s.yaml").write_text(yaml_text)
    out = tmp_path / "demo.acmi"
    assert main([str(tmp_path / "s.yaml"), "-o", str(out), "--max-time", "4"]) == 0
    parsed = Acmi()
    parsed.load_acmi(str(out))
    assert sum(o.is_plane for o in parsed.objects.values()) == 2
    assert max(parsed.timeframes) == pytest.approx(4.0)
    assert main([str(tmp_path / "missing.yaml"), "-o", str(out)]) == 2
    assert "cannot read scenario file" in capsys.readouterr().err
