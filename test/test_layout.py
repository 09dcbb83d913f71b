"""The import rules of the package layout (no ROS in the core; no import runs back up)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from bvr_nodes.core import ROOMS

pytestmark = pytest.mark.unit

PKG = Path(__file__).resolve().parents[1] / "bvr_nodes"
ROS = {"rclpy", "rosidl_runtime_py", "builtin_interfaces", "std_msgs", "sensor_msgs", "nav_msgs",
       "geometry_msgs", "rosgraph_msgs", "visualization_msgs", "rcl_interfaces"}
#: Layers, lowest first: a layer imports only layers before it (``models`` is data only,
#: ``paths`` finds the installed data and executables, ``bags`` reads and rebuilds
#: rosbag2 files for the recorder and the report, ``live`` builds what the live viewer nodes
#: send and the ACMI lines the file export shares).
LAYERS = ("models", "paths", "core", "bags", "live", "nodes", "training", "analysis",
          "orchestrator")
#: Layers that run without a ROS graph: they never import the node adapters or the
#: orchestrator (the ROS-free helpers they share live in the layers below ``nodes``).
OFFLINE = ("training", "analysis")


def _imports(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
            if node.module in ("bvr_nodes", "bvr_nodes.core"):
                out += [f"{node.module}.{a.name}" for a in node.names]
    return out


def test_the_core_never_imports_ros_or_a_higher_layer() -> None:
    for path in (PKG / "core").rglob("*.py"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top not in ROS, f"{path}: imports {name}"
            if top == "bvr_nodes":
                assert name.startswith(("bvr_nodes.core", "bvr_nodes.models")), \
                    f"{path}: imports {name}"


def test_a_room_imports_only_lower_rooms() -> None:
    rank = {r: i for i, r in enumerate(ROOMS)}
    seen = set()
    for room in ROOMS:
        for path in (PKG / "core" / room).glob("*.py"):
            seen.add(room)
            for name in _imports(path):
                parts = name.split(".")
                if parts[:2] != ["bvr_nodes", "core"] or len(parts) < 3:
                    continue
                assert parts[2] in rank, f"{path}: imports {name}, not a room"
                assert rank[parts[2]] <= rank[room], \
                    f"{path} ({room}) imports {name} ({parts[2]} is a higher room)"
    assert seen == set(ROOMS)
    flat = [p.name for p in (PKG / "core").glob("*.py") if p.name != "__init__.py"]
    assert flat == [], f"modules outside a room: {flat}"


def test_no_layer_imports_a_higher_one() -> None:
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG).parts
        layer = rel[0].removesuffix(".py")
        if layer not in rank:
            continue
        for name in _imports(path):
            parts = name.split(".")
            if parts[0] != "bvr_nodes" or len(parts) < 2 or parts[1] not in rank:
                continue
            assert rank[parts[1]] <= rank[layer], f"{path} ({layer}) imports {name}"


def test_the_live_helpers_never_import_ros() -> None:
    for path in (PKG / "live").rglob("*.py"):
        for name in _imports(path):
            assert name.split(".")[0] not in ROS, f"{path}: imports {name}"


def test_training_and_analysis_import_neither_nodes_nor_the_orchestrator() -> None:
    for layer in OFFLINE:
        for path in (PKG / layer).rglob("*.py"):
            for name in _imports(path):
                assert not name.startswith(("bvr_nodes.nodes", "bvr_nodes.orchestrator")), \
                    f"{path} ({layer}) imports {name}"
                assert name.split(".")[0] not in ROS, f"{path} ({layer}) imports {name}"


def test_the_share_folder_lookup_imports_no_ros() -> None:
    for name in _imports(PKG / "paths.py"):
        assert name.split(".")[0] not in ROS and not name.startswith("bvr_nodes"), name


#: Most lines in one module of the package: a module holds one concept (CONTRIBUTING.md).
MAX_MODULE_LINES = 500
#: Modules allowed over the limit for now, each with why: other work is editing them, so they
#: are split once it has landed (take a module off this list when it is split).
LONG_MODULES = {
    "core/simulation/world.py": "the world with the team picture: its sensing to split out",
    "nodes/simulator_node.py": "the simulator node: its parameter handling to split out",
    "core/tactics/doctrines.py": "the rule opponents: one module per doctrine to split out",
    "analysis/tournament.py": "the tournament with teams: its team rounds to split out",
    "analysis/tournament_tables.py": "the tables with teams: the team tables to split out",
}


def test_no_module_is_over_500_lines() -> None:
    long = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG).as_posix()
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > MAX_MODULE_LINES and rel not in LONG_MODULES:
            long[rel] = lines
    assert not long, f"modules over {MAX_MODULE_LINES} lines (split them by concept): {long}"


def test_the_package_never_imports_the_experiments() -> None:
    """``experiments/`` is not installed: a package module that imported it would break."""
    for path in PKG.rglob("*.py"):
        for name in _imports(path):
            assert name.split(".")[0] != "experiments", f"{path}: imports {name}"
