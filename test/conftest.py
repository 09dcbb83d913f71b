"""Shared fixtures for the graph tests: an isolated DDS domain, an rclpy context, node processes.

| fixture | scope | gives |
| --- | --- | --- |
| ``ros_domain`` | module | a ``ROS_DOMAIN_ID`` of its own (also set in ``os.environ``, restored after) |
| ``ros_context`` | module | an initialised ``rclpy.Context`` on that domain (shut down after) |
| ``start_node`` | function | ``start_node(exe, *ros_args, ns=None) -> NodeProcess``; every process is stopped (SIGINT, then SIGKILL) at teardown |

Domain ids are allocated here and nowhere else: :func:`allocate_domains` hands each caller
(the ``ros_domain`` fixture, or a module that needs its id at import or a block of ids for
``bvr-engage --domain-id``) ids of :data:`TEST_DOMAINS` that no other caller in this pytest run
got and that no DDS participant on this host holds (probed, so two suites on one machine do
not meet). :data:`TEST_DOMAINS` lies inside ROS 2's documented safe range for Linux (0..101),
below the ids ``bvr-engage`` picks for itself (``orchestrator.DOMAIN_RANGE``). Discovery is
limited to this host (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) so tests never reach the
network.

Markers (``pyproject.toml``; every module sets one in ``pytestmark``): ``unit`` (no DDS, fast),
``graph`` (starts rclpy nodes or node processes), ``slow`` (a module that takes more than
~20 s). ``./test.sh -m "not slow"`` is the quick loop (CONTRIBUTING.md).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # before any rclpy init
os.environ.setdefault("JSBSIM_DEBUG", "0")  # no JSBSim banner per aircraft

#: ``ROS_DOMAIN_ID`` values of the tests (``orchestrator.DOMAIN_RANGE`` is above them).
TEST_DOMAINS = (1, 79)
_allocated: set[int] = set()


def allocate_domains(n: int = 1) -> tuple[int, int]:
    """``(lo, hi)``: ``n`` consecutive ``ROS_DOMAIN_ID`` values of :data:`TEST_DOMAINS`, given to
    no other caller in this pytest run and held by no DDS participant on this host. The search
    starts at a pid-derived id so that concurrent suites rarely probe the same ids first."""
    from bvr_nodes.orchestrator.environment import domain_in_use

    lo, hi = TEST_DOMAINS
    span = hi - lo + 1
    start = (os.getpid() * 7) % span
    for k in range(span):
        first = lo + (start + k) % span
        block = range(first, first + n)
        if block[-1] > hi or any(d in _allocated or domain_in_use(d) for d in block):
            continue
        _allocated.update(block)
        return first, block[-1]
    raise RuntimeError(f"no {n} free ROS_DOMAIN_ID in {TEST_DOMAINS} ({len(_allocated)} taken)")


def allocate_domain() -> int:
    """One ``ROS_DOMAIN_ID`` of this pytest run's own (:func:`allocate_domains`)."""
    return allocate_domains(1)[0]


@pytest.fixture(scope="module")
def ros_domain() -> Iterator[int]:
    """A ROS_DOMAIN_ID for this test module, exported to os.environ for its lifetime."""
    domain = allocate_domain()
    saved = os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    try:
        yield domain
    finally:
        if saved is None:
            os.environ.pop("ROS_DOMAIN_ID", None)
        else:
            os.environ["ROS_DOMAIN_ID"] = saved


@pytest.fixture(scope="module")
def ros_context(ros_domain: int) -> Iterator:
    """An rclpy context on ``ros_domain`` (own context: other modules may use the default)."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


class NodeProcess:
    """A node executable run as a subprocess; stdout and stderr go to files (never a full pipe)."""

    def __init__(self, args: list[str], env: dict[str, str], log_dir: Path) -> None:
        self.args = args
        name = Path(args[0]).name
        self.stdout_path = log_dir / f"{name}.{os.getpid()}.{id(self)}.out"
        self.stderr_path = self.stdout_path.with_suffix(".err")
        with open(self.stdout_path, "wb") as out, open(self.stderr_path, "wb") as err:
            self.proc = subprocess.Popen(args, env=env, stdout=out, stderr=err)

    @property
    def returncode(self) -> int | None:
        return self.proc.poll()

    def wait(self, timeout_s: float) -> int:
        return self.proc.wait(timeout=timeout_s)

    def stdout(self) -> str:
        return self.stdout_path.read_text(errors="replace")

    def stderr(self) -> str:
        return self.stderr_path.read_text(errors="replace")

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGINT (rclpy's orderly shutdown), then SIGKILL if it lingers; the return code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=timeout_s)
        return self.proc.returncode


def executable(name: str) -> str:
    """A console script of this environment (the venv's bin beside the interpreter)."""
    path = Path(sys.executable).with_name(name)
    if not path.exists():
        pytest.fail(f"{name} is not installed beside {sys.executable}: run pip install -e .")
    return str(path)


@pytest.fixture
def start_node(ros_domain: int, tmp_path: Path) -> Iterator[Callable[..., NodeProcess]]:
    """Factory starting node executables in the module's domain; all stopped at teardown."""
    started: list[NodeProcess] = []
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1"}

    def start(exe: str, *ros_args: str, ns: str | None = None) -> NodeProcess:
        args = [executable(exe), "--ros-args", *ros_args]
        if ns is not None:
            args += ["-r", f"__ns:={ns}"]
        proc = NodeProcess(args, env, tmp_path)
        started.append(proc)
        return proc

    try:
        yield start
    finally:
        for proc in started:
            proc.stop()
