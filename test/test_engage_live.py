"""``bvr-engage --live --pace``: the viewers start with the graph, a Tacview client is served
the round, and the pace holds the lockstep graph near the asked multiple of real time."""

from __future__ import annotations

import json
import socket
import subprocess
import time
from pathlib import Path

import pytest
from engage_runs import engage_args

from bvr_nodes.live.tacview_server import client_handshake

pytestmark = [pytest.mark.graph, pytest.mark.slow]


def test_live_round_serves_tacview_and_keeps_its_pace(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen(engage_args(out, "--live", "--pace", "5", "--max-time", "20",
                                        "--no-record", "--seed", "3"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    received = b""
    try:
        deadline = time.monotonic() + 120
        sock = None
        while sock is None and time.monotonic() < deadline and proc.poll() is None:
            try:
                sock = socket.create_connection(("127.0.0.1", 42674), timeout=1.0)
            except OSError:
                time.sleep(0.2)
        assert sock is not None, "tacview_node never listened on 127.0.0.1:42674"
        sock.settimeout(1.0)
        sock.sendall(client_handshake("pytest"))
        while proc.poll() is None and time.monotonic() < deadline:
            try:
                chunk = sock.recv(65536)
            except TimeoutError:
                continue
            if not chunk:
                break
            received += chunk
        sock.close()
        _, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr[-3000:]
    assert "127.0.0.1:42674" in stderr and "ws://localhost:8765" in stderr
    text = received.decode("utf-8", "replace")
    assert "FileType=text/acmi/tacview" in text and "Name=F-16" in text
    summary = json.loads((out / "summary.json").read_text())
    # 20 s of sim time at 5x real time: at least ~4 s of wall time in the simulator.
    assert summary["sim_wall_time_s"] >= 3.5, summary["sim_wall_time_s"]
    nodes = {n["node"] for n in json.loads((out / "graph.json").read_text())["nodes"]}
    assert {"/tacview_node", "/foxglove_node"} <= nodes, nodes
