"""Thin rclpy adapters, one module per executable (see each module's docstring).

Shared helpers of the node layer live in :mod:`bvr_nodes.nodes.convert` (message <->
dataclass conversion) and :mod:`bvr_nodes.nodes.qos` (QoS profiles); the lookup of the
package's installed data (``share/bvr_nodes``) is :mod:`bvr_nodes.paths`, re-exported here.
"""

from __future__ import annotations

import os
import signal
import sys

from bvr_nodes.paths import PACKAGE, executable, share_dirs, share_path

__all__ = ["PACKAGE", "executable", "ignore_exit_signals", "make_executor", "share_dirs",
           "share_path", "spin_node"]


def spin_node(factory, name: str, args: list[str] | None = None,
              startup_errors: tuple[type[BaseException], ...] = (ValueError,)) -> int:
    """The ``main()`` of a node executable: init, build, spin, clean shutdown.

    A start-up error of a type in ``startup_errors`` (a bad parameter, a corrupt model) prints
    one line ``<name>: <message>`` to stderr and returns 2; Ctrl-C / SIGTERM return 0. The node
    spins in :func:`make_executor`'s executor.
    """
    import rclpy

    rclpy.init(args=args)
    try:
        node = factory()
    except startup_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    return spin_nodes([node])


def spin_nodes(nodes: list) -> int:
    """Spin ``nodes`` (one context) in one :func:`make_executor` executor until shutdown, then
    destroy them in reverse order and shut rclpy down; returns 0 (Ctrl-C / SIGTERM included)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.task import Future

    executor = make_executor(nodes[0].context)
    never = Future()
    try:
        for node in nodes:
            executor.add_node(node)
        # Slices of spin_until_future_complete, not spin(): this rclpy's EventsExecutor.spin()
        # never hands a message from another process to its callbacks (and ignores SIGINT);
        # a slice handles every message in it in C++ (spin_once returns after each one).
        while nodes[0].context.ok():
            executor.spin_until_future_complete(never, timeout_sec=SPIN_TIMEOUT_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_exit_signals()
        executor.shutdown()
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def ignore_exit_signals() -> None:
    """SIGINT and SIGTERM ignored from now on: called where a node's teardown begins. A second
    signal there (the orchestrator's SIGTERM to a slow exit, a user's second Ctrl-C) would
    raise in the middle of ``destroy_node`` and end the process with a traceback and an
    unclean status. SIGKILL still ends a teardown that hangs. Nothing is restored: the process
    is ending (a restored handler would reopen the window until it exits)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)


#: Wall seconds of one spin slice of :func:`spin_node` (then it checks the context).
SPIN_TIMEOUT_S = 0.5
#: ``BVR_EXECUTOR``: ``events`` (default) or ``single`` (rclpy's SingleThreadedExecutor).
EXECUTOR_ENV = "BVR_EXECUTOR"


def make_executor(context=None):
    """The executor a node spins in: rclpy's EventsExecutor (C++; a callback costs far less
    than with the SingleThreadedExecutor, which rebuilds its wait set in Python for each one:
    about half of a lockstep graph's CPU per step), or the SingleThreadedExecutor with
    ``BVR_EXECUTOR=single`` or where rclpy has no EventsExecutor (before Jazzy's 7.1.4)."""
    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get(EXECUTOR_ENV, "events") != "single":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            pass
        else:
            return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)
