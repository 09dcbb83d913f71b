"""actor_node + simulator_node in lockstep over real DDS: commands per state, a held heading change."""

import json
import math
import os
import subprocess
import sys
import time

import pytest
import rclpy
import yaml
from conftest import allocate_domain
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String

from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.tactics.maneuvers import Setpoint
from bvr_nodes.models import default_actor_path
from bvr_nodes.nodes import convert
from bvr_nodes.nodes.qos import CHAIN_QOS, CONTROL_QOS, EVENTS_QOS, STATE_QOS

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BIN = os.path.dirname(sys.executable)
DOMAIN_ID = allocate_domain()


def _scenario(tmp_path, max_time_s):
    data = {"origin_lat_deg": 30.0, "origin_lon_deg": 120.0, "seed": 0, "mode": "lockstep",
            "max_time_s": max_time_s, "lockstep_timeout_s": 5.0,
            "aircraft": [{"name": "red", "coalition": "red", "lat_deg": 30.0, "lon_deg": 120.0,
                          "altitude_m": 6000.0, "heading_deg": 0.0, "speed_mps": 280.0}]}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _start(cmd):
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID)})


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()


@pytest.fixture
def ros():
    rclpy.init(domain_id=DOMAIN_ID)
    node = rclpy.create_node("actor_test")
    yield node
    node.destroy_node()
    rclpy.shutdown()


def _fly(ros, tmp_path, model, steps, target_heading_rad):
    """Run sim + actor for ``steps`` steps with one setpoint; return odom stamps, headings, joys."""
    scenario = _scenario(tmp_path, steps * 0.2)
    odoms, joys, events = [], [], []
    ros.create_subscription(Odometry, "/red/odom", odoms.append, STATE_QOS)
    ros.create_subscription(String, "/engagement/events", lambda m: events.append(
        json.loads(m.data)), EVENTS_QOS)
    ros.create_subscription(Joy, "/red/control", joys.append, CONTROL_QOS)
    sp_pub = ros.create_publisher(JointState, "/red/setpoint", CHAIN_QOS)
    sp = Setpoint(target_heading_rad, 6000.0, 280.0, 0.5)
    msg = convert.named_vector_to_joint_state(Setpoint.field_names(), sp.as_floats(), 0)
    procs = [_start([f"{BIN}/actor_node", "--ros-args", "-r", "__ns:=/red", "-p",
                     f"model_path:={model}", "-p", "sync_setpoint:=false"])]
    try:
        # The simulator starts as soon as the actor connects and runs 250 steps in well under
        # a second, so the setpoint must reach the actor first: sent once our writer has
        # matched the actor's reader, and acknowledged by it (discovery is asymmetric).
        deadline = time.monotonic() + 60
        while sp_pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(ros, timeout_sec=0.05)
        assert sp_pub.get_subscription_count() > 0, "actor_node never subscribed to /red/setpoint"
        sp_pub.publish(msg)
        assert sp_pub.wait_for_all_acked(Duration(seconds=30.0)), "setpoint never acknowledged"
        # event_subscribers: the run is over in well under a second; without the gate it can
        # end (and exit) before this node has matched its transient-local events publisher.
        procs.append(_start([f"{BIN}/simulator_node", "--ros-args", "-p",
                             f"scenario:={scenario}", "-p", "event_subscribers:=1",
                             "-p", "wait_for_nodes:=actor_node"]))
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and procs[1].poll() is None:
            rclpy.spin_once(ros, timeout_sec=0.05)
        for _ in range(20):
            rclpy.spin_once(ros, timeout_sec=0.05)
        assert procs[1].poll() == 0, procs[1].stdout.read()
    finally:
        _stop(procs)
    end = [e for e in events if e["kind"] == "end"]
    assert end, events
    return odoms, joys, end[0]["stats"]


def test_pid_actor_reaches_heading_change(ros, tmp_path):
    target = math.radians(90.0)
    odoms, _, stats = _fly(ros, tmp_path, "pid", 250, target)
    # The test node may join after the first few states; the sim must have run to the end.
    assert convert.time_to_ns(odoms[-1].header.stamp) == 250 * convert.STEP_NS
    # The simulator counts every state the actor failed to answer in time.
    assert stats["red/timeouts"] == 0, stats
    state = convert.odom_to_state(odoms[-1])
    err = abs(math.remainder(target - state.heading_rad, 2 * math.pi))
    assert err < math.radians(10.0), math.degrees(err)


@pytest.mark.skipif(not os.path.isfile(default_actor_path()), reason="no shipped actor")
def test_shipped_actor_answers_every_state(ros, tmp_path):
    # 250 steps, as the PID test: this process hears the simulator's end event only once its
    # participant has matched the simulator's, and a 50-step lockstep run can be over first.
    _, joys, stats = _fly(ros, tmp_path, default_actor_path(), 250, math.radians(30.0))
    assert stats["red/timeouts"] == 0, stats
    for j in joys:
        assert len(j.axes) == 4 and all(math.isfinite(a) for a in j.axes)


def _actor_harness(ros):
    """An actor_node (PID) with this node publishing its state and setpoints, hearing control."""
    joys = []
    ros.create_subscription(Joy, "/red/control", joys.append, CONTROL_QOS)
    state_pub = ros.create_publisher(JointState, "/red/state", STATE_QOS)
    sp_pub = ros.create_publisher(JointState, "/red/setpoint", CHAIN_QOS)
    proc = _start([f"{BIN}/actor_node", "--ros-args", "-r", "__ns:=/red", "-p",
                   "model_path:=pid"])
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (
            state_pub.get_subscription_count() and sp_pub.get_subscription_count()
            and ros.count_publishers("/red/control")):
        rclpy.spin_once(ros, timeout_sec=0.05)
    for _ in range(20):  # the actor's side of the match too (discovery is asymmetric)
        rclpy.spin_once(ros, timeout_sec=0.05)
    return proc, joys, state_pub, sp_pub


def _level_state(k):
    return AircraftState(
        time_s=0.2 * k, lat_rad=0.5236, lon_rad=2.0944, east_m=0.0, north_m=0.0, up_m=6000.0,
        altitude_m=6000.0, roll_rad=0.0, pitch_rad=0.0, heading_rad=0.0, u_mps=250.0,
        v_mps=0.0, w_mps=0.0, v_east_mps=0.0, v_north_mps=250.0, v_up_mps=0.0, p_radps=0.0,
        q_radps=0.0, r_radps=0.0, airspeed_mps=250.0, mach=0.8, load_factor_g=1.0,
        alpha_rad=0.03)



def test_a_resent_state_gets_the_same_answer_without_a_second_controller_step(ros):
    """The lockstep simulator sends an unanswered state again after 0.5 s; the PID autopilot's
    integrators must still step once per sim step (as in the in-process runner)."""
    state = _level_state(1)
    # Far from the state in altitude and speed: the integrators move on every step.
    sp = Setpoint(math.radians(45.0), 7000.0, 300.0, 0.5)
    proc, joys, state_pub, sp_pub = _actor_harness(ros)
    try:
        for k in (1, 2):  # the setpoints first: then every state is answered on arrival
            sp_pub.publish(convert.named_vector_to_joint_state(
                Setpoint.field_names(), sp.as_floats(), k * convert.STEP_NS))
        for _ in range(10):
            rclpy.spin_once(ros, timeout_sec=0.05)
        for k in (1, 1, 2):  # step 1, step 1 again (a resend), step 2
            state_pub.publish(convert.state_to_joint_state(state, k * convert.STEP_NS))
            n = len(joys) + 1
            deadline = time.monotonic() + 20
            while time.monotonic() < deadline and len(joys) < n:
                rclpy.spin_once(ros, timeout_sec=0.05)
    finally:
        _stop([proc])
    assert [convert.time_to_ns(j.header.stamp) // convert.STEP_NS for j in joys] == [1, 1, 2]
    assert list(joys[1].axes) == list(joys[0].axes)
    # The same state one step later: the integrators stepped once in between, not twice.
    pid = PidAutopilot()
    want = [pid.act(state, sp.heading_rad, sp.altitude_m, sp.speed_mps, sp.row)
            for _ in range(2)]
    for joy, cmd in zip((joys[0], joys[2]), want):
        assert list(joy.axes) == list(cmd.as_sent().as_tuple())


def _answer_time(ros, joys, state_pub, k, resend_every_s=None, limit_s=20.0):
    """Publish state k (again every ``resend_every_s``, as lockstep does); wall s to its answer."""
    n = len(joys)
    t0 = last = time.monotonic()
    state_pub.publish(convert.state_to_joint_state(_level_state(k), k * convert.STEP_NS))
    while time.monotonic() - t0 < limit_s and len(joys) == n:
        rclpy.spin_once(ros, timeout_sec=0.02)
        if resend_every_s and time.monotonic() - last > resend_every_s:
            last = time.monotonic()
            state_pub.publish(convert.state_to_joint_state(_level_state(k), k * convert.STEP_NS))
    assert len(joys) > n, f"state {k} never answered"
    assert convert.time_to_ns(joys[n].header.stamp) == k * convert.STEP_NS
    return time.monotonic() - t0


def test_a_hand_made_setpoint_never_stalls_the_actor(ros):
    """``ros2 topic pub --once <ac>/setpoint`` with a stamp no state has: flown at once, and
    the states after it are answered without a wait (issue 13, item 2)."""
    proc, joys, state_pub, sp_pub = _actor_harness(ros)
    try:
        assert _answer_time(ros, joys, state_pub, 1) < 0.4  # no setpoint yet: answered at once
        sp = Setpoint(math.radians(90.0), 6500.0, 260.0, 0.5)
        sp_pub.publish(convert.named_vector_to_joint_state(Setpoint.field_names(),
                                                           sp.as_floats(), 123_456_789))
        for _ in range(10):
            rclpy.spin_once(ros, timeout_sec=0.05)
        waits = [_answer_time(ros, joys, state_pub, k, resend_every_s=0.4) for k in range(2, 8)]
    finally:
        _stop([proc])
    assert max(waits) < 0.4, waits  # below the 0.5 s setpoint timeout: nobody waited
    # The hand-made setpoint is what the actor flies (a right turn: positive aileron).
    assert joys[-1].axes[0] > 0.0, list(joys[-1].axes)


def test_a_synchronised_stream_that_stops_costs_one_timeout_even_with_resends(ros):
    """Setpoints stamped like the states, then none: the first state waits the 0.5 s timeout
    (lockstep resends it every 0.4 s, which must not restart the wait), the next do not."""
    proc, joys, state_pub, sp_pub = _actor_harness(ros)
    try:
        _answer_time(ros, joys, state_pub, 1)
        sp = Setpoint(math.radians(45.0), 6000.0, 250.0, 0.5)
        sp_pub.publish(convert.named_vector_to_joint_state(Setpoint.field_names(),
                                                           sp.as_floats(), convert.STEP_NS))
        for _ in range(10):
            rclpy.spin_once(ros, timeout_sec=0.05)
        first = _answer_time(ros, joys, state_pub, 2, resend_every_s=0.4)
        later = [_answer_time(ros, joys, state_pub, k, resend_every_s=0.4) for k in (3, 4, 5)]
    finally:
        _stop([proc])
    assert 0.45 < first < 3.0, first
    assert max(later) < 0.4, later


def test_absurd_setpoints_are_clamped_to_the_envelope(ros):
    proc, joys, state_pub, sp_pub = _actor_harness(ros)
    try:
        sp = Setpoint(0.0, -1.0e9, -500.0, 1.0e9)
        sp_pub.publish(convert.named_vector_to_joint_state(Setpoint.field_names(),
                                                           sp.as_floats(), 999))
        for _ in range(10):
            rclpy.spin_once(ros, timeout_sec=0.05)
        _answer_time(ros, joys, state_pub, 1)
    finally:
        _stop([proc])
    log = proc.stdout.read()
    assert "altitude_m, speed_mps, row outside the flight envelope, clamped (1 so far)" in log, log
    clamped, moved = sp.clamped()
    assert moved == ["altitude_m", "speed_mps", "row"]
    want = PidAutopilot().act(_level_state(1), clamped.heading_rad, clamped.altitude_m,
                              clamped.speed_mps, clamped.row)
    assert list(joys[-1].axes) == list(want.as_sent().as_tuple())
