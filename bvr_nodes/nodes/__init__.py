"""Thin rclpy adapters, one module per executable (see each module's docstring).

Shared helpers of the node layer live in :mod:`bvr_nodes.nodes.convert` (message <->
dataclass conversion) and :mod:`bvr_nodes.nodes.qos` (QoS profiles); this module finds the
package's installed data (``share/bvr_nodes``).
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

PACKAGE = "bvr_nodes"


def share_dirs() -> list[Path]:
    """Candidate ``share/bvr_nodes`` folders, best first.

    | order | install kind | where |
    | --- | --- | --- |
    | 1 | sourced colcon / ROS workspace | the ament index (``AMENT_PREFIX_PATH``) |
    | 2 | colcon install or pip wheel, not sourced | ``<prefix>/share/bvr_nodes`` of the prefix this module is installed under |
    | 3 | pip wheel into a virtual environment | ``sys.prefix/share/bvr_nodes`` |
    | 4 | source checkout (``pip install -e``) | the repository root (holds ``package.xml`` and ``config/``) |
    """
    found: list[Path] = []
    try:
        from ament_index_python.packages import get_package_share_directory

        found.append(Path(get_package_share_directory(PACKAGE)))
    except (LookupError, OSError, ValueError, ImportError):
        pass  # Not in a sourced workspace: fall back to the layouts below.
    here = Path(__file__).resolve()
    # <prefix>/lib/pythonX.Y/site-packages/bvr_nodes/nodes/__init__.py -> <prefix>
    if len(here.parents) > 5 and here.parents[3].name.startswith("python"):
        found.append(here.parents[5] / "share" / PACKAGE)
    found.append(Path(sys.prefix) / "share" / PACKAGE)
    found.append(here.parents[2])
    return found


def share_path(*parts: str) -> Path:
    """Path of an installed data file, e.g. ``share_path("config", "scenario_default.yaml")``.

    Raises ``FileNotFoundError`` listing every folder searched.
    """
    dirs = share_dirs()
    for d in dirs:
        candidate = d.joinpath(*parts)
        if candidate.exists() and (d / "package.xml").is_file():
            return candidate
    raise FileNotFoundError(f"{os.path.join(*parts)} not found in {', '.join(map(str, dirs))}")


def executable(name: str) -> Path:
    """Path of a node executable (console script), e.g. ``executable("simulator_node")``.

    Looks beside the running interpreter (virtual environment), in ``<prefix>/lib/bvr_nodes``
    of the install prefixes above (colcon) and on ``PATH``; raises ``FileNotFoundError``.
    """
    import shutil

    candidates = [Path(sys.executable).parent / name]
    candidates += [d.parent.parent / "lib" / PACKAGE / name for d in share_dirs()]
    on_path = shutil.which(name)
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    raise FileNotFoundError(f"executable {name} not found in {', '.join(map(str, candidates))}")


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
