"""A minimal external tactics node: your own tactics flying a ``bvr-engage`` seat.

    bvr-engage --blue external --domain-id 42          # prints what to start, then waits
    ROS_DOMAIN_ID=42 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \\
        python examples/external_tactics_node.py --ros-args -r __ns:=/blue

It reads the aircraft's own state and sensors (``sensor_msgs/JointState``, fields by name: see
``/blue/state`` and ``/blue/sensors``) and answers every state with a setpoint stamped like
it, so the lockstep graph stays deterministic. Standard messages only: nothing of bvr_nodes
is imported, any ROS 2 client can do the same.

| situation | setpoint |
| --- | --- |
| missile warning | turn away from the missile's bearing, dive to 4 km, full speed |
| radar track | point at the target at 8 km, 320 m/s; fire once on the launch cue |
| nothing known | hold the current heading, 8 km, 280 m/s |
"""

import math
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

SETPOINT_NAMES = ["heading_rad", "altitude_m", "speed_mps", "row", "fire"]


class ExternalTactics(Node):
    def __init__(self) -> None:
        super().__init__("external_tactics")
        self.pending: dict[tuple[int, int], dict[str, dict[str, float]]] = {}
        self.fired_at: float | None = None
        self.answered = 0
        self.pub = self.create_publisher(JointState, "setpoint", 10)
        self.create_subscription(JointState, "sensors", self.on_sensors, 10)
        self.create_subscription(JointState, "state", self.on_state, 10)

    def on_sensors(self, msg: JointState) -> None:
        self._arrived(msg, "sensors")

    def on_state(self, msg: JointState) -> None:
        self._arrived(msg, "state")

    def _arrived(self, msg: JointState, kind: str) -> None:
        """Answer a step once its state and its sensors are both here (either comes first)."""
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        got = self.pending.setdefault(stamp, {})
        got[kind] = dict(zip(msg.name, msg.position))
        if len(got) == 2:
            self.answer(msg.header.stamp, got["state"], got["sensors"])
        for old in [k for k in self.pending if k < stamp]:  # a resent or skipped step
            del self.pending[old]

    def answer(self, stamp, state: dict[str, float], seen: dict[str, float]) -> None:
        heading, altitude, speed, fire = state["heading_rad"], 8000.0, 280.0, 0.0
        if seen["mwr_warning"] > 0.5 and math.isfinite(seen["missile_bearing_rad"]):
            heading, altitude, speed = seen["missile_bearing_rad"] + math.pi, 4000.0, 400.0
        elif seen["radar_track"] > 0.5:
            heading, speed = seen["target_bearing_rad"], 320.0
            if seen["launch_cue"] > 0.5 and self.fired_at is None:
                fire, self.fired_at = 1.0, state["time_s"]
        out = JointState(name=SETPOINT_NAMES,
                         position=[heading % (2 * math.pi), altitude, speed, 0.5, fire])
        out.header.stamp = stamp
        self.pub.publish(out)
        self.answered += 1


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = ExternalTactics()
    try:
        # Short slices rather than rclpy.spin(): a SIGTERM that lands between spin's wait sets
        # can go unseen by it, and the slices end within 0.5 s of the context shutting down.
        while rclpy.ok(context=node.context):
            rclpy.spin_once(node, timeout_sec=0.5)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # Ctrl-C or SIGTERM
    finally:
        print(f"answered {node.answered} states", file=sys.stderr, flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
