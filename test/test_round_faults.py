"""``bvr-engage`` when its graph is not its own or not whole (issue 28; issue 26, item 8).

No mocks: ``bvr-engage`` runs as the console script and starts the real node executables over
DDS (PID baseline actors: no torch start-up).

| fault | what must happen |
| --- | --- |
| ``--domain-id`` held by another participant | refused at once, one line, exit 2, nothing started (``--force-domain`` joins it) |
| another round's simulator on a forced domain | the round ends naming it (its events carry no or another round id), exit 1, summary |
| a node that stops answering (``kill -STOP``) | flagged on bvr-engage's stderr within seconds; the round ends after ``--hang-grace`` naming the node, exit 1, summary |
| ``kill -9`` of the recorder | bvr-engage repairs the bag before it exits and says so in one line; any reader opens it |
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from engage_runs import engage_args, graph_doc, wait_until

from bvr_nodes.orchestrator import domain_in_use

pytestmark = [pytest.mark.graph, pytest.mark.slow]

#: Wall s a round may take to reach its first step on a loaded machine.
STARTUP_S = 180.0
#: Wall s within which a stall must be reported (the lockstep time-out is 2 s).
FLAGGED_WITHIN_S = 10.0


def _env() -> dict[str, str]:
    """This environment without a domain (bvr-engage chooses or is told its own)."""
    return {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}


def _start(out: Path, *extra: str) -> subprocess.Popen[str]:
    """``bvr-engage`` with PID actors, output to files beside ``out`` (never a full pipe)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(f"{out}.stdout", "w") as so, open(f"{out}.stderr", "w") as se:
        return subprocess.Popen(engage_args(out, "--actor-model", "pid", *extra), env=_env(),
                                stdout=so, stderr=se, text=True, start_new_session=True)


def _stderr(out: Path) -> str:
    return Path(f"{out}.stderr").read_text()


def _running(proc: subprocess.Popen[str], out: Path) -> None:
    assert wait_until(lambda: graph_doc(out).get("state") == "running" or proc.poll() is not None,
                 STARTUP_S), "the round never started"
    assert proc.poll() is None, _stderr(out)[-3000:]


def _pid(out: Path, node: str) -> int:
    return next(n["pid"] for n in graph_doc(out)["nodes"] if n["node"] == node)


def _finish(proc: subprocess.Popen[str], timeout_s: float) -> int:
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise


def test_a_domain_another_round_uses_is_refused(ros_domain: int, start_node,
                                                tmp_path: Path) -> None:
    """Issue 28: two rounds on one ``--domain-id`` mixed silently (7 missiles from a rack of
    4, two ``start`` events each) and both exited 0. Here a simulator holds the domain."""
    start_node("simulator_node", "-p", "mode:=realtime")
    assert wait_until(lambda: domain_in_use(ros_domain), 30.0)
    out = tmp_path / "run"
    run = subprocess.run(engage_args(out, "--actor-model", "pid", "--no-record",
                                     "--domain-id", str(ros_domain)),
                         capture_output=True, text=True, timeout=60, env=_env(), check=False)
    assert run.returncode == 2, run.stderr[-3000:]
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert f"another round uses ROS_DOMAIN_ID {ros_domain}" in lines[0], lines[0]
    assert "/simulator_node" in lines[0] and "--force-domain" in lines[0], lines[0]
    assert not out.exists()  # nothing started


def test_another_rounds_simulator_on_a_forced_domain_ends_the_round(
        ros_domain: int, start_node, tmp_path: Path) -> None:
    """A simulator that is not this round's (a hand-started one: no round id) publishes on
    the domain: the round ends naming it, exit 1, with its summary."""
    stranger = start_node("simulator_node", "-p", "mode:=realtime")
    out = tmp_path / "run"
    proc = _start(out, "--no-record", "--blue", "scripted", "--max-time", "60",
                  "--domain-id", str(ros_domain), "--force-domain")
    rc = _finish(proc, STARTUP_S)
    stderr = _stderr(out)
    assert rc == 1, stderr[-3000:]
    assert stranger.returncode is None  # the other round is not this one's to stop
    assert "another round's simulator_node (round without an id" in stderr, stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["end_reason"] == "foreign_round" and "another round" in s["error"]
    assert len(s["round_id"]) == 9 and s["round_id"][0] == "r"  # a letter, then 8 hex digits


def test_a_node_of_another_graph_with_this_rounds_name_ends_the_round(
        ros_domain: int, ros_context, start_node, tmp_path: Path) -> None:
    """A second ``/red/actor_node`` on the domain (another round's, or one started by hand)
    would fly red too: the graph lists the name twice, and the round ends naming it."""
    import rclpy

    start_node("actor_node", "-p", "model_path:=pid", ns="/red")
    # The stranger is up and discovered before the round starts (a slow start-up under load
    # would otherwise let a short round end first).
    probe = rclpy.create_node("probe", context=ros_context)
    try:
        assert wait_until(lambda: ("actor_node", "/red") in
                          probe.get_node_names_and_namespaces(), 60.0, 0.1)
    finally:
        probe.destroy_node()
    out = tmp_path / "run"
    # Two seats that never fire, paced (600 s at x20: 30 s): the round is surely still running
    # when the graph's check, once a second, lists the name twice.
    proc = _start(out, "--no-record", "--red", "scripted", "--blue", "scripted",
                  "--max-time", "600", "--pace", "20",
                  "--domain-id", str(ros_domain), "--force-domain")
    rc = _finish(proc, STARTUP_S)
    stderr = _stderr(out)
    assert rc == 1, stderr[-3000:]
    assert f"/red/actor_node appears twice on ROS_DOMAIN_ID {ros_domain}" in stderr, \
        stderr[-3000:]
    assert json.loads((out / "summary.json").read_text())["end_reason"] == "foreign_round"


def test_a_node_that_stops_answering_is_flagged_then_ends_the_round(tmp_path: Path) -> None:
    """Issue 28: after ``kill -STOP`` of blue's actor the round crawled (2 s a step, ~54 min)
    and only the simulator's log said so."""
    out = tmp_path / "run"
    proc = _start(out, "--no-record", "--blue", "scripted", "--max-time", "600",
                  "--hang-grace", "5")
    _running(proc, out)
    actor = _pid(out, "/blue/actor_node")
    os.kill(actor, signal.SIGSTOP)
    t_stop = time.monotonic()
    try:
        assert wait_until(lambda: "no command from blue" in _stderr(out), FLAGGED_WITHIN_S), \
            _stderr(out)[-3000:]
        flagged_s = time.monotonic() - t_stop
        rc = _finish(proc, 120.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        try:
            os.kill(actor, signal.SIGKILL)
        except ProcessLookupError:
            pass
    stderr = _stderr(out)
    assert rc == 1, stderr[-3000:]
    flag = next(x for x in stderr.splitlines() if "no command from blue" in x)
    assert f"/blue/actor_node (pid {actor}) is stopped" in flag and "--hang-grace" in flag
    assert flagged_s < FLAGGED_WITHIN_S
    s = json.loads((out / "summary.json").read_text())
    assert s["end_reason"] == "node_hung", s
    assert "/blue/actor_node" in s["error"] and "--hang-grace 5" in s["error"], s["error"]
    # The actors' own counters, beside the simulator's (issue 28, case 5).
    assert set(s["actor_counters"]) == {"red", "blue"}
    assert set(s["actor_counters"]["red"]) == {"rejected", "clamped", "wait_timeouts"}
    assert s["simulator_counters"]["blue/timeouts"] >= 2


def test_kill_9_of_the_recorder_leaves_a_bag_any_reader_opens(tmp_path: Path) -> None:
    """Issue 26, item 8: the bag was unreadable ("File end magic is invalid") until
    ``bvr-report`` or ``bvr-repair-bag`` ran."""
    from rosbags.rosbag2 import Reader

    from bvr_nodes import bags

    out = tmp_path / "run"
    # Two PID seats that never fire, paced: the round is surely still running at the kill.
    proc = _start(out, "--red", "scripted", "--blue", "scripted", "--max-time", "600",
                  "--pace", "20")
    _running(proc, out)
    time.sleep(2.0)  # a few checkpoints in the bag
    os.kill(_pid(out, "/recorder_node"), signal.SIGKILL)
    rc = _finish(proc, 120.0)
    stderr = _stderr(out)
    assert rc == 1, stderr[-3000:]
    said = [x for x in stderr.splitlines() if "repaired" in x]
    assert len(said) == 1 and said[0].startswith("bvr-engage: the recorder killed by SIGKILL; "
                                                 f"repaired {out / 'bag'}"), stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["bag_repair"] in said[0]
    assert not bags.needs_repair(out / "bag")
    with Reader(out / "bag") as reader:  # as any reader would, no extra step
        assert reader.message_count > 0
        assert "/red/state" in {c.topic for c in reader.connections}
