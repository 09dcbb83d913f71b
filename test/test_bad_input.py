"""Hostile or broken input files (issue 13): refused fast, on one line, with exit status 2.

Scenario files go through the real ``bvr-engage`` console script (and one through the
``simulator_node`` executable); models through ``bvr-eval-actor`` and :func:`load_actor`.
Every child runs under a 2 GiB address-space limit and a timeout, so that on a tree without
the fixes these tests fail in seconds instead of taking gigabytes and minutes (the alias bomb
took 3.4 GB and 55-94 s; a metadata ``hidden: 200000`` asks for ~160 GB).
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from bvr_nodes.analysis.acmi import main as acmi_main
from bvr_nodes.analysis.bag_reader import Engagement, Series
from bvr_nodes.analysis.report_plots import plot_flight
from bvr_nodes.core.common.config import ConfigError, load_scenario
from bvr_nodes.core.flight.policy import ActorCritic, ModelLoadError, load_actor, save_actor

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BIN = Path(sys.executable).parent
BVR_ENGAGE = BIN / "bvr-engage"
BVR_EVAL = BIN / "bvr-eval-actor"
#: Address-space limit of every child (the commands need ~0.5 GiB of it).
CHILD_MEMORY_BYTES = 2 << 30
#: Seconds after which a child is killed: the defects took 25-94 s.
CHILD_TIMEOUT_S = 30.0
#: Most time a refusal may cost beyond starting the command (interpreter and imports).
REFUSE_WITHIN_S = 1.0

#: Eight levels of nine-fold aliases: ~43 million strings once expanded, from 400 bytes.
ALIAS_BOMB = "a: &a [" + ",".join(['"lol"'] * 9) + "]\n" + "".join(
    f"{b}: &{b} [" + ",".join([f"*{a}"] * 9) + "]\n"
    for a, b in zip("abcdefg", "bcdefgh")) + "seed: *h\n"


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY_BYTES, CHILD_MEMORY_BYTES))


def _run(*args: str | Path) -> tuple[subprocess.CompletedProcess[str], float]:
    """Run a command under the memory limit; (result, wall seconds)."""
    t0 = time.monotonic()
    proc = subprocess.run([str(a) for a in args], capture_output=True, text=True,
                          timeout=CHILD_TIMEOUT_S, preexec_fn=_limit_memory, check=False)
    return proc, time.monotonic() - t0


def _one_line(stderr: str, prefix: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr[-3000:]
    assert lines[0].startswith(prefix) and "Traceback" not in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def engage_start_s(tmp_path_factory: pytest.TempPathFactory) -> float:
    """Wall time of ``bvr-engage`` refusing a tiny bad scenario: what starting it costs here."""
    path = tmp_path_factory.mktemp("baseline") / "typo.yaml"
    path.write_text("mdoe: lockstep\n")
    proc, wall = _run(BVR_ENGAGE, "--scenario", path, "--out", path.parent / "out")
    assert proc.returncode == 2, proc.stderr
    return wall


def _bad_scenario(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.yaml"
    if kind == "alias_bomb":
        path.write_text(ALIAS_BOMB)
    elif kind == "binary":
        path.write_bytes(bytes(range(256)) * 64)
    elif kind == "50MB":
        path.write_text("seed: 1\n" + "# padding\n" * (5 * 2**20))
    return path


@pytest.mark.parametrize(("kind", "says"), [
    ("alias_bomb", "line 2"), ("binary", "not UTF-8"), ("50MB", "larger than 1 MiB")])
def test_bvr_engage_refuses_a_hostile_scenario_at_once(tmp_path: Path, engage_start_s: float,
                                                      kind: str, says: str) -> None:
    path = _bad_scenario(tmp_path, kind)
    proc, wall = _run(BVR_ENGAGE, "--scenario", path, "--out", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr[-3000:]
    line = _one_line(proc.stderr, "bvr-engage: ")
    assert str(path) in line and says in line and len(line) < 300, line
    assert wall < engage_start_s + REFUSE_WITHIN_S, (wall, engage_start_s)
    assert not (tmp_path / "out").exists()


def test_bvr_engage_with_a_seed_refuses_a_binary_scenario(tmp_path: Path) -> None:
    path = _bad_scenario(tmp_path, "binary")
    proc, _ = _run(BVR_ENGAGE, "--scenario", path, "--seed", "1", "--out", tmp_path / "out")
    assert proc.returncode == 2
    _one_line(proc.stderr, "bvr-engage: ")


def test_simulator_node_refuses_an_alias_bomb(tmp_path: Path, start_node) -> None:
    sim = start_node("simulator_node", "-p", f"scenario:={_bad_scenario(tmp_path, 'alias_bomb')}")
    assert sim.wait(CHILD_TIMEOUT_S) == 2
    line = _one_line(sim.stderr(), "simulator_node: configuration error: ")
    assert "alias" in line and "line 2" in line, line


@pytest.mark.parametrize(("text", "says"), [
    ("seed: " + "[" * 100_000, "nested deeper than"),
    ("aircraft:\n" + "- 1\n" * 250_000, "more than 10000 values"),
    ("seed: 0\nmode: lockstep\x00\n", "line 2"),
    ("seed: " + "9" * 5000 + "\n", "cannot convert"),
    ("aircraft: [1\n", "line 2"),
])
def test_load_yaml_bounds_the_parse_and_names_the_line(tmp_path: Path, text: str,
                                                       says: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    assert time.monotonic() - t0 < REFUSE_WITHIN_S
    msg = str(info.value)
    assert str(path) in msg and says in msg and "\n" not in msg and len(msg) < 300, msg


def test_a_file_just_under_the_cap_is_read(tmp_path: Path) -> None:
    from bvr_nodes.core.common.bounded_yaml import MAX_CONFIG_BYTES, load_yaml

    path = tmp_path / "s.yaml"
    path.write_text("seed: 3\n" + "#\n" * ((MAX_CONFIG_BYTES - 8) // 2))
    assert path.stat().st_size <= MAX_CONFIG_BYTES
    assert load_yaml(path) == {"seed": 3}


_PLANE = "{lat_deg: 30, lon_deg: 120, altitude_m: 9000, heading_deg: 0, speed_mps: 250}"
#: A valid aircraft list: ``aircraft`` is checked first, the bad value must be reached.
_AIRCRAFT = f"aircraft: [{{name: red, {_PLANE[1:]}]\n"


@pytest.mark.parametrize("text", [
    _AIRCRAFT + "mode: " + "x" * 500_000,  # the value itself
    _AIRCRAFT + "seed: '" + "9" * 500_000 + "'",  # a mistyped value
    _AIRCRAFT + "? " + "x" * 5000 + "\n: 1",  # an unknown key
    "aircraft:\n" + f"- {{name: {'n' * 10_000}, {_PLANE[1:]}\n" * 2,  # names not unique
    _AIRCRAFT + "seed: 0x" + "f" * 100_000,  # Python cannot even print it in decimal
    _AIRCRAFT + "1: 2\nmdoe: 3",  # keys of mixed types (sorted() raised TypeError)
])
def test_error_messages_never_format_a_huge_value(tmp_path: Path, text: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert len(msg) < 400 and "\n" not in msg, msg[:1000]


def test_shown_cuts_values() -> None:
    from bvr_nodes.core.common.bounded_yaml import MAX_SHOWN_CHARS, shown

    assert shown("abc") == "'abc'"
    assert len(shown("x" * 10**6)) <= MAX_SHOWN_CHARS
    assert len(shown([["y" * 1000] * 1000] * 1000)) <= MAX_SHOWN_CHARS
    assert shown(1 << 10_000) == "<an integer of 10001 bits>"


# --------------------------------------------------------------------------- models

def test_eval_actor_refuses_missing_and_corrupt_models_before_writing(tmp_path: Path) -> None:
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"\x80\x02 not a torch file")
    for model, says in ((tmp_path / "missing.pt", "not found"), (corrupt, "corrupt")):
        out = tmp_path / f"out_{model.stem}"
        proc, _ = _run(BVR_EVAL, "pid", model, "--cases", "1", "--out", out)
        assert proc.returncode == 2, proc.stderr[-3000:]
        line = _one_line(proc.stderr, "bvr-eval-actor: ")
        assert str(model) in line and says in line, line
        assert not out.exists()
        assert proc.stdout == ""  # 'pid' was not evaluated either: nothing ran


def test_eval_actor_refuses_an_unwritable_out(tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for out in (blocker / "eval", blocker):
        proc, _ = _run(BVR_EVAL, "pid", "--cases", "1", "--out", out)
        assert proc.returncode == 2, proc.stderr[-3000:]
        line = _one_line(proc.stderr, "bvr-eval-actor: --out: ")
        assert str(out) in line, line


def _actor_with_meta(tmp_path: Path, meta: object) -> Path:
    path = tmp_path / "actor.pt"
    save_actor(ActorCritic(hidden=16), path, {})
    path.with_suffix(".json").write_text(json.dumps(meta))
    return path


@pytest.mark.parametrize("hidden", [-5, 0, 4097, True, "128", 12.5, None])
def test_load_actor_refuses_a_bad_hidden(tmp_path: Path, hidden: object) -> None:
    path = _actor_with_meta(tmp_path, {"hidden": hidden})
    with pytest.raises(ModelLoadError) as info:
        load_actor(path)
    msg = str(info.value)
    assert str(path.with_suffix(".json")) in msg and f"hidden = {hidden!r}" in msg, msg


def test_load_actor_refuses_a_huge_hidden_without_allocating(tmp_path: Path) -> None:
    path = _actor_with_meta(tmp_path, {"hidden": 200_000})
    code = ("import sys, time; from bvr_nodes.core.flight.policy import load_actor, ModelLoadError\n"
            "t = time.monotonic()\n"
            f"try: load_actor({str(path)!r})\n"
            "except ModelLoadError as e: print(f'{time.monotonic() - t:.3f}', e)\n")
    proc, _ = _run(sys.executable, "-c", code)
    assert proc.returncode == 0, proc.stderr[-3000:]
    seconds, msg = proc.stdout.split(" ", 1)
    assert float(seconds) < REFUSE_WITHIN_S
    assert "hidden = 200000" in msg and str(path.with_suffix(".json")) in msg, msg


def test_load_actor_checks_the_tensors_before_building(tmp_path: Path) -> None:
    path = _actor_with_meta(tmp_path, {"hidden": 32})  # weights of 16
    with pytest.raises(ModelLoadError, match=r"critic\.0\.weight has shape \(16, 13\)"):
        load_actor(path)
    state = ActorCritic(hidden=16).state_dict()
    state["actor_logstd"] = 3
    torch.save(state, path)
    path.with_suffix(".json").write_text('{"hidden": 16}')
    with pytest.raises(ModelLoadError, match="actor_logstd is of type int"):
        load_actor(path)
    path.with_suffix(".json").write_text("[16]")
    with pytest.raises(ModelLoadError, match="expected a JSON object"):
        load_actor(path)


# --------------------------------------------------------------------------- acmi, report

def test_acmi_usage_names_the_console_script(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        acmi_main([])
    assert info.value.code == 2
    assert capsys.readouterr().err.startswith("usage: bvr-acmi ")


def test_acmi_refuses_a_bad_record_on_one_line(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    record = tmp_path / "r.json"
    record.write_text('{"not": "a record"}')
    assert acmi_main(["--record", str(record), "-o", str(tmp_path / "x.acmi")]) == 2
    _one_line(capsys.readouterr().err, "bvr-acmi: --record: ")


def test_break_at_wraps_inserts_nan_and_keeps_every_sample() -> None:
    from bvr_nodes.analysis.report_plots import break_at_wraps

    t = np.arange(8.0)
    deg = np.array([350.0, 355.0, 359.0, 2.0, 6.0, 358.0, -1.0, 10.0])  # -1 is 359
    tb, yb = break_at_wraps(t, deg)
    finite = ~np.isnan(yb)
    assert np.array_equal(tb[finite], t)  # every sample, in order
    assert np.allclose(yb[finite], np.mod(deg, 360.0))
    assert np.flatnonzero(~finite).tolist() == [3, 6, 9]  # before 2, before 358, before 10
    assert np.all(np.diff(tb) >= 0.0)
    # no line between two drawn points jumps across the plot
    pairs = np.abs(np.diff(yb))
    assert np.all(pairs[~np.isnan(pairs)] <= 180.0)
    assert break_at_wraps(t[:1], deg[:1])[1].tolist() == [350.0]
    steady = np.array([10.0, 20.0, 30.0])
    assert np.array_equal(break_at_wraps(t[:3], steady)[1], steady)


def test_flight_plot_draws_a_wrapping_heading(tmp_path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    t = np.arange(0.0, 20.0, 0.2)
    heading = np.mod(np.radians(300.0 + 10.0 * t), 2 * np.pi)  # crosses north at 6 s
    values = {"altitude_m": np.full_like(t, 9000.0), "airspeed_mps": np.full_like(t, 250.0),
              "heading_rad": heading}
    eng = Engagement(["red"], {"red": "red"}, 30.0, 120.0,
                     states={"red": Series(t, values)},
                     setpoints={"red": Series(t, {"heading_rad": heading,
                                                  "altitude_m": values["altitude_m"],
                                                  "speed_mps": values["airspeed_mps"]})})
    plot_flight(eng, "red", tmp_path / "flight_red.png")
    assert (tmp_path / "flight_red.png").stat().st_size > 0


# --------------------------------------------------------------------------- bvr-engage start-up values

def _scenario_with(tmp_path: Path, old: str, new: str, name: str) -> Path:
    from bvr_nodes.paths import share_path

    text = share_path("config", "scenario_default.yaml").read_text()
    assert old in text
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(("kind", "says"), [
    ("empty_name", "aircraft[1].name: '' is not a ROS name"),
    ("space_name", "aircraft[1].name: 'blue team' is not a ROS name"),
    ("traversal_name", "aircraft[1].name: '../x' is not a ROS name"),
    ("model_path", "aircraft[1].model: '../../../../etc/passwd' is not a JSBSim model"),
    ("unknown_model", "aircraft[1].model: JSBSim has no aircraft model 'f17'"),
    ("duplicate_seed", "duplicate key 'seed'"),
    ("missing_zones", "rules.launch_zones_file: cannot read launch-zone table"),
])
def test_bvr_engage_refuses_what_ros_or_jsbsim_would_refuse_before_it_starts(
        tmp_path: Path, kind: str, says: str) -> None:
    """Issue 28: an empty name was a 27-line traceback with exit 1 and no summary; ``blue
    team``, ``../x`` and an unknown model started the graph and failed in a node; a model path
    left JSBSim's folder; a second ``seed:`` won silently."""
    old, new = {
        "empty_name": ("name: blue", 'name: ""'),
        "space_name": ("name: blue", 'name: "blue team"'),
        "traversal_name": ("name: blue", 'name: "../x"'),
        "model_path": ("coalition: blue\n    model: f16",
                       'coalition: blue\n    model: "../../../../etc/passwd"'),
        "unknown_model": ("coalition: blue\n    model: f16", "coalition: blue\n    model: f17"),
        "duplicate_seed": ("seed: 0\n", "seed: 0\nseed: 5\n"),
        # A value only the core checks (the simulator's World): it died in the graph.
        "missing_zones": ("marker_rate_hz: 1.0\n", "marker_rate_hz: 1.0\nrules:\n"
                          "  launch_zones_file: /nonexistent/zones.json\n"),
    }[kind]
    path = _scenario_with(tmp_path, old, new, kind)
    proc, _ = _run(BVR_ENGAGE, "--scenario", path, "--out", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr[-3000:]
    line = _one_line(proc.stderr, "bvr-engage: ")
    assert says in line and str(path) in line, line
    assert not (tmp_path / "out").exists()  # nothing started, nothing written


@pytest.mark.parametrize(("flag", "value", "says"), [
    ("--startup-timeout", "700", "--startup-timeout: 700 is outside (0, 600]"),
    ("--startup-timeout", "-1", "--startup-timeout: -1 is outside"),
    ("--startup-timeout", "nan", "--startup-timeout: nan is outside"),
    ("--pace", "1e9", "--pace: 1e+09 is outside [0, 10000]"),
    ("--hang-grace", "0", "--hang-grace: 0 is outside"),
])
def test_bvr_engage_checks_start_up_values_against_the_simulators_limits(
        tmp_path: Path, flag: str, value: str, says: str) -> None:
    """Issue 28: ``--startup-timeout 700`` started the graph and then said, falsely, that the
    simulator had not joined after 15 s; ``-1`` and ``nan`` were accepted."""
    proc, _ = _run(BVR_ENGAGE, flag, value, "--out", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert says in _one_line(proc.stderr, "bvr-engage: ")
    assert not (tmp_path / "out").exists()


def test_bvr_engage_refuses_a_junk_actor_model_with_exit_2(tmp_path: Path) -> None:
    """Issue 28: ``--actor-model junk.pt`` exited 1 after 4.5 s, from inside the graph."""
    junk = tmp_path / "junk.pt"
    junk.write_text("not a model\n")
    proc, _ = _run(BVR_ENGAGE, "--actor-model", junk, "--out", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr[-3000:]
    line = _one_line(proc.stderr, "bvr-engage: --actor-model: ")
    assert str(junk) in line and "corrupt" in line, line
    assert not (tmp_path / "out").exists()
