"""situation_node: one aircraft's situational awareness (paper section 2.2) as a ROS 2 node.

Pairs the aircraft's own ``state`` and ``sensors`` of the same step and publishes what
:func:`bvr_nodes.core.sensing.situation.assess` makes of them. The node never hears the opponent's
ground truth: only its own state and its own sensor report.

Topics (relative: ``situation_node --ros-args -r __ns:=/red`` assesses red; QoS in
:mod:`bvr_nodes.nodes.qos`)

| topic | type | dir | rate | content |
| --- | --- | --- | --- | --- |
| ``state`` | sensor_msgs/JointState | in | every step (5 Hz sim) | own AircraftState, every field by name (exact float64) |
| ``sensors`` | sensor_msgs/JointState | in | every step | own SensorReport by field name (NaN = unknown) |
| ``situation`` | sensor_msgs/JointState | out | one per (state, sensors) pair with equal stamps | every :class:`~bvr_nodes.core.sensing.situation.Situation` field by name (ΔD, ΔH, φA, φT, VA, VT, S_D, S_H, S_V, S_A, W, S, G, F, L, C, ...); bools 0/1, unknown NaN; stamped with the pair's stamp, frame ``map`` |

No parameters. Why ``state`` and not ``odom``: ``assess`` must see the state the in-process
runner's pilot sees, bit for bit (``test/test_parity.py``); Odometry would give the MSL altitude
and airspeed only through a second conversion whose last bits differ (see actor_node).

Matching: a situation is published as soon as a state and a sensors message with exactly the
same ``header.stamp`` (integer ns) have both arrived, whichever came first. Unmatched messages
older than ``MAX_PENDING_STEPS`` steps behind the newest are dropped (logged, counted); a
sensors message that is not a SensorReport (unknown field names, a NaN count), or a state
message that is not an AircraftState, is rejected (logged, counted). No clock is read:
the node works the same in lockstep and realtime mode.
"""

from __future__ import annotations

import sys

from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.core.sensing.situation import Situation, assess
from bvr_nodes.nodes import convert, spin_node
from bvr_nodes.nodes.qos import CHAIN_QOS, STATE_QOS

#: Unmatched messages more than this many agent steps older than the newest are dropped.
MAX_PENDING_STEPS = 50


class SituationNode(Node):
    """See module docstring."""

    def __init__(self, **kwargs) -> None:
        # kwargs (namespace=...): crew_node hosts one per aircraft in its process.
        super().__init__("situation_node", **kwargs)
        self.states: dict[int, AircraftState] = {}
        self.reports: dict[int, SensorReport] = {}
        self.newest_ns = -1
        self.dropped = 0
        self.rejected = 0
        self.pub = self.create_publisher(JointState, "situation", CHAIN_QOS)
        # Raw bytes in, pre-serialised bytes out: rclpy's message conversion would be most
        # of this node's work per step (convert.JointStateDecoder, convert.PreSerialized).
        self._state_dec = convert.JointStateDecoder(convert.STATE_FIELDS)
        self._sensors_dec = convert.JointStateDecoder(SensorReport.field_names())
        self._situation_enc = convert.joint_state_encoder(Situation.field_names(),
                                                          convert.MAP_FRAME)
        self.create_subscription(JointState, "state", self.on_state, STATE_QOS, raw=True)
        self.create_subscription(JointState, "sensors", self.on_sensors, STATE_QOS, raw=True)
        self.get_logger().info(f"assessing {self.get_namespace()}")

    def on_state(self, data: bytes) -> None:
        fast = self._state_dec.decode(data)
        if fast is not None:  # the simulator's layout: every field, in order
            self._arrived(fast[0], self.states, AircraftState(*fast[1]))
            return
        msg = deserialize_message(data, JointState)
        try:
            state = convert.joint_state_to_state(msg)
        except ValueError as exc:
            self._reject("state", exc)
            return
        self._arrived(convert.time_to_ns(msg.header.stamp), self.states, state)

    def on_sensors(self, data: bytes) -> None:
        fast = self._sensors_dec.decode(data)
        try:
            if fast is not None:
                stamp, report = fast[0], SensorReport.from_floats(self._sensors_dec.fields,
                                                                 fast[1])
            else:
                msg = deserialize_message(data, JointState)
                stamp = convert.time_to_ns(msg.header.stamp)
                report = convert.joint_state_to_sensor_report(msg)
        except ValueError as exc:
            self._reject("sensors", exc)
            return
        self._arrived(stamp, self.reports, report)

    def _reject(self, what: str, exc: ValueError) -> None:
        self.rejected += 1
        self.get_logger().warn(f"{what} rejected ({self.rejected}): {exc}",
                               throttle_duration_sec=1.0)

    def _arrived(self, stamp: int, store: dict[int, AircraftState] | dict[int, SensorReport],
                 item: AircraftState | SensorReport) -> None:
        horizon_ns = MAX_PENDING_STEPS * convert.STEP_NS
        if stamp < self.newest_ns - horizon_ns:
            self.get_logger().info("sim time jumped back: a new engagement, clearing buffers")
            self.states.clear()
            self.reports.clear()
            self.newest_ns = -1
        store[stamp] = item
        self.newest_ns = max(self.newest_ns, stamp)
        if stamp in self.states and stamp in self.reports:
            self._publish(stamp, self.states.pop(stamp), self.reports.pop(stamp))
        self._drop_older_than(self.newest_ns - horizon_ns)

    def _publish(self, stamp: int, state: AircraftState, report: SensorReport) -> None:
        sit = assess(state, report)
        self.pub.publish(self._situation_enc.encode(stamp, sit.as_floats()))

    def _drop_older_than(self, limit_ns: int) -> None:
        for store, what in ((self.states, "state"), (self.reports, "sensors")):
            old = [k for k in store if k < limit_ns]
            for k in old:
                del store[k]
            if old:
                self.dropped += len(old)
                self.get_logger().warn(f"{len(old)} {what} without a partner dropped "
                                       f"({self.dropped} in all)", throttle_duration_sec=1.0)


def main(args: list[str] | None = None) -> int:
    """Console script ``situation_node``: 0 on shutdown, 2 on a bad parameter."""
    return spin_node(SituationNode, "situation_node", args, (ConfigError,))


if __name__ == "__main__":
    sys.exit(main())
