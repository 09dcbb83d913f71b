"""bvr-search-tactics: a candidate's dataset, network and rounds, paired with the incumbent.

A tiny search (the shipped network against a launch-defence rule and the outcome-weighted
pool of its rows, one league member, two rounds of 40 s on one geometry, two 40 s dataset
engagements, PID controller): the real dataset, the real pgmpy fit with the launch parent K,
real rounds, and a rerun that reads everything back instead of flying it again.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bvr_nodes.analysis import tactic_search
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics.tactic_tables import TacticTables

pytestmark = [pytest.mark.unit, pytest.mark.slow]

ARGS = ["--candidates", "shipped,launch_defend,outcomes", "--opponents", "league-1", "--rounds", "2",
        "--engagements", "2", "--workers", "1", "--max-time-s", "40", "--controller", "pid"]


def test_a_search_pairs_a_candidate_with_the_incumbent_and_resumes(tmp_path: Path) -> None:
    assert tactic_search.main([*ARGS, "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "search.json").read_text(encoding="utf-8"))
    shipped, rule, pooled = doc["candidates"]
    assert [shipped["candidate"], rule["candidate"], pooled["candidate"]] == [
        "shipped", "launch_defend", "outcomes"]
    assert shipped["rounds"] == rule["rounds"] == 2 and "paired" not in shipped
    assert rule["paired"]["all"][0] == 2 and rule["paired"]["league-1"][0] == 2
    passing = [r for r in (rule, pooled) if r["passes"]]
    assert doc["chosen"] == (max(passing, key=lambda r: r["paired"]["all"][1])["candidate"]
                             if passing else "shipped")
    net = TacticTables.load(tmp_path / "launch_defend" / "tactics.npz")
    assert net.variables == fuzzy.LAUNCH_VARIABLES
    ds = json.loads((tmp_path / "launch_defend" / "dataset" / "dataset.json").read_text())
    assert ds["tactics"]["opponents"] == ["league-1"] and ds["expert_threat"] == "launch_defend"
    assert "| launch_defend |" in (tmp_path / "search.md").read_text(encoding="utf-8")
    # The pool: the rule's rows, twice for a won engagement, once for a draw, never a loss.
    side = json.loads((tmp_path / "outcomes" / "dataset" / "dataset.json").read_text())
    kept = side["pooled"]["launch_defend"]
    assert sum(kept.values()) == sum(e["rows"] for e in ds["per_engagement"])
    rows = (tmp_path / "outcomes" / "dataset" / "dataset.csv").read_text().count("\n") - 1
    assert rows == 2 * kept["win"] + kept["draw"]
    assert TacticTables.load(tmp_path / "outcomes" / "tactics.npz").variables == \
        fuzzy.LAUNCH_VARIABLES
    # A rerun reads every step back: nothing is flown or fitted again.
    stamps = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*") if p.suffix in (".npz",)}
    rounds = (tmp_path / "launch_defend" / "rounds" / "results.json").stat().st_mtime_ns
    assert tactic_search.main([*ARGS, "--out", str(tmp_path)]) == 0
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps
    assert (tmp_path / "launch_defend" / "rounds" / "results.json").stat().st_mtime_ns == rounds


@pytest.mark.parametrize("bad", [["--candidates", "shipped"],
                                 ["--candidates", "shipped,retreat"],
                                 ["--candidates", "shipped,ignore", "--opponents", "bayes"],
                                 ["--candidates", "shipped,ignore", "--rounds", "0"],
                                 ["--candidates", "shipped,outcomes,ignore"]])
def test_bad_arguments_are_refused_with_a_message(bad: list[str], tmp_path: Path,
                                                  capsys: pytest.CaptureFixture) -> None:
    assert tactic_search.main([*bad, "--out", str(tmp_path)]) == 2
    assert "bvr-search-tactics:" in capsys.readouterr().err
    assert not (tmp_path / "search.json").exists()
