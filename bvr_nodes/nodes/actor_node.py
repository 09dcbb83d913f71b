"""actor_node: the trained PPO actor (or the PID baseline) flying one aircraft.

Topics (relative: ``actor_node --ros-args -r __ns:=/red`` flies red)

| topic | type | dir | content |
| --- | --- | --- | --- |
| ``state`` | sensor_msgs/JointState | in | own AircraftState, every field by name (exact: the simulator's float64 values) |
| ``setpoint`` | sensor_msgs/JointState | in | heading_rad, altitude_m, speed_mps, row, fire |
| ``control`` | sensor_msgs/Joy | out | axes [aileron, elevator, rudder, throttle], buttons [fire]; one per state stamp, stamped with that state's time |
| ``actor_stats`` | sensor_msgs/JointState | out | this node's counters by name (:data:`COUNTERS`): setpoints ``rejected`` and ``clamped``, setpoint waits that timed out (``wait_timeouts``); at start and within 50 ms of a change, transient local (``bvr-engage`` puts them in ``summary.json``) |

Parameters

| name | default | meaning |
| --- | --- | --- |
| ``model_path`` | shipped PHP-ROW actor | actor ``state_dict`` (``.pt``); ``pid`` flies the PID baseline |
| ``sync_setpoint`` | true | once setpoints flow, wait (up to ``setpoint_timeout_s`` wall) for the setpoint stamped like the state, so a lockstep graph is deterministic |
| ``setpoint_timeout_s`` | 0.5 | wall-clock wait for a matching setpoint before using the latest |

Until the first setpoint arrives the actor holds the heading, altitude and speed of the first
state it saw. The fire flag of the setpoint is forwarded on ``buttons[0]``. Non-finite setpoint
values are rejected (counted, previous setpoint kept, logged at most once a second); finite
values outside the envelope (:meth:`~bvr_nodes.core.tactics.maneuvers.Setpoint.clamped`) are clamped
into it and counted.

When it waits: only while the setpoint stream is *synchronised*, i.e. the last setpoint carried
the stamp of a state this node has seen, or of the one after the latest (a tactics node
answering each state); before any state, a setpoint stamped one step before step 0 (how
``bvr-engage`` primes the actor) or at step 0. A setpoint from
anywhere else (``ros2 topic pub``, a node that stamps with its own clock or not at all) is flown
at once as the latest. A wait that times out (``setpoint_timeout_s`` wall from the state's
*first* arrival; a resent state does not restart it) flies the latest setpoint and stops
waiting until a synchronised setpoint arrives again, so no publisher can stall the actor.
The setpoint table keeps the last :data:`SETPOINT_TABLE_SIZE` entries by arrival.

Why ``state`` and not ``odom``: the controller must see the state the in-process runner's
controller sees, bit for bit (``test/test_parity.py``). Odometry carries neither Mach nor load
factor, and its pose gives the MSL altitude, airspeed and attitude only through a second
conversion whose last bits differ; over a few hundred steps those bits grow into a different
engagement. ``<ac>/state`` is :class:`~bvr_nodes.core.flight.aircraft.AircraftState` itself.

A state whose stamp was already answered (the lockstep simulator sends an unanswered state
again after 0.5 s wall, and the first copy may still have been on its way) is answered with the
same command again without stepping the controller: a stateful controller (the PID
integrators) must step once per sim step, as in the runner.
"""

from __future__ import annotations

import math
import sys
import time
from collections import OrderedDict

import torch
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState, Joy

from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.flight.policy import ActorController, ModelLoadError
from bvr_nodes.core.tactics.maneuvers import Setpoint
from bvr_nodes.models import default_actor_path
from bvr_nodes.nodes import convert, spin_node
from bvr_nodes.nodes.contract import ACTOR_COUNTERS
from bvr_nodes.nodes.qos import CHAIN_QOS, CONTROL_QOS, STATE_QOS, STATS_QOS

#: Setpoints (by stamp) and state stamps remembered for matching.
SETPOINT_TABLE_SIZE = 64
#: The counters ``actor_stats`` carries, by name.
COUNTERS = ACTOR_COUNTERS


class ActorNode(Node):
    """See module docstring."""

    def __init__(self, **kwargs) -> None:
        # kwargs (namespace=...): crew_node hosts one per aircraft in its process.
        super().__init__("actor_node", **kwargs)
        p = self.declare_parameter(
            "model_path", default_actor_path(),
            ParameterDescriptor(description="actor state_dict (.pt), or 'pid'")).value
        self.sync = self.declare_parameter("sync_setpoint", True, ParameterDescriptor(
            description="wait for the setpoint stamped like the state")).value
        self.timeout_s = self.declare_parameter("setpoint_timeout_s", 0.5, ParameterDescriptor(
            description="wall seconds to wait for a matching setpoint")).value
        # One thread: a 128x128 MLP gains nothing from more, and extra threads fight the other
        # nodes for the cores (measured 10x slower with torch's default on 2 cores).
        torch.set_num_threads(1)
        self.controller = PidAutopilot() if p == "pid" else ActorController.from_file(p)
        self.setpoints: OrderedDict[int, Setpoint] = OrderedDict()
        self.seen_states: OrderedDict[int, None] = OrderedDict()  # recent state stamps
        self.synced = False  # the last setpoint answered a state this node saw
        self.latest: Setpoint | None = None
        self.hold: Setpoint | None = None
        self.pending: tuple[int, AircraftState, float] | None = None
        self.answered: tuple[int, bytes] | None = None  # the last (stamp, control) sent
        self.rejected = 0
        self.clamped = 0
        self.timeouts = 0
        self.stats_changed = False
        self.pub = self.create_publisher(Joy, "control", CONTROL_QOS)
        # Counters a user (and bvr-engage's summary) can see, not only throttled log lines.
        self.stats_pub = self.create_publisher(JointState, "actor_stats", STATS_QOS)
        self.stats_stamp = 0
        self._publish_stats()
        # Raw bytes in, pre-serialised bytes out (see situation_node).
        self._state_dec = convert.JointStateDecoder(convert.STATE_FIELDS)
        self._setpoint_dec = convert.JointStateDecoder(Setpoint.field_names())
        self._joy_enc = convert.joy_encoder()
        self.create_subscription(JointState, "state", self.on_state, STATE_QOS, raw=True)
        self.create_subscription(JointState, "setpoint", self.on_setpoint, CHAIN_QOS, raw=True)
        # Wall clock: in lockstep, sim time stands still while we wait for a setpoint.
        self.create_timer(0.05, self.on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"flying {self.get_namespace()} with {p}")

    def on_setpoint(self, data: bytes) -> None:
        fast = self._setpoint_dec.decode(data)
        try:
            if fast is not None:
                stamp, names, values = fast[0], self._setpoint_dec.fields, fast[1]
            else:
                msg = deserialize_message(data, JointState)
                stamp, names, values = convert.time_to_ns(msg.header.stamp), msg.name, msg.position
            sp = Setpoint.from_floats(names, values)
            bad = [n for n, v in zip(names, values) if not math.isfinite(v)]
            if bad:
                raise ValueError(f"non-finite {bad}")
        except ValueError as exc:
            self.rejected += 1
            self.stats_changed = True
            self.get_logger().warn(f"setpoint rejected ({self.rejected} so far): {exc}",
                                   throttle_duration_sec=1.0)
            return
        sp, moved = sp.clamped()
        if moved:
            self.clamped += 1
            self.stats_changed = True
            self.get_logger().warn(f"setpoint {', '.join(moved)} outside the flight envelope, "
                                   f"clamped ({self.clamped} so far)", throttle_duration_sec=1.0)
        self.latest = sp
        self.setpoints[stamp] = sp
        self.setpoints.move_to_end(stamp)
        while len(self.setpoints) > SETPOINT_TABLE_SIZE:
            self.setpoints.popitem(last=False)
        # A tactics node may answer a state before this node has heard it: the next stamp
        # counts; before any state, the priming stamp (one step before step 0) and step 0 do.
        last = next(reversed(self.seen_states)) if self.seen_states else -convert.STEP_NS
        self.synced = stamp in self.seen_states or stamp in (last, last + convert.STEP_NS)
        if self.pending is not None and (self.pending[0] == stamp or not self.synced):
            self._act(*self.pending[:2], sp)

    def on_state(self, data: bytes) -> None:
        fast = self._state_dec.decode(data)
        msg = None if fast is not None else deserialize_message(data, JointState)
        stamp = fast[0] if fast is not None else convert.time_to_ns(msg.header.stamp)
        if self.answered is not None and self.answered[0] == stamp:
            self.pub.publish(self.answered[1])  # a resent state: the same answer, no new step
            return
        if self.pending is not None and self.pending[0] == stamp:
            return  # a resent state we are still waiting on: keep the first arrival's time
        if fast is not None:  # the simulator's layout: every field, in order
            state = AircraftState(*fast[1])
        else:
            try:
                state = convert.joint_state_to_state(msg)
            except ValueError as exc:
                self.get_logger().warn(f"state rejected: {exc}", throttle_duration_sec=1.0)
                return
        self.seen_states[stamp] = None
        self.stats_stamp = stamp
        while len(self.seen_states) > SETPOINT_TABLE_SIZE:
            self.seen_states.popitem(last=False)
        if stamp in self.setpoints or self.latest is None or not self.sync or not self.synced:
            self._act(stamp, state, self.setpoints.get(stamp, self.latest))
        else:
            self.pending = (stamp, state, time.monotonic())

    def _publish_stats(self) -> None:
        self.stats_changed = False
        self.stats_pub.publish(convert.named_vector_to_joint_state(
            COUNTERS, (float(self.rejected), float(self.clamped), float(self.timeouts)),
            self.stats_stamp))

    def on_timer(self) -> None:
        if self.stats_changed:
            self._publish_stats()
        if self.pending is not None and time.monotonic() - self.pending[2] > self.timeout_s:
            self.timeouts += 1
            self.stats_changed = True
            self.synced = False  # stop waiting until a setpoint answers a state again
            self.get_logger().warn(f"no setpoint stamped like state {self.pending[0]} ns within "
                                   f"{self.timeout_s} s; flying the latest ({self.timeouts} so "
                                   f"far)", throttle_duration_sec=1.0)
            self._act(*self.pending[:2], self.latest)

    def _act(self, stamp: int, state: AircraftState, sp: Setpoint | None) -> None:
        self.pending = None
        if sp is None:
            if self.hold is None:
                self.hold = Setpoint(state.heading_rad, state.altitude_m, state.airspeed_mps, 0.5)
            sp = self.hold
        cmd = self.controller.act(state, sp.heading_rad, sp.altitude_m, sp.speed_mps, sp.row)
        joy = convert.encode_joy(self._joy_enc, cmd, stamp, sp.fire)
        self.answered = (stamp, joy)
        self.pub.publish(joy)


def main(args: list[str] | None = None) -> int:
    """Console script ``actor_node``: 0 on shutdown, 2 on a bad parameter."""
    return spin_node(ActorNode, "actor_node", args, (ModelLoadError, ValueError))


if __name__ == "__main__":
    sys.exit(main())
