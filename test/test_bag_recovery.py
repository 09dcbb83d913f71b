"""A killed or starved recorder leaves a bag that is recovered (issue 13).

Over real DDS (a ``ROS_DOMAIN_ID`` of its own, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``):
``recorder_node`` records a publisher of this test and is ``kill -9``-ed, or runs into a real
write error (a file-size limit, ``RLIMIT_FSIZE``: writes past it fail with EFBIG, the same
``OSError`` path as ENOSPC — a real full filesystem needs a mount, i.e. root). Without the
network, :mod:`bvr_nodes.bags` is checked on bags that ``rosbags`` writes and
that are cut at every kind of offset.
"""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
import rclpy
from conftest import allocate_domain
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rosbags.interfaces import QosDurability
from rosbags.rosbag2 import (
    CompressionFormat,
    CompressionMode,
    Reader,
    ReaderError,
    StoragePlugin,
    Writer,
)
from rosbags.typesys import Stores, get_typestore
from ruamel.yaml import YAML
from std_msgs.msg import String

from bvr_nodes import bags
from bvr_nodes.analysis import report
from bvr_nodes.nodes.qos import EVENTS_QOS, STATE_QOS
from bvr_nodes.nodes.recorder_node import CLOCK_KEY, to_bag_qos

pytestmark = [pytest.mark.graph, pytest.mark.slow]

RECORDER = str(Path(sys.executable).with_name("recorder_node"))
DOMAIN_ID = str(allocate_domain())
RATE_HZ = 50.0
RECORD_S = 3.0
#: What a killed recorder may lose: the flush period (1 s) plus delivery and timer lag.
GRACE_S = 1.5
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def _env() -> dict[str, str]:
    return {**os.environ, "ROS_DOMAIN_ID": DOMAIN_ID,
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1"}


def _metadata(bag: Path) -> dict:
    return YAML(typ="safe").load(bag / "metadata.yaml")["rosbag2_bagfile_information"]


def _wait_matched(pubs: list, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not all(p.get_subscription_count() for p in pubs):
        assert time.monotonic() < deadline, "the recorder never subscribed"
        time.sleep(0.05)
    # Matched on the writers' side: from here a reliable writer resends every sample until
    # the recorder's reader acknowledges it, whenever that reader matches back.


def _decode_all(bag: Path) -> dict[str, list]:
    """Every message of the bag, strictly decoded (rosbags refuses any extra byte)."""
    out: dict[str, list] = {}
    with Reader(bag) as reader:
        for conn in reader.connections:
            out.setdefault(conn.topic, [])
        for conn, _t, raw in reader.messages():
            out[conn.topic].append(TYPESTORE.deserialize_cdr(raw, conn.msgtype))
    return out


@pytest.fixture
def ros_node() -> Iterator[Node]:
    rclpy.init(domain_id=int(DOMAIN_ID))
    node = Node("bag_recovery_publisher")
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


@dataclass
class KilledBag:
    bag: Path
    sent_at: list[float]  # monotonic publish time of odom message i (header.stamp.sec == i)
    killed_at: float
    events_sent: int
    live_metadata: dict  # metadata.yaml while the recorder was running
    live_repair_error: str  # what repair_bag said about the live bag
    log: str


@pytest.fixture(scope="module")
def killed_bag(tmp_path_factory: pytest.TempPathFactory) -> Iterator[KilledBag]:
    """A recorder that recorded ``RECORD_S`` of odometry and events, then got SIGKILL."""
    bag = tmp_path_factory.mktemp("killed") / "bag"
    log_path = bag.with_suffix(".log")
    rclpy.init(domain_id=int(DOMAIN_ID))
    node = Node("bag_recovery_killed_publisher")
    odom = node.create_publisher(Odometry, "/blue/odom", STATE_QOS)
    events = node.create_publisher(String, "/engagement/events", EVENTS_QOS)
    with open(log_path, "w") as log:
        proc = subprocess.Popen([RECORDER, "--ros-args", "-p", f"bag_path:={bag}"], env=_env(),
                                stdout=log, stderr=subprocess.STDOUT)
    try:
        _wait_matched([odom, events])
        sent_at: list[float] = []
        events_sent = 0
        live_metadata: dict = {}
        live_repair_error = "never tried"
        t0 = time.monotonic()
        i = 0
        while time.monotonic() - t0 < RECORD_S:
            msg = Odometry()
            msg.header.stamp.sec = i
            msg.header.frame_id = "map"
            msg.child_frame_id = "blue/base_link"
            msg.pose.pose.position.z = 1000.0 + i
            msg.pose.pose.orientation.w = 1.0
            odom.publish(msg)
            if i == 0:  # the recorder's reader has it: it matched back (an acknowledgement)
                assert odom.wait_for_all_acked(Duration(seconds=60.0)), "never acknowledged"
                t0 = time.monotonic()  # RECORD_S of recording from here
            sent_at.append(time.monotonic())
            if i % 25 == 0:
                events.publish(String(data=f'{{"kind": "tick", "i": {i}}}'))
                events_sent += 1
            if i == int(RATE_HZ * 2):  # two seconds in: the bag as it stands, live
                if (bag / "metadata.yaml").is_file():
                    live_metadata = _metadata(bag)
                try:
                    bags.repair_bag(bag)
                    live_repair_error = ""
                except bags.RepairError as exc:
                    live_repair_error = str(exc)
            i += 1
            time.sleep(max(0.0, t0 + i / RATE_HZ - time.monotonic()))
        proc.send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown()
    yield KilledBag(bag, sent_at, killed_at, events_sent, live_metadata, live_repair_error,
                    log_path.read_text(errors="replace"))


def _copy(killed: KilledBag, tmp_path: Path) -> Path:
    dst = tmp_path / "bag"
    shutil.copytree(killed.bag, dst)
    return dst


def _min_kept(killed: KilledBag) -> int:
    """Odometry messages sent more than ``GRACE_S`` before the kill: all must be kept."""
    return sum(t <= killed.killed_at - GRACE_S for t in killed.sent_at)


def test_live_bag_has_metadata_and_refuses_repair(killed_bag: KilledBag) -> None:
    """While recording, metadata.yaml is there (topics, counts flushed so far), and the repair
    refuses the bag: its recorder still holds the lock."""
    assert killed_bag.live_metadata, "no metadata.yaml while recording"
    topics = {t["topic_metadata"]["name"]: t["message_count"]
              for t in killed_bag.live_metadata["topics_with_message_count"]}
    assert {"/blue/odom", "/engagement/events"} <= set(topics), topics
    assert topics["/blue/odom"] > 0  # one checkpoint (1 s) has passed since the first message
    assert killed_bag.live_metadata["custom_data"] == {CLOCK_KEY: "system"}
    assert "being recorded" in killed_bag.live_repair_error, killed_bag.live_repair_error


def test_killed_recorder_bag_is_repaired(killed_bag: KilledBag, tmp_path: Path) -> None:
    bag = _copy(killed_bag, tmp_path)
    source = bag / "bag.mcap"
    unterminated = source.read_bytes()
    with pytest.raises(ReaderError, match="magic"), Reader(bag):  # no MCAP footer: refused
        pass
    assert bags.needs_repair(bag)

    rep = bags.repair_bag(bag)

    assert not bags.needs_repair(bag)
    assert rep.bag == bag and not rep.complete and rep.kept_as == bag / "bag.mcap.unterminated"
    assert rep.kept_as.read_bytes() == unterminated  # the evidence is kept, byte for byte
    decoded = _decode_all(bag)
    odom = decoded["/blue/odom"]
    # Everything but the last second (and a bit), in order, nothing missing in between.
    assert len(odom) >= _min_kept(killed_bag), (len(odom), _min_kept(killed_bag),
                                                len(killed_bag.sent_at), killed_bag.log)
    assert [m.header.stamp.sec for m in odom] == list(range(len(odom)))
    assert [m.pose.pose.position.z for m in odom] == [1000.0 + i for i in range(len(odom))]
    assert odom[0].child_frame_id == "blue/base_link"
    ticks = [m.data for m in decoded["/engagement/events"]]
    assert ticks == [f'{{"kind": "tick", "i": {25 * k}}}' for k in range(len(ticks))]
    assert len(ticks) >= (_min_kept(killed_bag) + 24) // 25
    assert rep.messages == sum(map(len, decoded.values()))
    assert rep.topics["/blue/odom"] == len(odom)

    info = _metadata(bag)
    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert reader.message_count == rep.messages == info["message_count"]
    assert conns["/blue/odom"].msgtype == "nav_msgs/msg/Odometry"
    assert conns["/blue/odom"].digest == TYPESTORE.hash_rihs01("nav_msgs/msg/Odometry")
    assert conns["/blue/odom"].msgcount == len(odom)
    qos = conns["/engagement/events"].ext.offered_qos_profiles
    assert qos and qos[0].durability == QosDurability.TRANSIENT_LOCAL
    assert info["custom_data"][CLOCK_KEY] == "system"  # carried over from the interim file
    assert f"kept {rep.messages} messages" in info["custom_data"][bags.REPAIRED_KEY]


def test_bvr_report_repairs_by_itself(killed_bag: KilledBag, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """``bvr-report``'s reader repairs the bag in place once and says so in one line."""
    bag = _copy(killed_bag, tmp_path)
    with pytest.raises(report.BagError, match="not a readable rosbag2 bag"):
        report.read_bag(bag, repair=False)
    assert not (bag / "bag.mcap.unterminated").exists()

    eng = report.read_bag(bag)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"bvr-report: repaired {bag}: kept "), err
    assert eng.names == ["blue"] and len(eng.states["blue"]) >= _min_kept(killed_bag)
    assert eng.topic_counts["/blue/odom"] == len(eng.states["blue"])
    assert f"kept {sum(eng.topic_counts.values())} messages" in err[0]

    again = report.read_bag(bag)  # a plain bag now: no second repair
    assert capsys.readouterr().err == ""
    assert again.topic_counts == eng.topic_counts


def test_repair_cli_to_another_directory(killed_bag: KilledBag, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """``-o OUT`` writes a new bag and leaves the source as it was."""
    bag = _copy(killed_bag, tmp_path)
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    out = tmp_path / "fixed"
    assert bags.main([str(bag), "-o", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"bvr-repair-bag: repaired {out}: kept ")
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before
    assert len(_decode_all(out)["/blue/odom"]) >= _min_kept(killed_bag)
    assert bags.main([str(bag), "-o", str(out)]) == 2  # never overwrites
    assert "exists already" in capsys.readouterr().err
    assert bags.main([str(out)]) == 0  # a closed bag: nothing to do
    assert "nothing to do" in capsys.readouterr().out


def test_write_error_stops_cleanly_and_bag_is_repairable(tmp_path: Path, ros_node: Node) -> None:
    """A write that fails (here EFBIG past a real ``RLIMIT_FSIZE``; ENOSPC takes the same path):
    one error line naming the bag and the error, exit 1, no traceback, a repairable bag."""
    limit = 256 * 1024
    data = ros_node.create_publisher(String, "/data", STATE_QOS)
    bag = tmp_path / "bag"
    log_path = tmp_path / "recorder.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen([RECORDER, "--ros-args", "-p", f"bag_path:={bag}"], env=_env(),
                                stdout=log, stderr=subprocess.STDOUT)
    try:
        # A real kernel limit on the recorder's file sizes (set from outside: this process
        # has DDS threads, so no preexec_fn). Python ignores SIGXFSZ: the write fails, EFBIG.
        resource.prlimit(proc.pid, resource.RLIMIT_FSIZE, (limit, limit))
        _wait_matched([data])
        pad = "x" * 2000
        i = 0
        deadline = time.monotonic() + 30.0  # ~100 kB/s: the limit is reached in ~3 s
        while proc.poll() is None and time.monotonic() < deadline:
            data.publish(String(data=f"{i:06d}{pad}"))
            i += 1
            time.sleep(1.0 / RATE_HZ)
        rc = proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    out = log_path.read_text(errors="replace")
    assert rc == 1, out
    assert "Traceback" not in out, out
    errors = [ln for ln in out.splitlines() if "[ERROR]" in ln and "[recorder_node]" in ln]
    assert len(errors) == 1, out
    assert f"cannot write the bag {bag}" in errors[0] and "EFBIG" in errors[0], errors
    assert (bag / "bag.mcap").stat().st_size <= limit

    rep = bags.repair_bag(bag, out=tmp_path / "fixed")
    kept = [m.data for m in _decode_all(tmp_path / "fixed")["/data"]]
    assert kept and kept == [f"{k:06d}{pad}" for k in range(len(kept))]
    assert rep.topics["/data"] == len(kept) < i


# --------------------------------------------------------------------------- no ROS graph

def _write_bag(path: Path, n: int, compress: bool = False, every: int = 7) -> list[tuple]:
    """A bag by rosbags' Writer, checkpointed every ``every`` messages (several chunks);
    returns what was written as (topic, time, bytes)."""
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    conns = [writer.add_connection("/a", "std_msgs/msg/String", typestore=TYPESTORE),
             writer.add_connection("/b", "std_msgs/msg/Int32", typestore=TYPESTORE)]
    written = []
    for i in range(n):
        if i % 2:
            raw = TYPESTORE.serialize_cdr(TYPESTORE.types["std_msgs/msg/Int32"](data=i),
                                          "std_msgs/msg/Int32")
        else:
            raw = TYPESTORE.serialize_cdr(TYPESTORE.types["std_msgs/msg/String"](data=f"m{i}"),
                                          "std_msgs/msg/String")
        writer.write(conns[i % 2], 1000 + i, raw)
        written.append((conns[i % 2].topic, 1000 + i, bytes(raw)))
        if i % every == every - 1:
            bags.checkpoint(writer)
    writer.close()
    return written


def _read(bag: Path) -> list[tuple]:
    with Reader(bag) as reader:
        return sorted((c.topic, t, bytes(raw)) for c, t, raw in reader.messages())


def test_interim_metadata_is_the_final_one(tmp_path: Path) -> None:
    """The recorder's interim metadata.yaml says what rosbags' own says at close."""
    writer = Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    writer.set_custom_data(CLOCK_KEY, "sim")
    conn = writer.add_connection("/a", "std_msgs/msg/String", typestore=TYPESTORE,
                                 offered_qos_profiles=[to_bag_qos(EVENTS_QOS)])
    for i in range(5):
        writer.write(conn, 10 + i, TYPESTORE.serialize_cdr(
            TYPESTORE.types["std_msgs/msg/String"](data=str(i)), "std_msgs/msg/String"))
    bags.checkpoint(writer)
    interim = _metadata(bags.write_interim_metadata(writer).parent)
    writer.close()
    assert _metadata(tmp_path / "bag") == interim


@pytest.mark.parametrize("compress", [False, True], ids=["uncompressed", "zstd"])
def test_every_cut_keeps_a_prefix(tmp_path: Path, compress: bool) -> None:
    """A file cut anywhere (or with a zero-filled tail) gives back the messages of its whole
    chunks: always a prefix of what was written, growing with the cut, all of it uncut."""
    written = _write_bag(tmp_path / "full", 60, compress)
    data = (tmp_path / "full" / "full.mcap").read_bytes()
    cuts = sorted({*range(8, len(data), max(1, len(data) // 37)), len(data) - 37, len(data)})
    previous = -1
    for k, cut in enumerate(cuts):
        bag = tmp_path / f"cut{k}"
        bag.mkdir()
        (bag / "cut.mcap").write_bytes(data[:cut] + (b"\0" * 64 if k % 3 == 0 else b""))
        rep = bags.repair_bag(bag, out=tmp_path / f"fixed{k}")
        got = _read(tmp_path / f"fixed{k}")
        in_order = sorted(written[:len(got)])
        assert got == in_order, (cut, len(got))
        assert rep.messages == len(got) >= previous
        previous = len(got)
    assert previous == len(written) and rep.complete
    assert len({len(_read(tmp_path / f"fixed{k}")) for k in range(len(cuts))}) > 3


def test_not_mcap_is_refused(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "bag.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(bags.RepairError, match="not an MCAP file"):
        bags.repair_bag(bag)
    assert sorted(p.name for p in bag.iterdir()) == ["bag.mcap"]  # untouched, no scratch left
