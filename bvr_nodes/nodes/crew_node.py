"""crew_node: the situation, tactics and actor nodes of several aircraft in one process.

The same three node classes as ``situation_node``, ``tactics_node`` and ``actor_node``, one of
each per aircraft in its namespace (``/red1/situation_node``, ...), with the same topics and
parameters (each reads its own section of the parameter file by its full name), spun by one
executor. What it saves is the process: one Python interpreter and one torch for a whole
team instead of three interpreters and a torch per aircraft (``bvr-engage --crew``; measured
in ``bench/engagement_teams.py``). The messages between the nodes still go through DDS, so
a bag, a parity test or a ROS tool sees the same graph.

Parameters (of the node ``/crew_node`` itself):

| parameter | type | meaning |
| --- | --- | --- |
| ``aircraft`` | string array | the aircraft whose nodes this process hosts (a ROS name each) |

Exit codes: 0 on Ctrl-C / SIGTERM, 2 on a start-up error (a bad parameter, an unloadable
actor) naming the node.
"""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from bvr_nodes.core.common.config import AIRCRAFT_NAME, ConfigError
from bvr_nodes.core.flight.policy import ModelLoadError
from bvr_nodes.nodes import SPIN_TIMEOUT_S, ignore_exit_signals, make_executor
from bvr_nodes.nodes.actor_node import ActorNode
from bvr_nodes.nodes.situation_node import SituationNode
from bvr_nodes.nodes.tactics_node import TacticsNode

#: Per aircraft, in start order (as ``bvr-engage`` starts the separate processes).
HOSTED = (SituationNode, TacticsNode, ActorNode)


def build(host: Node) -> list[Node]:
    """The hosted nodes of ``host``'s ``aircraft`` parameter (``ValueError`` naming a bad one)."""
    names = host.declare_parameter(
        "aircraft", Parameter.Type.STRING_ARRAY,
        ParameterDescriptor(description="aircraft whose situation, tactics and actor nodes "
                            "this process hosts")).value or []
    bad = [n for n in names if not AIRCRAFT_NAME.fullmatch(n)]
    if bad or not names:
        raise ValueError(f"parameter aircraft: expected aircraft names, got {list(names)!r}")
    nodes: list[Node] = []
    for name in names:
        for cls in HOSTED:
            try:
                nodes.append(cls(namespace=f"/{name}"))
            except (ConfigError, ModelLoadError, ValueError) as exc:
                raise ValueError(f"/{name}/{cls.__name__}: {exc}") from exc
    return nodes


def main(args: list[str] | None = None) -> int:
    """Console script ``crew_node`` (module docstring)."""
    rclpy.init(args=args)
    host = Node("crew_node")
    try:
        nodes = build(host)
    except ValueError as exc:
        print(f"crew_node: {exc}", file=sys.stderr)
        host.destroy_node()
        rclpy.try_shutdown()
        return 2
    executor = make_executor(host.context)
    never = Future()
    try:
        for node in (host, *nodes):
            executor.add_node(node)
        while host.context.ok():  # slices, as spin_node (see there)
            executor.spin_until_future_complete(never, timeout_sec=SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_exit_signals()
        executor.shutdown()
        for node in (*nodes, host):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
