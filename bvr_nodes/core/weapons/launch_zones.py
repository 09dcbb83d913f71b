"""Launch zones of the missile, as a table swept from the missile model itself.

Two ranges per launch condition, read by the launch cue (L) and by doctrines:

| zone | method | meaning |
| --- | --- | --- |
| ``R_max`` | :meth:`LaunchZones.r_max_m` | largest launch range at which a non-manoeuvring target is hit |
| ``R_ne`` | :meth:`LaunchZones.r_ne_m` | no-escape range: hit even if the target turns cold (away) at launch at full power |

Inputs (the shooter's own state and the target's aspect, nothing the shooter cannot know):

| argument | unit | meaning | grid of the shipped table |
| --- | --- | --- | --- |
| altitude_m | m | shooter altitude above MSL; the target flies at the same altitude | 1.5, 3, 6, 9, 12 km |
| speed_mps | m/s | shooter true airspeed at launch | 200-400 m/s |
| aspect_rad | rad | target aspect: 0 = nose on (hot), pi = tail on (cold), as :func:`~bvr_nodes.core.weapons.engagement.target_aspect_rad` | 0-180 deg |

Between grid points the table is interpolated multilinearly; outside it is clamped to the
nearest edge (a shooter at 14 km reads the 12 km row). A range of 0 would mean that no
range hits. The target flies at the shooter's altitude, where the seeker's Doppler notch
(look-down only, :mod:`~bvr_nodes.core.weapons.missile`) does not apply: against a target
below, beaming can defeat a shot that the table counts as inside ``R_max``.

How the table is made (``bvr-launch-zones``, :mod:`bvr_nodes.analysis.launch_zones`): the
shipped missile model (:class:`~bvr_nodes.core.weapons.missile.MissileBank`, with the
scenario's default :class:`~bvr_nodes.core.common.config.WeaponsConfig`) is launched as the
world launches it, from a shooter flying straight and level that keeps the target on its
radar (datalink), at a target ``target_speed_mps`` (280 m/s) at the same altitude; for
``R_ne`` the target is a JSBSim F-16 flown by the PID autopilot to the heading away from the
shooter at full throttle from the moment of launch. A search over range (a ladder, then
bisection) finds the largest range that hits. The file records the grid, the command, the
missile configuration and its hash, and the wall time.

File format (JSON): ``altitudes_m``, ``speeds_mps``, ``aspects_deg`` (each strictly
increasing), ``r_max_m`` and ``r_ne_m`` nested lists indexed ``[altitude][speed][aspect]``
(metres, finite, >= 0, ``r_ne_m <= r_max_m``), ``target_speed_mps`` and a free ``meta``
mapping. :func:`load_zones` checks all of it and names the file and the problem.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from bvr_nodes.core.common.bounded_yaml import MAX_CONFIG_BYTES, ConfigError
from bvr_nodes.models import model_path

#: The shipped table's file name in ``bvr_nodes/models``.
DEFAULT_FILE = "launch_zones.json"
#: Format version written into and required from a table file.
FORMAT_VERSION = 1
#: Slack allowed on ``r_ne_m <= r_max_m`` in a file (m): both come from bisections.
_NE_SLACK_M = 1.0


def _axis(values: list[float], x: float) -> tuple[int, float]:
    """Lower grid index and weight of ``x`` on an increasing grid, clamped at the edges."""
    if x <= values[0] or len(values) == 1:
        return 0, 0.0
    if x >= values[-1]:
        return len(values) - 2, 1.0
    i = bisect.bisect_right(values, x) - 1
    return i, (x - values[i]) / (values[i + 1] - values[i])


@dataclass(frozen=True, eq=False)
class LaunchZones:
    """The launch-zone table (module docstring): ``R_max`` and ``R_ne`` over the grid.

    | field | unit | meaning |
    | --- | --- | --- |
    | altitudes_m | m | grid of shooter altitudes |
    | speeds_mps | m/s | grid of shooter speeds |
    | aspects_rad | rad | grid of target aspects in [0, pi] |
    | r_max_table_m, r_ne_table_m | m | ``(altitude, speed, aspect)`` arrays (read-only) |
    | target_speed_mps | m/s | target speed the table was swept against |
    | meta | - | how the table was made (command, missile config and hash, wall time) |
    """

    altitudes_m: tuple[float, ...]
    speeds_mps: tuple[float, ...]
    aspects_rad: tuple[float, ...]
    r_max_table_m: np.ndarray
    r_ne_table_m: np.ndarray
    target_speed_mps: float = 280.0
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        shape = (len(self.altitudes_m), len(self.speeds_mps), len(self.aspects_rad))
        for name in ("r_max_table_m", "r_ne_table_m"):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != shape:
                raise ValueError(f"{name}: shape {arr.shape}, the grid needs {shape}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        # Plain nested lists: the cue reads the table every step, and indexing lists of
        # floats is ~10x faster than numpy scalar indexing.
        object.__setattr__(self, "_grid", (list(self.altitudes_m), list(self.speeds_mps),
                                           list(self.aspects_rad)))
        object.__setattr__(self, "_tables", {"r_max": self.r_max_table_m.tolist(),
                                             "r_ne": self.r_ne_table_m.tolist()})

    def _interp(self, table: str, altitude_m: float, speed_mps: float,
                aspect_rad: float) -> float:
        if not (math.isfinite(altitude_m) and math.isfinite(speed_mps)
                and math.isfinite(aspect_rad)):
            raise ValueError(f"launch zone at a non-finite condition: altitude_m={altitude_m}, "
                             f"speed_mps={speed_mps}, aspect_rad={aspect_rad}")
        # Aspect is symmetric (left or right of the nose) and lies in [0, pi].
        aspect = abs(math.remainder(aspect_rad, 2.0 * math.pi))
        ga, gs, gk = self._grid
        (i, wi), (j, wj), (k, wk) = _axis(ga, altitude_m), _axis(gs, speed_mps), _axis(gk, aspect)
        t = self._tables[table]
        i1, j1, k1 = min(i + 1, len(ga) - 1), min(j + 1, len(gs) - 1), min(k + 1, len(gk) - 1)

        def along_k(row: list[float]) -> float:
            return row[k] + (row[k1] - row[k]) * wk

        def along_j(plane: list[list[float]]) -> float:
            a = along_k(plane[j])
            return a + (along_k(plane[j1]) - a) * wj

        a = along_j(t[i])
        return a + (along_j(t[i1]) - a) * wi

    def r_max_m(self, altitude_m: float, speed_mps: float, aspect_rad: float) -> float:
        """Largest launch range (m) at which a non-manoeuvring target is hit."""
        return self._interp("r_max", altitude_m, speed_mps, aspect_rad)

    def r_ne_m(self, altitude_m: float, speed_mps: float, aspect_rad: float) -> float:
        """No-escape range (m): hit even if the target turns cold at launch at full power."""
        return self._interp("r_ne", altitude_m, speed_mps, aspect_rad)

    def range_m(self, zone: str, altitude_m: float, speed_mps: float, aspect_rad: float) -> float:
        """``r_max_m`` or ``r_ne_m`` by name (``"r_max"`` / ``"r_ne"``, as ``rules.launch_cue_zone``)."""
        if zone not in self._tables:
            raise ValueError(f"unknown launch zone {zone!r} (known: r_max, r_ne)")
        return self._interp(zone, altitude_m, speed_mps, aspect_rad)

    def as_dict(self) -> dict:
        """The file's JSON document (ranges rounded to 0.1 m)."""
        return {
            "format_version": FORMAT_VERSION,
            "altitudes_m": list(self.altitudes_m), "speeds_mps": list(self.speeds_mps),
            "aspects_deg": [round(math.degrees(a), 6) for a in self.aspects_rad],
            "target_speed_mps": self.target_speed_mps,
            "r_max_m": np.round(self.r_max_table_m, 1).tolist(),
            "r_ne_m": np.round(self.r_ne_table_m, 1).tolist(),
            "meta": self.meta,
        }

    def save(self, path: str | os.PathLike) -> None:
        """Write the table as JSON (readable by :func:`load_zones`)."""
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(self.as_dict(), fh, indent=1)
            fh.write("\n")


def _grid(doc: dict, key: str, lo: float, hi: float) -> tuple[float, ...]:
    values = doc.get(key)
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{key}: expected a non-empty list of numbers")
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
           for v in values):
        raise ConfigError(f"{key}: expected finite numbers")
    if any(b <= a for a, b in itertools.pairwise(values)):
        raise ConfigError(f"{key}: must be strictly increasing")
    if values[0] < lo or values[-1] > hi:
        raise ConfigError(f"{key}: values must lie in [{lo}, {hi}]")
    return tuple(float(v) for v in values)


def _table(doc: dict, key: str, shape: tuple[int, int, int]) -> np.ndarray:
    try:
        arr = np.array(doc.get(key), dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected nested lists of numbers") from None
    if arr.shape != shape:
        raise ConfigError(f"{key}: shape {arr.shape}, the grid needs {shape} "
                         "(altitudes x speeds x aspects)")
    if not np.isfinite(arr).all() or (arr < 0.0).any():
        raise ConfigError(f"{key}: ranges must be finite and >= 0")
    return arr


def zones_from_dict(doc: object) -> LaunchZones:
    """Build a :class:`LaunchZones` from its JSON document, checked
    (:class:`~bvr_nodes.core.common.config.ConfigError` naming the key and the problem)."""
    if not isinstance(doc, dict):
        raise ConfigError(f"expected a JSON object, got {type(doc).__name__}")
    if doc.get("format_version") != FORMAT_VERSION:
        raise ConfigError(f"format_version: expected {FORMAT_VERSION}, got "
                         f"{doc.get('format_version')!r}")
    alt = _grid(doc, "altitudes_m", -1000.0, 40000.0)
    spd = _grid(doc, "speeds_mps", 0.0, 2000.0)
    asp = _grid(doc, "aspects_deg", 0.0, 180.0)
    shape = (len(alt), len(spd), len(asp))
    r_max, r_ne = _table(doc, "r_max_m", shape), _table(doc, "r_ne_m", shape)
    bad = np.argwhere(r_ne > r_max + _NE_SLACK_M)
    if bad.size:
        i, j, k = bad[0]
        raise ConfigError(f"r_ne_m exceeds r_max_m at altitude {alt[i]:g} m, speed {spd[j]:g} "
                         f"m/s, aspect {asp[k]:g} deg")
    target = doc.get("target_speed_mps", 280.0)
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not target > 0:
        raise ConfigError("target_speed_mps: expected a positive number")
    meta = doc.get("meta", {})
    if not isinstance(meta, dict):
        raise ConfigError("meta: expected a mapping")
    return LaunchZones(alt, spd, tuple(math.radians(a) for a in asp), r_max,
                       np.minimum(r_ne, r_max), float(target), meta)


def load_zones(path: str | os.PathLike) -> LaunchZones:
    """Read a launch-zone table; :class:`~bvr_nodes.core.common.config.ConfigError`
    ``"launch-zone table <path>: <problem>"`` for a missing, oversized, non-JSON or
    inconsistent file."""
    what = f"launch-zone table {path}"
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what}: {exc.strerror or exc}") from exc
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{what}: larger than {MAX_CONFIG_BYTES} bytes; not a table?")
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{what}: not valid JSON ({exc})") from None
    try:
        return zones_from_dict(doc)
    except ConfigError as exc:
        raise ConfigError(f"{what}: {exc}") from None


@functools.cache
def default_zones() -> LaunchZones:
    """The table shipped with the package (``bvr_nodes/models/launch_zones.json``), cached."""
    return load_zones(model_path(DEFAULT_FILE))
