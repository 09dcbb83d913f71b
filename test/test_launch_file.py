"""The ROS 2 launch file: valid Python, and the same graph as ``bvr-engage`` (no ``launch``
package here, so it is read, not run)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from bvr_nodes import orchestrator as orch
from bvr_nodes.core.tactics import seats

pytestmark = pytest.mark.unit

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "engage.launch.py"


def _literal(name: str):
    tree = ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError(f"{name} not found in {LAUNCH}")


def test_launch_file_compiles_and_defines_its_entry_point() -> None:
    code = compile(LAUNCH.read_text(), str(LAUNCH), "exec")
    assert "generate_launch_description" in code.co_names or \
        "generate_launch_description" in LAUNCH.read_text()


def test_launch_file_starts_the_orchestrators_graph() -> None:
    seats = _literal("SEAT_NODES")
    assert _literal("RED_SEAT") == orch.RED_SEAT
    for seat, nodes in orch.SEAT_NODES.items():
        if seat == "human":  # needs the orchestrator's foreground terminal
            continue
        assert tuple(seats[seat]) == tuple(nodes), seat
    assert set(seats) - set(orch.SEAT_NODES) <= {"external"}


def test_the_launch_files_seats_are_the_registrys() -> None:
    """The launch file writes the registry's graph out: every seat but ``human`` (it needs the
    orchestrator's terminal), with the same nodes, and the registry's red seat."""
    assert {k: tuple(v) for k, v in _literal("SEAT_NODES").items()} == seats.launch_seat_nodes()
    assert _literal("RED_SEAT") == seats.RED_SEAT
    assert set(seats.SEATS) - set(_literal("SEAT_NODES")) == {"human"}


def test_the_launch_file_is_installed() -> None:
    setup = (LAUNCH.parents[1] / "setup.py").read_text()
    assert "launch/*.launch.py" in setup


def _simulator_call() -> ast.Call:
    tree = ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and any(
                k.arg == "executable" and isinstance(k.value, ast.Constant)
                and k.value.value == "simulator_node" for k in node.keywords):
            return node
    raise AssertionError("no simulator_node in the launch file")


def test_the_launch_ends_with_the_engagement() -> None:
    """Issue 28: ``ros2 launch`` kept running after the engagement ended."""
    on_exit = [k for k in _simulator_call().keywords if k.arg == "on_exit"]
    assert on_exit, "the simulator node has no on_exit action"
    call = on_exit[0].value
    assert isinstance(call, ast.Call) and getattr(call.func, "id", "") == "Shutdown"


def test_the_launch_takes_the_seed_its_docstring_shows() -> None:
    text = LAUNCH.read_text()
    assert "seed:=3" in text  # the docstring's example
    assert 'DeclareLaunchArgument("seed"' in text
    params = next(k for k in _simulator_call().keywords if k.arg == "parameters").value
    keys = [k.value for d in ast.walk(params) if isinstance(d, ast.Dict) for k in d.keys
            if isinstance(k, ast.Constant)]
    assert "seed" in keys  # handed to simulator_node's seed parameter
