"""The orchestrator's own ROS 2 participant (rclpy, imported only when a round starts).

It joins the round's graph as the nodes do, hears ``/engagement/events`` and
``/simulator/stats``, announces every contract topic before step 0 (so that the recorder
subscribes early), primes the tactical actors, and looks at the graph (which endpoints are up,
who has matched whom).

| name | what |
| --- | --- |
| ``_RosSide`` | the participant (used by :class:`~bvr_nodes.orchestrator.round.Round` only) |
| ``ROUND_NODES``, ``rounds_on_domain`` | the nodes every round has; which of them a domain holds already |
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bvr_nodes.orchestrator.environment import graph_env
from bvr_nodes.orchestrator.graph import SEAT_NODES, TACTICAL_SEATS, NodeSpec, endpoints

#: Nodes every round's graph has (``bvr-engage``'s own participant, the simulator): one of
#: them on a domain means another round there (any other node may be a user's, such as the
#: external seat's tactics, started before ``bvr-engage``).
ROUND_NODES = ("/bvr_engage", "/simulator_node")


def rounds_on_domain(domain_id: int, listen_s: float = 4.0) -> list[str]:
    """The :data:`ROUND_NODES` a participant on ``domain_id`` sees within ``listen_s``
    (stops at the first): whether another round runs there. A participant with Fast DDS's
    default discovery (a node started by hand) was seen after 2-3 s here; a round's (its
    profile announces every 250 ms) at once. The participant joins with the
    graph's Fast DDS profile: Fast DDS reads a profile once per process, at its first
    participant, and the rounds' own participant must get it."""
    import tempfile
    import time

    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from bvr_nodes.orchestrator.environment import FASTDDS_PROFILE

    with tempfile.NamedTemporaryFile("w", suffix=".xml", prefix="bvr_engage_") as profile:
        profile.write(FASTDDS_PROFILE)
        profile.flush()
        os.environ.update({k: v for k, v in graph_env(domain_id, Path(profile.name)).items()
                           if k.startswith(("ROS_AUTOMATIC", "FASTRTPS_"))})
        context = Context()
        rclpy.init(context=context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        try:
            node = rclpy.create_node("bvr_engage_probe", context=context, enable_rosout=False,
                                     start_parameter_services=False)
            deadline = time.monotonic() + listen_s
            while True:
                seen = sorted({f"{ns.rstrip('/')}/{n}" for n, ns in
                               node.get_node_names_and_namespaces()} & set(ROUND_NODES))
                if seen or time.monotonic() >= deadline:
                    return seen
                time.sleep(0.05)
        finally:
            rclpy.try_shutdown(context=context)


class _RosSide:
    """The orchestrator's own participant: hears ``/engagement/events``, announces the topics
    the recorder must subscribe to before step 0, and looks at the graph."""

    def __init__(self, domain_id: int, on_event: Callable[[str], None],
                 profile: Path | None = None) -> None:
        # This process joins the graph as its nodes do (Fast DDS reads the profile once, at
        # its first participant: later rounds reuse it, it is the same text).
        os.environ.update({k: v for k, v in graph_env(domain_id, profile).items()
                           if k.startswith(("ROS_AUTOMATIC", "FASTRTPS_"))})
        for k in ("ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS"):
            os.environ.pop(k, None)
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from bvr_nodes.nodes.qos import EVENTS_QOS, STATS_QOS

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("bvr_engage", context=self.context, enable_rosout=False,
                                      start_parameter_services=False)
        self.events_sub = self.node.create_subscription(
            String, "/engagement/events", lambda m: on_event(m.data), EVENTS_QOS)
        self.stats: dict[str, float] = {}  # latest /simulator/stats: progress if no end event
        self.node.create_subscription(JointState, "/simulator/stats", self._on_stats, STATS_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.placeholders: list[Any] = []
        self.domain_id = domain_id
        #: Aircraft → the latest counters of its actor_node (``<ac>/actor_stats``).
        self.actor_stats: dict[str, dict[str, float]] = {}

    def watch_actors(self, names: list[str]) -> None:
        """Hear ``/<name>/actor_stats`` of each aircraft's actor (the summary's
        ``actor_counters``); rare messages: on a change only."""
        from sensor_msgs.msg import JointState

        from bvr_nodes.nodes.qos import STATS_QOS

        for n in names:
            self.node.create_subscription(
                JointState, f"/{n}/actor_stats",
                lambda m, n=n: self.actor_stats.__setitem__(n, dict(zip(m.name, m.position))),
                STATS_QOS)

    def duplicated_nodes(self, specs: list[NodeSpec]) -> list[str]:
        """The nodes of ``specs`` that the graph lists more than once (another graph's node of
        the same name on this domain)."""
        seen: dict[str, int] = {}
        for name, ns in self.node.get_node_names_and_namespaces():
            fqn = f"{ns.rstrip('/')}/{name}"
            seen[fqn] = seen.get(fqn, 0) + 1
        return [s.fqn for s in specs if seen.get(s.fqn, 0) > 1]

    def announce(self, seats: dict[str, str], scenario: dict[str, Any]) -> list[str]:
        """Publishers (never used) on every contract topic of this round, with the profile its
        real publisher offers; returns the topic names."""
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState, Joy
        from std_msgs.msg import String
        from visualization_msgs.msg import MarkerArray

        from bvr_nodes.nodes import qos

        topics: list[tuple[str, type, Any]] = [
            ("/clock", Clock, qos.CLOCK_QOS), ("/engagement/events", String, qos.EVENTS_QOS),
            ("/visualization/markers", MarkerArray, qos.MARKER_QOS),
            ("/simulator/stats", JointState, qos.STATS_QOS)]
        for name, seat in seats.items():
            topics += [(f"/{name}/odom", Odometry, qos.STATE_QOS),
                       (f"/{name}/state", JointState, qos.STATE_QOS),
                       (f"/{name}/sensors", JointState, qos.STATE_QOS),
                       (f"/{name}/control", Joy, qos.CONTROL_QOS)]
            if "tactics_node" in SEAT_NODES[seat]:
                topics += [(f"/{name}/situation", JointState, qos.CHAIN_QOS),
                           (f"/{name}/setpoint", JointState, qos.CHAIN_QOS),
                           (f"/{name}/tactic", JointState, qos.CHAIN_QOS)]
        self.placeholders = [self.node.create_publisher(t, n, q) for n, t, q in topics]
        return [n for n, _, _ in topics]

    def events_matched(self) -> bool:
        """Whether this participant's events subscription has matched a publisher."""
        return self.events_sub.get_publisher_count() > 0

    def events_diagnosis(self) -> str:
        """What this participant knows of the events publisher (for a start-up time-out)."""
        pubs = self.node.get_publishers_info_by_topic("/engagement/events")
        nodes = sorted(f"{ns.rstrip('/')}/{n}" for n, ns in
                       self.node.get_node_names_and_namespaces())
        return (f"this process sees {len(pubs)} publisher(s) of /engagement/events, "
                f"{self.events_sub.get_publisher_count()} matched; nodes {nodes}")

    def _on_stats(self, msg: Any) -> None:
        self.stats = dict(zip(msg.name, msg.position))

    def priming_publishers(self, names: list[str]) -> list[Any]:
        """A ``<ac>/setpoint`` publisher per tactical aircraft, for :meth:`prime`."""
        from sensor_msgs.msg import JointState

        from bvr_nodes.nodes.qos import CHAIN_QOS

        pubs = [self.node.create_publisher(JointState, f"/{n}/setpoint", CHAIN_QOS)
                for n in names]
        self.placeholders += pubs
        return pubs

    def all_matched(self, pub: Any) -> bool:
        """Whether ``pub`` has matched every subscriber of its topic in the graph (>= 1)."""
        n = self.node.count_subscribers(pub.topic_name)
        return n > 0 and pub.get_subscription_count() >= n

    def prime(self, pubs: list[Any], aircraft: list[dict[str, Any]]) -> None:
        """Send each tactical actor its hold setpoint, stamped one step before step 0.

        ``actor_node`` acts at once on a state while it has never heard a setpoint (so that a
        seat without tactics flies) and waits for the setpoint stamped like the state once it
        has. Primed, it waits from step 0 on, so whether the tactics' first setpoints beat the
        next state is no longer a race, and a lost chain message is repaired by the
        simulator's resend instead of flying the hold setpoint: the same seed gives the same
        engagement. The message (initial heading, altitude, speed; ROW 0.5; no fire) is what
        the actor would fly anyway until its first setpoint; the bag keeps it (stamp -0.2 s).
        """
        from rclpy.duration import Duration

        from bvr_nodes.core.tactics.maneuvers import Setpoint
        from bvr_nodes.nodes import convert

        for pub, a in zip(pubs, aircraft):
            hold = Setpoint(math.radians(a["heading_deg"]) % (2.0 * math.pi),
                            float(a["altitude_m"]), float(a["speed_mps"]), 0.5, False)
            pub.publish(convert.named_vector_to_joint_state(
                Setpoint.field_names(), hold.as_floats(), -convert.STEP_NS))
        for pub in pubs:
            pub.wait_for_all_acked(Duration(seconds=5.0))

    def unannounce(self) -> None:
        for p in self.placeholders:
            self.node.destroy_publisher(p)
        self.placeholders = []

    def recorder_subscribed(self, topics: list[str]) -> bool:
        return all(any(i.node_name == "recorder_node" and i.node_namespace == "/"
                       for i in self.node.get_subscriptions_info_by_topic(t)) for t in topics)

    def external_publishers(self, names: list[str]) -> bool:
        """Whether each ``/<name>/setpoint`` has a publisher that is not this process."""
        me = self.node.get_name()
        return all(any(i.node_name != me for i in
                       self.node.get_publishers_info_by_topic(f"/{n}/setpoint"))
                   for n in names)

    def node_up(self, spec: NodeSpec) -> bool:
        """Whether every endpoint of ``spec`` (:func:`endpoints`) is in the graph (a crew:
        of every node it hosts)."""
        if spec.members:
            return all(self.node_up(m) for m in spec.members)
        ns = f"/{spec.namespace}" if spec.namespace else "/"
        ep = endpoints(spec, spec.seat in TACTICAL_SEATS)

        def has(infos: list[Any]) -> bool:
            return any(i.node_name == spec.exe and i.node_namespace == ns for i in infos)

        return all(has(self.node.get_publishers_info_by_topic(t)) for t in ep["pub"]) and \
            all(has(self.node.get_subscriptions_info_by_topic(t)) for t in ep["sub"])

    def spin(self, timeout_s: float) -> None:
        self.executor.spin_once(timeout_sec=timeout_s)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
