"""Where a lockstep step's CPU goes: ``bvr-engage`` once, each node's CPU time per step.

Samples every node process's ``utime + stime`` (``/proc/<pid>/stat``; pids from the round's
``graph.json``) when the round reports ``running`` (step 0 published) and for the last time
before ``simulator_node`` exits, and divides the difference by the steps flown. Start-up and
shutdown are left out. On a 2-core machine the graph's summed CPU per step bounds its wall
time per step (README, "Full engagement").

Usage (flags after ``--`` go to ``bvr-engage``)::

    .venv/bin/python bench/engagement_cpu.py
    .venv/bin/python bench/engagement_cpu.py -- --no-record --actor-model pid
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def cpu_s(pid: int) -> float | None:
    """utime + stime of ``pid`` in seconds, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    with tempfile.TemporaryDirectory(prefix="bvr_cpu_") as tmp:
        out = Path(tmp) / "run"
        proc = subprocess.Popen([str(Path(sys.executable).with_name("bvr-engage")), "--out",
                                 str(out), *extra], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        start: dict[str, float] | None = None
        last: dict[str, float] = {}
        while proc.poll() is None:
            try:
                graph = json.loads((out / "graph.json").read_text())
            except (OSError, ValueError):
                time.sleep(0.05)
                continue
            now = {n["node"]: cpu_s(n["pid"]) for n in graph["nodes"]}
            if graph["state"] == "running" and start is None:
                start = {n: c for n, c in now.items() if c is not None}
            if start is not None and "/simulator_node" in now:
                if now["/simulator_node"] is None:
                    break
                last = {n: c for n, c in now.items() if c is not None}
            time.sleep(0.02)
        proc.wait()
        if start is None or proc.returncode != 0:
            print(f"bvr-engage exited {proc.returncode} before step 0", file=sys.stderr)
            return 1
        s = json.loads((out / "summary.json").read_text())
    steps = max(1, s["steps"])
    print(f"{s['steps']} steps, x{s['real_time_factor']:.1f} real time, start-up "
          f"{s['startup_s']:.1f} s; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    total = 0.0
    for node, c in last.items():
        per = 1000.0 * (c - start.get(node, 0.0)) / steps
        total += per
        print(f"{node:24s} {per:6.2f} ms CPU/step")
    print(f"{'sum':24s} {total:6.2f} ms CPU/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
