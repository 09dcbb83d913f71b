"""situation_node and tactics_node: the decision gate, start-up failures, and a real DDS graph.

The graph test runs simulator_node (lockstep) + situation_node + tactics_node for ``/red`` as
subprocesses in an isolated graph (own ``ROS_DOMAIN_ID``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=
LOCALHOST``); the test node flies red with a neutral stick, answering each state only once the
setpoint stamped like it has arrived (as actor_node does), so every step must flow through the
whole chain. The tests fit their own network on expert-labelled synthetic situations
(independent of the shipped one, which test_tactics_core.py checks).
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from conftest import allocate_domain
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from sensor_msgs.msg import JointState, Joy

from bvr_nodes.core.sensing.situation import Situation, assess
from bvr_nodes.core.tactics import bayes, expert
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES, Setpoint
from bvr_nodes.core.tactics.tactics import Tactician
from bvr_nodes.nodes import convert, share_path
from bvr_nodes.nodes.qos import CHAIN_QOS, CONTROL_QOS, STATE_QOS

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BIN = Path(sys.executable).parent
DOMAIN_ID = allocate_domain()
SIM_TIME_S = 8.0  # 40 steps, 41 states
STEP = convert.STEP_NS
NEUTRAL_AXES = [0.0, 0.0, 0.0, 0.7]  # aileron, elevator, rudder, throttle


# The DecisionGate itself is tested in test_tactics_core.py (it lives in the core now).


# --- helpers ---------------------------------------------------------------------------------

def _env() -> dict[str, str]:
    return {**os.environ, "ROS_DOMAIN_ID": str(DOMAIN_ID),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1"}


def _start(exe: str, *ros_args: str, ns: str | None = None) -> subprocess.Popen[str]:
    args = [str(BIN / exe), "--ros-args", *ros_args]
    if ns is not None:
        args += ["-r", f"__ns:={ns}"]
    return subprocess.Popen(args, env=_env(), text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)


def _stop(proc: subprocess.Popen[str]) -> str:
    """SIGINT, then kill if it lingers; returns what it printed."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=10.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate(timeout=10.0)
    return out


@pytest.fixture(scope="module")
def network(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A tactic network fitted on expert-labelled synthetic situations, saved as BIF."""
    rng = np.random.default_rng(5)
    sits = [expert.synthetic_situation(rng) for _ in range(3000)]
    selector = bayes.TacticSelector.fit(bayes.evidence_rows(sits),
                                        [expert.choose(s).value for s in sits], seed=0)
    return selector.save(tmp_path_factory.mktemp("net") / "tactics")["bif"]


# --- start-up failures -----------------------------------------------------------------------

@pytest.mark.parametrize(("exe", "ros_args", "parameter"), [
    ("tactics_node", ["-p", "policy:=bayes", "-p", "network_path:=/nonexistent/tactics.bif"],
     "network_path"),
    ("tactics_node", ["-p", "policy:=fuzzy"], "policy"),
    ("tactics_node", ["-p", "policy:=expert", "-p", "hysteresis:=1.5"], "hysteresis"),
    ("tactics_node", ["-p", "policy:=disciplined", "-p", "area_radius_m:=10.0"],
     "area_radius_m"),
])
def test_bad_parameter_fails_at_start_naming_it(exe: str, ros_args: list[str],
                                                parameter: str) -> None:
    proc = subprocess.run([str(BIN / exe), "--ros-args", *ros_args], check=False, env=_env(),
                          text=True, capture_output=True, timeout=50)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{exe}: parameter {parameter}:"), proc.stderr


def test_bad_maneuver_config_fails_at_start_naming_it(tmp_path: Path) -> None:
    cfg = tmp_path / "maneuvers.yaml"
    cfg.write_text("tail_escape: {altitude_m: 6000.0, speed_mps: 300.0, row: 0.0}\n"
                   "s_amplitud_rad: 0.5\n", encoding="utf-8")
    proc = subprocess.run([str(BIN / "tactics_node"), "--ros-args", "-p", "policy:=expert",
                           "-p", f"maneuver_config:={cfg}"],
                          check=False, env=_env(), text=True, capture_output=True, timeout=50)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.startswith("tactics_node: parameter maneuver_config:"), proc.stderr
    assert "s_amplitud_rad" in proc.stderr


# --- the graph -------------------------------------------------------------------------------

class RedPilot(Node):
    """Flies red with a neutral stick; answers state k once setpoint k is in (or after 3 s)."""

    def __init__(self, context: Context) -> None:
        super().__init__("red_test_pilot", context=context)
        self.states: dict[int, JointState] = {}
        self.sensors: dict[int, JointState] = {}
        self.situations: dict[int, JointState] = {}
        self.setpoints: dict[int, JointState] = {}
        self.tactics: dict[int, JointState] = {}
        self.order: dict[str, list[int]] = {"state": [], "setpoint": [], "tactic": []}
        self.pending: dict[int, float] = {}
        self.late = 0
        self.control: Publisher | None = None
        self.create_subscription(JointState, "/red/state", self.on_state, STATE_QOS)
        self.create_subscription(JointState, "/red/sensors", self._keep(self.sensors), STATE_QOS)
        self.create_subscription(JointState, "/red/situation", self._keep(self.situations),
                                 CHAIN_QOS)
        self.create_subscription(JointState, "/red/setpoint", self.on_setpoint, CHAIN_QOS)
        self.create_subscription(JointState, "/red/tactic", self.on_tactic, CHAIN_QOS)
        self.create_timer(0.1, self.on_timer)

    def _keep(self, store: dict) -> Callable[[JointState], None]:
        return lambda msg: store.__setitem__(convert.time_to_ns(msg.header.stamp), msg)

    def on_state(self, msg: JointState) -> None:
        k = convert.time_to_ns(msg.header.stamp)
        self.states[k] = msg
        self.order["state"].append(k)
        if k in self.setpoints:
            self._answer(k)
        else:
            self.pending[k] = time.monotonic()

    def on_setpoint(self, msg: JointState) -> None:
        k = convert.time_to_ns(msg.header.stamp)
        self.setpoints[k] = msg
        self.order["setpoint"].append(k)
        if k in self.pending:
            self._answer(k)

    def on_tactic(self, msg: JointState) -> None:
        k = convert.time_to_ns(msg.header.stamp)
        self.tactics[k] = msg
        self.order["tactic"].append(k)

    def on_timer(self) -> None:
        for k, t0 in list(self.pending.items()):
            if time.monotonic() - t0 > 3.0:
                self.late += 1
                self._answer(k)

    def _answer(self, k: int) -> None:
        self.pending.pop(k, None)
        if self.control is not None:
            joy = Joy(axes=NEUTRAL_AXES, buttons=[0])
            convert.ns_to_time(k, joy.header.stamp)
            self.control.publish(joy)


def _spin_until(executor: SingleThreadedExecutor, done: Callable[[], bool],
                timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done():
        executor.spin_once(timeout_sec=0.05)
    return done()


def _publishers(node: Node, topic: str) -> set[str]:
    return {i.node_name for i in node.get_publishers_info_by_topic(topic)}


def _subscribers(node: Node, topic: str) -> set[str]:
    return {i.node_name for i in node.get_subscriptions_info_by_topic(topic)}


@pytest.fixture
def pilot(monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[RedPilot, SingleThreadedExecutor]]:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN_ID)
    node = RedPilot(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def _short_scenario(tmp_path: Path) -> Path:
    """The default scenario, cut to SIM_TIME_S, with blue not waited for (``ai: false``)."""
    data = yaml.safe_load(share_path("config", "scenario_default.yaml").read_text("utf-8"))
    data["max_time_s"] = SIM_TIME_S
    data["mode"] = "lockstep"
    for ac in data["aircraft"]:
        ac["ai"] = ac["name"] == "red"
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


@pytest.mark.parametrize("policy", ["bayes", "expert", "disciplined"])
def test_graph_setpoints_stamped_like_the_states(tmp_path: Path, network: Path, pilot,
                                                 policy: str) -> None:
    node, executor = pilot
    scenario = _short_scenario(tmp_path)
    procs = {
        "situation": _start("situation_node", ns="/red"),
        "tactics": _start("tactics_node", "-p", f"policy:={policy}",
                          "-p", f"network_path:={network}", ns="/red"),
        "simulator": _start("simulator_node", "-p", f"scenario:={scenario}",
                            "-p", "startup_timeout_s:=40.0",
                            "-p", "wait_for_nodes:=situation_node,tactics_node"),
    }
    outs: dict[str, str] = {}
    try:
        def ready() -> bool:
            return ("simulator_node" in _publishers(node, "/red/state")
                    and "simulator_node" in _publishers(node, "/red/sensors")
                    and "situation_node" in _subscribers(node, "/red/state")
                    and "situation_node" in _subscribers(node, "/red/sensors")
                    and "tactics_node" in _subscribers(node, "/red/situation")
                    and "tactics_node" in _publishers(node, "/red/setpoint"))

        assert _spin_until(executor, ready, 40.0), "the graph never came up"
        _spin_until(executor, lambda: False, 1.0)  # let the others match each other too
        # Only now may the simulator start: it waits for a publisher on /red/control.
        node.control = node.create_publisher(Joy, "/red/control", CONTROL_QOS)
        assert _spin_until(executor, lambda: procs["simulator"].poll() is not None, 45.0), \
            "the simulator did not finish"
        n_states = round(SIM_TIME_S * convert.NS_PER_S / STEP) + 1
        _spin_until(executor, lambda: len(node.setpoints) >= n_states
                    and len(node.tactics) >= n_states, 5.0)
        for name in ("situation", "tactics"):
            assert procs[name].poll() is None, f"{name}_node died"
    finally:
        for name, proc in procs.items():
            outs[name] = _stop(proc)
    log = "\n".join(f"--- {k}\n{v[-3000:]}" for k, v in outs.items())
    assert procs["simulator"].returncode == 0, log
    assert procs["situation"].returncode == 0 and procs["tactics"].returncode == 0, log

    # Every state answered by exactly one setpoint and one posterior, stamped exactly like it.
    states = node.order["state"]
    assert states == [k * STEP for k in range(n_states)], log
    assert node.order["setpoint"] == states, log
    assert node.order["tactic"] == states, log
    assert node.late == 0, log
    for k in states:
        sp = node.setpoints[k]
        assert tuple(sp.name) == Setpoint.field_names()
        assert all(math.isfinite(v) for v in sp.position), (k, list(sp.position))
        tactic = node.tactics[k]
        assert tuple(tactic.name) == MANEUVER_NAMES
        assert all(0.0 <= p <= 1.0 for p in tactic.position)
        assert math.fsum(tactic.position) == pytest.approx(1.0, abs=1e-9)
        if policy != "bayes":  # rules: a one-hot posterior
            assert sorted(tactic.position) == [0.0] * 5 + [1.0]

    # situation_node is conversion + core: the same assess() on what the aircraft heard.
    assert sorted(node.situations) == states, log
    for k in states:
        report = convert.joint_state_to_sensor_report(node.sensors[k])
        want = assess(convert.joint_state_to_state(node.states[k]), report)
        got = node.situations[k]
        assert tuple(got.name) == Situation.field_names()
        bad = [(n, g, w) for n, g, w in zip(got.name, got.position, want.as_floats())
               if not _same(g, w)]
        assert not bad, (k, bad)

    if policy == "disciplined":
        # tactics_node is conversion + core too: a core tactician replaying the situations
        # flies the same setpoints (the doctrine's memory included).
        core = Tactician(policy)
        for k in states:
            sit = Situation.from_floats(node.situations[k].name, node.situations[k].position)
            want = core.decide(sit, k).setpoint.as_floats()
            got = list(node.setpoints[k].position)
            assert all(_same(g, w) for g, w in zip(got, want)), (k, got, want)
