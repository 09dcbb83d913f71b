"""Teacher tables (training/teacher_table.py) and ``bvr-train-tactics`` on a teacher's dataset.

The dataset is ``bvr-make-dataset``'s (four 40 s engagements flown by the PID controller) with
the R_ne flag column a teacher's dataset carries, its sidecar saying it was flown as a teacher
flies (the disengage, the keep-in, the start network's maneuver parameters).
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics.maneuvers import ManeuverConfig
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.models import model_path
from bvr_nodes.training import dataset, train_tactics
from bvr_nodes.training import teacher_table as tt
from bvr_nodes.training.dataset import read_rows
from bvr_nodes.training.train_tactics import calibration

pytestmark = [pytest.mark.unit, pytest.mark.slow]

# A launch-cue key: track, in R_max, not inside R_ne (the expert launches here).
LAUNCH = tt.teacher_key({"S_A": "Z", "S_H": "Z", "S_V": "Z", "S_D": "S", "W": "N", "S": "Y",
                         "G": "N", "F": "Y", "L": "Y", "C": "Y"}, False)


@pytest.fixture(scope="module")
def teacher_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A dataset in a teacher's layout (rows with ``inside_r_ne``) and its sidecar."""
    made = tmp_path_factory.mktemp("made")
    dataset.make_dataset(made, 4, seed=3, controller="pid", workers=1, max_time_s=40.0,
                         sample_every=5, test_fraction=0.25)
    rows = read_rows(made / "dataset.csv")
    # Which rows are inside R_ne does not matter to the fit; inside only with the launch cue
    # (R_ne < R_max), every other such row, so that both flag values occur.
    for i, r in enumerate(rows):
        r["inside_r_ne"] = "1" if r["L"] == fuzzy.YES and i % 2 else "0"
    out = tmp_path_factory.mktemp("teacher")
    with open(out / "dataset.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    sidecar = json.loads((made / "dataset.json").read_text(encoding="utf-8"))
    start = TacticTables.load(model_path("tactics.bif")).metadata.get("maneuvers") or {}
    sidecar.update(columns=list(rows[0]), labeller="outcome_teacher",
                   tactics={**sidecar["tactics"], "policy": "bayes", "disengage_when_empty": True,
                            "keep_in_area": True, **({"maneuver_config": start} if start else {})})
    (out / "dataset.json").write_text(json.dumps(sidecar), encoding="utf-8")
    return out


def test_key_round_trip_and_expert_label():
    states = tt.key_states(LAUNCH)
    assert states["L"] == "Y" and states["S_D"] == "S" and LAUNCH.endswith("|0")
    assert tt.expert_label(LAUNCH) == "weapon_launch"
    no_track = tt.teacher_key({v: None for v in fuzzy.VARIABLES}, False)
    assert tt.key_states(no_track) == {v: None for v in fuzzy.VARIABLES}


def test_a_key_of_the_papers_nine_states_stands_for_both_values_of_c(tmp_path):
    """Teachers written before the contact parent C existed still load, for C = Y and N."""
    old = "Z|Z|Z|L|N|Y|N|Y|N"
    assert tt.expand_key(f"{old}|0") == [f"{old}|Y|0", f"{old}|N|0"]
    assert tt.expand_key(old, flagged=False) == [f"{old}|Y", f"{old}|N"]
    assert tt.expand_key(f"{old}|Y|0") == [f"{old}|Y|0"]
    teacher = tmp_path / "teacher.json"
    teacher.write_text(json.dumps({"format": tt.TEACHER_FORMAT,
                                   "overrides": {f"{old}|1": "s_maneuver"}}))
    assert tt.load_teacher(teacher) == {f"{old}|Y|1": "s_maneuver", f"{old}|N|1": "s_maneuver"}
    # Without C the expert reads a key as before C existed (no track: the search).
    assert tt.expert_label("||||N|N|N|Y|N||0") == "s_maneuver"
    assert tt.expert_label("||||N|N|N|Y|N|N|0") == "directional_attack"


def test_calibration_bins_and_ece():
    top = np.array([0.95, 0.95, 0.55, 0.55])
    correct = np.array([True, True, True, False])
    c = calibration(top, correct, np.where(correct, top, 0.1))
    assert c["ece"] == pytest.approx(0.5 * 0.05 + 0.5 * 0.05)
    assert [b[2] for b in c["bins"]] == [2, 2]
    assert c["accuracy"] == 0.75 and math.isfinite(c["nll"])


def test_reliability_diagram_of_the_shipped_network(tmp_path, capsys):
    from bvr_nodes.analysis import calibration as cal

    png = tmp_path / "rel.png"
    assert cal.main([model_path("tactics.json"), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = tmp_path / "bad.json"
    bad.write_text('{"evaluation": {}}')
    assert cal.main([str(bad), "--out", str(png)]) == 2
    assert "no calibration" in capsys.readouterr().err


def test_train_tactics_records_how_the_network_flies(teacher_dataset, tmp_path, capsys):
    """The network's metadata says whether it flies with the disengage and the keep-in: as the
    dataset's labels were flown, or as the command line says; ``--teacher`` relabels."""
    out = teacher_dataset
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "a")]) == 0
    meta = json.loads((tmp_path / "a.json").read_text())
    assert meta["disengage_when_empty"] is True and meta["keep_in_area"] is True
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "b"),
                               "--no-keep-in-area"]) == 0
    assert json.loads((tmp_path / "b.json").read_text())["keep_in_area"] is False
    # The maneuver parameters it is to be flown with travel in the metadata to the Tactician.
    flies = tmp_path / "flies.yaml"
    flies.write_text("fire_zone: 0.5\nescape_offset_rad: 1.5\n")
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "c"),
                               "--maneuver-config", str(flies)]) == 0
    assert json.loads((tmp_path / "c.json").read_text())["maneuvers"] == {
        "fire_zone": 0.5, "escape_offset_rad": 1.5}
    ai = Tactician.from_network(tmp_path / "c.bif")
    assert ai.config.fire_zone == 0.5 and ai.config.escape_offset_rad == 1.5
    # Unset, it is as the learner flew: the start network's parameters (the shipped AI's).
    start = TacticTables.load(model_path("tactics.bif")).metadata.get("maneuvers") or {}
    assert meta.get("maneuvers", {}) == start
    assert Tactician.from_network(tmp_path / "a.bif").config == ManeuverConfig.from_dict(start)
    flies.write_text("fire_zone: 2.0\n")
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "d"),
                               "--maneuver-config", str(flies)]) == 2
    assert not (tmp_path / "d.json").exists()
    # --teacher relabels every row by its key before the fit: an override for every key seen
    # makes the network's labels that override, and the metadata names the table.
    rows = read_rows(out / "dataset.csv")
    keys = sorted({tt.row_key(r) for r in rows})
    table = {k: ("tail_escape" if tt.expert_label(k) != "tail_escape" else "s_maneuver")
             for k in keys}
    tfile = tmp_path / "teacher.json"
    tfile.write_text(json.dumps({"format": tt.TEACHER_FORMAT, "overrides": table}))
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "e"),
                               "--teacher", str(tfile)]) == 0
    relabelled = json.loads((tmp_path / "e.json").read_text())
    assert relabelled["teacher_overrides"] == table
    support = relabelled["evaluation"]["train_full"]["support"]
    assert sum(support.values()) == relabelled["train_rows"]
    assert {m for m, n in support.items() if n} <= {"tail_escape", "s_maneuver"}
    # Bad teachers and an expert dataset (no inside_r_ne) are one-line errors, nothing written.
    tfile.write_text(json.dumps({"format": tt.TEACHER_FORMAT, "overrides": {keys[0]: "loop"}}))
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    tfile.write_text(json.dumps({"format": tt.TEACHER_FORMAT, "overrides": {"Z|Z": "s_maneuver"}}))
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    tfile.write_text("{not json")
    assert train_tactics.main(["--dataset", str(out), "--out", str(tmp_path / "f"),
                               "--teacher", str(tfile)]) == 2
    assert not (tmp_path / "f.json").exists()
    plain = tmp_path / "plain"
    plain.mkdir()
    with open(plain / "dataset.csv", "w", newline="") as fh:
        names = [c for c in rows[0] if c != "inside_r_ne"]
        writer = csv.DictWriter(fh, fieldnames=names, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    (plain / "dataset.json").write_text((out / "dataset.json").read_text())
    # Without the R_ne flag a teacher that decides a key by it cannot relabel the rows ...
    original = [r for r in rows if r["split"] == "train"]
    one = Counter(tt.row_key(r) for r in original).most_common(1)[0][0]
    tfile.write_text(json.dumps({"format": tt.TEACHER_FORMAT,
                                 "overrides": {one: table[one]}}))
    capsys.readouterr()
    assert train_tactics.main(["--dataset", str(plain), "--out", str(tmp_path / "g"),
                               "--teacher", str(tfile)]) == 2
    assert "inside_r_ne" in capsys.readouterr().err and not (tmp_path / "g.json").exists()
    # ... one keyed on what the network sees (the policy teacher's) relabels its rows only.
    parent = tt.parent_key(one)
    tfile.write_text(json.dumps({"format": tt.TEACHER_FORMAT, "overrides": {
        f"{parent}|0": table[one], f"{parent}|1": table[one]}}))
    assert train_tactics.main(["--dataset", str(plain), "--out", str(tmp_path / "g"),
                               "--teacher", str(tfile)]) == 0
    plain_fit = json.loads((tmp_path / "g.json").read_text())["evaluation"]["train_full"]
    moved = sum(tt.parent_key(tt.row_key(r)) == parent and r["expert_maneuver"] != table[one]
                for r in original)
    assert moved > 0
    assert plain_fit["support"][table[one]] == moved + sum(r["expert_maneuver"] == table[one]
                                                           for r in original)
    # A dataset written before the contact parent C existed fits the paper's nine parents.
    nine = tmp_path / "nine"
    nine.mkdir()
    with open(nine / "dataset.csv", "w", newline="") as fh:
        names = [c for c in rows[0] if c != "C" and not c.startswith("mu_C_")]
        writer = csv.DictWriter(fh, fieldnames=names, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    (nine / "dataset.json").write_text((out / "dataset.json").read_text())
    assert train_tactics.main(["--dataset", str(nine), "--out", str(tmp_path / "h")]) == 0
    assert TacticTables.load(tmp_path / "h.bif").variables == fuzzy.PAPER_VARIABLES
