"""recorder_node: record the graph's topics into a rosbag2 bag (MCAP storage) with ``rosbags``.

There is no rosbag2 C++ on these machines, so this node is ``ros2 bag record`` in Python: every
topic is subscribed with ``raw=True`` and the CDR bytes go unchanged into the bag.

Topics

| topic | type | dir | content |
| --- | --- | --- | --- |
| every topic in the graph, or those in ``topics`` | any (type from discovery) | in | serialized messages, written as received |

The recorder's own publishers (``/rosout``, ``/parameter_events``) are not a reason to record a
topic: a topic is recorded once some *other* node publishes it.

Parameters

| name | default | meaning |
| --- | --- | --- |
| ``bag_path`` | ``rosbag2_<YYYY_MM_DD-HH_MM_SS>`` | output directory; must not exist yet (start-up fails naming it) |
| ``storage`` | ``mcap`` | storage plugin; only ``mcap`` is supported |
| ``topics`` | ``[]`` | topics to record (relative names resolve in the node's namespace); empty = all |
| ``discovery_period_s`` | 0.2 | wall seconds between graph scans for new topics (0.01 .. 10) |
| ``queue_depth`` | 100 | subscription history depth (keep last); transient-local topics get at least 1000 |
| ``flush_period_s`` | 1.0 | wall seconds between checkpoints of the bag (0.05 .. 60): a killed recorder loses at most this much (see *Crash safety*) |
| ``log_time`` | ``node_clock`` | ``node_clock``: log time = the node clock at receipt (sim time with ``use_sim_time``); ``clock_topic``: the latest ``/clock`` this node received itself (sim time without rclpy's time source) |
| ``use_sim_time`` | false | standard: with true, the node clock is sim time from ``/clock`` |

QoS: each topic is subscribed with a profile matched to its publishers at discovery (as
``ros2 bag record`` does): reliable if every publisher is reliable, else best effort;
transient local if every publisher is transient local (so a late-joining recorder still gets
the early ``/engagement/events``), else volatile. The publishers' offered profiles are stored in
the bag (``offered_qos_profiles``), so a player can re-offer them. The profile is chosen once,
from the publishers present when the topic is first seen; a later publisher that offers less
(volatile or best effort against a transient-local or reliable subscription) does not connect.

Timestamps: each message's log time is its receive time. With ``log_time:=node_clock`` that is
the node clock when the callback ran: sim time with ``use_sim_time:=true`` (0 until the first
``/clock`` arrives), system time otherwise. With ``log_time:=clock_topic`` it is the sim time of
the latest ``/clock`` message the recorder itself took (0 before the first), read from its
bytes: the same sim receive time, without rclpy's time source, which would take every
``/clock`` a second time through a Python callback and read the clock for each message
(``bvr-engage`` records this way). The clock is stored in the bag's custom data
(``bvr_nodes.log_time_clock``: ``sim`` or ``system``). The messages' own ``header.stamp`` is
untouched inside the serialized data.

Bag layout (rosbag2 version 9)::

    <bag_path>/
        metadata.yaml           topics with type, type hash, offered QoS and message count
        <bag_name>.mcap         schemas (ros2msg message definitions), channels, messages

Crash safety: rosbags' MCAP writer keeps the current chunk (up to 1 MiB) in memory and writes
the summary, the footer and ``metadata.yaml`` only at close, so a killed recorder used to leave
a bag nothing could read. Every ``flush_period_s`` the recorder now closes the pending chunk,
flushes the file and rewrites ``metadata.yaml`` atomically with the counts flushed so far
(:mod:`bvr_nodes.bags`). After a ``kill -9`` (or a full disk) the MCAP file
still lacks its footer, but everything up to the last checkpoint is whole in it:
``bvr-report`` repairs such a bag by itself, or run
``bvr-repair-bag <bag_path>``. While recording, the node holds an
exclusive ``flock`` on the MCAP file, so the repair refuses a bag that is still being written.

Shutdown: SIGINT and SIGTERM stop the spin loop; the bag is then closed (MCAP summary and
``metadata.yaml`` written) and the message count of each topic is logged. A failed write (disk
full, file too large, I/O error) stops recording: one error line names the bag and the error,
the bag is left as of its last checkpoint (repairable as above). Exit status 0 after a clean
close, 1 after a failed write, 2 on a configuration error.
"""

from __future__ import annotations

import errno
import importlib
import os
import re
import signal
import sys
import time
from datetime import datetime
from pathlib import Path
from types import FrameType
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore
from rosgraph_msgs.msg import Clock as ClockMsg

from bvr_nodes import bags
from bvr_nodes.nodes import convert, make_executor
from bvr_nodes.nodes.qos import CLOCK_QOS

#: The only supported storage plugin.
STORAGE = "mcap"
#: Minimum history depth for transient-local topics (``EVENTS_QOS`` keeps 1000).
TRANSIENT_LOCAL_MIN_DEPTH = 1000
#: Custom-data key saying which clock gave the log times.
CLOCK_KEY = "bvr_nodes.log_time_clock"
#: Values of the ``log_time`` parameter (module docstring).
LOG_TIMES = ("node_clock", "clock_topic")
CLOCK_TOPIC = "/clock"

_MSGTYPE = re.compile(r"^\w+/msg/\w+$")


class ConfigError(ValueError):
    """A parameter has a bad value; the message names it."""


def describe_os_error(exc: OSError) -> str:
    """``[Errno 28] No space left on device (ENOSPC)``: the text and the symbolic name, which
    is what one greps for in a log."""
    name = errno.errorcode.get(exc.errno or 0)
    return f"{exc} ({name})" if name else str(exc)


def _ns_to_qos_time(ns: int) -> QosTime:
    return QosTime(*divmod(int(ns), 1_000_000_000))


def to_bag_qos(profile: QoSProfile) -> Qos:
    """rclpy ``QoSProfile`` (as discovered) -> rosbags ``Qos`` (the enums share values)."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_ns_to_qos_time(profile.deadline.nanoseconds),
        lifespan=_ns_to_qos_time(profile.lifespan.nanoseconds),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_ns_to_qos_time(profile.liveliness_lease_duration.nanoseconds),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def matched_qos(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """Subscription profile that connects to every offered profile and keeps what they keep."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(depth, TRANSIENT_LOCAL_MIN_DEPTH) if latched else depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _nested_types(node: Any) -> set[str]:
    """Every ``pkg/msg/Name`` string inside a typestore field definition."""
    if isinstance(node, str):
        return {node} if _MSGTYPE.match(node) else set()
    if isinstance(node, (tuple, list)):
        return set().union(*(_nested_types(n) for n in node)) if node else set()
    return set()


def ensure_type(typestore: Typestore, msgtype: str) -> None:
    """Make ``msgtype`` (and what it nests) known to ``typestore``.

    Types missing from the store are parsed from the installed ``share/<pkg>/msg/<Name>.msg``
    under ``AMENT_PREFIX_PATH`` or, for the pip wheels, ``sys.prefix``. Raises ``LookupError``
    when a definition cannot be found.
    """
    todo = [msgtype]
    while todo:
        name = todo.pop()
        if name in typestore.fielddefs:
            continue
        if not _MSGTYPE.match(name):
            raise LookupError(f"{name}: only pkg/msg/Name types can be recorded")
        pkg, _, base = name.split("/")
        prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
        paths = [Path(p, "share", pkg, "msg", f"{base}.msg") for p in [*prefixes, sys.prefix]]
        path = next((p for p in paths if p.is_file()), None)
        if path is None:
            raise LookupError(f"{name}: no message definition installed "
                              f"(looked for {', '.join(map(str, paths))})")
        types = get_types_from_msg(path.read_text(), name)
        typestore.register(types)
        todo.extend(_nested_types(types[name]) - set(typestore.fielddefs))


def message_class(msgtype: str) -> type:
    """``pkg/msg/Name`` -> the generated rclpy message class (for the type support)."""
    pkg, sub, base = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), base)


class RecorderNode(Node):
    """See module docstring."""

    def __init__(self) -> None:
        super().__init__("recorder_node")
        default_path = datetime.now().strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
        bag_path = self.declare_parameter("bag_path", default_path, ParameterDescriptor(
            description="output bag directory (must not exist yet)")).value
        storage = self.declare_parameter("storage", STORAGE, ParameterDescriptor(
            description="storage plugin (only 'mcap')")).value
        topics = self.declare_parameter(
            "topics", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
                description="topics to record; empty = all")).value or []
        period_s = self.declare_parameter("discovery_period_s", 0.2, ParameterDescriptor(
            description="wall seconds between graph scans (0.01 .. 10)",
            floating_point_range=[FloatingPointRange(from_value=0.01, to_value=10.0)])).value
        self.depth = self.declare_parameter("queue_depth", 100, ParameterDescriptor(
            description="subscription history depth (1 .. 100000)",
            integer_range=[IntegerRange(from_value=1, to_value=100000)])).value
        flush_period_s = self.declare_parameter("flush_period_s", 1.0, ParameterDescriptor(
            description="wall seconds between checkpoints of the bag (0.05 .. 60); a killed "
                        "recorder loses at most this much",
            floating_point_range=[FloatingPointRange(from_value=0.05, to_value=60.0)])).value
        log_time = self.declare_parameter("log_time", LOG_TIMES[0], ParameterDescriptor(
            description="log time: 'node_clock' (receipt, node clock) or 'clock_topic' "
                        "(latest /clock received)")).value
        if log_time not in LOG_TIMES:
            raise ConfigError(f"parameter log_time: {log_time!r} is not one of {LOG_TIMES}")
        if storage != STORAGE:
            raise ConfigError(f"parameter storage: {storage!r} is not supported (only 'mcap')")
        if not bag_path:
            raise ConfigError("parameter bag_path: must not be empty")
        if Path(bag_path).exists():
            raise ConfigError(f"parameter bag_path: {bag_path} exists already; "
                              "a bag is never overwritten, choose a new directory")
        self.wanted = {self.resolve_topic_name(t) for t in topics}
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        #: The write error that stopped recording (main() then exits 1), None while all is well.
        self.failed: OSError | None = None
        self.writer = Writer(bag_path, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self.writer.open()
        except WriterError as exc:
            raise ConfigError(f"parameter bag_path: {exc}") from None
        self.from_clock_topic = log_time == "clock_topic"
        sim = self.from_clock_topic or self.get_parameter("use_sim_time").value
        self.writer.set_custom_data(CLOCK_KEY, "sim" if sim else "system")
        # Crash safety (module docstring): the lock, and the header and metadata.yaml on disk
        # from the start (an OSError here ends main() with status 1).
        bags.check_flushable(self.writer)
        self.lock = bags.lock_recording(self.writer)
        bags.checkpoint(self.writer)
        bags.write_interim_metadata(self.writer)
        #: (connections, messages) at the last checkpoint that rewrote metadata.yaml.
        self.flushed_state = (0, 0)
        self.connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self.skipped: set[str] = set()
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.clock_ns = 0  # log_time clock_topic: sim time of the latest /clock
        if self.from_clock_topic and self.wanted and CLOCK_TOPIC not in self.wanted:
            # Not recorded, but its time is needed.
            self.create_subscription(ClockMsg, CLOCK_TOPIC, self._on_clock, CLOCK_QOS, raw=True)
        # Wall-clock timer: with use_sim_time and a paused (or absent) /clock, a sim-time timer
        # would never fire and the recorder would never discover a topic.
        self.create_timer(period_s, self.discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(flush_period_s, self.checkpoint,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"recording {sorted(self.wanted) or 'all topics'} into {bag_path} ({STORAGE}, "
            f"log time = {'sim' if sim else 'system'} clock"
            f"{' (/clock received)' if self.from_clock_topic else ''})")
        self.discover()

    def discover(self) -> None:
        """Subscribe to every new topic (of interest) that another node publishes."""
        me = (self.get_name(), self.get_namespace())
        for topic, types in self.get_topic_names_and_types():
            if topic in self.connections or topic in self.skipped:
                continue
            if self.wanted and topic not in self.wanted:
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not any((p.node_name, p.node_namespace) != me for p in pubs):
                continue
            self.subscribe(topic, types, pubs)

    def subscribe(self, topic: str, types: list[str], pubs: list[Any]) -> None:
        msgtype = types[0]
        if len(types) > 1:
            self.get_logger().warn(f"{topic} has several types {types}; recording {msgtype}")
        try:
            ensure_type(self.typestore, msgtype)
            cls = message_class(msgtype)
        except (LookupError, ImportError, AttributeError, ValueError) as exc:
            self.get_logger().error(f"not recording {topic}: {exc}")
            self.skipped.add(topic)
            return
        offered = [p.qos_profile for p in pubs if p.topic_type == msgtype]
        digest = self.typestore.hash_rihs01(msgtype)
        ros_digest = next((str(p.topic_type_hash) for p in pubs if p.topic_type == msgtype), "")
        if ros_digest.startswith("RIHS01_") and ros_digest != digest:
            self.get_logger().warn(f"{topic}: publisher's type hash {ros_digest} differs from "
                                   f"the stored definition's {digest}")
        conn = self.writer.add_connection(
            topic, msgtype, typestore=self.typestore,
            offered_qos_profiles=[to_bag_qos(q) for q in offered])
        self.connections[topic] = conn
        self.counts[topic] = 0
        qos = matched_qos(offered, self.depth)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls, topic, lambda data, t=topic: self.on_message(t, data), qos, raw=True)
        self.get_logger().info(
            f"recording {topic} [{msgtype}] {qos.reliability.name.lower()} "
            f"{qos.durability.name.lower()} depth {qos.depth}")

    def _on_clock(self, data: bytes) -> None:
        try:
            self.clock_ns = convert.parse_clock(data)
        except ValueError as exc:  # keep the last good time; the message is still recorded
            self.get_logger().warn(f"{CLOCK_TOPIC}: {exc}", throttle_duration_sec=1.0)

    def on_message(self, topic: str, data: bytes) -> None:
        if self.failed is not None:
            return  # stopped on a write error; main() is about to exit
        if self.from_clock_topic:
            if topic == CLOCK_TOPIC:
                self._on_clock(data)
            log_ns = self.clock_ns
        else:
            log_ns = self.get_clock().now().nanoseconds
        try:  # rosbags writes a full 1 MiB chunk to the file from here
            self.writer.write(self.connections[topic], log_ns, data)
        except OSError as exc:
            self.fail(exc)
            return
        self.counts[topic] += 1

    def checkpoint(self) -> None:
        """Make everything received so far survive a ``kill -9`` (module docstring).

        Closes the pending MCAP chunk, flushes the file, and rewrites ``metadata.yaml`` when
        a topic or a message was added since the last checkpoint.
        """
        if self.failed is not None or self.writer.storage is None:
            return
        state = (len(self.writer.connections), sum(self.writer.counts.values()))
        try:
            bags.checkpoint(self.writer)
            if state != self.flushed_state:
                bags.write_interim_metadata(self.writer)
                self.flushed_state = state
        except OSError as exc:
            self.fail(exc)

    def fail(self, exc: OSError) -> None:
        """Stop recording on a write error: one log line, the bag left as of its last
        checkpoint (an unterminated MCAP file, which the repair recovers)."""
        if self.failed is not None:
            return
        self.failed = exc
        self.get_logger().error(
            f"cannot write the bag {self.writer.path}: {describe_os_error(exc)}; recording "
            f"stopped after {sum(self.counts.values())} messages, at least "
            f"{self.flushed_state[1]} safely in the file "
            f"(repair: bvr-repair-bag {self.writer.path})")

    def close(self) -> bool:
        """Finalise the bag (MCAP summary + ``metadata.yaml``) and log the counts.

        Returns False when the bag could not be finalised (a write error, logged once by
        :meth:`fail`); the file is then left unterminated, as of its last checkpoint.
        """
        if self.writer.storage is None:
            return self.failed is None
        if self.failed is None:
            try:
                self.writer.close()
            except OSError as exc:
                self.fail(exc)
        if self.failed is not None:
            try:
                self.writer.abort()  # closes the file; flushing what is buffered may fail again
            except OSError:
                pass
        self.lock.close()
        if self.failed is not None:
            return False
        lines = "".join(f"\n  {t}: {n}" for t, n in sorted(self.counts.items()))
        self.get_logger().info(
            f"closed {self.writer.path}: {sum(self.counts.values())} messages on "
            f"{len(self.counts)} topics{lines}")
        return True


def main(args: list[str] | None = None) -> int:
    """Console script ``recorder_node``: 0 after a clean close, 1 after a write error (the bag
    is repairable), 2 on a configuration error."""
    # Our own handlers: a signal only stops the loop, so the bag is always closed afterwards.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        stop.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node = None
    try:
        node = RecorderNode()
    except (ConfigError, ParameterException) as exc:
        print(f"recorder_node: configuration error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except OSError as exc:  # the bag's first bytes or metadata.yaml could not be written
        print(f"recorder_node: cannot write the bag: {describe_os_error(exc)}", file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    executor = make_executor(node.context)  # EventsExecutor: ~15 messages per step
    executor.add_node(node)
    never = Future()  # spin in 0.1 s slices (then look at the signal flag), not per message
    closed = False
    try:
        while not stop and node.context.ok() and node.failed is None:
            executor.spin_until_future_complete(never, timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    finally:
        t0 = time.monotonic()
        closed = node.close()
        if stop and closed:
            node.get_logger().info(f"signal {signal.Signals(stop[0]).name}: bag closed in "
                                   f"{time.monotonic() - t0:.2f} s")
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0 if closed else 1


if __name__ == "__main__":
    sys.exit(main())
