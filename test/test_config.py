"""Strict scenario configuration (core, no ROS): every error names its key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from bvr_nodes.core.common.config import ConfigError, Scenario, from_dict, load_scenario
from bvr_nodes.paths import share_path

pytestmark = pytest.mark.unit

DEFAULT = share_path("config", "scenario_default.yaml")


def _raw() -> dict:
    return yaml.safe_load(DEFAULT.read_text())


def test_default_scenario_loads() -> None:
    s = load_scenario(DEFAULT)
    assert isinstance(s, Scenario)
    assert [a.name for a in s.aircraft] == ["red", "blue"]
    assert [a.coalition for a in s.aircraft] == ["red", "blue"]
    assert all(a.model == "f16" and a.altitude_m == 9000.0 for a in s.aircraft)
    assert (s.mode, s.seed) == ("lockstep", 0)


def _error(data: dict) -> str:
    with pytest.raises(ConfigError) as info:
        from_dict(Scenario, data)
    return str(info.value)


def _with(path: list, value) -> dict:
    data = copy.deepcopy(_raw())
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


@pytest.mark.parametrize(("path", "value", "key", "why"), [
    (["mdoe"], "lockstep", "mdoe", "unknown key"),
    (["aircraft", 1, "spede_mps"], 300.0, "aircraft[1].spede_mps", "unknown key"),
    (["aircraft", 0, "lat_deg"], KeyError, "aircraft[0].lat_deg", "missing"),
    (["aircraft", 0, "altitude_m"], 50.0, "aircraft[0].altitude_m", "out of range"),
    (["limits", "max_mach"], -1.0, "limits.max_mach", "out of range"),
    (["seed"], "zero", "seed", "integer"),
    (["mode"], "fast", "mode", "not one of"),
    (["aircraft", 0, "ai"], "yes", "aircraft[0].ai", "true/false"),
    (["lockstep_timeout_s"], float("nan"), "lockstep_timeout_s", "finite"),
    (["aircraft", 1, "fuel_fraction"], 1.5, "aircraft[1].fuel_fraction", "out of range"),
])
def test_bad_values_name_their_key(path: list, value, key: str, why: str) -> None:
    message = _error(_with(path, value))
    assert message.startswith(key + ":"), message
    assert why in message


def test_duplicate_names_and_empty_aircraft_are_rejected() -> None:
    data = _raw()
    data["aircraft"][1]["name"] = "red"
    assert "unique" in _error(data)
    data["aircraft"] = []
    assert "at least one" in _error(data)


def test_file_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_scenario(tmp_path / "absent.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("aircraft: [\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scenario(bad)
    typo = tmp_path / "typo.yaml"
    typo.write_text(yaml.safe_dump(_with(["mdoe"], "x")))
    with pytest.raises(ConfigError, match=r"typo\.yaml: mdoe: unknown key"):
        load_scenario(typo)


@pytest.mark.parametrize("name", ["", "blue team", "../x", "red/blue", "1st", "a__b", "_red",
                                  "x" * 33, "simulator", "engagement"])
def test_names_ros_rejects_or_the_graph_uses_are_refused(name: str) -> None:
    """Issue 28: an empty name crashed bvr-engage (``'//setpoint'``), ``blue team`` and
    ``../x`` killed a node with an RCLError; ``simulator`` would publish into the graph's own
    ``/simulator/stats``."""
    message = _error(_with(["aircraft", 1, "name"], name))
    assert message.startswith("aircraft[1].name:"), message


@pytest.mark.parametrize("name", ["blue", "Red_2", "f16_lead"])
def test_ros_name_tokens_are_accepted(name: str) -> None:
    assert from_dict(Scenario, _with(["aircraft", 1, "name"], name)).aircraft[1].name == name


@pytest.mark.parametrize("model", ["../../../../etc/passwd", "/etc/passwd", "f16/../x", ""])
def test_a_model_path_is_refused(model: str) -> None:
    message = _error(_with(["aircraft", 0, "model"], model))
    assert message.startswith("aircraft[0].model:") and "no path" in message, message


def test_duplicate_keys_are_refused_naming_both_lines(tmp_path: Path) -> None:
    """PyYAML keeps the last of two equal keys: a second ``seed:`` silently won."""
    path = tmp_path / "twice.yaml"
    path.write_text(DEFAULT.read_text() + "seed: 5\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    first = next(i for i, x in enumerate(DEFAULT.read_text().splitlines(), 1)
                 if x.startswith("seed:"))
    message = str(info.value)
    assert "duplicate key 'seed'" in message and f"first on line {first}" in message, message


def test_the_aircraft_count_is_capped() -> None:
    from bvr_nodes.core.common.config import MAX_AIRCRAFT

    data = _raw()
    plane = data["aircraft"][0]
    data["aircraft"] = [{**plane, "name": f"a{i}"} for i in range(MAX_AIRCRAFT)]
    assert len(from_dict(Scenario, data).aircraft) == MAX_AIRCRAFT
    data["aircraft"].append({**plane, "name": "one_more"})
    assert f"more than the {MAX_AIRCRAFT}" in _error(data)
