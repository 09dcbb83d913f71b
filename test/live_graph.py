"""Shared pieces of the live-viewer graph tests (tacview_node, foxglove_node, teleop panel).

| name | what |
| --- | --- |
| :func:`node_command` | a node executable: its console script, or ``python -m bvr_nodes.nodes.<exe>`` where none is installed yet |
| :func:`start` | start a node executable as a :class:`conftest.NodeProcess` in a domain |
| :func:`scenario_file` | the default scenario at a chosen range, length and marker rate |
| :class:`ClockPilot` | answers every step of a lockstep simulator with a constant Joy per aircraft (on ``/clock``, or on each aircraft's state), records the states and events it hears |
| :func:`free_port` | a TCP port nobody listens on |
"""

from __future__ import annotations

import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable
from pathlib import Path

import yaml
from conftest import NodeProcess
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String

from bvr_nodes.nodes import convert, qos, share_path

NAMES = ("red", "blue")
NEUTRAL = (0.0, 0.0, 0.0, 0.6)
EARTH_RADIUS_M = 6378137.0


def node_command(exe: str) -> list[str]:
    """The command line of a node executable of this environment."""
    script = Path(sys.executable).with_name(exe)
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", f"bvr_nodes.nodes.{exe}"]


def start(exe: str, *ros_args: str, domain: int, log_dir: Path,
          env: dict[str, str] | None = None) -> NodeProcess:
    """Start ``exe --ros-args ros_args`` in ``domain`` (stdout/stderr to files in log_dir)."""
    full_env = {**os.environ, "ROS_DOMAIN_ID": str(domain),
                "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1",
                **(env or {})}
    return NodeProcess([*node_command(exe), "--ros-args", *ros_args], full_env, log_dir)


def scenario_file(path: Path, range_m: float = 25_000.0, max_time_s: float = 40.0,
                  aircraft: dict[str, dict] | None = None, **overrides) -> Path:
    """The shipped default scenario, head-on at ``range_m`` around the origin, ``max_time_s``
    long, with ``overrides`` (top-level keys) and ``aircraft`` (per name, aircraft keys)."""
    data = yaml.safe_load(share_path("config", "scenario_default.yaml").read_text())
    dlon = math.degrees(range_m / 2.0 / (EARTH_RADIUS_M * math.cos(math.radians(30.0))))
    lon0 = data["origin_lon_deg"]
    for ac, sign in zip(data["aircraft"], (-1.0, 1.0)):
        ac["lat_deg"] = data["origin_lat_deg"]
        ac["lon_deg"] = lon0 + sign * dlon
        ac.update((aircraft or {}).get(ac["name"], {}))
    data.update(max_time_s=max_time_s, lockstep_timeout_s=5.0, **overrides)
    path.write_text(yaml.safe_dump(data))
    return path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class ClockPilot(Node):
    """Flies every aircraft with a constant Joy, answering each ``/clock`` of the simulator
    (lockstep: the command is stamped like the step). ``buttons`` per aircraft (fire held).

    ``answer_states``: answer an aircraft only once its own ``<ac>/state`` of that step has
    arrived (the first copy). Lockstep then cannot step past a state this pilot missed: the
    simulator sends an unanswered state again (``RESEND_S``), so :attr:`states` holds every
    step however late this node's readers matched."""

    def __init__(self, context, buttons: dict[str, int] | None = None,
                 axes: dict[str, tuple[float, ...]] | None = None,
                 fly: tuple[str, ...] = NAMES, answer_states: bool = False) -> None:
        super().__init__("test_clock_pilot", context=context)
        self.buttons = {n: (buttons or {}).get(n, 0) for n in NAMES}
        self.axes = {n: (axes or {}).get(n, NEUTRAL) for n in NAMES}
        self.fly = fly
        self.answer_states = answer_states
        self.clock: list[int] = []
        self.states: dict[str, dict[int, JointState]] = {n: {} for n in NAMES}
        self.events: list[dict] = []
        self.on_step: Callable[[int], None] | None = None
        self.pub: dict[str, object] = {}
        self.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK_QOS)
        self.state_subs = {n: self.create_subscription(
            JointState, f"/{n}/state", lambda m, n=n: self._on_state(n, m), qos.STATE_QOS)
            for n in NAMES}
        self.create_subscription(String, "/engagement/events",
                                 lambda m: self.events.append(json.loads(m.data)),
                                 qos.EVENTS_QOS)
        self.executor_ = SingleThreadedExecutor(context=context)
        self.executor_.add_node(self)

    def take_off(self) -> None:
        """Create the control publishers: a lockstep simulator waits for them before step 0."""
        for n in self.fly:
            self.pub[n] = self.create_publisher(Joy, f"/{n}/control", qos.CONTROL_QOS)

    def _answer(self, n: str, stamp: int) -> None:
        joy = Joy(axes=[float(a) for a in self.axes[n]], buttons=[self.buttons[n]])
        convert.ns_to_time(stamp, joy.header.stamp)
        self.pub[n].publish(joy)

    def _on_state(self, n: str, msg: JointState) -> None:
        stamp = convert.time_to_ns(msg.header.stamp)
        if stamp in self.states[n]:
            return  # a copy the simulator sent again; answered already
        self.states[n][stamp] = msg
        if self.answer_states and n in self.pub:
            self._answer(n, stamp)

    def _on_clock(self, msg: Clock) -> None:
        stamp = convert.time_to_ns(msg.clock)
        self.clock.append(stamp)
        if not self.answer_states:
            for n in self.pub:
                self._answer(n, stamp)
        if self.on_step is not None:
            self.on_step(stamp)

    def spin_until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            self.executor_.spin_once(timeout_sec=0.01)
        return done()

    def subscribers(self, topic: str) -> int:
        return self.count_subscribers(topic)

    def states_matched(self) -> bool:
        """Whether this node's own state readers are matched to a publisher: the graph can list
        a subscription before the simulator's writer has matched it, and step 0 is then lost."""
        return all(sub.get_publisher_count() > 0 for sub in self.state_subs.values())

    def end(self) -> dict | None:
        return next((e for e in self.events if e.get("kind") == "end"), None)

    def close(self) -> None:
        self.executor_.shutdown()
        self.destroy_node()
