"""actor_node's counters on ``<ac>/actor_stats`` over real DDS (issue 28, case 5: they were in
throttled log lines only, and ``summary.json`` showed the simulator's ``rejected: 0``).

An actor_node (PID) in ``/red``; this process sends it bad setpoints and reads the counters.
"""

from __future__ import annotations

import math
import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from bvr_nodes.core.tactics.maneuvers import Setpoint
from bvr_nodes.nodes import convert
from bvr_nodes.nodes.contract import ACTOR_COUNTERS
from bvr_nodes.nodes.qos import CHAIN_QOS, STATS_QOS

pytestmark = pytest.mark.graph


def test_rejected_and_clamped_setpoints_are_counted_on_actor_stats(ros_context,
                                                                  start_node) -> None:
    import rclpy

    node = rclpy.create_node("actor_stats_test", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    seen: list[dict[str, float]] = []
    node.create_subscription(JointState, "/red/actor_stats",
                             lambda m: seen.append(dict(zip(m.name, m.position))), STATS_QOS)
    sp_pub = node.create_publisher(JointState, "/red/setpoint", CHAIN_QOS)
    actor = start_node("actor_node", "-p", "model_path:=pid", ns="/red")

    def spin_until(done, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while not done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return done()

    try:
        # Transient local: the zeros of its start reach a reader that joins later.
        assert spin_until(lambda: bool(seen) and sp_pub.get_subscription_count() > 0, 60.0), \
            actor.stderr()[-2000:]
        assert tuple(seen[-1]) == ACTOR_COUNTERS and not any(seen[-1].values())
        names = Setpoint.field_names()
        bad = Setpoint(0.0, 6000.0, 250.0, 0.5).as_floats()
        bad[names.index("altitude_m")] = math.nan
        for stamp, values, fields in (
                (1, bad, names),                                     # NaN: rejected
                (2, [0.0, 6000.0], ["heading_rad", "altitude_m"]),   # short: rejected
                (3, Setpoint(0.0, -1e9, 250.0, 0.5).as_floats(), names)):  # clamped
            sp_pub.publish(convert.named_vector_to_joint_state(fields, values, stamp))
        assert spin_until(lambda: seen[-1]["rejected"] == 2 and seen[-1]["clamped"] == 1, 20.0), \
            (seen[-1], actor.stderr()[-2000:])
        assert seen[-1]["wait_timeouts"] == 0
    finally:
        executor.shutdown()
        node.destroy_node()
