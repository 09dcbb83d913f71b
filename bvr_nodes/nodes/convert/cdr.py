"""The CDR fast path: hot-path messages pre-serialised once, then patched in place per send.

A template message is serialised once with sentinel values; the byte offsets of the stamp and
of each float block are found in it, and each send writes the new values at those offsets
(``Publisher.publish`` takes the ``bytes``). The parsers read a received message's bytes the
same way without building the message. Every template is cut to the exact CDR
(:func:`exact_cdr`).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Joy

from bvr_nodes.core.flight.aircraft import AircraftState, Command
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.nodes.convert.messages import (
    JOY_AXES,
    MAP_FRAME,
    NS_PER_S,
    SENSOR_FIELDS,
    STATE_FIELDS,
    base_link,
    ground_truth_covariance,
    odom_blocks,
)

_SENTINEL_SEC, _SENTINEL_NSEC = 0x5EC0_5EC0, 987_654_321
_STAMP = struct.Struct("<iI")


def _sentinels(n: int, first: int = 0) -> list[float]:
    """Distinct, improbable float64 values marking where a block lands in the CDR bytes."""
    return [1.0e300 * (1.0 + (first + i) / 1024.0) for i in range(n)]


def _typestore():
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


_TYPESTORE = None


def ros_type_name(msg) -> str:
    """``sensor_msgs/msg/JointState`` for an rclpy message instance."""
    return f"{type(msg).__module__.split('.')[0]}/msg/{type(msg).__name__}"


def exact_cdr(msg) -> bytes:
    """The CDR bytes a strict reader expects of ``msg``: exact length, zeroed padding.

    rclpy's ``serialize_message`` can return a buffer longer than the encoding (8 bytes more
    for a JointState with empty ``velocity`` and ``effort``: the sizer's upper bound) and
    leaves alignment padding uninitialised. Strict readers (``rosbags``) refuse the longer
    buffer, and leftover bytes would make two identical runs differ in their bags. rosbags
    finds the exact length (it refuses every other) and re-encodes with zero padding; the
    result must equal rclpy's bytes but for zeroed padding, and deserialise in rclpy. Once
    per template, never per publish.
    """
    buf = serialize_message(msg)
    ts, name = _typestore(), ros_type_name(msg)
    for n in range(len(buf), max(len(buf) - 64, 3), -1):
        try:
            decoded = ts.deserialize_cdr(buf[:n], name)
        except Exception:  # noqa: BLE001, S112 — rosbags refuses every length but the exact one
            continue
        exact = bytes(ts.serialize_cdr(decoded, name))
        deserialize_message(exact, type(msg))  # rclpy must read it too
        # The same encoding: only padding may differ, and it is zero in ``exact`` (rosbags
        # also accepts up to 3 stray bytes at the end, hence <= n).
        if len(exact) <= n and all(a == b or a == 0 for a, b in zip(exact, buf)):
            return exact
        break
    raise ValueError(f"no exact CDR encoding of {name} found")


def _find_once(buf: bytes, pattern: bytes) -> int:
    at = buf.find(pattern)
    if at < 0 or buf.find(pattern, at + 1) >= 0:
        raise ValueError("sentinel not found exactly once in the serialised template")
    return at


class PreSerialized:
    """CDR bytes of a message whose header stamp and float64 blocks are patched per publish.

    rclpy spends most of a publish converting the Python message to C and serialising it;
    ``Publisher.publish(bytes)`` skips both. The template must hold the sentinel values of
    :func:`_sentinels` in each block (contiguous float64 fields in CDR order); their offsets
    are found once in the serialised bytes, so no CDR layout is hard-coded here.
    """

    def __init__(self, template, sentinel_blocks: Sequence[Sequence[float]],
                 formats: Sequence[str] | None = None, stamp: Time | None = None) -> None:
        stamp = template.header.stamp if stamp is None else stamp  # the Time patched per encode
        stamp.sec, stamp.nanosec = _SENTINEL_SEC, _SENTINEL_NSEC
        buf = bytearray(exact_cdr(template))
        if buf[:2] != b"\x00\x01":  # CDR little-endian encapsulation
            raise ValueError(f"unexpected CDR encapsulation {bytes(buf[:4])!r}")
        self._stamp_at = _find_once(buf, _STAMP.pack(_SENTINEL_SEC, _SENTINEL_NSEC))
        self._blocks = []
        for i, block in enumerate(sentinel_blocks):
            packer = struct.Struct(f"<{len(block)}{formats[i] if formats else 'd'}")
            self._blocks.append((_find_once(buf, packer.pack(*block)), packer))
        self._buf = buf

    def encode(self, stamp_ns: int, *blocks: Sequence[float]) -> bytes:
        """The message's bytes with this stamp and these block values."""
        buf = self._buf
        _STAMP.pack_into(buf, self._stamp_at, *divmod(stamp_ns, NS_PER_S))
        for (at, packer), values in zip(self._blocks, blocks, strict=True):
            packer.pack_into(buf, at, *values)
        return bytes(buf)


def clock_encoder() -> PreSerialized:
    """A :class:`PreSerialized` ``rosgraph_msgs/Clock`` (no header: the stamp is ``clock``);
    ``encode(stamp_ns)``."""
    msg = Clock()
    return PreSerialized(msg, [], stamp=msg.clock)


def parse_clock(data: bytes) -> int:
    """Integer nanoseconds of a serialised ``rosgraph_msgs/Clock`` (``ValueError`` if it is
    not little-endian CDR of one)."""
    if len(data) < 12 or data[:2] != b"\x00\x01":
        raise ValueError(f"not a little-endian CDR Clock ({len(data)} bytes)")
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * NS_PER_S + nsec


def odom_encoder(aircraft: str) -> PreSerialized:
    """A :class:`PreSerialized` Odometry of ``aircraft``, for :func:`encode_odom`."""
    msg = Odometry()
    msg.header.frame_id = MAP_FRAME
    msg.child_frame_id = base_link(aircraft)
    ground_truth_covariance(msg)
    pose, twist = _sentinels(7), _sentinels(6, first=7)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = pose
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = twist
    return PreSerialized(msg, [pose, twist])


def encode_odom(encoder: PreSerialized, state: AircraftState, stamp_ns: int) -> bytes:
    """CDR bytes equal to ``serialize_message(state_to_odom(state, aircraft, stamp_ns))``."""
    return encoder.encode(stamp_ns, *odom_blocks(state))


def joint_state_encoder(names: Sequence[str], frame_id: str = "") -> PreSerialized:
    """A :class:`PreSerialized` JointState with fixed ``names``; encode(stamp_ns, values)."""
    msg = JointState()
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = _sentinels(len(names))
    return PreSerialized(msg, [msg.position.tolist()])


def state_encoder() -> PreSerialized:
    """A :class:`PreSerialized` ``<ac>/state``; use with :func:`encode_state`."""
    return joint_state_encoder(STATE_FIELDS, MAP_FRAME)


def encode_state(encoder: PreSerialized, state: AircraftState, stamp_ns: int) -> bytes:
    """CDR bytes equal to ``serialize_message(state_to_joint_state(state, stamp_ns))``."""
    return encoder.encode(stamp_ns, [getattr(state, n) for n in STATE_FIELDS])


def sensors_encoder() -> PreSerialized:
    """A :class:`PreSerialized` ``<ac>/sensors``; use with :func:`encode_sensors`."""
    return joint_state_encoder(SensorReport.field_names(), MAP_FRAME)


def encode_sensors(encoder: PreSerialized, report: SensorReport, stamp_ns: int) -> bytes:
    """CDR bytes equal to ``serialize_message(sensor_report_to_joint_state(report, stamp_ns))``."""
    return encoder.encode(stamp_ns, [float(getattr(report, n)) for n in SENSOR_FIELDS])


def joy_encoder(frame_id: str = "") -> PreSerialized:
    """A :class:`PreSerialized` ``<ac>/control`` (4 float32 axes, 1 int32 button); use with
    :func:`encode_joy`."""
    msg = Joy()
    msg.header.frame_id = frame_id
    axes = [1.0e30 * (1.0 + i / 64.0) for i in range(len(JOY_AXES))]  # exact in float32
    msg.axes = axes
    msg.buttons = [0x7B5E_11A5]
    return PreSerialized(msg, [axes, [0x7B5E_11A5]], formats=("f", "i"))


def encode_joy(encoder: PreSerialized, command: Command, stamp_ns: int,
               fire: bool = False) -> bytes:
    """CDR bytes equal to ``serialize_message(command_to_joy(command, stamp_ns, fire))``."""
    return encoder.encode(stamp_ns, [float(a) for a in command.as_tuple()], [1 if fire else 0])


_U32 = struct.Struct("<I")


def parse_joint_state(data: bytes) -> tuple[int, bytes, tuple[bytes, ...], tuple[float, ...]]:
    """CDR bytes of a ``sensor_msgs/JointState`` -> ``(stamp_ns, frame_id, names, position)``
    (``frame_id`` and names as UTF-8 bytes; velocity and effort are not read).

    A plain CDR walk (little-endian, the encapsulation rclpy publishes): ~5x cheaper than
    ``deserialize_message`` and the Python message; the floats are the same bits. Padding
    bytes are skipped, never compared (Fast CDR leaves them uninitialised). Raises
    ``ValueError`` on another encapsulation or truncated data.
    """
    if data[:2] != b"\x00\x01":
        raise ValueError(f"not little-endian CDR: {bytes(data[:4])!r}")
    try:
        sec, nsec = _STAMP.unpack_from(data, 4)
        n = _U32.unpack_from(data, 12)[0]
        frame = data[16:15 + n]
        o = 16 + n
        o += -(o - 4) % 4
        count = _U32.unpack_from(data, o)[0]
        o += 4
        names = []
        for _ in range(count):
            o += -(o - 4) % 4
            n = _U32.unpack_from(data, o)[0]
            names.append(data[o + 4:o + 3 + n])
            o += 4 + n
        o += -(o - 4) % 4
        count = _U32.unpack_from(data, o)[0]
        o += 4
        if count:
            o += -(o - 4) % 8
        values = struct.unpack_from(f"<{count}d", data, o)
    except struct.error as exc:
        raise ValueError(f"truncated JointState: {exc}") from None
    return sec * NS_PER_S + nsec, frame, tuple(names), values


class JointStateDecoder:
    """Fast path for a raw ``sensor_msgs/JointState`` subscription whose ``name[]`` is known.

    :meth:`decode` returns ``(stamp_ns, position)`` when the message's names are exactly
    ``names`` (in order), else ``None``: the caller then deserialises the bytes and takes its
    general path (which names what is wrong).
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.fields = tuple(names)
        self.names = tuple(n.encode() for n in names)

    def decode(self, data: bytes) -> tuple[int, tuple[float, ...]] | None:
        try:
            stamp_ns, _frame, names, values = parse_joint_state(data)
        except ValueError:
            return None
        if names != self.names or len(values) != len(names):
            return None
        return stamp_ns, values


def parse_joy(data: bytes) -> tuple[int, tuple[float, ...], tuple[int, ...]]:
    """CDR bytes of a ``sensor_msgs/Joy`` -> ``(stamp_ns, axes, buttons)``, the values
    ``deserialize_message`` would give (float32 axes as Python floats). Raises ``ValueError``
    on another encapsulation or truncated data."""
    if data[:2] != b"\x00\x01":
        raise ValueError(f"not little-endian CDR: {bytes(data[:4])!r}")
    try:
        sec, nsec = _STAMP.unpack_from(data, 4)
        o = 16 + _U32.unpack_from(data, 12)[0]
        o += -(o - 4) % 4
        n = _U32.unpack_from(data, o)[0]
        axes = struct.unpack_from(f"<{n}f", data, o + 4)
        o += 4 + 4 * n
        n = _U32.unpack_from(data, o)[0]
        buttons = struct.unpack_from(f"<{n}i", data, o + 4)
    except struct.error as exc:
        raise ValueError(f"truncated Joy: {exc}") from None
    return sec * NS_PER_S + nsec, axes, buttons
