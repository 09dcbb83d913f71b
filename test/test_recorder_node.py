"""recorder_node over real DDS: record String, Joy and Odometry, SIGINT, read the bag back.

Runs in an isolated graph (own ``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from conftest import allocate_domain
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from ruamel.yaml import YAML
from sensor_msgs.msg import Joy
from std_msgs.msg import String

from bvr_nodes.nodes.qos import CLOCK_QOS, CONTROL_QOS, EVENTS_QOS, STATE_QOS
from bvr_nodes.nodes.recorder_node import ensure_type

pytestmark = [pytest.mark.graph, pytest.mark.slow]

RECORDER = str(Path(sys.executable).with_name("recorder_node"))
DOMAIN_ID = str(allocate_domain())
N_MSGS = 20
EARLY_EVENTS = 3  # published before the recorder starts: transient local must deliver them


def _env() -> dict[str, str]:
    return {**os.environ, "ROS_DOMAIN_ID": DOMAIN_ID,
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1"}


def _start_recorder(*ros_args: str) -> subprocess.Popen[str]:
    return subprocess.Popen([RECORDER, "--ros-args", *ros_args], env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


def _metadata(bag: Path) -> dict:
    return YAML(typ="safe").load(bag / "metadata.yaml")["rosbag2_bagfile_information"]


def _acked(*pubs, timeout_s: float = 10.0) -> None:
    """Until every matched reader (the recorder's) has acknowledged all of ``pubs``' samples."""
    for pub in pubs:
        assert pub.wait_for_all_acked(Duration(seconds=timeout_s)), f"{pub.topic_name}: not acked"


def _stop(proc: subprocess.Popen[str]) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)


@pytest.fixture
def ros_node() -> Iterator[tuple[Node, SingleThreadedExecutor]]:
    rclpy.init(domain_id=int(DOMAIN_ID))
    node = Node("recorder_test_publisher")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def _spin_until(executor: SingleThreadedExecutor, done, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if done():
            return True
        executor.spin_once(timeout_sec=0.05)
    return done()


def test_records_and_finalises_on_sigint(tmp_path: Path, ros_node) -> None:
    node, executor = ros_node
    events = node.create_publisher(String, "/engagement/events", EVENTS_QOS)
    joy = node.create_publisher(Joy, "/blue/control", CONTROL_QOS)
    odom = node.create_publisher(Odometry, "/blue/odom", STATE_QOS)
    for i in range(EARLY_EVENTS):
        events.publish(String(data=f'{{"event": "early", "i": {i}}}'))

    bag = tmp_path / "bag"
    proc = _start_recorder("-p", f"bag_path:={bag}")
    try:
        # The recorder is ready once it has subscribed to all three topics.
        pubs = (events, joy, odom)
        assert _spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs),
                           20.0), "recorder never subscribed"
        for i in range(N_MSGS):
            events.publish(String(data=f'{{"event": "tick", "i": {i}}}'))
            msg = Joy(axes=[0.1 * (i % 10), -0.5, 0.0, 0.8], buttons=[i % 2])
            msg.header.stamp.sec = i
            joy.publish(msg)
            o = Odometry()
            o.header.frame_id = "map"
            o.child_frame_id = "blue/base_link"
            o.pose.pose.position.z = 1000.0 + i
            odom.publish(o)
            executor.spin_once(timeout_sec=0.01)
        _acked(*pubs)  # reliable delivery finished
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=5.0)
        assert time.monotonic() - t0 < 5.0
    finally:
        _stop(proc)
    assert proc.returncode == 0, out
    assert "closed" in out and "/blue/odom: " in out, out  # per-topic counts logged at close

    assert (bag / "metadata.yaml").is_file()
    # Nothing else is left by the checkpoints (interim metadata.yaml.tmp) or a repair.
    assert sorted(p.name for p in bag.iterdir()) == ["bag.mcap", "metadata.yaml"]
    typestore = get_typestore(Stores.ROS2_JAZZY)
    info = _metadata(bag)
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 3 * N_MSGS + EARLY_EVENTS + sum(
        t["message_count"] for t in info["topics_with_message_count"]
        if t["topic_metadata"]["name"] not in {"/engagement/events", "/blue/control",
                                               "/blue/odom"})
    with Reader(bag) as reader:
        conns = {c.topic: c for c in reader.connections}
        expected = {"/engagement/events": "std_msgs/msg/String",
                    "/blue/control": "sensor_msgs/msg/Joy", "/blue/odom": "nav_msgs/msg/Odometry"}
        for topic, msgtype in expected.items():
            assert conns[topic].msgtype == msgtype
            assert conns[topic].digest == typestore.hash_rihs01(msgtype)
            assert conns[topic].msgdef.data == typestore.generate_msgdef(msgtype, ros_version=2)[0]
        assert conns["/blue/control"].msgcount == N_MSGS
        assert conns["/blue/odom"].msgcount == N_MSGS
        assert conns["/engagement/events"].msgcount == N_MSGS + EARLY_EVENTS
        qos = conns["/engagement/events"].ext.offered_qos_profiles
        assert qos and qos[0].durability == QosDurability.TRANSIENT_LOCAL
        assert qos[0].reliability == QosReliability.RELIABLE
        assert conns["/blue/odom"].ext.offered_qos_profiles[0].durability == QosDurability.VOLATILE

        decoded: dict[str, list] = {t: [] for t in expected}
        stamps = []
        for conn, t_ns, raw in reader.messages(connections=[conns[t] for t in expected]):
            decoded[conn.topic].append(typestore.deserialize_cdr(raw, conn.msgtype))
            stamps.append(t_ns)
    # Log time = wall receive time (use_sim_time false): within the test's run.
    assert all(abs(t - time.time_ns()) < 120e9 for t in stamps)
    texts = [m.data for m in decoded["/engagement/events"]]
    assert texts[:EARLY_EVENTS] == [f'{{"event": "early", "i": {i}}}' for i in range(EARLY_EVENTS)]
    assert [m.header.stamp.sec for m in decoded["/blue/control"]] == list(range(N_MSGS))
    assert list(decoded["/blue/control"][3].axes) == pytest.approx([0.3, -0.5, 0.0, 0.8])
    assert [m.pose.pose.position.z for m in decoded["/blue/odom"]] == [1000.0 + i
                                                                      for i in range(N_MSGS)]
    assert decoded["/blue/odom"][0].child_frame_id == "blue/base_link"


def test_topics_parameter_records_only_listed(tmp_path: Path, ros_node) -> None:
    node, executor = ros_node
    keep = node.create_publisher(String, "/keep", STATE_QOS)
    drop = node.create_publisher(String, "/drop", STATE_QOS)
    bag = tmp_path / "bag"
    proc = _start_recorder("-p", f"bag_path:={bag}", "-p", "topics:=[/keep]",
                           "-p", "use_sim_time:=true")
    try:
        assert _spin_until(executor, lambda: keep.get_subscription_count() > 0, 20.0)
        for i in range(5):
            keep.publish(String(data=str(i)))
            drop.publish(String(data=str(i)))
        _acked(keep)
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=5.0)
    finally:
        _stop(proc)
    assert proc.returncode == 0, out
    assert drop.get_subscription_count() == 0
    with Reader(bag) as reader:
        assert [c.topic for c in reader.connections] == ["/keep"]
        assert reader.message_count == 5
        # use_sim_time with no /clock: log time is sim time 0, and the bag says so.
        assert reader.start_time == 0 and reader.end_time <= 1
    assert _metadata(bag)["custom_data"] == {"bvr_nodes.log_time_clock": "sim"}


@pytest.mark.parametrize("record_clock", [True, False])
def test_log_time_from_the_clock_topic(tmp_path: Path, ros_node, record_clock: bool) -> None:
    """``log_time:=clock_topic``: each message is logged at the latest /clock received,
    whether /clock is recorded (all topics) or only read for the time (``topics`` without it)."""
    node, executor = ros_node
    clock = node.create_publisher(Clock, "/clock", CLOCK_QOS)
    data = node.create_publisher(String, "/data", STATE_QOS)
    bag = tmp_path / "bag"
    topics = [] if record_clock else ["-p", "topics:=[/data]"]
    proc = _start_recorder("-p", f"bag_path:={bag}", "-p", "log_time:=clock_topic", *topics)
    try:
        assert _spin_until(executor, lambda: data.get_subscription_count() > 0
                           and clock.get_subscription_count() > 0, 20.0)
        for k in range(1, 6):
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(k * 200_000_000 + 7, 1_000_000_000)
            clock.publish(msg)
            _acked(clock)  # in the recorder's reader before the data that follows it
            time.sleep(0.05)  # the two topics are separate readers: let its callback run first
            data.publish(String(data=str(k)))
            _acked(data)
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=5.0)
    finally:
        _stop(proc)
    assert proc.returncode == 0, out
    with Reader(bag) as reader:
        recorded = {c.topic for c in reader.connections}  # all: also the test node's /rosout
        assert {"/clock", "/data"} <= recorded if record_clock else recorded == {"/data"}
        logged = [(c.topic, t) for c, t, _ in reader.messages()]
    assert [t for topic, t in logged if topic == "/data"] == [
        k * 200_000_000 + 7 for k in range(1, 6)]
    if record_clock:  # a /clock message is logged at its own time
        assert [t for topic, t in logged if topic == "/clock"] == [
            k * 200_000_000 + 7 for k in range(1, 6)]
    assert _metadata(bag)["custom_data"] == {"bvr_nodes.log_time_clock": "sim"}


def test_bad_log_time_fails_clearly(tmp_path: Path) -> None:
    proc = _start_recorder("-p", f"bag_path:={tmp_path / 'b'}", "-p", "log_time:=gps")
    try:
        out, _ = proc.communicate(timeout=20.0)
    finally:
        _stop(proc)
    assert proc.returncode == 2 and "log_time" in out and "gps" in out, out
    assert not (tmp_path / "b").exists()


def test_existing_bag_path_fails_clearly(tmp_path: Path) -> None:
    bag = tmp_path / "exists"
    bag.mkdir()
    proc = _start_recorder("-p", f"bag_path:={bag}")
    try:
        out, _ = proc.communicate(timeout=20.0)
    finally:
        _stop(proc)
    assert proc.returncode == 2
    assert "bag_path" in out and "exists already" in out and str(bag) in out, out
    assert list(bag.iterdir()) == []


def test_unknown_storage_fails_clearly(tmp_path: Path) -> None:
    proc = _start_recorder("-p", f"bag_path:={tmp_path / 'b'}", "-p", "storage:=sqlite3")
    try:
        out, _ = proc.communicate(timeout=20.0)
    finally:
        _stop(proc)
    assert proc.returncode == 2 and "storage" in out, out
    assert not (tmp_path / "b").exists()


def test_types_missing_from_the_store_load_from_share() -> None:
    """A type the typestore lacks is parsed from the installed .msg, with the same hash."""
    store = get_typestore(Stores.EMPTY)
    builtin = get_typestore(Stores.ROS2_JAZZY)
    ensure_type(store, "nav_msgs/msg/Odometry")
    assert store.hash_rihs01("nav_msgs/msg/Odometry") == builtin.hash_rihs01(
        "nav_msgs/msg/Odometry")
    with pytest.raises(LookupError, match="no message definition"):
        ensure_type(store, "no_such_pkg/msg/Thing")
