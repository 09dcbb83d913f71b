"""simulator_node over real DDS: lockstep timing, bad input, start-up failures, realtime watchdog.

The node runs as its console script (a subprocess) in an isolated domain (``conftest``); a test
node in this process plays every aircraft's controller, answering each state with a Joy
stamped like it, exactly as actor_node does.
"""

from __future__ import annotations

import json
import math
import re
import time
from pathlib import Path

import pytest
import yaml
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.nodes import convert, qos, share_path

pytestmark = [pytest.mark.graph, pytest.mark.slow]

NAMES = ("red", "blue")
NEUTRAL = [0.0, 0.0, 0.0, 0.6]
STEPS = 10  # 2 s of sim time
STEP = convert.STEP_NS
#: These tests fly the aircraft from this process: wait for no node, only the control topics.
NO_CHAIN = ("-p", "wait_for_nodes:=none")


def _scenario(tmp_path: Path, **overrides) -> Path:
    """The default scenario, shortened to STEPS steps, with ``overrides`` (None deletes)."""
    data = yaml.safe_load(share_path("config", "scenario_default.yaml").read_text())
    data.update(max_time_s=STEPS * 0.2, lockstep_timeout_s=5.0)
    for key, value in overrides.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class Pilot(Node):
    """Records what the simulator publishes and sends commands for every aircraft."""

    def __init__(self, context) -> None:
        super().__init__("test_pilot", context=context)
        self.clock: list[int] = []
        self.odom: dict[str, list[Odometry]] = {n: [] for n in NAMES}
        self.state: dict[str, list[JointState]] = {n: [] for n in NAMES}
        self.sensors: dict[str, list[JointState]] = {n: [] for n in NAMES}
        self.markers: list[MarkerArray] = []
        self.events: list[dict] = []
        self.pub = {n: self.create_publisher(Joy, f"/{n}/control", qos.CONTROL_QOS)
                    for n in NAMES}
        self.create_subscription(Clock, "/clock", lambda m: self.clock.append(
            convert.time_to_ns(m.clock)), qos.CLOCK_QOS)
        for n in NAMES:
            self.create_subscription(Odometry, f"/{n}/odom", self.odom[n].append, qos.STATE_QOS)
            self.create_subscription(JointState, f"/{n}/state", self.state[n].append,
                                     qos.STATE_QOS)
            self.create_subscription(JointState, f"/{n}/sensors", self.sensors[n].append,
                                     qos.STATE_QOS)
        self.create_subscription(MarkerArray, "/visualization/markers", self.markers.append,
                                 qos.MARKER_QOS)
        self.create_subscription(String, "/engagement/events",
                                 lambda m: self.events.append(json.loads(m.data)),
                                 qos.EVENTS_QOS)
        self.executor_ = SingleThreadedExecutor(context=context)
        self.executor_.add_node(self)

    def spin_until(self, done, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            self.executor_.spin_once(timeout_sec=0.02)
        return done()

    def state_ready(self, k: int) -> bool:
        """Clock and every aircraft's odom of step k have arrived."""
        return STEP * k in self.clock and all(
            any(convert.time_to_ns(o.header.stamp) == STEP * k for o in self.odom[n])
            for n in NAMES)

    def send(self, name: str, k: int, axes: list[float], stamp_ns: int | None = None) -> None:
        joy = Joy(axes=[float(a) for a in axes], buttons=[0])
        convert.ns_to_time(STEP * k if stamp_ns is None else stamp_ns, joy.header.stamp)
        self.pub[name].publish(joy)

    def end(self) -> dict | None:
        return next((e for e in self.events if e["kind"] == "end"), None)

    def close(self) -> None:
        self.executor_.shutdown()
        self.destroy_node()


@pytest.fixture
def pilot(ros_context):
    node = Pilot(ros_context)
    yield node
    node.close()


def _finite(o: Odometry) -> bool:
    p, q = o.pose.pose.position, o.pose.pose.orientation
    t = o.twist.twist
    return all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w, t.linear.x,
                                          t.linear.y, t.linear.z, t.angular.x, t.angular.y,
                                          t.angular.z))


def _fly(pilot: Pilot, sim, axes_at=lambda name, k: NEUTRAL, hold_step: int | None = None,
         extra=None) -> None:
    """Answer every step of the run; at ``hold_step`` first check that the sim waits."""
    for k in range(STEPS):
        assert pilot.spin_until(lambda k=k: pilot.state_ready(k), 20.0), \
            f"no state for step {k}; sim stderr: {sim.stderr()[-2000:]}"
        if k == hold_step:
            pilot.spin_until(lambda: False, 0.5)  # no command: lockstep must not advance
            assert max(pilot.clock) == STEP * k
        if extra is not None:
            extra(pilot, k)
        for n in NAMES:
            pilot.send(n, k, axes_at(n, k))
    assert pilot.spin_until(lambda: pilot.end() is not None, 20.0), sim.stderr()[-2000:]
    assert sim.wait(20.0) == 0, sim.stderr()[-2000:]


def test_lockstep_advances_exactly_one_step_per_command(tmp_path, start_node, pilot) -> None:
    sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path)}", *NO_CHAIN)
    _fly(pilot, sim, hold_step=3)

    expected = [STEP * k for k in range(STEPS + 1)]
    assert pilot.clock == expected  # /clock: +0.2 s exactly per command, nothing skipped
    for n in NAMES:  # every aircraft's odom and state each step, stamped like /clock
        # An unanswered state is sent again after RESEND_S (here at the held step): dedupe.
        # Odom is not resent: no controller flies from it.
        odom = [convert.time_to_ns(o.header.stamp) for o in pilot.odom[n]]
        assert odom == expected
        state = [convert.time_to_ns(s.header.stamp) for s in pilot.state[n]]
        assert list(dict.fromkeys(state)) == expected
        assert len(state) == len(expected) + pilot.end()["stats"][f"{n}/resent"]
        assert all(_finite(o) for o in pilot.odom[n])
        assert pilot.odom[n][0].header.frame_id == "map"
        assert pilot.odom[n][0].child_frame_id == f"{n}/base_link"
        first = convert.joint_state_to_state(pilot.state[n][0])
        assert first.altitude_m == pytest.approx(9000.0, abs=1.0)
        assert len({convert.time_to_ns(m.header.stamp) for m in pilot.sensors[n]}) == STEPS + 1
        assert tuple(pilot.sensors[n][0].name) == SensorReport.field_names()
    red, blue = (convert.odom_to_state(pilot.odom[n][0]) for n in NAMES)
    assert blue.east_m - red.east_m == pytest.approx(60_000.0, rel=0.01)
    assert red.heading_rad == pytest.approx(math.pi / 2, abs=1e-3)  # red flies east

    assert pilot.events[0]["kind"] == "start"
    end = pilot.end()
    assert end["stats"]["steps"] == STEPS
    # No fault counters; "resent" counts the held step's state sent again (expected).
    assert all(v == 0 for k, v in end["stats"].items() if "/" in k and "resent" not in k), \
        end["stats"]
    shown = {m.ns for array in pilot.markers for m in array.markers}
    assert {"aircraft", "labels"} <= shown


def test_bad_commands_are_rejected_counted_and_the_sim_stays_finite(tmp_path, start_node,
                                                                    pilot) -> None:
    bad = {2: [math.nan, 0.0, 0.0, 0.6], 3: [0.0, 0.0, 0.0, math.inf], 4: [0.0, 0.0, 0.6],
           5: [5.0, 0.0, 0.0, 0.6]}  # NaN, inf, 3 axes: rejected; 5.0: clamped to 1.0

    def stale_first(p: Pilot, k: int) -> None:
        if k == 6:  # a late answer to an old state is ignored, not applied
            p.send("red", k, [1.0, 1.0, 0.0, 1.0], stamp_ns=STEP * (k - 1))

    sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path)}", *NO_CHAIN)
    _fly(pilot, sim, axes_at=lambda n, k: bad.get(k, NEUTRAL) if n == "red" else NEUTRAL,
         extra=stale_first)

    assert pilot.clock == [STEP * k for k in range(STEPS + 1)]
    assert all(_finite(o) for n in NAMES for o in pilot.odom[n])
    stats = pilot.end()["stats"]
    assert (stats["red/rejected"], stats["red/clamped"], stats["red/stale"]) == (3, 1, 1)
    assert stats["blue/rejected"] == stats["blue/clamped"] == 0
    assert stats["red/timeouts"] == stats["blue/timeouts"] == 0  # a rejected Joy still answers
    log = sim.stderr() + sim.stdout()
    assert "not finite" in log and "expected 4 axes" in log


def test_a_missing_command_times_out_is_counted_and_never_hangs(tmp_path, start_node,
                                                                pilot) -> None:
    sim = start_node("simulator_node", "-p",
                     f"scenario:={_scenario(tmp_path, lockstep_timeout_s=0.2)}", *NO_CHAIN)
    for k in range(STEPS):  # only red answers; blue's controller is connected but silent
        assert pilot.spin_until(lambda k=k: pilot.state_ready(k), 20.0), sim.stderr()[-2000:]
        pilot.send("red", k, NEUTRAL)
    assert pilot.spin_until(lambda: pilot.end() is not None, 20.0), sim.stderr()[-2000:]
    assert sim.wait(20.0) == 0
    stats = pilot.end()["stats"]
    assert stats["blue/timeouts"] == STEPS  # (red's answers may be late on a busy machine)
    assert pilot.clock == [STEP * k for k in range(STEPS + 1)]
    assert "no command from ['blue']" in sim.stderr() + sim.stdout()
    # Each time-out is an event an observer (bvr-engage) can act on: who, and for how long.
    stalls = [e for e in pilot.events if e["kind"] == "lockstep_timeout"]
    assert len(stalls) == STEPS and all(e["aircraft"] == ["blue"] for e in stalls)
    stalled = [e["stalled_s"]["blue"] for e in stalls]
    assert stalled == sorted(stalled) and stalled[-1] >= STEPS * 0.2


def test_seed_round_id_and_the_outcome_line(tmp_path, start_node, pilot) -> None:
    """The launch file's ``seed:=`` reaches the engagement; every event names its round; the
    last line names the result (issue 28: it said only ``max_time: 10 steps``)."""
    sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path, seed=1)}",
                     "-p", "seed:=7", "-p", "round_id:=r0und", *NO_CHAIN)
    _fly(pilot, sim)
    start = pilot.events[0]
    assert start["kind"] == "start" and start["seed"] == 7
    assert all(e["round"] == "r0und" for e in pilot.events)
    line = next(x for x in (sim.stderr() + sim.stdout()).splitlines() if "max_time:" in x)
    assert "red draw" in line and "blue draw" in line, line


@pytest.mark.parametrize(("change", "key"), [
    ({"aircraft": [{"name": "red", "model": "no_such_jet", "lat_deg": 30.0, "lon_deg": 120.0,
                    "altitude_m": 9000.0, "heading_deg": 0.0, "speed_mps": 300.0}]},
     "aircraft[0].model"),
    ({"lockstep_timeout_s": 999.0}, "lockstep_timeout_s"),
    ({"max_time_s": None, "mdoe": "lockstep"}, "mdoe"),
])
def test_bad_scenario_exits_non_zero_naming_the_key(tmp_path, start_node, change,
                                                    key) -> None:
    sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path, **change)}",
                     *NO_CHAIN)
    assert sim.wait(60.0) != 0
    err = sim.stderr()
    assert key in err and "Traceback" not in err, err


def test_missing_key_and_bad_parameter_exit_non_zero_naming_them(tmp_path, start_node) -> None:
    data = yaml.safe_load(share_path("config", "scenario_default.yaml").read_text())
    del data["aircraft"][1]["speed_mps"]
    path = tmp_path / "missing.yaml"
    path.write_text(yaml.safe_dump(data))
    missing = start_node("simulator_node", "-p", f"scenario:={path}")
    bad_mode = start_node("simulator_node", "-p", "mode:=fast")
    bad_count = start_node("simulator_node", "-p", "event_subscribers:=-1")
    for proc, key in ((missing, "aircraft[1].speed_mps"), (bad_mode, "parameter mode"),
                      (bad_count, "parameter event_subscribers")):
        assert proc.wait(60.0) != 0
        err = proc.stderr()
        assert key in err and "Traceback" not in err, err
        assert len(err.strip().splitlines()) == 1, err  # one clear line, no traceback spam


def test_realtime_watchdog_flies_the_safe_command(tmp_path, start_node) -> None:
    path = _scenario(tmp_path, mode="realtime", realtime_factor=10.0, command_timeout_s=0.05)
    sim = start_node("simulator_node", "-p", f"scenario:={path}", *NO_CHAIN)
    assert sim.wait(60.0) == 0, sim.stderr()
    counters = re.findall(r"(\w+): rejected \d+, clamped \d+, timeouts \d+, stale \d+, "
                          r"watchdog (\d+)", sim.stderr() + sim.stdout())
    assert {name for name, _ in counters} == set(NAMES)
    assert all(int(n) > 0 for _, n in counters)  # nobody commanded: safe command flown


def test_parameters_show_the_values_in_effect_and_stay_read_only(tmp_path, start_node,
                                                                 pilot) -> None:
    """``ros2 param get/dump`` must show the scenario file and mode in use, not ``''``."""
    from rcl_interfaces.msg import Parameter as ParameterMsg
    from rcl_interfaces.msg import ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters

    sim = start_node("simulator_node", "-p", "startup_timeout_s:=30.0", *NO_CHAIN)
    get = pilot.create_client(GetParameters, "/simulator_node/get_parameters")
    put = pilot.create_client(SetParameters, "/simulator_node/set_parameters")
    assert pilot.spin_until(lambda: get.service_is_ready() and put.service_is_ready(), 30.0), \
        sim.stderr()[-2000:]
    future = get.call_async(GetParameters.Request(names=["scenario", "mode", "wait_for_nodes"]))
    assert pilot.spin_until(future.done, 20.0)
    scenario, mode, wait_for = (v.string_value for v in future.result().values)
    assert scenario == str(share_path("config", "scenario_default.yaml"))
    assert mode == "lockstep" and wait_for == "none"
    future = put.call_async(SetParameters.Request(parameters=[ParameterMsg(
        name="mode", value=ParameterValue(type=4, string_value="realtime"))]))
    assert pilot.spin_until(future.done, 20.0)
    assert not future.result().results[0].successful


def test_expand_wait_for() -> None:
    from bvr_nodes.nodes.simulator_node import expand_wait_for

    assert expand_wait_for("auto", ["red"]) == ["/red/situation_node", "/red/tactics_node",
                                                "/red/actor_node"]
    assert expand_wait_for("actor_node, /x/y", ["red", "blue"]) == [
        "/red/actor_node", "/blue/actor_node", "/x/y"]
    assert expand_wait_for("none", ["red"]) == expand_wait_for("", ["red"]) == []


def test_pace_holds_lockstep_to_a_multiple_of_real_time(tmp_path, start_node, pilot) -> None:
    """``pace:=20.0``: a 10 s round takes at least 0.5 s of wall time; sim time never runs ahead
    of 20 times the wall time since step 0."""
    steps = 50
    sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path, max_time_s=10.0)}",
                     "-p", "pace:=20.0", *NO_CHAIN)
    arrived: dict[int, float] = {}
    for k in range(steps):
        assert pilot.spin_until(lambda k=k: pilot.state_ready(k), 20.0), sim.stderr()[-2000:]
        arrived[k] = time.monotonic()
        for n in NAMES:
            pilot.send(n, k, NEUTRAL)
    assert pilot.spin_until(lambda: pilot.end() is not None, 20.0), sim.stderr()[-2000:]
    assert sim.wait(20.0) == 0, sim.stderr()[-2000:]
    stats = pilot.end()["stats"]
    assert stats["steps"] == steps and stats["wall_time_s"] >= 0.5, stats
    assert stats["real_time_factor"] <= 20.0 + 1e-6, stats
    # Seen from here too: step k arrives no earlier than k * 0.01 s after step 0 (less the
    # delivery delay of step 0, which this side cannot see: 50 ms of slack).
    assert all(t - arrived[0] >= k * 0.2 / 20.0 - 0.05 for k, t in arrived.items())


def test_a_signal_in_a_nodes_teardown_is_ignored() -> None:
    """Every node's teardown starts with ``ignore_exit_signals``: the orchestrator's SIGINT to
    a simulator still tearing down after its end event must not raise in ``destroy_node``.
    In a child process, so that this one keeps its handlers."""
    import subprocess
    import sys

    code = ("import os, signal, time\n"
            "from bvr_nodes.nodes import ignore_exit_signals\n"
            "ignore_exit_signals()\n"
            "os.kill(os.getpid(), signal.SIGINT); os.kill(os.getpid(), signal.SIGTERM)\n"
            "time.sleep(0.1)\n"
            "print('torn down')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 0 and done.stdout.strip() == "torn down", done.stderr
    without = subprocess.run([sys.executable, "-c", code.replace("ignore_exit_signals()\n", "")],
                             capture_output=True, text=True, timeout=60, check=False)
    assert without.returncode != 0  # the same signals end a process that does not ignore them
