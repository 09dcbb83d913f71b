"""bvr-engage: the graph it starts, a short engagement end to end, determinism and faults.

No mocks: ``bvr-engage`` runs as a console script and starts the real node executables over
DDS (its own isolated graph). The short engagement of :func:`engage_runs.shared_run` (default
scenario, 30 s) is flown once and checked from its summary and its bag; a ``--rounds 2`` run
repeats its seed (determinism); two long runs are interrupted (``kill -9`` of a node, SIGINT
to ``bvr-engage``). The pure helpers (seats, parameter file, Table 5) are tested without ROS.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from engage_runs import (
    MAX_TIME_S,
    SEED,
    engage,
    engage_args,
    read_bag,
    shared_run,
)

from bvr_nodes import orchestrator as orch
from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.nodes import convert, share_path

pytestmark = [pytest.mark.graph, pytest.mark.slow]

STEP_NS = convert.STEP_NS
PER_STEP_TOPICS = ("/clock", "/{ac}/odom", "/{ac}/state", "/{ac}/sensors", "/{ac}/situation",
                   "/{ac}/setpoint", "/{ac}/tactic", "/{ac}/control")
#: Share of the steps each per-step topic must hold (a recorder that matches a publisher a
#: moment late may miss the first message or two on a busy machine; the lockstep loop never
#: does, which the determinism test checks).
MIN_COVERAGE = 0.95


def _default_scenario() -> dict:
    return yaml.safe_load(share_path("config", "scenario_default.yaml").read_text())


def _opts(tmp_path: Path, **kw) -> orch.EngageOptions:
    return orch.EngageOptions(scenario=share_path("config", "scenario_default.yaml"),
                              out=tmp_path, **kw)


# --- the graph, without ROS ------------------------------------------------------------------

@pytest.mark.parametrize(("blue", "blue_nodes"), [
    ("expert", ["situation_node", "tactics_node", "actor_node"]),
    ("bayes", ["situation_node", "tactics_node", "actor_node"]),
    ("scripted", ["actor_node"]),
    ("human", ["teleop_node"]),
])
def test_each_seat_gets_its_processes_and_parameters(tmp_path: Path, blue: str,
                                                     blue_nodes: list[str]) -> None:
    base = _default_scenario()
    seats = orch.seats_of(base, blue)
    assert seats == {"red": "bayes", "blue": blue}
    scenario = orch.round_scenario(base, seats, seed=7, max_time_s=12.0)
    nodes = orch.graph_nodes(seats, record=True)
    first, last = orch.start_phases(nodes)
    assert [n.fqn for n in last] == ["/simulator_node"]
    assert first[0].fqn == "/recorder_node"
    assert [n.exe for n in nodes if n.namespace == "blue"] == blue_nodes
    assert [n.exe for n in nodes if n.namespace == "red"] == ["situation_node", "tactics_node",
                                                               "actor_node"]
    params = orch.node_parameters(nodes, scenario, _opts(tmp_path, blue=blue),
                                  orch.base_parameters(share_path("config")))
    assert set(params) == {n.fqn for n in nodes}
    p = {k: v["ros__parameters"] for k, v in params.items()}
    assert p["/simulator_node"]["scenario"] == str((tmp_path / "scenario.yaml").resolve())
    assert p["/recorder_node"]["bag_path"] == str((tmp_path / "bag").resolve())
    assert p["/red/tactics_node"]["policy"] == "bayes"
    # No per-aircraft AI node reads a clock: no time source taking every /clock.
    assert not any(v.get("use_sim_time") for k, v in p.items()
                   if k.count("/") == 2 and not k.endswith("teleop_node"))
    assert p["/recorder_node"]["log_time"] == "clock_topic"
    assert scenario["seed"] == 7 and scenario["max_time_s"] == 12.0
    if blue == "human":
        assert scenario["mode"] == "realtime" and scenario["realtime_factor"] == 1.0
        assert [a["ai"] for a in scenario["aircraft"]] == [True, False]
        assert next(n for n in nodes if n.exe == "teleop_node").foreground
        assert "setpoint_timeout_s" not in p["/red/actor_node"]
    else:
        assert scenario["mode"] == "lockstep"
        assert all(a["ai"] for a in scenario["aircraft"])
        assert p["/red/actor_node"]["setpoint_timeout_s"] < scenario["lockstep_timeout_s"]
    if blue == "scripted":
        assert p["/blue/actor_node"]["model_path"] == "pid"  # holds its initial flight
        assert orch.endpoints(nodes[-2], seat_has_tactics=False)["sub"] == ["/blue/state"]
    if blue == "expert":
        assert p["/blue/tactics_node"]["policy"] == "expert"
        assert "network_path" not in p["/blue/tactics_node"]


def test_bad_round_settings_fail_naming_them(tmp_path: Path) -> None:
    base = _default_scenario()
    with pytest.raises(ConfigError, match="max_time_s"):
        orch.round_scenario(base, orch.seats_of(base, "expert"), seed=None, max_time_s=0.0)
    # --fly-on lands in the scenario's rules; out of range names the key.
    seats = orch.seats_of(base, "expert")
    assert orch.round_scenario(base, seats, seed=None, max_time_s=None,
                               fly_on_s=60.0)["rules"]["fly_on_s"] == 60.0
    with pytest.raises(ConfigError, match="fly_on_s"):
        orch.round_scenario(base, seats, seed=None, max_time_s=None, fly_on_s=-1.0)
    with pytest.raises(ConfigError, match="--blue"):
        orch.seats_of(base, "joystick")
    with pytest.raises(ConfigError, match="--actor-model"):
        orch.check_artifacts({"red": "bayes"}, _opts(tmp_path, actor_model="/no/actor.pt"))
    with pytest.raises(ConfigError, match="--network"):
        orch.check_artifacts({"red": "bayes"}, _opts(tmp_path, actor_model="pid",
                                                     network="/no/net.bif"))


def test_missing_actor_exits_2_before_starting_anything(tmp_path: Path) -> None:
    run = engage(tmp_path / "run", "--actor-model", "/nonexistent/actor.pt", timeout_s=60)
    assert run.returncode == 2
    assert "--actor-model" in run.stderr
    assert not (tmp_path / "run" / "graph.json").exists()


def test_a_domain_in_use_is_skipped() -> None:
    d = orch.free_domain()
    assert orch.DOMAIN_RANGE[0] <= d <= orch.DOMAIN_RANGE[1]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("0.0.0.0", 7410 + 250 * d))  # what a DDS participant of domain d holds
        assert orch.domain_in_use(d)
        assert orch.free_domain(d, d + 1) == d + 1


def test_table5_counts_per_side_per_round() -> None:
    def round_(outcome: dict, status: dict, kills: dict, fired: dict) -> dict:
        return {"coalition": {"red": "red", "blue": "blue"}, "outcome": outcome,
                "status": status, "kills": kills, "missiles_fired": fired,
                "seats": {"red": "bayes", "blue": "expert"}}

    rounds = [round_({"red": "win", "blue": "loss"}, {"red": "alive", "blue": "destroyed"},
                     {"red": 1, "blue": 0}, {"red": 2, "blue": 1}),
              round_({"red": "loss", "blue": "win"}, {"red": "operator error", "blue": "alive"},
                     {"red": 0, "blue": 0}, {"red": 0, "blue": 2}),
              round_({"red": "draw", "blue": "draw"}, {"red": "alive", "blue": "alive"},
                     {"red": 0, "blue": 0}, {"red": 1, "blue": 1}),
              round_({"red": "win", "blue": "loss"}, {"red": "alive", "blue": "destroyed"},
                     {"red": 1, "blue": 0}, {"red": 1, "blue": 0})]
    header, rows = orch.table5(rounds)
    table = {r[0]: dict(zip(header, r)) for r in rows}
    assert [r[0] for r in rows] == ["red", "blue"]
    assert table["red"]["wins"] == "2" and table["red"]["draws"] == "1"
    assert table["red"]["operator errors / round"] == "0.25"
    assert table["blue"]["engagement losses / round"] == "0.50"
    assert table["red"]["kills / round"] == "0.50"
    assert table["blue"]["missiles / round"] == "1.00"
    assert orch.markdown_table(header, rows).count("\n") == 4


# --- a short engagement end to end -----------------------------------------------------------

def unclean_exits(out: Path, s: dict, bad: dict[str, int]) -> str:
    """Which nodes did not exit cleanly, the signals they got and their logs' tails."""
    lines = [f"unclean exits {bad}; shutdown signals {s.get('shutdown_signals')}"]
    for fqn in bad:
        log = out / "logs" / (fqn.strip("/").replace("/", ".") + ".log")
        tail = log.read_text(errors="replace").splitlines()[-15:] if log.is_file() else []
        lines += [f"--- {log.name}", *tail]
    return "\n".join(lines)


@pytest.fixture(scope="module")
def run() -> tuple[Path, subprocess.CompletedProcess[str], dict]:
    out, proc = shared_run()
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, proc, json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def bag(run) -> dict[str, list[tuple[int, object]]]:
    return read_bag(run[0] / "bag")


def test_engagement_ends_and_writes_its_summary(run) -> None:
    out, proc, s = run
    assert "outcome:" in proc.stdout and "real time" in proc.stdout
    assert s["end_reason"] in ("outcome", "max_time", "all_down")
    assert s["steps"] == round(s["sim_time_s"] / 0.2) <= round(MAX_TIME_S / 0.2)
    assert s["seed"] == SEED and s["mode"] == "lockstep"
    assert s["seats"] == {"red": "bayes", "blue": "expert"}
    for key in ("kills", "crashes", "missiles_fired", "status"):
        assert set(s[key]) == {"red", "blue"}
    assert s["outcome"] is None or set(s["outcome"]) == {"red", "blue"}
    assert s["real_time_factor"] > 1.0 and s["sim_wall_time_s"] > 0.0
    assert 0.0 < s["startup_s"] < s["total_wall_time_s"]
    assert s["graph_peak_rss_mb"] > 100.0 and len(s["peak_rss_mb"]) == 8
    bad = {fqn: rc for fqn, rc in s["exit_codes"].items() if rc not in (0, 130)}
    assert not bad, unclean_exits(out, s, bad)
    assert not any(v for k, v in s["simulator_counters"].items() if "timeouts" in k)
    for name in ("scenario.yaml", "params.yaml", "fastdds.xml", "events.jsonl", "graph.json"):
        assert (out / name).is_file()
    assert json.loads((out / "graph.json").read_text())["state"] == "stopped"


def test_bag_holds_every_contract_topic_once_per_step(run, bag) -> None:
    s = run[2]
    steps = s["steps"]
    for ac in ("red", "blue"):
        for pattern in PER_STEP_TOPICS:
            topic = pattern.format(ac=ac)
            stamps = {t for t, _ in bag.get(topic, []) if t >= 0}
            assert all(t % STEP_NS == 0 for t in stamps), topic
            assert stamps <= set(range(0, (steps + 1) * STEP_NS, STEP_NS)), topic
            assert len(stamps) >= MIN_COVERAGE * steps, f"{topic}: {len(stamps)} of {steps}"
            # at most a lockstep resend's duplicate or two, and the priming setpoint
            assert len(bag[topic]) <= len(stamps) + 3, topic
    markers = bag["/visualization/markers"]  # 1 Hz sim: every 5th step
    assert abs(len(markers) - (steps // 5 + 1)) <= 2
    assert any(m.ns == "missiles" for _, msg in markers for m in msg.markers) == \
        (sum(s["missiles_fired"].values()) > 0)
    assert len(bag["/simulator/stats"]) >= len(markers)
    primed = [msg for t, msg in bag["/red/setpoint"] if t < 0]
    assert len(primed) <= 1  # bvr-engage's priming setpoint (see orchestrator._RosSide.prime)


def test_bag_events_match_the_orchestrator_log(run, bag) -> None:
    out, _, s = run
    events = [json.loads(msg.data) for _, msg in bag["/engagement/events"]]
    logged = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert orch.deterministic_events(events) == orch.deterministic_events(logged)
    kinds = [e["kind"] for e in events]
    assert kinds[0] == "start" and kinds[-1] == "end"
    if s["end_reason"] == "outcome":
        assert "outcome" in kinds
    assert kinds.count("launch") == sum(s["missiles_fired"].values())


def test_same_seed_same_event_log_over_rounds(run, tmp_path: Path) -> None:
    """Rounds run seeds seed + i: round 1 of ``--seed SEED-1`` repeats the shared run."""
    out = tmp_path / "rounds"
    proc = engage(out, "--rounds", "2", "--seed", str(SEED - 1), "--max-time", str(MAX_TIME_S),
                  "--no-record")
    assert proc.returncode == 0, proc.stderr[-3000:]
    first = [json.loads(x) for x in (run[0] / "events.jsonl").read_text().splitlines()]
    again = [json.loads(x) for x in (out / "round_01" / "events.jsonl").read_text().splitlines()]
    assert orch.deterministic_events(again) == orch.deterministic_events(first)
    assert not (out / "round_00" / "bag").exists()
    rounds = json.loads((out / "rounds.json").read_text())
    assert [r["seed"] for r in rounds] == [SEED - 1, SEED]
    table = (out / "table5.md").read_text()
    assert "operator errors / round" in table and "| red | bayes | 2 |" in table


# --- faults ----------------------------------------------------------------------------------

def _start_long(out: Path) -> tuple[subprocess.Popen[str], dict]:
    """bvr-engage on a long engagement, once it is stepping: (process, graph.json)."""
    proc = subprocess.Popen(engage_args(out, "--max-time", "600"), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 180.0
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            graph = json.loads((out / "graph.json").read_text())
        except (OSError, ValueError):
            graph = {}
        if graph.get("state") == "running":
            time.sleep(0.5)  # mid-engagement
            return proc, graph
        time.sleep(0.1)
    proc.kill()
    pytest.fail(f"bvr-engage did not start stepping: {proc.communicate()[1][-2000:]}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _assert_bag_finalised(bag_path: Path) -> None:
    meta = yaml.safe_load((bag_path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] > 0
    messages = read_bag(bag_path)
    assert len(messages["/clock"]) > 0 and len(messages["/engagement/events"]) >= 1


def test_kill_9_of_a_node_stops_the_graph_naming_it(tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc, graph = _start_long(out)
    pids = {n["node"]: n["pid"] for n in graph["nodes"]}
    os.kill(pids["/red/tactics_node"], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert "/red/tactics_node" in err and "SIGKILL" in err
    assert not [n for n, pid in pids.items() if _alive(pid)]
    _assert_bag_finalised(out / "bag")
    s = json.loads((out / "summary.json").read_text())
    assert s["end_reason"] == "node_failed" and "/red/tactics_node" in s["error"]


def test_sigint_ends_everything_within_5_s_and_finalises_the_bag(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    proc, graph = _start_long(out)
    pids = [n["pid"] for n in graph["nodes"]]
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    took_s = time.monotonic() - t0
    assert proc.returncode == 130
    assert took_s < 5.0, f"took {took_s:.1f} s"
    assert not [pid for pid in pids if _alive(pid)]
    _assert_bag_finalised(out / "bag")
    s = json.loads((out / "summary.json").read_text())
    assert s["end_reason"] == "interrupted" and s["sim_time_s"] > 0.0
    assert not math.isnan(s["real_time_factor"])


def test_random_geometry_is_drawn_from_the_seed():
    base = yaml.safe_load(share_path("config", "scenario_default.yaml").read_text())
    seats = orch.seats_of(base, "expert")
    a = orch.round_scenario(base, seats, seed=5, max_time_s=None, random_geometry=True)
    again = orch.round_scenario(base, seats, seed=5, max_time_s=None, random_geometry=True)
    other = orch.round_scenario(base, seats, seed=6, max_time_s=None, random_geometry=True)
    assert a == again and a["aircraft"] != other["aircraft"]
    assert a["aircraft"] != base["aircraft"]
    # The scenario's own settings survive; only positions, headings, altitudes, speeds change.
    assert [x["name"] for x in a["aircraft"]] == [x["name"] for x in base["aircraft"]]
    assert a["max_time_s"] == base["max_time_s"] and a["seed"] == 5
    with pytest.raises(ConfigError, match="needs a seed"):
        orch.round_scenario({**base, "seed": None}, seats, seed=None, max_time_s=None,
                            random_geometry=True)
