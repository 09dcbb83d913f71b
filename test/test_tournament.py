"""bvr-tournament: same seeds → byte-identical results, in worker processes, in-process, on Ray.

A tiny round robin (the AI against the disciplined doctrine, 2 rounds of 40 s on one
geometry, colours swapped, PID controller) flown three ways: two worker processes, this
process (through the console script's ``main``), and a local Ray with two workers; and the
rounds start where ``bvr-engage --random-geometry`` starts.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest
import yaml

from bvr_nodes.analysis import tournament
from bvr_nodes.analysis.tournament import Settings, schedule, wilson
from bvr_nodes.core.common.config import Scenario, from_dict, load_scenario
from bvr_nodes.core.simulation.geometry import random_scenario
from bvr_nodes.orchestrator import round_scenario
from bvr_nodes.paths import share_path

pytestmark = [pytest.mark.unit, pytest.mark.slow]

SEATS = ["bayes", "disciplined"]
ROUNDS, SEED, MAX_TIME_S = 2, 7, 40.0
SCENARIO = str(share_path("config", "scenario_default.yaml"))
FILES = ("results.json", "table.md")
NINE_PARENT_NETWORK = Path(__file__).parent / "data" / "nine_parent_network" / "network.bif"


def _run(out: Path, workers: int, ray_address: str | None = None) -> dict:
    settings = Settings(load_scenario(SCENARIO), MAX_TIME_S, controller="pid")
    return tournament.tournament(SEATS, ROUNDS, SEED, settings, SCENARIO, out, workers,
                                 ray_address, acmi_pairings=1, progress=False)


@pytest.fixture(scope="module")
def processes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("processes")
    _run(out, workers=2)
    return out


def _same_files(a: Path, b: Path) -> None:
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_worker_processes_and_this_process_give_identical_files(
        processes: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    here = tmp_path / "here"
    code = tournament.main(["--seats", ",".join(SEATS), "--rounds", str(ROUNDS), "--seed",
                            str(SEED), "--max-time", str(MAX_TIME_S), "--controller", "pid",
                            "--workers", "1", "--acmi", "1", "--out", str(here),
                            "--no-progress"])
    assert code == 0
    _same_files(processes, here)
    doc = json.loads((processes / "results.json").read_text())
    rounds = doc["rounds"]
    assert [r["round"] for r in rounds] == [0, 1]
    # One geometry, both colour assignments.
    assert rounds[0]["seed"] == rounds[1]["seed"] == SEED
    assert rounds[0]["seats"] == {"red": "bayes", "blue": "disciplined"}
    assert rounds[1]["seats"] == {"red": "disciplined", "blue": "bayes"}
    assert rounds[0]["geometry"] == rounds[1]["geometry"]
    for r in rounds:
        assert r["sim_time_s"] == pytest.approx(MAX_TIME_S) or r["end_reason"] == "outcome"
        assert set(r["losses"]) == {"red", "blue"}
    table = (processes / "table.md").read_text()
    assert "| bayes vs disciplined | bayes | 2 |" in table
    assert "wall" not in (processes / "results.json").read_text()  # wall times: timing.json
    assert json.loads((processes / "timing.json").read_text())["workers"] == 2
    acmi = sorted((processes / "acmi").iterdir())
    assert [p.name for p in acmi] == ["round_0000.acmi"]
    assert acmi[0].read_text().startswith("FileType=text/acmi/tacview")


def test_ray_gives_the_identical_table(processes: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is optional: pip install -r requirements-ray.txt")
    _run(tmp_path, workers=2, ray_address="local")
    _same_files(processes, tmp_path)


def test_schedule_and_wilson() -> None:
    specs = schedule(["defensive", "bayes", "expert"], 3, 10, acmi_pairings=1)
    assert [s.pairing for s in specs[::3]] == [("bayes", "expert"), ("bayes", "defensive"),
                                                ("expert", "defensive")]
    assert [s.seed for s in specs[:3]] == [10, 10, 11]
    assert [s.seats["red"] for s in specs[:3]] == ["bayes", "expert", "bayes"]
    assert [s.acmi for s in specs] == [True] + [False] * 8
    lo, hi = wilson(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == pytest.approx(1.0)
    # W − L per round: 8 / 84 / 8 is even, 25 / 70 / 5 is ahead with 0 outside the interval.
    assert tournament.net_score(8, 84, 8) == pytest.approx((0.0, -0.0784, 0.0784), abs=1e-4)
    mean, lo, hi = tournament.net_score(25, 70, 5)
    assert mean == pytest.approx(0.20) and 0.0 < lo < mean < hi
    assert tournament.net_score(0, 0, 0) == (0.0, -1.0, 1.0)
    assert tournament.net_score(10, 0, 0) == (1.0, 1.0, 1.0)


def test_rounds_start_where_bvr_engage_random_geometry_starts() -> None:
    raw = yaml.safe_load(Path(SCENARIO).read_text(encoding="utf-8"))
    base = load_scenario(SCENARIO)
    for seed in range(5):
        graph = from_dict(Scenario, round_scenario(raw, {"red": "bayes", "blue": "expert"},
                                                   seed, None, random_geometry=True))
        assert random_scenario(base, seed)[0] == graph, seed


def test_maneuver_config_reaches_the_bayes_seat_and_a_bad_one_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    climb = {"altitude_m": 10000.0, "speed_mps": 320.0, "row": 0.5}
    settings = Settings(load_scenario(SCENARIO), MAX_TIME_S, controller="pid",
                        maneuver_config={"climbing_expansion": climb})
    scenario = load_scenario(SCENARIO)
    ai = tournament.make_pilot("bayes", scenario, settings).tactician
    assert ai.config.climbing_expansion.altitude_m == 10000.0
    other = tournament.make_pilot("expert", scenario, settings).tactician
    assert other.config.climbing_expansion.altitude_m == 8000.0  # the library default
    bad = tmp_path / "bad.yaml"
    bad.write_text("climbing_expansion: {altitude_m: 10000.0, speed_mps: 320.0}\n")
    code = tournament.main(["--seats", "bayes,expert", "--rounds", "1", "--controller", "pid",
                            "--maneuver-config", str(bad), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2 and "--maneuver-config" in err and "row" in err, err
    assert not (tmp_path / "x").exists()


def test_a_network_file_is_a_seat_and_a_broken_one_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Another fitted network (nine parents) plays as a seat, flown as its metadata says."""
    from bvr_nodes.models import model_path

    league = str(NINE_PARENT_NETWORK)
    settings = Settings(load_scenario(SCENARIO), MAX_TIME_S, controller="pid")
    pilot = tournament.make_pilot(league, load_scenario(SCENARIO), settings).tactician
    assert pilot.policy == "bayes" and pilot.config.fire_zone == 0.25  # its metadata
    assert pilot.disengage_when_empty and pilot.keep_in_area
    doc = tournament.tournament(["bayes", str(model_path("tactics.bif"))], 2, SEED, settings,
                                SCENARIO, tmp_path / "t", 1, None, progress=False)
    assert len(doc["rounds"]) == 2
    broken = tmp_path / "broken.bif"
    broken.write_text("not a network\n")
    with pytest.raises(SystemExit) as exit_:
        tournament.main(["--seats", f"bayes,{broken}", "--rounds", "1",
                         "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "broken.npz: missing" in err, err
    assert not (tmp_path / "x").exists()


def test_read_results_reads_the_plain_and_the_gzipped_copy(processes: Path,
                                                          tmp_path: Path) -> None:
    doc = tournament.read_results(processes)
    assert [r["round"] for r in doc["rounds"]] == [0, 1]
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "results.json.gz").write_bytes(
        gzip.compress((processes / "results.json").read_bytes()))
    assert tournament.read_results(kept) == doc
    with pytest.raises(FileNotFoundError, match="no results.json"):
        tournament.read_results(tmp_path / "empty")


def test_summarize_prints_the_table_of_a_finished_run(processes: Path, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture) -> None:
    assert tournament.main(["summarize", str(processes)]) == 0
    assert capsys.readouterr().out == (processes / "table.md").read_text(encoding="utf-8")
    kept = tmp_path / "kept"  # a folder under results/ keeps only the gzipped copy
    kept.mkdir()
    (kept / "results.json.gz").write_bytes(
        gzip.compress((processes / "results.json").read_bytes()))
    assert tournament.main(["summarize", str(kept)]) == 0
    assert capsys.readouterr().out == (processes / "table.md").read_text(encoding="utf-8")
    assert tournament.main(["summarize", str(tmp_path / "empty")]) == 2
    assert "no results.json" in capsys.readouterr().err
    assert tournament.main(["summarize"]) == 2
    assert "usage" in capsys.readouterr().err
