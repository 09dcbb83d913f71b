"""``bvr-report --check``: every message decoded with rosbags, failures counted, the exit status
(0 all decode, 1 some fail, 2 no readable bag), and ``--changes`` on a JointState topic; on
bags written here with rosbags' own writer."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bvr_nodes.analysis import report
from bvr_nodes.analysis.bag_check import check_bag

pytestmark = pytest.mark.unit

BVR_REPORT = Path(sys.executable).with_name("bvr-report")


def write_bag(path: Path, bad: int = 0) -> Path:
    """An MCAP bag: three /red/situation JointStates (c_contact 0, 1, 1), one String and
    ``bad`` String messages of bytes that are no CDR string."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    js = store.types["sensor_msgs/msg/JointState"]
    header = store.types["std_msgs/msg/Header"]
    stamp = store.types["builtin_interfaces/msg/Time"]
    string = store.types["std_msgs/msg/String"]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        sit = w.add_connection("/red/situation", js.__msgtype__, typestore=store)
        ev = w.add_connection("/engagement/events", string.__msgtype__, typestore=store)
        for i, c in enumerate((0.0, 1.0, 1.0)):
            msg = js(header=header(stamp=stamp(sec=i, nanosec=0), frame_id=""),
                     name=["time_s", "c_contact"], position=np.array([float(i), c]),
                     velocity=np.array([]), effort=np.array([]))
            w.write(sit, i * 1_000_000_000, store.serialize_cdr(msg, js.__msgtype__))
        w.write(ev, 5, store.serialize_cdr(string(data="{}"), string.__msgtype__))
        for j in range(bad):
            w.write(ev, 10 + j, b"\x00\x01\x00\x00\xff\xff\xff\x7f")
    return path


def test_every_message_decodes(tmp_path: Path) -> None:
    found = check_bag(write_bag(tmp_path / "bag"), ("/red/situation", "c_contact"))
    assert found.ok and dict(found.counts) == {"/red/situation": 3, "/engagement/events": 1}
    assert found.changes == [(0.0, 0.0), (1.0, 1.0)]
    assert found.lines()[0] == "2 topics, 4 messages, 0 failed to deserialize"


def test_cli_exit_status(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good, bad = write_bag(tmp_path / "good"), write_bag(tmp_path / "bad", bad=2)
    assert report.main(["--check", str(good), "--changes", "/red/situation", "c_contact"]) == 0
    assert "c_contact: 0 from 0.0 s, 1 from 1.0 s" in capsys.readouterr().out
    assert report.main(["--check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "2 failed to deserialize" in out and "/engagement/events: 1 (2 failed)" in out
    assert report.main(["--check", str(good), "--changes", "/red/situation", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
    missing = tmp_path / "nothing"
    assert report.main(["--check", str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    assert not (tmp_path / "report").exists()  # --check writes nothing


def test_console_script_on_a_missing_bag(tmp_path: Path) -> None:
    done = subprocess.run([str(BVR_REPORT), "--check", str(tmp_path / "nothing")],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2 and str(tmp_path / "nothing") in done.stderr
