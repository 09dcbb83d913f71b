"""``bvr-engage --blue external``: a round flown by a user's own ROS node (the shipped example)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import allocate_domain
from engage_runs import engage_args

pytestmark = [pytest.mark.graph, pytest.mark.slow]

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "external_tactics_node.py"
DOMAIN = allocate_domain()


def test_an_external_tactics_node_flies_the_blue_seat(tmp_path: Path) -> None:
    out = tmp_path / "run"
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    engage = subprocess.Popen(
        engage_args(out, "--blue", "external", "--seed", "3", "--max-time", "40",
                    "--no-record", "--domain-id", str(DOMAIN)),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    tactics = None
    try:
        time.sleep(1.0)  # the orchestrator waits for us; start in any order
        tactics = subprocess.Popen(
            [sys.executable, str(EXAMPLE), "--ros-args", "-r", "__ns:=/blue"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**env, "ROS_DOMAIN_ID": str(DOMAIN)})
        _, stderr = engage.communicate(timeout=240)
    finally:
        if tactics is not None:
            tactics.terminate()
            try:
                _, tactics_err = tactics.communicate(timeout=20)
            except subprocess.TimeoutExpired:
                tactics.kill()
                tactics.communicate()
                raise AssertionError("the external tactics node did not exit within 20 s of "
                                     "SIGTERM") from None
        if engage.poll() is None:
            engage.kill()
    assert engage.returncode == 0, stderr[-3000:]
    assert f"ROS_DOMAIN_ID={DOMAIN}" in stderr and "/blue/setpoint" in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seats"] == {"red": "bayes", "blue": "external"}
    assert summary["steps"] >= 150
    # Every blue state was answered in time: the external node kept the lockstep going.
    assert not any(v for k, v in summary["simulator_counters"].items()
                   if k.startswith("blue/") and "timeouts" in k), summary["simulator_counters"]
    answered = int(tactics_err.strip().split()[-2])
    assert answered >= summary["steps"] - 5, tactics_err
