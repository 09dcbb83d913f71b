"""The paper's Experiment 1 flown through the ROS graph as a user would: simulator_node and
actor_node (the shipped model) in lockstep, waypoint steering from this test's own node (a
setpoint stamped like each state). The same figures as the in-process
:func:`bvr_nodes.training.evaluate.experiment1` (which the regression tests bound)."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from bvr_nodes.core.common import frames
from bvr_nodes.core.flight.policy import ActorController
from bvr_nodes.core.tactics.maneuvers import Setpoint
from bvr_nodes.models import default_actor_path
from bvr_nodes.nodes import convert, qos
from bvr_nodes.training import evaluate

pytestmark = [pytest.mark.graph, pytest.mark.slow]

ALT_M = 20000 * frames.FT_TO_M
WAYPOINTS = [(0.0, 2000.0 * k) for k in (1, 2, 3, 4)]
STEPS = 3000


def _scenario(path: Path) -> Path:
    data = {"origin_lat_deg": 30.0, "origin_lon_deg": 120.0, "seed": 0, "mode": "lockstep",
            "max_time_s": STEPS * 0.2, "lockstep_timeout_s": 5.0,
            "aircraft": [{"name": "red", "coalition": "red", "lat_deg": 30.0, "lon_deg": 120.0,
                          "altitude_m": ALT_M, "heading_deg": 90.0, "speed_mps": 300.0}]}
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("row", [0.5])
def test_experiment1_through_the_graph(tmp_path: Path, ros_domain: int, start_node,
                                       row: float) -> None:
    rclpy.init()
    node = rclpy.create_node("experiment1_tactics")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    pub = node.create_publisher(JointState, "/red/setpoint", qos.CHAIN_QOS)
    min_dist, altitudes, events = [math.inf] * 4, [], []

    def on_state(msg: JointState) -> None:
        s = dict(zip(msg.name, msg.position))
        k = convert.time_to_ns(msg.header.stamp) // convert.STEP_NS
        if k < len(altitudes):
            return  # a lockstep resend
        altitudes.append(s["altitude_m"])
        w = min(k // 400, 3)
        de, dn = WAYPOINTS[w][0] - s["east_m"], WAYPOINTS[w][1] - s["north_m"]
        min_dist[w] = min(min_dist[w], math.hypot(de, dn))
        sp = Setpoint(frames.bearing_of_enu_vector(de, dn), ALT_M, 300.0, row)
        pub.publish(convert.named_vector_to_joint_state(Setpoint.field_names(), sp.as_floats(),
                                                        convert.time_to_ns(msg.header.stamp)))

    node.create_subscription(JointState, "/red/state", on_state, qos.STATE_QOS)
    node.create_subscription(String, "/engagement/events",
                             lambda m: events.append(json.loads(m.data)), qos.EVENTS_QOS)
    start_node("actor_node", "-p", f"model_path:={default_actor_path()}", ns="/red")
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not pub.get_subscription_count():
            executor.spin_once(timeout_sec=0.05)
        # Primed like bvr-engage: the actor then waits for each state's setpoint from step 0.
        prime = Setpoint(0.0, ALT_M, 300.0, row)
        pub.publish(convert.named_vector_to_joint_state(Setpoint.field_names(),
                                                        prime.as_floats(), -convert.STEP_NS))
        sim = start_node("simulator_node", "-p", f"scenario:={_scenario(tmp_path / 's.yaml')}",
                         "-p", "wait_for_nodes:=actor_node", "-p", "event_subscribers:=1")
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and not any(e["kind"] == "end" for e in events):
            executor.spin_once(timeout_sec=0.05)
        assert any(e["kind"] == "end" for e in events), sim.stderr()[-2000:]
    finally:
        node.destroy_node()
        rclpy.shutdown()
    end = next(e for e in events if e["kind"] == "end")
    assert not [e for e in events if e["kind"] == "crash"], events
    assert end["stats"]["red/timeouts"] == 0, end["stats"]
    assert len(altitudes) >= STEPS
    # Issue 10's Experiment 1 bounds, through the graph (full internal fuel, the default).
    assert min(altitudes) >= 3000.0, min(altitudes)
    assert sum(abs(a - ALT_M) for a in altitudes) / len(altitudes) <= 150.0
    assert max(min_dist[1:]) <= 300.0, min_dist
    # The graph flies what the in-process evaluation flies (same actor, same observation).
    ref = evaluate.experiment1(ActorController.from_file(default_actor_path()), row)
    assert abs(min(altitudes) - ref["min_altitude_m"]) < 100.0, (min(altitudes), ref)
    for got, want in zip(min_dist, ref["min_distance_m"]):
        assert abs(got - want) < 150.0, (min_dist, ref["min_distance_m"])
