"""Launch zones: the table's file round trip, interpolation and errors; the shipped table's
shape (R_ne < R_max, head-on > tail, growing with altitude) and that it is the current
missile's (spot shots, config hash); the sweep tool on its quick grid."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bvr_nodes.analysis import launch_zones as sweep
from bvr_nodes.core.common.config import ConfigError, SensorsConfig, WeaponsConfig
from bvr_nodes.core.weapons.launch_zones import (
    LaunchZones,
    default_zones,
    load_zones,
    zones_from_dict,
)

pytestmark = [pytest.mark.unit, pytest.mark.slow]


def linear_table() -> LaunchZones:
    """R_max = 1000 + 2 h + 10 v - 3000 A (A in rad), R_ne = R_max / 2: trilinear exactly."""
    alt, spd, asp = (1000.0, 5000.0, 9000.0), (200.0, 300.0), (0.0, math.pi / 2, math.pi)
    h, v, a = np.meshgrid(alt, spd, asp, indexing="ij")
    r_max = 20000.0 + 2.0 * h + 10.0 * v - 3000.0 * a
    return LaunchZones(alt, spd, asp, r_max, r_max / 2.0, 280.0, {"note": "test"})


def test_round_trip_and_multilinear_interpolation(tmp_path):
    zones = linear_table()
    path = tmp_path / "zones.json"
    zones.save(path)
    back = load_zones(path)
    assert back.altitudes_m == zones.altitudes_m and back.speeds_mps == zones.speeds_mps
    assert back.aspects_rad == pytest.approx(zones.aspects_rad)
    assert np.allclose(back.r_max_table_m, zones.r_max_table_m, atol=0.05)
    assert back.meta == {"note": "test"}
    for h, v, a in ((1000.0, 200.0, 0.0), (3000.0, 250.0, 0.3), (7777.0, 211.0, 2.9)):
        want = 20000.0 + 2.0 * h + 10.0 * v - 3000.0 * a
        assert back.r_max_m(h, v, a) == pytest.approx(want, abs=0.1)
        assert back.r_ne_m(h, v, a) == pytest.approx(want / 2.0, abs=0.1)
    # Clamped at the grid edges; aspect symmetric about the nose.
    assert back.r_max_m(20000.0, 500.0, 0.0) == pytest.approx(back.r_max_m(9000.0, 300.0, 0.0))
    assert back.r_max_m(0.0, 100.0, 0.0) == pytest.approx(back.r_max_m(1000.0, 200.0, 0.0))
    assert back.r_max_m(5000.0, 250.0, -1.0) == pytest.approx(back.r_max_m(5000.0, 250.0, 1.0))
    assert back.r_max_m(5000.0, 250.0, 2 * math.pi - 1.0) == pytest.approx(
        back.r_max_m(5000.0, 250.0, 1.0))
    assert back.range_m("r_ne", 5000.0, 250.0, 1.0) == back.r_ne_m(5000.0, 250.0, 1.0)
    with pytest.raises(ValueError, match="non-finite"):
        back.r_max_m(math.nan, 250.0, 0.0)


@pytest.mark.parametrize(("change", "problem"), [
    (None, "not valid JSON"),
    ({"altitudes_m": [1000.0, 900.0, 9000.0]}, "altitudes_m: must be strictly increasing"),
    ({"aspects_deg": [0.0, 90.0, 270.0]}, r"aspects_deg: values must lie in \[0.0, 180.0\]"),
    ({"r_max_m": [[[1.0]]]}, r"r_max_m: shape \(1, 1, 1\), the grid needs \(3, 2, 3\)"),
    ({"r_ne_m": "many"}, "r_ne_m: expected nested lists of numbers"),
    ({"format_version": 7}, "format_version: expected 1"),
    ({"speeds_mps": [200.0, "fast"]}, "speeds_mps: expected finite numbers"),
])
def test_a_corrupt_table_is_an_error_naming_the_file_and_the_problem(tmp_path, change, problem):
    path = tmp_path / "bad.json"
    doc = linear_table().as_dict()
    if change is None:
        path.write_text(json.dumps(doc)[:-20])
    else:
        path.write_text(json.dumps({**doc, **change}))
    with pytest.raises(ConfigError, match=f"launch-zone table {path}: {problem}"):
        load_zones(path)


def test_negative_or_inverted_ranges_and_missing_files_are_refused(tmp_path):
    doc = linear_table().as_dict()
    neg = json.loads(json.dumps(doc))
    neg["r_max_m"][0][0][0] = -5.0
    with pytest.raises(ConfigError, match="r_max_m: ranges must be finite and >= 0"):
        zones_from_dict(neg)
    inverted = {**doc, "r_ne_m": doc["r_max_m"], "r_max_m": doc["r_ne_m"]}
    with pytest.raises(ConfigError, match="r_ne_m exceeds r_max_m at altitude 1000 m"):
        zones_from_dict(inverted)
    with pytest.raises(ConfigError, match="cannot read launch-zone table"):
        load_zones(tmp_path / "absent.json")


def test_shipped_table_shape():
    """R_ne < R_max in every cell; head-on R_max beats tail-on at every altitude and speed;
    R_max grows with altitude at every aspect and speed, and with the shooter's speed."""
    z = default_zones()
    assert z is default_zones()  # cached
    r_max, r_ne = z.r_max_table_m, z.r_ne_table_m
    assert (r_ne > 0.0).all() and (r_ne < r_max).all()
    assert (r_max[:, :, 0] > r_max[:, :, -1]).all()
    assert (np.diff(r_max, axis=0) > 0.0).all() and (np.diff(r_max, axis=1) > 0.0).all()
    # Between grid points too (the cue reads interpolated values).
    rng = np.random.default_rng(0)
    for h, v, a in zip(rng.uniform(0, 14000, 200), rng.uniform(150, 450, 200),
                       rng.uniform(0, math.pi, 200)):
        assert z.r_ne_m(h, v, a) < z.r_max_m(h, v, a)


def test_shipped_table_is_the_current_missiles():
    """Swept from today's WeaponsConfig (rerun ``bvr-launch-zones`` after changing it), and a
    spot check: shots just inside R_max / R_ne hit, shots 10 % beyond them miss."""
    z = default_zones()
    assert z.meta["weapons_hash"] == sweep.config_hash(WeaponsConfig()), \
        "the missile model changed: rerun bvr-launch-zones and ship the new table"
    cfg, sensors = WeaponsConfig(), SensorsConfig()
    steps = sweep._steps(cfg)
    h, v, aspect = 9000.0, 300.0, math.radians(30.0)
    for path, r in ((sweep.straight_path(h, aspect, steps), z.r_max_m(h, v, aspect)),
                    (sweep.cold_turn_path(h, aspect, steps), z.r_ne_m(h, v, aspect))):
        assert sweep.fly_shots(path, h, v, [0.97 * r, 1.1 * r], cfg, sensors) == [True, False]


def test_sweep_tool_quick_grid(tmp_path):
    out, png = tmp_path / "zones.json", tmp_path / "zones.png"
    assert sweep.main(["--quick", "--out", str(out), "--plot", str(png), "--workers", "1",
                       "--no-progress"]) == 0
    z = load_zones(out)
    assert z.altitudes_m == sweep.QUICK_GRID.altitudes_m
    assert z.meta["command"].startswith("bvr-launch-zones --quick")
    assert z.meta["weapons"]["fuze_radius_m"] == WeaponsConfig().fuze_radius_m
    assert z.meta["wall_time_s"] > 0.0 and z.meta["shots"] > 0
    shipped = default_zones()
    for h in z.altitudes_m:  # the coarse grid agrees with the shipped one within its tolerance
        for a in z.aspects_rad:
            assert z.r_max_m(h, 300.0, a) == pytest.approx(shipped.r_max_m(h, 300.0, a),
                                                           abs=sweep.QUICK_GRID.tolerance_m)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
