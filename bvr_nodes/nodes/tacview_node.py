"""tacview_node: a running engagement streamed live to Tacview (real-time telemetry, TCP).

The node is a Tacview real-time telemetry *host*: Tacview (File > Connect > Real-time
telemetry, address ``bind_address``, port ``port``) joins as a client and draws the round as
it is flown. The protocol, the ACMI lines and the per-client buffering are ROS-free, in
:mod:`bvr_nodes.live.tacview` (the ACMI lines, the same as the ``.acmi`` file export,
:mod:`bvr_nodes.analysis.acmi`) and :mod:`bvr_nodes.live.tacview_server` (the handshake and the
per-client buffering); this node only subscribes and feeds them. See
``docs/live_view.md``.

Why a node and not a simulator option: the simulator's step loop is the lockstep's critical
path (it bypasses the executor to keep ~100x real time, see ``simulator_node``). A viewer there
would put socket writes and text formatting on every step, and a stuck viewer on the round;
as a separate process it only adds one more reader of topics that are published anyway, and
it can be started, stopped or crash without touching the round.

Topics (absolute; ``<ac>`` is each aircraft of the scenario)

| topic | type | dir | used for |
| --- | --- | --- | --- |
| ``/<ac>/state`` | sensor_msgs/JointState | in | aircraft position and attitude (lat/lon, altitude, roll, pitch, heading) |
| ``/visualization/markers`` | visualization_msgs/MarkerArray | in | missile positions (namespace ``missiles``, at the marker rate) |
| ``/engagement/events`` | std_msgs/String (JSON) | in | launches (a missile's owner), hits / misses / crashes (removals), every event as an ACMI event |

Time: every ACMI frame is the ``header.stamp`` (sim time) of the messages in it, never the
node's clock, so ``use_sim_time`` is not needed. A frame is sent once a stamp two steps later
has arrived (a step's launch events carry the previous step's time: see
:class:`~bvr_nodes.live.tacview.LiveAcmi`), or after ``idle_flush_s`` of wall time without a
message (a paused or finished round).

Parameters (read at start-up; a bad value exits 2 naming it)

| name | default | meaning |
| --- | --- | --- |
| ``scenario`` | ``""`` | scenario YAML (aircraft names, coalitions, origin); empty = the package's ``config/scenario_default.yaml``; must be the simulator's |
| ``port`` | 42674 | TCP port (Tacview's default; 0 = any free port, logged) |
| ``bind_address`` | ``127.0.0.1`` | listen address; ``0.0.0.0`` to let other machines connect |
| ``password`` | ``""`` | empty: any client may join; else the client's hash must match (CRC-64 or CRC-32 of the UTF-16LE password, see the stream module) |
| ``host_name`` | ``bvr_nodes`` | the name sent in the handshake |
| ``reference_time`` | ``2026-01-01T00:00:00Z`` | ACMI ``ReferenceTime`` (UTC) of sim time 0, as in the file export |
| ``max_lag_bytes`` | 8388608 | a client with more unsent bytes than this (it stopped reading) is dropped |
| ``send_buffer_bytes`` | 0 | ``SO_SNDBUF`` of each client socket; 0 = the OS default (autotuned, MBs on loopback) |
| ``stall_timeout_s`` | 10.0 | a client whose socket accepts nothing for this long is dropped |
| ``idle_flush_s`` | 0.5 | wall seconds without a message after which the open frames are sent |

Threads: the ROS callbacks only update the stream and queue bytes; an accept thread and one
thread per client do the socket work, so no callback waits on a client. With no client
connected a message costs a decode and a few dictionary updates. Exit: 0 on SIGINT / SIGTERM,
2 on a bad parameter or a port in use.
"""

from __future__ import annotations

import json
import sys
import time

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from bvr_nodes.core.common.config import ConfigError, load_scenario
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.live.acmi_lines import DEFAULT_REFERENCE_TIME
from bvr_nodes.live.tacview import LiveAcmi
from bvr_nodes.live.tacview_server import DEFAULT_PORT, TelemetryServer
from bvr_nodes.nodes import convert, share_path, spin_node
from bvr_nodes.nodes.qos import EVENTS_QOS, MARKER_QOS, STATE_QOS


class TacviewNode(Node):
    """See module docstring."""

    def __init__(self) -> None:
        super().__init__("tacview_node")
        p = self._param
        scenario_path = p("scenario", "", "scenario YAML; empty = the package default")
        port = p("port", DEFAULT_PORT, "TCP port (0 = any free port)")
        bind = p("bind_address", "127.0.0.1", "listen address")
        password = p("password", "", "session password; empty = none")
        host_name = p("host_name", "bvr_nodes", "host name sent in the handshake")
        reference_time = p("reference_time", DEFAULT_REFERENCE_TIME, "ACMI ReferenceTime (UTC)")
        max_lag = p("max_lag_bytes", 8 << 20, "unsent bytes after which a client is dropped")
        sndbuf = p("send_buffer_bytes", 0, "SO_SNDBUF of client sockets; 0 = OS default")
        stall_s = p("stall_timeout_s", 10.0, "seconds a client may accept nothing")
        idle_s = p("idle_flush_s", 0.5, "wall seconds without a message before a flush")
        for name, value, ok in (("port", port, 0 <= port <= 65535),
                                ("max_lag_bytes", max_lag, max_lag > 0),
                                ("send_buffer_bytes", sndbuf, sndbuf >= 0),
                                ("stall_timeout_s", stall_s, stall_s > 0.0),
                                ("idle_flush_s", idle_s, 0.0 < idle_s <= 60.0)):
            if not ok:
                raise ValueError(f"parameter {name}: {value!r} is out of range")
        scenario = load_scenario(scenario_path or share_path("config", "scenario_default.yaml"))
        self.names = [a.name for a in scenario.aircraft]
        self.stream = LiveAcmi([(a.name, a.coalition, a.model) for a in scenario.aircraft],
                               scenario.origin_lat_deg, scenario.origin_lon_deg,
                               reference_time=reference_time)
        self.server = TelemetryServer(self.stream.snapshot, bind, port, host_name, password,
                                      max_lag, sndbuf, stall_s, log=self.get_logger().info)
        try:
            self.server.start()
        except OSError as exc:
            raise ValueError(f"cannot listen on {bind}:{port}: {exc.strerror or exc}") from exc
        self._round = self.stream.round
        self._state_dec = convert.JointStateDecoder(convert.STATE_FIELDS)
        for n in self.names:
            self.create_subscription(JointState, f"/{n}/state", lambda data, n=n: self.on_state(
                n, data), STATE_QOS, raw=True)
        self.create_subscription(MarkerArray, "/visualization/markers", self.on_markers,
                                 MARKER_QOS)
        self.create_subscription(String, "/engagement/events", self.on_event, EVENTS_QOS)
        self.idle_s = idle_s
        self._last_input = time.monotonic()
        self.create_timer(idle_s / 2.0, self.on_timer,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"Tacview real-time telemetry on {bind}:{self.server.port} "
                               f"(File > Connect > Real-time telemetry), aircraft {self.names}")

    def _param(self, name: str, default, description: str):
        return self.declare_parameter(name, default, ParameterDescriptor(
            description=description, read_only=True)).value

    def _feed(self, method, *args) -> None:
        """Call a stream method and queue its text for the clients, under the server lock."""
        self._last_input = time.monotonic()
        with self.server.lock:
            self.stream.emit = self.server.has_clients()
            self.server.broadcast(method(*args))
            if self.stream.round != self._round:
                self._round = self.stream.round
                self.server.close_clients("a new round began: reconnect for its stream")

    def on_timer(self) -> None:
        """Send the open frames of a stream that has gone quiet."""
        if time.monotonic() - self._last_input >= self.idle_s:
            with self.server.lock:
                self.stream.emit = self.server.has_clients()
                self.server.broadcast(self.stream.flush())

    def on_state(self, name: str, data: bytes) -> None:
        fast = self._state_dec.decode(data)
        if fast is not None:
            stamp_ns, state = fast[0], AircraftState(*fast[1])
        else:
            msg = deserialize_message(data, JointState)
            try:
                state = convert.joint_state_to_state(msg)
            except ValueError as exc:
                self.get_logger().warn(f"/{name}/state rejected: {exc}",
                                       throttle_duration_sec=1.0)
                return
            stamp_ns = convert.time_to_ns(msg.header.stamp)
        self._feed(self.stream.aircraft, name, stamp_ns / convert.NS_PER_S, state)

    def on_markers(self, msg: MarkerArray) -> None:
        missiles = [m for m in msg.markers if m.ns == "missiles"]
        if not missiles:
            return
        stamp_ns = convert.time_to_ns(missiles[0].header.stamp)
        positions = {m.id: (m.pose.position.x, m.pose.position.y, m.pose.position.z)
                     for m in missiles if m.action == Marker.ADD}
        self._feed(self.stream.missiles, stamp_ns / convert.NS_PER_S, positions)

    def on_event(self, msg: String) -> None:
        try:
            event = json.loads(msg.data)
        except ValueError as exc:
            self.get_logger().warn(f"event rejected (not JSON): {exc}", throttle_duration_sec=1.0)
            return
        if isinstance(event, dict):
            self._feed(self.stream.event, event)

    def destroy_node(self) -> None:
        self.server.stop()
        if self.stream.late:
            self.get_logger().info(f"{self.stream.late} samples arrived after their frame")
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script ``tacview_node``: 0 on shutdown, 2 on a bad parameter or port."""
    return spin_node(TacviewNode, "tacview_node", args, (ValueError, ConfigError))


if __name__ == "__main__":
    sys.exit(main())
