"""bvr-engage under faults of its own: killed with ``kill -9``, an output it cannot write.

No mocks: ``bvr-engage`` runs as the console script and starts the real node executables over
DDS, in a ``ROS_DOMAIN_ID`` of this module (:data:`DOMAINS`, given with ``--domain-id`` so
that the node processes can be found in ``/proc`` by their environment even before
``graph.json`` names them) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``.

The faults are real ones: ``kill -9`` of the orchestrator (mid-engagement, and during start-up
while the actors are frozen); a file size limit (``ulimit -f``) that stops the recorder's bag
like a full disk does; an output folder replaced by a file mid-run, so that every write of the
orchestrator fails (``ENOTDIR``; these tests may run as root, for whom ``chmod`` stops
nothing); ``--out`` under ``/proc`` or under a regular file.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import allocate_domains
from engage_runs import engage_args, graph_doc, wait_until

from bvr_nodes import orchestrator as orch

pytestmark = [pytest.mark.graph, pytest.mark.slow]

#: Domain ids of this module: a block of its own from conftest (bvr-engage's own are above).
DOMAINS = allocate_domains(6)
#: How long the children of a killed orchestrator may take to be gone.
GONE_WITHIN_S = 5.0
STARTUP_S = 180.0


def _env() -> dict[str, str]:
    """This environment without a domain of its own (so that /proc finds only the graph's)."""
    return {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}


def _start(out: Path, domain: int, *extra: str, prefix: tuple[str, ...] = ()
           ) -> subprocess.Popen[str]:
    """``bvr-engage`` on ``domain`` (PID baseline actors: no torch start-up), output to
    files beside ``out`` (never a full pipe)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    args = [*prefix, *engage_args(out, "--domain-id", str(domain), *extra)]
    with open(f"{out}.stdout", "w") as so, open(f"{out}.stderr", "w") as se:
        return subprocess.Popen(args, env=_env(), stdout=so, stderr=se, text=True,
                                start_new_session=True)


def _output(out: Path) -> tuple[str, str]:
    return Path(f"{out}.stdout").read_text(), Path(f"{out}.stderr").read_text()


def _state(pid: int) -> str | None:
    """Process state letter (``R``, ``S``, ``T`` ...) from ``/proc``; ``None`` once gone (a
    zombie is gone: it has ended, its new parent just has not reaped it yet)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            state = fh.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return None
    return None if state in ("Z", "X") else state


def _domain_pids(domain: int) -> set[int]:
    """Every living process whose environment holds ``ROS_DOMAIN_ID=<domain>``: the nodes
    ``bvr-engage`` started on it, whether ``graph.json`` names them yet or not."""
    needle = f"ROS_DOMAIN_ID={domain}".encode()
    found = set()
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            env = Path(f"/proc/{entry}/environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if needle in env and _state(int(entry)) is not None:
            found.add(int(entry))
    return found


def _living(pids: set[int]) -> dict[int, str]:
    return {p: s for p in pids if (s := _state(p)) is not None}


def _kill_9_and_check_all_gone(proc: subprocess.Popen[str], domain: int,
                               pids: set[int]) -> None:
    """``kill -9`` the orchestrator; every process of its graph must be gone soon after."""
    pids |= _domain_pids(domain)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    t0 = time.monotonic()
    gone = wait_until(lambda: not _living(pids) and not _domain_pids(domain), GONE_WITHIN_S, 0.05)
    left = _living(pids | _domain_pids(domain))
    for pid in left:  # never leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert gone, f"still running {time.monotonic() - t0:.1f} s after kill -9 (pid: state): {left}"


@pytest.fixture
def domain() -> int:
    return orch.free_domain(*DOMAINS)


# --- kill -9 of bvr-engage --------------------------------------------------------------------

def test_kill_9_of_bvr_engage_takes_the_whole_graph_with_it(tmp_path: Path, domain: int
                                                            ) -> None:
    out = tmp_path / "run"
    proc = _start(out, domain, "--max-time", "600", "--actor-model", "pid")
    assert wait_until(lambda: graph_doc(out).get("state") == "running" or proc.poll() is not None,
                 STARTUP_S, 0.1), "bvr-engage did not start stepping"
    assert proc.poll() is None, _output(out)[1][-2000:]
    graph = graph_doc(out)
    pids = {n["pid"] for n in graph["nodes"]}
    assert len(pids) == 8 and pids <= _domain_pids(domain)  # /proc sees what graph.json says
    _kill_9_and_check_all_gone(proc, domain, pids)
    # The recorder got SIGTERM, not SIGKILL: its bag is closed (metadata written).
    assert (out / "bag" / "metadata.yaml").is_file()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp") or
                p.name.startswith(".")]


def test_kill_9_during_start_up_leaves_no_frozen_actor(tmp_path: Path, domain: int) -> None:
    """Killed while the actors are stopped (SIGSTOP, while the simulator joins): a stopped
    process does not act on a handled signal, the actors must still go."""
    out = tmp_path / "run"
    proc = _start(out, domain, "--max-time", "600", "--actor-model", "pid")
    actors: set[int] = set()

    def frozen() -> bool:
        actors.update(n["pid"] for n in graph_doc(out).get("nodes", [])
                      if n["node"].endswith("/actor_node"))
        return any(_state(p) == "T" for p in actors) or proc.poll() is not None \
            or graph_doc(out).get("state") == "running"

    assert wait_until(frozen, STARTUP_S, 0.01), "the actors were never frozen"
    assert proc.poll() is None, _output(out)[1][-2000:]
    assert any(_state(p) == "T" for p in actors), "missed the start-up window"
    _kill_9_and_check_all_gone(proc, domain, {n["pid"] for n in graph_doc(out)["nodes"]})


# --- outputs that cannot be written -----------------------------------------------------------

@pytest.mark.parametrize("where", ["proc", "under_a_file"])
def test_unwritable_out_is_one_line_and_exit_2(tmp_path: Path, where: str) -> None:
    if where == "proc":
        out, why = Path("/proc/bvr_engage_test") / "run", "No such file or directory"
    else:
        (tmp_path / "file").write_text("a file, not a folder")
        out, why = tmp_path / "file" / "run", "Not a directory"
    run = subprocess.run(engage_args(out, "--actor-model", "pid"), capture_output=True,
                         text=True, timeout=120, env=_env(), check=False)
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert str(out) in lines[0] and why in lines[0], lines[0]
    assert "graph of" not in run.stderr  # no node started


def test_full_disk_for_the_recorder_stops_the_round_with_its_summary(tmp_path: Path,
                                                                    domain: int) -> None:
    """A file size limit stops the recorder's bag as a full disk does (the same failing
    write, EFBIG instead of ENOSPC): the round stops naming it, the summary is written."""
    out = tmp_path / "run"
    # dash counts ulimit -f in 512-byte blocks, bash in 1024: 0.5 or 1 MiB, either fills up in
    # a few seconds of a 600 s engagement, and holds the small files and the reserve.
    proc = _start(out, domain, "--max-time", "600", "--actor-model", "pid",
                  prefix=("sh", "-c", 'ulimit -f 1024 && exec "$@"', "sh"))
    proc.wait(timeout=STARTUP_S + 120)
    stderr = _output(out)[1]
    assert proc.returncode == 1, stderr[-3000:]
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("bvr-engage: round 0 failed: /recorder_node"), last
    assert "File too large" in last and str(out / "summary.json") in last, last
    s = json.loads((out / "summary.json").read_text())
    assert s["end_reason"] == "node_failed" and "/recorder_node" in s["error"]
    assert "write_errors" not in s and (out / "events.jsonl").is_file()
    assert json.loads((out / "graph.json").read_text())["state"] == "stopped"
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp") or
                p.name.startswith(".")]


def test_output_gone_mid_run_prints_the_summary_on_stdout(tmp_path: Path, domain: int
                                                          ) -> None:
    """Every write of the orchestrator fails once the round is running: the round still ends,
    its summary (an end by the time limit: ``max_time``) goes to stdout, the exit status is 1
    and the last line says what could not be written."""
    out = tmp_path / "run"
    proc = _start(out, domain, "--max-time", "10", "--actor-model", "pid", "--no-record")
    assert wait_until(lambda: graph_doc(out).get("state") == "running" or proc.poll() is not None,
                 STARTUP_S, 0.01)
    assert proc.poll() is None, _output(out)[1][-2000:]
    out.rename(tmp_path / "moved")
    out.write_text("not a folder any more")
    proc.wait(timeout=120)
    stdout, stderr = _output(out)
    assert proc.returncode == 1, stderr[-3000:]
    assert "Traceback" not in stderr
    last = stderr.strip().splitlines()[-1]
    assert "could not be written" in last and "Not a directory" in last, last
    assert "summary on stdout" in last and str(out / "summary.json") in last, last
    assert "end: max_time" in stdout  # the printed summary
    s = json.loads(stdout[stdout.index("\n{") + 1:])
    assert s["end_reason"] == "max_time" and s["outcome"] == {"red": "draw", "blue": "draw"}
    assert math.isclose(s["sim_time_s"], 10.0)
    assert str(out / "summary.json") in s["write_errors"]
    assert not [p.name for p in (tmp_path / "moved").iterdir() if p.name.endswith(".tmp")]


# --- the end reason, without ROS --------------------------------------------------------------

def test_an_outcome_decided_at_the_time_limit_is_a_max_time_end() -> None:
    coalitions = {"red": "red", "blue": "blue"}
    timeout = [{"time_s": 0.0, "kind": "start"},
               {"time_s": 30.0, "kind": "outcome", "result": {"red": "draw", "blue": "draw"},
                "reason": "timeout", "status": {"red": "alive", "blue": "alive"}},
               {"time_s": 30.0, "kind": "end", "reason": "outcome", "stats": {"steps": 150}}]
    s = orch.summarise(timeout, coalitions, max_time_s=30.0)
    assert s["end_reason"] == "max_time" and s["outcome_reason"] == "timeout"
    kill = [{"time_s": 0.0, "kind": "start"},
            {"time_s": 21.4, "kind": "hit", "aircraft": "red", "target": "blue"},
            {"time_s": 21.4, "kind": "outcome", "result": {"red": "win", "blue": "loss"},
             "reason": "red wins: blue destroyed",
             "status": {"red": "alive", "blue": "destroyed"}},
            {"time_s": 21.4, "kind": "end", "reason": "outcome", "stats": {"steps": 107}}]
    assert orch.summarise(kill, coalitions, max_time_s=30.0)["end_reason"] == "outcome"
    s = {**s, "seats": {}, "startup_s": 1.0, "total_wall_time_s": 2.0,
         "graph_peak_rss_mb": 0.0, "summary_path": "summary.json"}
    assert "end: max_time" in orch.summary_text(s)
