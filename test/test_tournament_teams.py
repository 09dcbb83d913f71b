"""bvr-tournament with teams: a 2v2 scenario flies NvM rounds in which a seat flies every
aircraft of its coalition, from random team geometries, into per-team and per-aircraft tables
with shots per kill and duplicated shots (real rounds in the in-process runner, PID
controller)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml

from bvr_nodes.analysis import tournament
from bvr_nodes.analysis.tournament import duplicated_shots
from bvr_nodes.nodes import share_path

pytestmark = pytest.mark.unit

SCENARIO = str(share_path("config", "scenario_2v2.yaml"))
SEATS = "bayes,expert"
ROUNDS, SEED, MAX_TIME_S = 4, 2, 90.0


@pytest.fixture(scope="module")
def played(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, str]:
    out = tmp_path_factory.mktemp("teams")
    code = tournament.main(["--scenario", SCENARIO, "--seats", SEATS, "--rounds", str(ROUNDS),
                            "--seed", str(SEED), "--max-time", str(MAX_TIME_S),
                            "--controller", "pid", "--workers", "2", "--acmi", "1",
                            "--out", str(out), "--no-progress"])
    assert code == 0
    return (json.loads((out / "results.json").read_text()),
            (out / "table.md").read_text(encoding="utf-8"))


def test_a_seat_flies_every_aircraft_of_its_coalition(played: tuple[dict, str]) -> None:
    doc, _ = played
    rounds = doc["rounds"]
    assert len(rounds) == ROUNDS
    assert [r["seed"] for r in rounds] == [SEED, SEED, SEED + 1, SEED + 1]
    assert rounds[0]["seats"] == {"red": "bayes", "blue": "expert"}
    assert rounds[1]["seats"] == {"red": "expert", "blue": "bayes"}
    fired = 0
    for r in rounds:
        coalition = r["coalitions"]
        assert coalition == {"red1": "red", "red2": "red", "blue1": "blue", "blue2": "blue"}
        for x in r["launches"] + r["hits"] + r["misses"]:
            assert x["seat"] == r["seats"][coalition[x["aircraft"]]]
        fired += len(r["launches"])
        for side in ("red", "blue"):
            assert r["kills"][side] == sum(coalition[h["aircraft"]] == side for h in r["hits"])
            lost = [n for n, c in coalition.items() if c == side and r["status"][n] != "alive"]
            assert sum(r["losses"][side].values()) == len(lost)
        assert sum(r["aircraft_kills"].values()) == len(r["hits"])
    assert fired > 0, "no round fired a missile: nothing of the missile columns was tested"


def test_duplicated_shots_are_the_launches_at_a_target_under_a_friendly_missile(
        played: tuple[dict, str]) -> None:
    doc, _ = played
    for r in doc["rounds"]:
        ends = {m["missile_id"]: m["time_s"] for m in r["hits"] + r["misses"]}
        side = r["coalitions"]
        for i, x in enumerate(r["launches"]):
            under = [y for y in r["launches"][:i] if side[y["aircraft"]] == side[x["aircraft"]]
                     and y["target"] == x["target"]
                     and ends.get(y["missile_id"], math.inf) > x["time_s"]]
            assert x["duplicate"] == bool(under), (r["round"], x)
            assert side[x["target"]] != side[x["aircraft"]]
    # The rule on a made-up log: own second shot while the first flies, a wingman's after
    # the first ended, the other coalition's at the same target.
    coalition = {"a1": "red", "a2": "red", "b1": "blue"}
    launches = [{"aircraft": "a1", "target": "b1", "missile_id": 1, "time_s": 0.0},
                {"aircraft": "a1", "target": "b1", "missile_id": 2, "time_s": 10.0},
                {"aircraft": "a2", "target": "b1", "missile_id": 3, "time_s": 50.0},
                {"aircraft": "b1", "target": "a1", "missile_id": 4, "time_s": 50.0}]
    assert duplicated_shots(launches, {1: 30.0, 2: 40.0}, coalition) == [False, True, False,
                                                                         False]


def test_the_tables_are_per_team_and_per_aircraft(played: tuple[dict, str]) -> None:
    doc, table = played
    assert table.startswith("# bvr-tournament, teams (2v2): bayes, expert")
    for section in ("## Per pairing, per team", "## Per seat, all pairings, per team",
                    "## Per aircraft", "## Missiles"):
        assert section in table
    assert "| bayes vs expert | bayes | 4 |" in table
    for seat in ("bayes", "expert"):
        for n in ("red1", "red2", "blue1", "blue2"):
            assert f"| {seat} | {n} | 2 |" in table  # each aircraft in each seat twice
        launches = sum(x["seat"] == seat for r in doc["rounds"] for x in r["launches"])
        dups = sum(bool(x["duplicate"]) for r in doc["rounds"] for x in r["launches"]
                   if x["seat"] == seat)
        kills = sum(h["seat"] == seat for r in doc["rounds"] for h in r["hits"])
        row = next(line for line in table.splitlines()
                   if line.startswith(f"| {seat} | 4 |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[8].split()[0] == f"{launches / ROUNDS:.2f}", row  # missiles fired / round
        assert cells[9] == (f"{launches / kills:.2f}" if kills else "- (no kill)"), row
        assert cells[10].split()[0] == f"{dups / ROUNDS:.2f}", row


def test_a_scenario_the_geometry_cannot_place_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    raw = yaml.safe_load(Path(SCENARIO).read_text(encoding="utf-8"))
    for a in raw["aircraft"]:
        a["coalition"] = "red"
    bad = tmp_path / "all_red.yaml"
    bad.write_text(yaml.safe_dump(raw), encoding="utf-8")
    code = tournament.main(["--scenario", str(bad), "--seats", SEATS, "--controller", "pid",
                            "--out", str(tmp_path / "out"), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "coalitions red and blue, got ['red']" in err


def test_runs_on_consecutive_seeds_pool_into_one(played: tuple[dict, str], tmp_path: Path
                                                  ) -> None:
    from bvr_nodes.analysis.tournament_tables import pool, read_results

    doc, table = played
    halves = []
    for k, seed in ((0, SEED), (2, SEED + 1)):
        part = {**doc, "settings": {**doc["settings"], "seed": seed, "rounds": 2},
                "rounds": [dict(r, round=r["round"] - k) for r in doc["rounds"][k:k + 2]]}
        folder = tmp_path / f"part{k}"
        folder.mkdir()
        (folder / "results.json").write_text(json.dumps(part), encoding="utf-8")
        halves.append((part, folder))
    assert pool([p for p, _ in halves]) == doc
    assert tournament.main(["pool", str(tmp_path / "pooled"), *(str(f) for _, f in halves)]) == 0
    assert read_results(tmp_path / "pooled") == doc
    assert (tmp_path / "pooled" / "table.md").read_text(encoding="utf-8") == table
    with pytest.raises(ValueError, match="run 1: seed 2 with 2 rounds per pairing does not "
                                         "follow on"):
        pool([halves[0][0], halves[0][0]])
