"""Message <-> dataclass conversion: round trips, known values, exact stamps, no ROS graph."""

from __future__ import annotations

import dataclasses
import math
import os

import pytest
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Joy

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.flight.aircraft import AircraftState, Command
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.core.simulation.world import World
from bvr_nodes.nodes import convert, share_path

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def world() -> World:
    w = World(load_scenario(share_path("config", "scenario_default.yaml")))
    for _ in range(5):  # a turning, climbing state: every field non-trivial
        w.step({"red": Command(aileron=0.4, elevator=0.3, throttle=0.9)})
    return w


@pytest.fixture(scope="module")
def state(world: World) -> AircraftState:
    return world.states["red"]


# --- time ------------------------------------------------------------------------------------

def test_step_stamps_are_exact_integer_nanoseconds() -> None:
    assert convert.STEP_NS == 200_000_000
    for k in (0, 1, 4, 5, 3000, 179_999, 10**7):
        ns = convert.step_to_ns(k)
        t = convert.ns_to_time(ns)
        assert (t.sec, t.nanosec) == divmod(k * 200_000_000, 10**9)
        assert convert.time_to_ns(t) == ns
        # A float k * 0.2 s (the World's time_s) maps back to exactly the same stamp.
        assert convert.time_to_ns(convert.seconds_to_time(k * 0.2)) == ns
    assert all(convert.time_to_ns(convert.seconds_to_time(k * 0.2)) == k * convert.STEP_NS
               for k in range(0, 180_001, 7))


def test_time_seconds_round_trip_and_fill_in_place() -> None:
    t = Time()
    assert convert.ns_to_time(1_500_000_001, t) is t and (t.sec, t.nanosec) == (1, 500_000_001)
    assert convert.time_to_seconds(t) == pytest.approx(1.500000001, abs=1e-12)


# --- odometry --------------------------------------------------------------------------------

def test_state_to_odom_frames_and_known_values(state: AircraftState) -> None:
    msg = convert.state_to_odom(state, "red", convert.step_to_ns(5))
    assert (msg.header.frame_id, msg.child_frame_id) == ("map", "red/base_link")
    assert convert.time_to_ns(msg.header.stamp) == 1_000_000_000
    p = msg.pose.pose.position
    assert (p.x, p.y, p.z) == (state.east_m, state.north_m, state.up_m)
    q = msg.pose.pose.orientation
    expected = frames.euler_to_quaternion(*frames.aero_to_enu_attitude(
        state.roll_rad, state.pitch_rad, state.heading_rad))
    assert (q.x, q.y, q.z, q.w) == pytest.approx(expected, abs=1e-15)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    assert (lin.x, lin.y, lin.z) == (state.u_mps, -state.v_mps, -state.w_mps)  # FRD -> FLU
    assert (ang.x, ang.y, ang.z) == (state.p_radps, -state.q_radps, -state.r_radps)


def test_level_flight_east_gives_identity_roll_pitch_and_zero_yaw(state: AircraftState) -> None:
    level_east = dataclasses.replace(state, roll_rad=0.0, pitch_rad=0.0, heading_rad=math.pi / 2)
    q = convert.state_to_odom(level_east, "red", 0).pose.pose.orientation
    assert (q.x, q.y, q.z, q.w) == pytest.approx((0.0, 0.0, 0.0, 1.0), abs=1e-12)


def test_odom_round_trip(world: World, state: AircraftState) -> None:
    msg = convert.state_to_odom(state, "red", convert.step_to_ns(world.step_count))
    back = convert.odom_to_state(msg, world.plane)
    for f in ("east_m", "north_m", "up_m", "u_mps", "v_mps", "w_mps", "p_radps", "q_radps",
              "r_radps", "lat_rad", "lon_rad"):
        assert getattr(back, f) == pytest.approx(getattr(state, f), abs=1e-9), f
    for f in ("roll_rad", "pitch_rad"):
        assert getattr(back, f) == pytest.approx(getattr(state, f), abs=1e-9), f
    assert frames.wrap_pi(back.heading_rad - state.heading_rad) == pytest.approx(0.0, abs=1e-9)
    assert back.altitude_m == pytest.approx(state.altitude_m, abs=1e-3)
    assert back.time_s == pytest.approx(world.time_s, abs=1e-12)
    # Reconstructed from the body velocity and attitude: JSBSim's own ENU velocity (no wind).
    for f in ("v_east_mps", "v_north_mps", "v_up_mps"):
        assert getattr(back, f) == pytest.approx(getattr(state, f), abs=1e-6), f
    assert back.airspeed_mps == pytest.approx(state.airspeed_mps, abs=1e-6)
    assert back.alpha_rad == pytest.approx(state.alpha_rad, abs=1e-6)
    assert math.isnan(back.mach) and math.isnan(back.load_factor_g)  # not carried by Odometry
    assert math.isnan(convert.odom_to_state(msg).altitude_m)  # no plane: unknown


def test_state_joint_state_round_trip_is_exact(state: AircraftState) -> None:
    msg = convert.state_to_joint_state(state, 7)
    assert list(msg.name) == [f.name for f in dataclasses.fields(AircraftState)]
    assert convert.joint_state_to_state(msg) == state
    msg.name = list(msg.name)[:-1]
    msg.position = list(msg.position)[:-1]
    with pytest.raises(ValueError, match="missing"):
        convert.joint_state_to_state(msg)


# --- commands --------------------------------------------------------------------------------

def test_joy_to_command_valid_clamped_and_rejected() -> None:
    cmd, clamped = convert.joy_to_command(Joy(axes=[0.1, -0.2, 0.3, 0.7]))
    assert cmd.as_tuple() == pytest.approx((0.1, -0.2, 0.3, 0.7)) and not clamped
    cmd, clamped = convert.joy_to_command(Joy(axes=[5.0, -3.0, 0.0, 1.5]))
    assert cmd.as_tuple() == (1.0, -1.0, 0.0, 1.0) and clamped
    with pytest.raises(ValueError, match="aileron is not finite"):
        convert.joy_to_command(Joy(axes=[math.nan, 0.0, 0.0, 0.5]))
    with pytest.raises(ValueError, match="throttle is not finite"):
        convert.joy_to_command(Joy(axes=[0.0, 0.0, 0.0, math.inf]))
    with pytest.raises(ValueError, match="expected 4 axes"):
        convert.joy_to_command(Joy(axes=[0.0, 0.0, 0.5]))


def test_command_joy_round_trip_with_stamp_and_fire() -> None:
    cmd = Command(aileron=0.25, elevator=-0.5, rudder=0.125, throttle=0.75)
    joy = convert.command_to_joy(cmd, convert.step_to_ns(12), fire=True)
    assert convert.time_to_ns(joy.header.stamp) == convert.step_to_ns(12)
    assert convert.joy_to_command(joy) == (cmd, False)  # float32 axes: exact for these
    assert convert.joy_fire(joy)
    assert not convert.joy_fire(convert.command_to_joy(cmd, 0))
    assert not convert.joy_fire(Joy(axes=[0.0] * 4))  # no buttons: not pressed


def test_command_as_sent_is_what_the_simulator_gets_from_joy() -> None:
    # Command.as_sent is the runner's model of <ac>/control: float32 axes, then from_axes.
    for cmd in (Command(0.1, -0.2, 0.3, (0.0654 + 1.0) / 2.0), Command(1.5, -2.0, 0.0, 1.2)):
        got, _ = convert.joy_to_command(convert.command_to_joy(cmd, 0))
        assert cmd.as_sent() == got
    assert Command(0.1, 0.0, 0.0, 0.5).as_sent() != Command(0.1, 0.0, 0.0, 0.5)  # 0.1 rounds


# --- sensors and named vectors ---------------------------------------------------------------

def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def test_sensor_report_round_trip(world: World) -> None:
    for report in (SensorReport(), world.sensor_report("red"),
                   SensorReport(time_s=3.2, radar_track=True, target_east_m=1.5e4,
                                target_range_m=2.0e4, mwr_warning=True, missiles_left=3)):
        msg = convert.sensor_report_to_joint_state(report, convert.step_to_ns(16))
        assert tuple(msg.name) == SensorReport.field_names()
        back = convert.joint_state_to_sensor_report(msg)
        assert all(_same(x, y) for x, y in zip(back.as_floats(), report.as_floats()))
        assert type(back.radar_track) is bool and type(back.missiles_left) is int


def test_named_vector_round_trip_and_errors() -> None:
    values = {"heading_rad": 1.25, "altitude_m": 9000.0, "speed_mps": math.nan}
    msg = convert.dict_to_joint_state(values, 42, "map")
    assert convert.time_to_ns(msg.header.stamp) == 42 and msg.header.frame_id == "map"
    back = convert.joint_state_to_dict(msg)
    assert list(back) == list(values)
    assert all(_same(back[k], values[k]) for k in values)
    with pytest.raises(ValueError):
        convert.named_vector_to_joint_state(["a", "b"], [1.0], 0)
    with pytest.raises(ValueError):
        convert.joint_state_to_dict(JointState(name=["a"], position=[]))


# --- markers and pre-serialised messages -----------------------------------------------------

def test_markers_sit_on_the_aircraft(state: AircraftState) -> None:
    arrow, label = convert.aircraft_markers("red", 0, state, (1.0, 0.0, 0.0, 1.0), 5)
    odom = convert.state_to_odom(state, "red", 5)
    assert arrow.header.frame_id == "map" and arrow.ns == "aircraft"
    assert arrow.pose.position == odom.pose.pose.position
    assert arrow.pose.orientation == odom.pose.pose.orientation
    assert label.pose.position.z > arrow.pose.position.z and label.text.startswith("red ")
    delete = convert.delete_marker("missiles", 3, 5)
    assert (delete.ns, delete.id, delete.action) == ("missiles", 3, delete.DELETE)


def test_reused_markers_equal_new_ones(state: AircraftState, world: World) -> None:
    """The simulator moves one pair per aircraft: the result equals a freshly built pair."""
    pair = convert.aircraft_markers("red", 0, state, (1.0, 0.0, 0.0, 1.0), 5)
    other = world.states["blue"]
    moved = convert.update_aircraft_markers(pair, "red", other, (0.5, 0.5, 0.5, 0.6), 10)
    assert moved is pair
    assert pair == convert.aircraft_markers("red", 0, other, (0.5, 0.5, 0.5, 0.6), 10)


def test_pre_serialised_messages_decode_to_the_converted_ones(world: World) -> None:
    ns = convert.step_to_ns(987_654)
    for name in ("red", "blue"):
        state = world.states[name]
        encoder = convert.odom_encoder(name)
        for stamp in (0, ns):  # the buffer is reused: a second encode must fully overwrite
            odom = deserialize_message(convert.encode_odom(encoder, state, stamp), Odometry)
            assert odom == convert.state_to_odom(state, name, stamp)
        clock = deserialize_message(convert.clock_encoder().encode(ns), Clock)
        assert convert.time_to_ns(clock.clock) == ns
        assert convert.parse_clock(convert.clock_encoder().encode(ns)) == ns
        js = deserialize_message(convert.encode_state(convert.state_encoder(), state, ns),
                                 JointState)
        assert js == convert.state_to_joint_state(state, ns)
        report = world.sensor_report(name)
        js = deserialize_message(convert.encode_sensors(convert.sensors_encoder(), report, ns),
                                 JointState)
        expected = convert.sensor_report_to_joint_state(report, ns)
        assert list(js.name) == list(expected.name) and js.header == expected.header
        assert all(_same(a, b) for a, b in zip(js.position, expected.position))


def test_joint_state_fast_decode_equals_deserialize(world: World) -> None:
    """The raw-subscription fast path (nodes' ``raw=True``) reads exactly what rclpy would."""
    from rclpy.serialization import serialize_message

    state = world.states["red"]
    dec = convert.JointStateDecoder(convert.STATE_FIELDS)
    raw = convert.encode_state(convert.state_encoder(), state, 7 * convert.STEP_NS + 3)
    stamp, values = dec.decode(raw)
    assert stamp == 7 * convert.STEP_NS + 3
    assert AircraftState(*values) == convert.joint_state_to_state(
        deserialize_message(raw, JointState))
    # Python-serialised messages (garbage in the CDR padding), NaN, velocity present.
    names = ("a", "bb", "ccc", "dddd", "eeeee")
    msg = convert.named_vector_to_joint_state(names, [math.nan, -0.0, 1e300, -1.5, 2.0], 5, "x")
    msg.velocity = [1.0]
    stamp, frame, got_names, got = convert.parse_joint_state(serialize_message(msg))
    assert (stamp, frame, got_names) == (5, b"x", tuple(n.encode() for n in names))
    assert math.isnan(got[0]) and math.copysign(1.0, got[1]) < 0 and got[2:] == (1e300, -1.5, 2.0)
    # Other names, fewer names, garbage: no fast path (the node deserialises and names why).
    assert convert.JointStateDecoder(names[:4]).decode(serialize_message(msg)) is None
    assert dec.decode(serialize_message(msg)) is None
    assert dec.decode(b"\x00\x01\x00\x00\x01") is None


def test_pre_serialised_joy_decodes_to_command_to_joy() -> None:
    enc = convert.joy_encoder()
    for cmd, fire in ((Command(0.1, -0.7, 0.33, 0.9), True), (Command(-1.0, 1.0, 0.0, 0.0), False)):
        got = deserialize_message(convert.encode_joy(enc, cmd, 12 * convert.STEP_NS, fire), Joy)
        want = convert.command_to_joy(cmd, 12 * convert.STEP_NS, fire)
        assert list(got.axes) == list(want.axes) and list(got.buttons) == list(want.buttons)
        assert got.header == want.header


def test_parse_joy_equals_deserialize() -> None:
    """The simulator's raw take of ``<ac>/control``: the same stamp, axes and buttons."""
    from rclpy.serialization import serialize_message

    for frame, axes, buttons in (("", [0.1, -0.7, 0.33, 0.9], [1]), ("abc", [math.nan], []),
                                 ("ab", [], [0, 3]), ("", [math.inf, 2.5, -1.0, 0.0, 7.0], [])):
        msg = convert.command_to_joy(Command(), 31 * convert.STEP_NS)
        msg.header.frame_id, msg.axes, msg.buttons = frame, axes, buttons
        raw = serialize_message(msg)
        stamp, got_axes, got_buttons = convert.parse_joy(raw)
        back = deserialize_message(raw, Joy)
        assert stamp == 31 * convert.STEP_NS
        assert [repr(a) for a in got_axes] == [repr(a) for a in back.axes]
        assert list(got_buttons) == list(back.buttons)
    with pytest.raises(ValueError):
        convert.parse_joy(b"\x00\x01\x00\x00\x01")


def test_parse_clock_rejects_other_bytes() -> None:
    with pytest.raises(ValueError, match="Clock"):
        convert.parse_clock(b"\x00\x01\x00\x00\x01")
    with pytest.raises(ValueError, match="CDR"):
        convert.parse_clock(b"\x01\x00" + bytes(10))  # big-endian encapsulation


def test_every_encoder_puts_a_plain_publishers_bytes_on_the_wire(world: World,
                                                                  ros_domain: int) -> None:
    """Each pre-serialised encoder's bytes equal, byte for byte, what a plain rclpy publisher
    of the converted message sends over DDS, and rosbags' strict decoder reads them."""
    import time

    import rclpy
    from rosbags.typesys import Stores, get_typestore

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ts = get_typestore(Stores.ROS2_JAZZY)
    ns = convert.step_to_ns(4321)
    state = world.states["red"]
    report = world.sensor_report("red")
    cmd = Command(0.25, -0.5, 0.125, 0.75)
    names = ("heading_rad", "altitude_m", "speed_mps", "row", "fire")
    cases = [
        ("odom", Odometry, convert.encode_odom(convert.odom_encoder("red"), state, ns),
         convert.state_to_odom(state, "red", ns)),
        ("state", JointState, convert.encode_state(convert.state_encoder(), state, ns),
         convert.state_to_joint_state(state, ns)),
        ("sensors", JointState, convert.encode_sensors(convert.sensors_encoder(), report, ns),
         convert.sensor_report_to_joint_state(report, ns)),
        ("vector", JointState,
         convert.joint_state_encoder(names).encode(ns, [1.0, 2.0, 3.0, 0.5, 0.0]),
         convert.named_vector_to_joint_state(names, [1.0, 2.0, 3.0, 0.5, 0.0], ns)),
        ("joy", Joy, convert.encode_joy(convert.joy_encoder(), cmd, ns, True),
         convert.command_to_joy(cmd, ns, True)),
        ("clock", Clock, convert.clock_encoder().encode(ns), Clock(clock=convert.ns_to_time(ns))),
    ]
    assert isinstance(report, SensorReport)
    rclpy.init()
    try:
        node = rclpy.create_node("wire_test")
        got: dict[str, list[bytes]] = {}
        pubs = {}
        for topic, kind, _, _ in cases:
            got[topic] = []
            node.create_subscription(kind, f"/wire/{topic}", got[topic].append, 10, raw=True)
            pubs[topic] = node.create_publisher(kind, f"/wire/{topic}", 10)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not all(p.get_subscription_count()
                                                      for p in pubs.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        for topic, _, _, msg in cases:
            pubs[topic].publish(msg)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not all(got.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_node()
    finally:
        rclpy.shutdown()
    for topic, _kind, encoded, msg in cases:
        assert got[topic], f"{topic}: nothing received"
        assert bytes(got[topic][0]) == encoded, topic
        assert encoded == convert.exact_cdr(msg), topic
        ts.deserialize_cdr(encoded, convert.ros_type_name(msg))  # strict: raises on any excess


def test_odometry_says_ground_truth_in_its_covariances(state: AircraftState) -> None:
    for odom in (convert.state_to_odom(state, "red", 0),
                 deserialize_message(convert.encode_odom(convert.odom_encoder("red"), state, 0),
                                     Odometry)):
        for cov in (odom.pose.covariance, odom.twist.covariance):
            assert [cov[i] for i in range(0, 36, 7)] == [convert.GROUND_TRUTH_VARIANCE] * 6
            assert sum(1 for c in cov if c != 0.0) == 6
