"""ament_python package bvr_nodes (also pip-installable)."""

import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "bvr_nodes"
HERE = os.path.dirname(os.path.abspath(__file__))

NODES = ["simulator_node", "situation_node", "tactics_node", "actor_node", "crew_node", "recorder_node",
         "teleop_node", "tacview_node", "foxglove_node"]
#: Trained artifacts shipped in bvr_nodes/models (actors, tactics network and its runtime
#: tables, their metadata).
MODEL_EXTS = ("pt", "json", "bif", "xmlbif", "npz")

TOOLS = {
    "bvr-train-actor": "bvr_nodes.training.train_actor:main",
    "bvr-eval-actor": "bvr_nodes.training.evaluate:main",
    "bvr-fly": "bvr_nodes.analysis.fly:main",
    "bvr-make-dataset": "bvr_nodes.training.dataset:main",
    "bvr-train-tactics": "bvr_nodes.training.train_tactics:main",
    "bvr-acmi": "bvr_nodes.analysis.acmi:main",
    "bvr-engage": "bvr_nodes.orchestrator:main",
    "bvr-report": "bvr_nodes.analysis.report:main",
    "bvr-repair-bag": "bvr_nodes.bags.repair:main",
    "bvr-tournament": "bvr_nodes.analysis.tournament:main",
    "bvr-launch-zones": "bvr_nodes.analysis.launch_zones:main",
    "bvr-missile-defence": "bvr_nodes.analysis.missile_defence:main",
    "bvr-calibration": "bvr_nodes.analysis.calibration:main",
    "bvr-search-tactics": "bvr_nodes.analysis.tactic_search:main",
}


def _requirements(name: str = "requirements.txt") -> list[str]:
    with open(os.path.join(HERE, name), encoding="utf-8") as fh:
        lines = [ln.split("#")[0].strip() for ln in fh]
    return [ln for ln in lines if ln]


def _existing(pattern: str) -> list[str]:
    return sorted(p for p in glob(pattern, recursive=True) if os.path.isfile(p))


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench", "experiments", "experiments.*"]),
    # canonical_ic.xml: the IC state every aircraft reset starts from (core/flight/aircraft.py).
    package_data={PACKAGE: [f"models/*.{ext}" for ext in MODEL_EXTS] + ["core/flight/*.xml"]},
    include_package_data=True,
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", _existing("config/*.yaml") + _existing("config/*.json")),
        (f"share/{PACKAGE}/launch", _existing("launch/*.launch.py")),
        (f"share/{PACKAGE}/models",
         [p for ext in MODEL_EXTS for p in _existing(f"{PACKAGE}/models/*.{ext}")]),
    ],
    install_requires=_requirements(),
    extras_require={"ray": _requirements("requirements-ray.txt")},
    zip_safe=False,
    maintainer="bvr_nodes maintainers",
    maintainer_email="maintainers@bvr-nodes.dev",
    description="BVR 1v1 air engagement as a ROS 2 node graph (JSBSim, pgmpy, torch).",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [f"{n} = {PACKAGE}.nodes.{n}:main" for n in NODES]
        + [f"{k} = {v}" for k, v in TOOLS.items()],
    },
)
