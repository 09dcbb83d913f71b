"""`colcon build` of the package: a ROS workspace finds every executable and the ament index entry.

colcon silently builds a plain Python package when catkin_pkg rejects ``package.xml`` (an
invalid maintainer e-mail is enough), and then ``ros2 run`` finds nothing; so this test checks
the package type as well as the installed files, and runs an installed executable.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from catkin_pkg.package import InvalidPackage, parse_package

pytestmark = pytest.mark.graph

REPO = Path(__file__).resolve().parents[1]
COLCON = str(Path(sys.executable).with_name("colcon"))


def _setup_nodes() -> list[str]:
    """The ``NODES`` list of setup.py, read without running setup()."""
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "NODES"
                                                for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py has no NODES list")


def _colcon(tmp_path: Path, *args: str) -> str:
    done = subprocess.run([COLCON, "--log-base", str(tmp_path / "log"), *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_package_xml_is_valid_ament_python() -> None:
    package = parse_package(str(REPO))  # raises InvalidPackage (e.g. a bad e-mail)
    assert package.name == "bvr_nodes" and package.package_format == 3
    assert package.get_build_type() == "ament_python"
    assert {"rclpy", "nav_msgs", "sensor_msgs"} <= {d.name for d in package.exec_depends}


def test_colcon_build_installs_every_executable_and_the_ament_index(tmp_path: Path) -> None:
    listed = _colcon(tmp_path, "list", "--base-paths", str(REPO))
    assert f"bvr_nodes\t{REPO}\t(ros.ament_python)" in listed, listed  # not plain "python"

    _colcon(tmp_path, "build", "--base-paths", str(REPO),
            "--build-base", str(tmp_path / "build"), "--install-base", str(tmp_path / "install"))
    prefix = tmp_path / "install" / "bvr_nodes"
    nodes = _setup_nodes()
    assert "simulator_node" in nodes
    for exe in nodes:  # where `ros2 run bvr_nodes <exe>` looks
        path = prefix / "lib" / "bvr_nodes" / exe
        assert path.is_file() and os.access(path, os.X_OK), path
    share = prefix / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "bvr_nodes").is_file()
    assert (share / "bvr_nodes" / "package.xml").is_file()
    assert (share / "bvr_nodes" / "config" / "scenario_default.yaml").is_file()
    assert (share / "colcon-core" / "packages" / "bvr_nodes").is_file()

    # The installed executable runs from the install space and finds its installed share
    # folder through the ament index (a bad parameter: it must exit at once, naming it).
    site = next((prefix / "lib").glob("python3*/site-packages"))
    env = {**os.environ, "PYTHONPATH": str(site), "AMENT_PREFIX_PATH": str(prefix)}
    code = ("import bvr_nodes.nodes as n; print(n.__file__); "
            "print(n.share_path('config', 'scenario_default.yaml'))")
    probe = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                           capture_output=True, text=True, timeout=60, check=False)
    assert probe.returncode == 0, probe.stderr
    module, scenario = probe.stdout.split()
    assert module.startswith(str(site)) and scenario.startswith(str(share / "bvr_nodes"))
    run = subprocess.run([str(prefix / "lib" / "bvr_nodes" / "simulator_node"), "--ros-args",
                          "-p", "mode:=bogus"], env=env, cwd=tmp_path, capture_output=True,
                         text=True, timeout=60, check=False)
    assert run.returncode != 0 and "parameter mode" in run.stderr, run.stderr


def test_the_type_check_catches_a_package_xml_that_catkin_pkg_rejects(tmp_path: Path) -> None:
    """The failure mode above, reproduced: a bad e-mail makes colcon fall back to plain python."""
    broken = tmp_path / "src" / "bvr_nodes"
    broken.mkdir(parents=True)
    for name in ("setup.py", "setup.cfg", "requirements.txt"):
        (broken / name).write_text((REPO / name).read_text())
    xml = (REPO / "package.xml").read_text()
    (broken / "package.xml").write_text(xml.replace('email="', 'email="not an e-mail ', 1))
    with pytest.raises(InvalidPackage):
        parse_package(str(broken))
    listed = _colcon(tmp_path, "list", "--base-paths", str(broken))
    assert "(ros.ament_python)" not in listed, listed
