"""Where the package's installed data and executables are (``share/bvr_nodes``, the node
console scripts), for every install kind; imports no rclpy, so that every layer may use it.

:mod:`bvr_nodes.nodes` re-exports these for the node layer.
"""

from __future__ import annotations

import os
import shutil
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
    # <prefix>/lib/pythonX.Y/site-packages/bvr_nodes/paths.py -> <prefix>
    if len(here.parents) > 4 and here.parents[2].name.startswith("python"):
        found.append(here.parents[4] / "share" / PACKAGE)
    found.append(Path(sys.prefix) / "share" / PACKAGE)
    found.append(here.parents[1])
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
    candidates = [Path(sys.executable).parent / name]
    candidates += [d.parent.parent / "lib" / PACKAGE / name for d in share_dirs()]
    on_path = shutil.which(name)
    if on_path:
        candidates.append(Path(on_path))
    for c in candidates:
        if c.is_file() and os.access(c, os.X_OK):
            return c
    raise FileNotFoundError(f"executable {name} not found in {', '.join(map(str, candidates))}")
