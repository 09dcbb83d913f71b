"""bvr-report on the bag of a short bvr-engage run: PNGs, the ACMI (parsed back with pyacmi),
the markdown and JSON summaries, and the flown maneuvers against the tactics node's own log.

The engagement is :func:`engage_runs.shared_run` (flown once per pytest process, shared with
test_orchestrator.py).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import pytest
from engage_runs import BVR_REPORT, read_bag, shared_run
from pyacmi.acmi import Acmi

from bvr_nodes.analysis import bag_reader, report
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES

pytestmark = [pytest.mark.graph, pytest.mark.slow]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FIGURES = ("tracks.png", "flight_red.png", "flight_blue.png", "tactics_red.png",
           "tactics_blue.png")
#: tactics_node logs each change of the flown maneuver: "t=9.8 s: switch → weapon_launch (P=..)"
CHANGE = re.compile(r"t=([0-9.]+) s: (\w+) → (\w+) \(P=")


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict]:
    run, proc = shared_run()
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = tmp_path_factory.mktemp("report")
    done = subprocess.run([str(BVR_REPORT), str(run / "bag"), "-o", str(out)],
                          capture_output=True, text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return run, out, json.loads((out / "report.json").read_text())


def test_writes_every_figure(written) -> None:
    _, out, _ = written
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 20_000, name


def test_acmi_holds_both_tracks_and_the_missiles(written) -> None:
    run, out, figs = written
    acmi = Acmi()
    acmi.load_acmi(str(out / "engagement.acmi"))
    planes = {o.call_sign(): o for o in acmi.objects.values() if o.is_plane}
    missiles = [o for o in acmi.objects.values() if o.is_missile]
    assert set(planes) == {"red", "blue"}
    assert {p.coalition() for p in planes.values()} == {"Red", "Blue"}
    fired = sum(a["missiles_fired"] for a in figs["aircraft"].values())
    assert len(missiles) == fired
    bag = read_bag(run / "bag")
    t_s, state = bag["/red/state"][-1]
    truth = dict(zip(state.name, state.position))
    t = t_s / 1e9
    if figs["aircraft"]["red"]["status"] == "alive":
        assert planes["red"].longitude(t) == pytest.approx(math.degrees(truth["lon_rad"]),
                                                           abs=1e-6)
        assert planes["red"].altitude(t) == pytest.approx(truth["altitude_m"], abs=0.1)


def test_markdown_summary_lists_outcome_events_and_shares(written) -> None:
    run, out, figs = written
    md = (out / "report.md").read_text()
    events = [json.loads(x) for x in (run / "events.jsonl").read_text().splitlines()]
    assert md.startswith("# Engagement report")
    assert "Outcome:" in md and "## Events" in md and "## Maneuver time shares" in md
    table = md.split("## Events")[1].split("##")[0]
    assert table.count("\n| ") - 2 == len(events)  # one row per event (and a header)
    for name in FIGURES:
        assert f"]({name})" in md
    for ac in ("red", "blue"):
        shares = figs["maneuver_shares"][ac]
        assert set(shares) == set(MANEUVER_NAMES)
        assert sum(v["flown"] for v in shares.values()) == pytest.approx(1.0)
        assert sum(v["mean_posterior"] for v in shares.values()) == pytest.approx(1.0, abs=1e-6)


def test_replayed_maneuvers_are_what_the_tactics_node_flew(written) -> None:
    run, _, _ = written
    eng = report.read_bag(run / "bag")
    for ac in ("red", "blue"):
        flown = bag_reader.flown_maneuvers(eng.tactics[ac], **eng.gate[ac])
        replayed = [(round(float(t), 1), m) for k, (t, m) in enumerate(
            zip(eng.tactics[ac].t_s, flown)) if k == 0 or flown[k - 1] != m]
        log = (run / "logs" / f"{ac}.tactics_node.log").read_text()
        logged = [(round(float(t), 1), m) for t, _why, m in CHANGE.findall(log)]
        assert replayed == logged


def test_a_missing_bag_exits_2(tmp_path: Path) -> None:
    done = subprocess.run([str(BVR_REPORT), str(tmp_path / "nothing")], capture_output=True,
                          text=True, timeout=60, check=False)
    assert done.returncode == 2 and "bvr-report" in done.stderr


def test_check_decodes_every_message_of_the_real_bag(written) -> None:
    run, _out, _figs = written
    done = subprocess.run([str(BVR_REPORT), "--check", str(run / "bag")], capture_output=True,
                          text=True, timeout=180, check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    head = re.match(r"(\d+) topics, (\d+) messages, 0 failed to deserialize", done.stdout)
    assert head, done.stdout[:500]
    assert int(head[2]) == sum(len(v) for v in read_bag(run / "bag").values())
    assert "/engagement/events" in done.stdout
