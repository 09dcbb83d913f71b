"""Helpers of test_orchestrator.py and test_report.py: ``bvr-engage`` runs and bag reading.

The engagement both test modules look at is flown once per pytest process
(:func:`shared_run`), through the real console script, in the graph ``bvr-engage`` isolates
itself (a free ``ROS_DOMAIN_ID`` in ``orchestrator.DOMAIN_RANGE``, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``).
"""

from __future__ import annotations

import atexit
import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from bvr_nodes.models import default_actor_path, model_path

BVR_ENGAGE = Path(sys.executable).with_name("bvr-engage")
BVR_REPORT = Path(sys.executable).with_name("bvr-report")
#: The shared run: the default scenario (60 km head-on; both sides launch at ~15 s).
SEED = 3
MAX_TIME_S = 30.0
RUN_TIMEOUT_S = 240.0


def actor_model() -> str:
    """The shipped actor if it is there yet, else the PID baseline."""
    path = default_actor_path()
    return path if Path(path).is_file() else "pid"


def network() -> str:
    return model_path("tactics.bif")


def engage_args(out: Path, *extra: str) -> list[str]:
    return [str(BVR_ENGAGE), "--out", str(out), "--actor-model", actor_model(),
            "--network", network(), *extra]


def engage(out: Path, *extra: str, timeout_s: float = RUN_TIMEOUT_S
           ) -> subprocess.CompletedProcess[str]:
    """Run ``bvr-engage --out OUT ... EXTRA`` to its end; its output captured."""
    return subprocess.run(engage_args(out, *extra), capture_output=True, text=True,
                          timeout=timeout_s, check=False)


@functools.cache
def shared_run() -> tuple[Path, subprocess.CompletedProcess[str]]:
    """The engagement of the tests (seed :data:`SEED`, :data:`MAX_TIME_S` s), flown once."""
    root = Path(tempfile.mkdtemp(prefix="bvr_engage_test_"))
    if not os.environ.get("BVR_KEEP_TEST_RUNS"):  # set it to look at a failed run
        atexit.register(shutil.rmtree, root, ignore_errors=True)
    out = root / "run"
    return out, engage(out, "--seed", str(SEED), "--max-time", str(MAX_TIME_S))


def read_bag(bag: Path) -> dict[str, list[tuple[int, object]]]:
    """Topic -> [(header stamp in ns or -1 without a header, message)], read with rosbags'
    strict decoder (an encoding one byte off its exact CDR size fails here)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list[tuple[int, object]]] = {}
    with Reader(bag) as reader:
        for c in reader.connections:
            out.setdefault(c.topic, [])
        for conn, _t, raw in reader.messages():
            msg = typestore.deserialize_cdr(raw, conn.msgtype)
            header = getattr(msg, "header", None)
            if header is None and hasattr(msg, "clock"):
                stamp = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
            elif header is not None:
                stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
            else:
                stamp = -1
            out[conn.topic].append((stamp, msg))
    return out


def wait_until(cond: Callable[[], bool], timeout_s: float, poll_s: float = 0.02) -> bool:
    """Poll ``cond`` every ``poll_s`` until it holds (True) or ``timeout_s`` passes (False)."""
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            return False
        time.sleep(poll_s)
    return True


def graph_doc(out: Path) -> dict:
    """``bvr-engage``'s ``graph.json`` in ``out`` (``{}`` until it is written and whole)."""
    try:
        return json.loads((out / "graph.json").read_text())
    except (OSError, ValueError):
        return {}
