"""Strict scenario configuration (core, no ROS): every error names its key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from bvr_nodes.core.common.config import ConfigError, Scenario, from_dict, load_scenario
from bvr_nodes.nodes import share_path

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
