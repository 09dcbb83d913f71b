"""simulator_node: the core :class:`~bvr_nodes.core.simulation.world.World` (JSBSim, 60 Hz) as a ROS 2 node.

The node owns one World, converts its states to messages and commands from messages
(:mod:`bvr_nodes.nodes.convert`) and paces it; everything that simulates lives in the core.

Topics (``<ac>`` is each aircraft's ``name`` in the scenario, e.g. ``/red``; QoS in
:mod:`bvr_nodes.nodes.qos`):

| topic | type | dir | rate | content |
| --- | --- | --- | --- | --- |
| ``/clock`` | rosgraph_msgs/Clock | pub | every step (5 Hz sim) | sim time of the state just published |
| ``<ac>/odom`` | nav_msgs/Odometry | pub | every step (realtime: ``odom_rate_hz``) | pose in ``map`` (ENU m), twist in ``<ac>/base_link`` (FLU m/s, rad/s) |
| ``<ac>/state`` | sensor_msgs/JointState | pub | as odom | every AircraftState field by name (altitude_m, mach, load_factor_g, ...) |
| ``<ac>/sensors`` | sensor_msgs/JointState | pub | as odom, when the core has sensors | SensorReport fields by name (NaN = unknown); the target is the one the sorting assigned |
| ``<ac>/tracks`` | std_msgs/String | pub | as odom, while it has a subscriber | JSON: the aircraft's picture (own radar and datalink tracks by track number, the assigned one; :func:`~bvr_nodes.nodes.convert.tracks_to_string`) |
| ``/engagement/events`` | std_msgs/String | pub | on event | JSON ``Event.as_dict()``: ``start``, the core's (``launch``, ``hit``, ``crash``, ``outcome``, ...), ``end`` |
| ``/visualization/markers`` | visualization_msgs/MarkerArray | pub | ``marker_rate_hz`` (sim) | per aircraft an arrow and a label, per missile a sphere, in ``map`` |
| ``/simulator/stats`` | sensor_msgs/JointState | pub | ``marker_rate_hz`` and at the end | counters by name (``red/rejected``, ...) |
| ``<ac>/control`` | sensor_msgs/Joy | sub | - | axes [aileron, elevator, rudder, throttle], buttons [fire] |

Every published message of step ``k`` is stamped ``k * 0.2 s`` exactly (integer ns); within a
step every ``state`` and ``sensors`` goes out first, then ``/clock``, then every ``odom`` (and ``tracks``), then
the step's events. A resent state (lockstep) is ``state`` and ``sensors`` only.

Parameters (read-only, validated at start-up; a bad value exits non-zero naming it):

| parameter | type | default | meaning |
| --- | --- | --- | --- |
| ``scenario`` | string | ``""`` | scenario YAML; empty = the package's ``config/scenario_default.yaml`` (the parameter then shows the file in use) |
| ``mode`` | string | ``""`` | ``lockstep`` / ``realtime`` override; empty = the scenario's ``mode`` (the parameter then shows it) |
| ``startup_timeout_s`` | double [0, 600] | 10.0 | lockstep: wall time to wait for the graph (``wait_for_nodes``) before step 0 |
| ``wait_for_nodes`` | string | ``auto`` | lockstep: comma-separated nodes to wait for before step 0; a name without a leading ``/`` means that node in every AI aircraft's namespace; ``auto`` = ``situation_node,tactics_node,actor_node`` (the scenario's full chain); ``none`` or empty = no node, only the controllers' topics |
| ``event_subscribers`` | int ≥ 0 | 0 | lockstep: also wait (same timeout) until ``/engagement/events`` has this many subscribers, so that a short run cannot end before its observer has matched |
| ``pace`` | double [0, 10000] | 0.0 | lockstep: at most this many times real time (a live viewer can follow: 1 = real time, 10 = ten times); 0 = as fast as the graph answers. Ignored in ``realtime`` (``realtime_factor`` paces it) |
| ``seed`` | int [-1, 2^31 - 1] | -1 | the engagement's seed; -1 = the scenario's |
| ``round_id`` | string | ``""`` | the round this simulator serves (``bvr-engage`` sets it): every event carries it as ``round``, so that an observer tells two rounds on one domain apart |

The ranges are :mod:`bvr_nodes.nodes.limits` (``bvr-engage`` checks its flags against them).

Modes:

- ``lockstep``: before step 0, wait up to ``startup_timeout_s`` until every node of
  ``wait_for_nodes`` is in the graph, every AI aircraft's ``<ac>/control`` has a publisher
  and ``<ac>/state`` as many subscribers as the awaited situation and actor nodes of its
  namespace, then :data:`STARTUP_SETTLE_S` more (the others' discovery of each other). So a
  graph started by hand, in any order, starts step 0 with every node listening: the same seed
  gives the same engagement. Then publish
  the state of step k, and wait until a ``<ac>/control`` whose
  ``header.stamp`` equals that state's stamp has arrived for every live ``ai: true``
  aircraft, then advance. A missing command past ``lockstep_timeout_s`` (wall) is logged,
  counted and the aircraft's last command held. Commands with another stamp are counted
  ``stale`` and ignored. Human (``ai: false``) aircraft are never waited for; their latest
  command is held. With ``pace`` > 0 it also waits, before advancing, until the next step's
  sim time is at most ``pace`` times the wall time since step 0. Each time-out is also an
  event, ``lockstep_timeout``: the aircraft that did not answer and, per aircraft,
  ``stalled_s``, the wall time since its last answer (``bvr-engage`` says so at once and ends
  the round after its ``--hang-grace``).
- ``realtime``: advance every ``0.2 s / realtime_factor`` of wall time with the latest
  command of each aircraft; one older than ``command_timeout_s`` (wall) is replaced by
  :func:`~bvr_nodes.core.flight.safety.safe_command` (wings level, neutral stick, throttle 0.6).

Bad input: a Joy with a NaN/inf axis or not exactly 4 axes is rejected (logged with the
reason, counted ``rejected``; in lockstep it still answers its step, the previous command is
held); out-of-range axes are clamped and counted ``clamped``. ``buttons[0]`` is the trigger,
passed to the core as held (the rules fire on it). The node stops when the core decides the
outcome, at ``max_time_s`` or when no aircraft is left flying: it publishes an ``end`` event
(reason, survivors, counters), logs one line naming the outcome (``outcome: red win, blue loss
(destroyed); ...``) and exits 0. Exit codes: 0 engagement ended, 2 configuration
error (one line on stderr naming the key or parameter), 130 interrupted (SIGINT/SIGTERM).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
import os
import sys
import time
from functools import partial

import rclpy
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerGuardCondition
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from bvr_nodes.core.common.config import ConfigError, Scenario, load_scenario, to_dict
from bvr_nodes.core.flight.aircraft import AGENT_DT_S, Command
from bvr_nodes.core.flight.safety import safe_command
from bvr_nodes.core.simulation.world import Event, World
from bvr_nodes.nodes import convert, ignore_exit_signals, limits, qos, share_path
from bvr_nodes.nodes.contract import SIMULATOR_COUNTERS, SIMULATOR_STATS

MODES = ("lockstep", "realtime")
COUNTERS = SIMULATOR_COUNTERS
#: Lockstep: wall seconds without an answer after which the state is sent again. A reader
#: that matched a moment after the first send (DDS discovery is asymmetric) never got it.
RESEND_S = 0.5
#: Wall seconds between servicing the node's parameter services (the step loop bypasses
#: the executor for speed, see :meth:`SimulatorNode._wait`).
SERVICE_PERIOD_S = 0.5
#: Lockstep: wall seconds between "the graph is up" and step 0, for the other nodes to finish
#: discovering each other (tactics → actor), which the simulator cannot observe.
STARTUP_SETTLE_S = 0.3
#: ``wait_for_nodes: auto``: every AI aircraft's full chain.
FULL_CHAIN = ("situation_node", "tactics_node", "actor_node")


def expand_wait_for(spec: str, ai_aircraft: list[str]) -> list[str]:
    """``wait_for_nodes`` → fully qualified node names (see the parameter table)."""
    spec = spec.strip()
    if spec == "none":
        return []
    items = list(FULL_CHAIN) if spec == "auto" else [
        x.strip() for x in spec.split(",") if x.strip()]
    out: list[str] = []
    for item in items:
        names = [item] if item.startswith("/") else [f"/{a}/{item}" for a in ai_aircraft]
        out += [n for n in names if n not in out]
    return out
COLOURS = {"red": (1.0, 0.25, 0.2, 1.0), "blue": (0.25, 0.5, 1.0, 1.0)}
DEAD_COLOUR = (0.5, 0.5, 0.5, 0.6)


class SimulatorNode(Node):
    """Owns a World; :meth:`run` steps it until the engagement ends (see module docstring)."""

    def __init__(self, **kwargs) -> None:
        super().__init__("simulator_node", **kwargs)
        scenario_path = self._declare(
            "scenario", "", "scenario YAML file; empty = the package's config/scenario_default.yaml")
        mode = self._declare(
            "mode", "", "'lockstep' or 'realtime' to override the scenario's mode; empty = keep it")
        self.startup_timeout_s = self._declare(
            "startup_timeout_s", 10.0,
            "lockstep: wall seconds to wait for the AI controllers before step 0",
            *limits.STARTUP_TIMEOUT_S)
        wait_for = self._declare(
            "wait_for_nodes", "auto", "lockstep: nodes to wait for before step 0 (comma-"
            "separated; relative = in each AI aircraft's namespace; auto = the full chain)")
        self.event_subscribers = self._declare(
            "event_subscribers", 0,
            "lockstep: subscribers of /engagement/events to wait for before step 0")
        self.pace = self._declare(
            "pace", 0.0, "lockstep: at most this many times real time; 0 = as fast as possible",
            *limits.PACE)
        seed = self._declare("seed", -1, "the engagement's seed; -1 = the scenario's")
        self.round_id = str(self._declare(
            "round_id", "", "the round this simulator serves (every event carries it)"))
        if isinstance(seed, bool) or not isinstance(seed, int) \
                or not limits.SEED[0] <= seed <= limits.SEED[1]:
            raise ConfigError(f"parameter seed: must be an integer in {limits.SEED[0]}.."
                              f"{limits.SEED[1]}, got {seed!r}")
        if not isinstance(self.event_subscribers, int) or self.event_subscribers < 0:
            raise ConfigError(f"parameter event_subscribers: must be an integer >= 0, got "
                              f"{self.event_subscribers!r}")
        if mode not in ("",) + MODES:
            raise ConfigError(f"parameter mode: {mode!r} is not one of {MODES}")
        if not scenario_path:
            try:
                scenario_path = str(share_path("config", "scenario_default.yaml"))
            except FileNotFoundError as exc:
                raise ConfigError(f"parameter scenario: no default scenario ({exc})") from exc
        scenario = load_scenario(scenario_path)
        if mode:
            scenario = dataclasses.replace(scenario, mode=mode)
        if seed >= 0:
            scenario = dataclasses.replace(scenario, seed=seed)
        self.scenario: Scenario = scenario
        # Show the values in effect (``ros2 param get/dump``), not the empty defaults.
        self.set_parameters([Parameter("scenario", value=str(scenario_path)),
                             Parameter("mode", value=scenario.mode)])
        self.add_on_set_parameters_callback(self._refuse_changes)
        try:
            self.world = World(scenario)
        except ConfigError as exc:
            raise ConfigError(f"{scenario_path}: {exc}") from exc
        self.get_logger().info(f"scenario {scenario_path}: {json.dumps(to_dict(scenario))}")
        if self.pace > 0.0 and scenario.mode != "lockstep":
            self.get_logger().warn(f"pace {self.pace:g} ignored: it paces lockstep only "
                                   "(realtime runs at realtime_factor)")

        self.names = [a.name for a in scenario.aircraft]
        self.ai = {a.name: a.ai for a in scenario.aircraft}
        self.wait_for_nodes = expand_wait_for(wait_for, [n for n in self.names if self.ai[n]])
        self.coalition = {a.name: a.coalition for a in scenario.aircraft}
        self.max_steps = math.ceil(scenario.max_time_s / AGENT_DT_S - 1e-9)
        self.marker_every = max(1, round(1.0 / (scenario.marker_rate_hz * AGENT_DT_S)))
        # Lockstep controllers answer every state; realtime thins it to odom_rate_hz.
        self.state_every = 1 if scenario.mode == "lockstep" else max(
            1, round(1.0 / (scenario.odom_rate_hz * AGENT_DT_S)))
        # Sensors and weapons arrive in the core with the weapons issue: use them when there.
        self.has_sensors = hasattr(self.world, "sensor_report")
        self.takes_fire = "fire" in inspect.signature(self.world.step).parameters

        self.commands: dict[str, Command] = {
            n: self.world.aircraft[n].command for n in self.names}
        self.fire = dict.fromkeys(self.names, False)  # buttons[0], for the weapons issue
        self.last_command_wall = dict.fromkeys(self.names, time.monotonic())
        self.last_answer_wall = dict.fromkeys(self.names, time.monotonic())  # lockstep
        self.answered: set[str] = set()
        self._on_watchdog: set[str] = set()
        self._warned: dict[str, float] = {}
        self.counts = {f"{n}/{c}": 0 for n in self.names for c in COUNTERS}
        self.current_ns = -1  # no stamp matches before step 0 is published
        self.wall_start = self.wall_end = time.monotonic()
        self.cpu_start = self.cpu_end = time.process_time()
        self.end_reason = ""
        self.end_sent = False  # the end event is published: a signal now is no interruption

        self.clock_pub = self.create_publisher(Clock, "/clock", qos.CLOCK_QOS)
        self.events_pub = self.create_publisher(String, "/engagement/events", qos.EVENTS_QOS)
        self.marker_pub = self.create_publisher(MarkerArray, "/visualization/markers",
                                                qos.MARKER_QOS)
        self.stats_pub = self.create_publisher(JointState, "/simulator/stats", qos.STATS_QOS)
        self.odom_pub, self.state_pub, self.sensors_pub, self.control_sub = {}, {}, {}, {}
        self.tracks_pub = {}
        for n in self.names:
            self.odom_pub[n] = self.create_publisher(Odometry, f"/{n}/odom",
                                                     qos.STATE_QOS)
            self.state_pub[n] = self.create_publisher(JointState, f"/{n}/state", qos.STATE_QOS)
            if self.has_sensors:
                self.sensors_pub[n] = self.create_publisher(JointState, f"/{n}/sensors",
                                                            qos.STATE_QOS)
                self.tracks_pub[n] = self.create_publisher(String, f"/{n}/tracks",
                                                           qos.STATE_QOS)
            self.control_sub[n] = self.create_subscription(
                Joy, f"/{n}/control", partial(self._on_control, n), qos.CONTROL_QOS)

        # Per-step messages are published as pre-serialised CDR bytes: converting a Python
        # message to C is most of what an rclpy publish costs.
        self._clock_enc = convert.clock_encoder()
        self._odom_enc = {n: convert.odom_encoder(n) for n in self.names}
        self._state_enc = {n: convert.state_encoder() for n in self.names}
        self._sensors_enc = convert.sensors_encoder()
        self._stats_enc = convert.joint_state_encoder(list(self.stats()))
        self._missile_ids: set[int] = set()
        self._aircraft_markers: dict[str, list] = {}  # reused: see convert.update_aircraft_markers

        # The step loop waits on the control subscriptions directly (an executor rebuilds its
        # wait set for every callback, which would cap lockstep near 100x real time).
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self)
        self._sigint = SignalHandlerGuardCondition(context=self.context)
        self._wait_set = _rclpy.WaitSet(len(self.names), 1, 0, 0, 0, 0, self.context.handle)
        self._next_service = 0.0

    def _refuse_changes(self, _params: list[Parameter]) -> SetParametersResult:
        return SetParametersResult(successful=False,
                                   reason="simulator_node parameters are read-only")

    def _declare(self, name: str, default: str | float, description: str,
                 lo: float | None = None, hi: float | None = None) -> str | float:
        """Declare a parameter, read-only (``scenario`` and ``mode`` by a callback, so that
        the resolved values can be shown); a wrong type or range raises ConfigError naming it."""
        d = ParameterDescriptor(description=description,
                                read_only=name not in ("scenario", "mode"))
        if lo is not None:
            d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
        try:  # rclpy checks the type and the range against the descriptor
            return self.declare_parameter(name, default, d).value
        except ParameterException as exc:
            raise ConfigError(f"parameter {name}: {exc}") from exc

    def _warn(self, text: str) -> None:
        """Log a warning, but the same text at most once per wall second (a flood of bad
        messages must not flood the log; each distinct reason is still logged)."""
        now = time.monotonic()
        if now - self._warned.get(text, -math.inf) >= 1.0:
            self._warned[text] = now
            self.get_logger().warn(text)

    # --- input -------------------------------------------------------------------------------

    def _on_control(self, name: str, msg: Joy) -> None:
        """Validate and hold one aircraft's command (see module docstring for the rules)."""
        self._command(name, convert.time_to_ns(msg.header.stamp), msg.axes, msg.buttons)

    def _on_raw_control(self, name: str, data: bytes) -> None:
        """:meth:`_on_control` of the CDR bytes (the step loop takes them raw: cheaper)."""
        try:
            stamp_ns, axes, buttons = convert.parse_joy(data)
        except ValueError:
            self._on_control(name, deserialize_message(data, Joy))
            return
        self._command(name, stamp_ns, axes, buttons)

    def _command(self, name: str, stamp_ns: int, axes, buttons) -> None:
        if self.scenario.mode == "lockstep" and self.ai[name]:
            if stamp_ns != self.current_ns:
                self.counts[f"{name}/stale"] += 1
                return
            self.answered.add(name)
            self.last_answer_wall[name] = time.monotonic()
        try:
            command, clamped = Command.from_axes(axes)
        except ValueError as exc:
            self.counts[f"{name}/rejected"] += 1
            self._warn(f"{name}/control rejected, holding the previous command: {exc}")
            return
        if clamped:
            self.counts[f"{name}/clamped"] += 1
        self.commands[name] = command
        self.fire[name] = len(buttons) > convert.FIRE_BUTTON and buttons[convert.FIRE_BUTTON] != 0
        self.last_command_wall[name] = time.monotonic()

    def _wait(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` for control messages and handle every one that arrived.

        Raises ``KeyboardInterrupt`` on SIGINT / context shutdown.
        """
        ws = self._wait_set
        ws.clear_entities()
        for sub in self.control_sub.values():
            ws.add_subscription(sub.handle)
        ws.add_guard_condition(self._sigint.handle)
        ws.wait(max(0, int(timeout_s * 1e9)))
        if not self.context.ok() or ws.get_ready_entities("guard_condition"):
            raise KeyboardInterrupt
        for name, sub in self.control_sub.items():
            while (taken := sub.handle.take_message(Joy, True)) is not None:
                self._on_raw_control(name, taken[0])
        now = time.monotonic()
        if now >= self._next_service:  # Parameter services and anything else of the node.
            self._next_service = now + SERVICE_PERIOD_S
            self._executor.spin_once(timeout_sec=0.0)

    # --- output ------------------------------------------------------------------------------

    def _publish_state(self) -> None:
        """Publish every aircraft's state and sensors, then /clock, then every odom, all
        stamped with step k.

        What the controllers wait for goes first; odom (no node flies from it: the recorder,
        RViz) after /clock, off the lockstep's critical path.
        """
        world, ns = self.world, convert.step_to_ns(self.world.step_count)
        self.current_ns = ns
        send = self.names if world.step_count % self.state_every == 0 else ()
        for n in send:
            self._send_state(n, ns)
        self.clock_pub.publish(self._clock_enc.encode(ns))
        for n in send:
            self._send_odom(n, ns)
            # Off the lockstep's path, and only for a listener: JSON costs per aircraft.
            if n in self.tracks_pub and self.tracks_pub[n].get_subscription_count():
                self.tracks_pub[n].publish(
                    convert.tracks_to_string(self.world.tracks_report(n), ns))
        if world.step_count % self.marker_every == 0:
            self._publish_markers(ns)
            self._publish_stats(ns)

    def publish_event(self, event: Event) -> None:
        """One event on /engagement/events as JSON."""
        # numpy scalars from the core (missile ids, ...) become plain JSON numbers.
        payload = event.as_dict()
        if self.round_id:
            payload["round"] = self.round_id
        data = json.dumps(payload, default=lambda o: o.item() if hasattr(o, "item")
                          else str(o))
        self.events_pub.publish(String(data=data))

    def _publish_markers(self, ns: int) -> None:
        world, markers = self.world, []
        for i, n in enumerate(self.names):
            colour = COLOURS.get(self.coalition[n], DEAD_COLOUR) if world.alive[n] else DEAD_COLOUR
            if n in self._aircraft_markers:
                convert.update_aircraft_markers(self._aircraft_markers[n], n, world.states[n],
                                                colour, ns)
            else:
                self._aircraft_markers[n] = convert.aircraft_markers(n, i, world.states[n],
                                                                     colour, ns)
            markers += self._aircraft_markers[n]
        shown = set()
        for m in getattr(world, "missiles", ()):
            colour = COLOURS.get(self.coalition.get(m.owner, ""), DEAD_COLOUR)
            markers.append(convert.missile_marker(m, colour, ns))
            shown.add(int(m.missile_id))
        markers += [convert.delete_marker("missiles", i, ns) for i in self._missile_ids - shown]
        self._missile_ids = shown
        self.marker_pub.publish(MarkerArray(markers=markers))

    def stats(self) -> dict[str, float]:
        """Counters and speed since step 0 (``cpu_time_s``: this process, all its threads)."""
        ended = bool(self.end_reason)
        wall = max(1e-9, (self.wall_end if ended else time.monotonic()) - self.wall_start)
        cpu = (self.cpu_end if ended else time.process_time()) - self.cpu_start
        values = (float(self.world.step_count), self.world.time_s, wall,
                  self.world.time_s / wall, cpu)
        return {**dict(zip(SIMULATOR_STATS, values)),
                **{k: float(v) for k, v in self.counts.items()}}

    def _publish_stats(self, ns: int) -> None:
        self.stats_pub.publish(self._stats_enc.encode(ns, list(self.stats().values())))

    # --- stepping ----------------------------------------------------------------------------

    def _graph_waiting(self) -> list[str]:
        """What step 0 still waits for: missing nodes, unmatched aircraft topics."""
        present = {f"{ns.rstrip('/')}/{name}" for name, ns in
                   self.get_node_names_and_namespaces()}
        waiting = [f for f in self.wait_for_nodes if f not in present]
        for n in self.names:
            if not self.ai[n]:
                continue
            readers = sum(f"/{n}/{x}" in self.wait_for_nodes
                          for x in ("situation_node", "actor_node"))
            # Per aircraft, so that step 0 reaches its own controller (same run every time).
            if self.control_sub[n].get_publisher_count() == 0:
                waiting.append(f"/{n}/control publisher")
            if self.state_pub[n].get_subscription_count() < max(readers, 1):
                waiting.append(f"/{n}/state subscribers")
        return waiting

    def _wait_for_controllers(self) -> None:
        """Lockstep: give the graph up to ``startup_timeout_s`` to connect (module docstring)."""
        deadline = time.monotonic() + self.startup_timeout_s
        waiting = self._graph_waiting()
        while waiting and time.monotonic() < deadline:
            self._wait(0.02)
            waiting = self._graph_waiting()
        if waiting:
            self.get_logger().warn(f"still waiting for {waiting} after {self.startup_timeout_s}"
                                   " s; starting anyway (missing controllers' last command is "
                                   "held)")
        else:
            settle = time.monotonic() + STARTUP_SETTLE_S
            while time.monotonic() < settle:
                self._wait(0.02)
        while (self.events_pub.get_subscription_count() < self.event_subscribers
               and time.monotonic() < deadline):
            self._wait(0.02)
        if self.events_pub.get_subscription_count() < self.event_subscribers:
            self.get_logger().warn(f"fewer than {self.event_subscribers} event subscribers after "
                                   f"{self.startup_timeout_s} s; starting anyway")

    def _await_commands(self) -> None:
        """Lockstep: wait for this step's command of every live AI aircraft, or time out."""
        pending = [n for n in self.names if self.ai[n] and self.world.alive[n]]
        deadline = time.monotonic() + self.scenario.lockstep_timeout_s
        resend_at = time.monotonic() + RESEND_S
        while True:
            pending = [n for n in pending if n not in self.answered]
            if not pending:
                break
            if time.monotonic() >= resend_at:
                self._resend_state(pending)
                resend_at = time.monotonic() + RESEND_S
            remaining = min(deadline, resend_at) - time.monotonic()
            if deadline - time.monotonic() <= 0.0:
                for n in pending:
                    self.counts[f"{n}/timeouts"] += 1
                self.get_logger().warn(
                    f"t={self.world.time_s:.1f} s: no command from {pending} within "
                    f"{self.scenario.lockstep_timeout_s} s; holding their last command")
                now = time.monotonic()
                self.publish_event(Event(self.world.time_s, "lockstep_timeout", "", {
                    "aircraft": pending,
                    "stalled_s": {n: round(now - self.last_answer_wall[n], 3) for n in pending}}))
                self._publish_stats(self.current_ns)  # an observer sees the count at once
                break
            self._wait(max(remaining, 0.0))
        if self.pace > 0.0:
            self._keep_pace()
        self.answered.clear()  # after the pace wait: a late copy of an answer is not the next

    def _keep_pace(self) -> None:
        """Lockstep at ``pace``: wait (taking messages) until the next step's sim time is at
        most ``pace`` times the wall time since step 0."""
        due = self.wall_start + (self.world.step_count + 1) * AGENT_DT_S / self.pace
        while (remaining := due - time.monotonic()) > 0.0:
            self._wait(remaining)

    def _resend_state(self, names: list[str]) -> None:
        """Send step k's state again to the aircraft whose controller has not answered."""
        for n in names:
            self.counts[f"{n}/resent"] += 1
            self._send_state(n, self.current_ns)

    def _send_state(self, n: str, ns: int) -> None:
        """Publish aircraft ``n``'s state and sensors stamped ``ns``."""
        state = self.world.states[n]
        self.state_pub[n].publish(convert.encode_state(self._state_enc[n], state, ns))
        if self.has_sensors:
            self.sensors_pub[n].publish(
                convert.encode_sensors(self._sensors_enc, self.world.sensor_report(n), ns))

    def _send_odom(self, n: str, ns: int) -> None:
        """Publish aircraft ``n``'s odom stamped ``ns``."""
        self.odom_pub[n].publish(convert.encode_odom(self._odom_enc[n], self.world.states[n], ns))

    def _await_tick(self, tick_wall: float) -> None:
        """Realtime: take commands until ``tick_wall``, then apply the stale-command watchdog."""
        while (remaining := tick_wall - time.monotonic()) > 0.0:
            self._wait(remaining)
        now, timeout_s = time.monotonic(), self.scenario.command_timeout_s
        for n in self.names:
            if not self.world.alive[n] or now - self.last_command_wall[n] <= timeout_s:
                self._on_watchdog.discard(n)
                continue
            if n not in self._on_watchdog:
                self._on_watchdog.add(n)
                self.get_logger().warn(f"{n}/control older than {timeout_s} s: flying the safe "
                                       "command until a new one arrives")
            self.counts[f"{n}/watchdog"] += 1
            self.commands[n] = safe_command(self.world.states[n])
            self.fire[n] = False

    def _done(self) -> str:
        """Why the engagement is over (``outcome``, ``max_time``, ``all_down``), or ``""``."""
        return self.world.end_reason(self.max_steps)

    def run(self) -> str:
        """Step the world until the engagement ends; returns the end reason."""
        lockstep = self.scenario.mode == "lockstep"
        if lockstep:
            self._wait_for_controllers()
        self.publish_event(Event(0.0, "start", "", {
            "mode": self.scenario.mode, "seed": self.scenario.seed, "aircraft": self.names}))
        self.wall_start, self.cpu_start = time.monotonic(), time.process_time()
        self.last_answer_wall = dict.fromkeys(self.names, self.wall_start)
        period_s = AGENT_DT_S / self.scenario.realtime_factor
        self._publish_state()
        while not (reason := self._done()):
            if lockstep:
                self._await_commands()
            else:
                self._await_tick(self.wall_start + (self.world.step_count + 1) * period_s)
            live = {n: c for n, c in self.commands.items() if self.world.alive[n]}
            if self.takes_fire:
                events = self.world.step(live, fire={n: self.fire[n] for n in live})
            else:
                events = self.world.step(live)
            self._publish_state()
            for event in events:
                self.publish_event(event)
        self.wall_end, self.cpu_end = time.monotonic(), time.process_time()
        self.end_reason = reason
        self._publish_stats(self.current_ns)
        stats = self.stats()
        self.publish_event(Event(self.world.time_s, "end", "", {
            "reason": reason, "alive": [n for n in self.names if self.world.alive[n]],
            "stats": stats}))
        self.end_sent = True
        self.get_logger().info(self.summary())
        # The end event must reach every matched subscriber before the process exits (the
        # states need no wait: a reader acknowledges only on the writer's next heartbeat).
        self.events_pub.wait_for_all_acked(Duration(seconds=1.0))
        return reason

    def summary(self) -> str:
        """One line of the run's counters (logged at the end and on interruption)."""
        s = self.stats()
        counters = "; ".join(
            f"{n}: " + ", ".join(f"{c} {self.counts[f'{n}/{c}']}" for c in COUNTERS)
            for n in self.names)
        outcome = getattr(self.world, "outcome", None)
        result = ", ".join(f"{side} {r}" for side, r in outcome.items()) if outcome else \
            "undecided"
        down = [f"{n} {st}" for n, st in getattr(self.world, "status", {}).items()
                if st != "alive"]
        result += f" ({', '.join(down)})" if down else ""
        return (f"{self.end_reason or 'interrupted'}: {result}; {s['steps']:.0f} steps, "
                f"{s['sim_time_s']:.1f} s sim in {s['wall_time_s']:.2f} s wall "
                f"(x{s['real_time_factor']:.0f}); {counters}")

    def destroy_node(self) -> None:
        self._executor.remove_node(self)
        self._sigint.destroy()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console script ``simulator_node``: 0 when the engagement ended (also if a signal came
    after its end, while the end event was being acknowledged), 2 on a config error, 130 when
    interrupted. The teardown ignores further signals (:func:`ignore_exit_signals`)."""
    os.environ.setdefault("JSBSIM_DEBUG", "0")  # no JSBSim banner on stdout per aircraft
    rclpy.init(args=args)
    node = None
    try:
        node = SimulatorNode()
        node.run()
        return 0
    except ConfigError as exc:
        print(f"simulator_node: configuration error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None and node.end_sent:
            return 0  # the engagement had ended and its end event was sent
        if node is not None:  # the context is already down: no /rosout, plain stderr
            print(f"simulator_node: {node.summary()}", file=sys.stderr)
        return 130
    finally:
        ignore_exit_signals()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
