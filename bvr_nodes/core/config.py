"""Scenario configuration: typed dataclasses loaded strictly from YAML.

Every field has one default, here. Unknown keys, missing required keys, wrong types and
out-of-range values raise :class:`ConfigError` naming the full key path
(``aircraft[1].speed_mps``), so a typo never silently becomes a default.
"""

from __future__ import annotations

import dataclasses
import math
import os
import typing
from dataclasses import dataclass, field
from typing import Any

import yaml


class ConfigError(ValueError):
    """A configuration value is missing, unknown, mistyped or out of range."""


def _range(lo: float | None = None, hi: float | None = None, **kw: Any) -> dict:
    return {"lo": lo, "hi": hi, **kw}


@dataclass(frozen=True)
class AircraftConfig:
    """One aircraft of the scenario (``aircraft[]`` entries).

    | key | unit | meaning |
    | --- | --- | --- |
    | name | - | namespace of its topics (``/red`` for ``red``) |
    | model | - | JSBSim aircraft model |
    | coalition | - | ``red`` or ``blue`` (Tacview colour, side of the outcome) |
    | lat_deg, lon_deg | deg | initial geodetic position |
    | altitude_m | m | initial height above MSL |
    | heading_deg | deg | initial compass heading |
    | speed_mps | m/s | initial true airspeed |
    | ai | - | whether the lockstep simulator waits for this aircraft's command |
    """

    name: str
    lat_deg: float = field(metadata=_range(-89.0, 89.0))
    lon_deg: float = field(metadata=_range(-180.0, 180.0))
    altitude_m: float = field(metadata=_range(100.0, 20000.0))
    heading_deg: float = field(metadata=_range(-360.0, 360.0))
    speed_mps: float = field(metadata=_range(80.0, 700.0))
    model: str = "f16"
    coalition: str = field(default="red", metadata={"choices": ("red", "blue")})
    ai: bool = True


@dataclass(frozen=True)
class LimitsConfig:
    """Crash / extreme-state limits checked after every agent step.

    | key | unit | meaning |
    | --- | --- | --- |
    | altitude_floor_m | m | below this MSL altitude the aircraft has crashed |
    | altitude_ceiling_m | m | above this the state is out of the model's envelope |
    | max_load_factor_g | g | absolute normal load factor limit (airframe) |
    | max_mach | - | overspeed limit |
    | max_rate_radps | rad/s | body rate limit (a tumbling airframe) |
    """

    altitude_floor_m: float = field(default=100.0, metadata=_range(-500.0, 10000.0))
    altitude_ceiling_m: float = field(default=25000.0, metadata=_range(1000.0, 100000.0))
    max_load_factor_g: float = field(default=12.0, metadata=_range(1.0, 50.0))
    max_mach: float = field(default=2.5, metadata=_range(0.5, 10.0))
    max_rate_radps: float = field(default=10.0, metadata=_range(0.1, 100.0))


@dataclass(frozen=True)
class Scenario:
    """A whole scenario file.

    | key | unit | meaning |
    | --- | --- | --- |
    | aircraft | - | list of :class:`AircraftConfig` (at least one, unique names) |
    | origin_lat_deg, origin_lon_deg | deg | anchor of the ENU ``map`` frame |
    | seed | - | seed of every random draw of the run |
    | mode | - | ``lockstep`` (wait for commands) or ``realtime`` (wall clock) |
    | realtime_factor | - | sim seconds per wall second in realtime mode |
    | lockstep_timeout_s | s | wall time to wait for a command before holding the last one |
    | command_timeout_s | s | realtime: a command older than this is replaced by the safe one |
    | max_time_s | s | engagement time limit (sim time) |
    | odom_rate_hz | Hz | state publication rate (at most the 5 Hz agent rate) |
    | marker_rate_hz | Hz | ``/visualization/markers`` rate |
    | limits | - | :class:`LimitsConfig` |
    """

    aircraft: tuple[AircraftConfig, ...]
    origin_lat_deg: float = field(default=30.0, metadata=_range(-89.0, 89.0))
    origin_lon_deg: float = field(default=120.0, metadata=_range(-180.0, 180.0))
    seed: int = field(default=0, metadata=_range(0, 2**31 - 1))
    mode: str = field(default="lockstep", metadata={"choices": ("lockstep", "realtime")})
    realtime_factor: float = field(default=1.0, metadata=_range(0.01, 1000.0))
    lockstep_timeout_s: float = field(default=2.0, metadata=_range(0.01, 60.0))
    command_timeout_s: float = field(default=1.0, metadata=_range(0.05, 60.0))
    max_time_s: float = field(default=600.0, metadata=_range(0.2, 36000.0))
    odom_rate_hz: float = field(default=5.0, metadata=_range(0.1, 5.0))
    marker_rate_hz: float = field(default=1.0, metadata=_range(0.1, 5.0))
    limits: LimitsConfig = field(default_factory=LimitsConfig)

    def __post_init__(self) -> None:
        names = [a.name for a in self.aircraft]
        if not names:
            raise ConfigError("aircraft: at least one aircraft is required")
        if len(set(names)) != len(names):
            raise ConfigError(f"aircraft: names must be unique, got {names}")


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, path)
    if origin is tuple:
        (item_tp, _) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        return tuple(_convert(item_tp, v, f"{path}[{i}]") for i, v in enumerate(value))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true/false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{path}: expected a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported config type {tp} at {path}")


def from_dict(cls: type, data: Any, path: str = "") -> Any:
    """Build dataclass ``cls`` from a mapping, strictly (see module docstring)."""
    prefix = f"{path}." if path else ""
    if not isinstance(data, dict):
        raise ConfigError(f"{path or 'top level'}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{prefix}{unknown[0]}: unknown key (known: {', '.join(known)})")
    kwargs = {}
    for name, f in known.items():
        key = f"{prefix}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{key}: required key is missing")
            continue
        value = _convert(hints[name], data[name], key)
        lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
        if lo is not None and value < lo or hi is not None and value > hi:
            raise ConfigError(f"{key}: {value!r} is out of range [{lo}, {hi}]")
        choices = f.metadata.get("choices")
        if choices and value not in choices:
            raise ConfigError(f"{key}: {value!r} is not one of {choices}")
        kwargs[name] = value
    return cls(**kwargs)


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Load and validate a scenario YAML file."""
    try:
        with open(path, encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
    except OSError as exc:
        raise ConfigError(f"cannot read scenario file {path}: {exc}") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"scenario file {path} is not valid YAML: {exc}") from exc
    try:
        return from_dict(Scenario, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def to_dict(obj: Any) -> Any:
    """Dataclass -> plain dict (for logging the full config with a run)."""
    return dataclasses.asdict(obj)
