"""Frames and units (core, no ROS): known values and round trips."""

from __future__ import annotations

import math
import random

import pytest

from bvr_nodes.core.common import frames

pytestmark = pytest.mark.unit

LAT0, LON0 = math.radians(30.0), math.radians(120.0)


def test_geodetic_enu_round_trip_below_a_millimetre() -> None:
    plane = frames.LocalTangentPlane(LAT0, LON0)
    rng = random.Random(0)
    for _ in range(200):
        e, n, u = (rng.uniform(-100e3, 100e3), rng.uniform(-100e3, 100e3),
                   rng.uniform(0.0, 20e3))
        back = plane.geodetic_to_enu(*plane.enu_to_geodetic(e, n, u))
        assert back == pytest.approx((e, n, u), abs=1e-3)


def test_geodetic_enu_known_offsets_at_30_north() -> None:
    plane = frames.LocalTangentPlane(LAT0, LON0)
    # Standard tables (WGS-84): 1 deg of latitude at 30 N = 110.852 km, of longitude 96.486 km.
    e, n, u = plane.geodetic_to_enu(LAT0 + math.radians(0.01), LON0, 0.0)
    assert (e, n) == pytest.approx((0.0, 1108.52), abs=0.1)
    e, n, u = plane.geodetic_to_enu(LAT0, LON0 + math.radians(0.1), 0.0)
    assert e == pytest.approx(9648.6, abs=1.0)
    # The tangent plane stays flat while the earth curves away: e^2 / 2N below it
    # (N = 6383.5 km, the prime-vertical radius at 30 N).
    assert u == pytest.approx(-(9648.6**2) / (2 * 6_383_481.0), abs=0.05)
    assert plane.geodetic_to_enu(LAT0, LON0 + math.radians(0.1), 9000.0)[2] - u == \
        pytest.approx(9000.0, abs=0.1)
    assert plane.geodetic_to_enu(LAT0, LON0, 123.0) == pytest.approx((0.0, 0.0, 123.0), abs=1e-6)


def test_ecef_round_trip() -> None:
    for lat_deg, lon_deg, h in ((0.0, 0.0, 0.0), (30.0, 120.0, 9000.0), (-45.0, -170.0, 20e3),
                                (89.0, 10.0, 100.0)):
        lat, lon = math.radians(lat_deg), math.radians(lon_deg)
        back = frames.ecef_to_geodetic(*frames.geodetic_to_ecef(lat, lon, h))
        assert back[0] == pytest.approx(lat, abs=1e-10)
        assert back[1] == pytest.approx(lon, abs=1e-10)
        assert back[2] == pytest.approx(h, abs=1e-3)


@pytest.mark.parametrize(("bearing_deg", "yaw_deg"), [
    (0.0, 90.0), (90.0, 0.0), (180.0, -90.0), (270.0, -180.0), (45.0, 45.0), (135.0, -45.0)])
def test_bearing_to_enu_yaw_known_values(bearing_deg: float, yaw_deg: float) -> None:
    yaw = frames.bearing_to_enu_yaw(math.radians(bearing_deg))
    assert yaw == pytest.approx(math.radians(yaw_deg), abs=1e-12)
    assert frames.enu_yaw_to_bearing(yaw) == pytest.approx(math.radians(bearing_deg), abs=1e-12)


def test_bearing_of_enu_vectors() -> None:
    assert frames.bearing_of_enu_vector(0.0, 1.0) == pytest.approx(0.0)
    assert frames.bearing_of_enu_vector(1.0, 0.0) == pytest.approx(math.pi / 2)
    assert frames.bearing_of_enu_vector(0.0, -1.0) == pytest.approx(math.pi)
    assert frames.bearing_of_enu_vector(-1.0, 0.0) == pytest.approx(3 * math.pi / 2)


def test_frd_flu_flip_is_its_own_inverse() -> None:
    assert frames.frd_to_flu(300.0, 5.0, 10.0) == (300.0, -5.0, -10.0)
    assert frames.flu_to_frd(*frames.frd_to_flu(1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)
    assert frames.ned_to_enu(1.0, 2.0, 3.0) == (2.0, 1.0, -3.0)


def test_wrapping() -> None:
    assert frames.wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert frames.wrap_pi(math.pi) == pytest.approx(-math.pi)  # [-pi, pi)
    assert frames.wrap_pi(-math.pi) == pytest.approx(-math.pi)
    assert frames.wrap_2pi(-0.1) == pytest.approx(2 * math.pi - 0.1)
    assert frames.wrap_2pi(4 * math.pi + 0.5) == pytest.approx(0.5)


def test_quaternion_euler_round_trip() -> None:
    rng = random.Random(1)
    for _ in range(200):
        rpy = (rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1))
        q = frames.euler_to_quaternion(*rpy)
        assert sum(c * c for c in q) == pytest.approx(1.0)
        assert frames.quaternion_to_euler(*q) == pytest.approx(rpy, abs=1e-9)


def _forward_enu(roll: float, pitch: float, bearing: float) -> tuple[float, float, float]:
    """The nose direction in ENU of an aerospace attitude, through the ROS quaternion."""
    qx, qy, qz, qw = frames.euler_to_quaternion(*frames.aero_to_enu_attitude(roll, pitch,
                                                                               bearing))
    # First column of the rotation matrix of q: the body x axis in the parent frame.
    return (1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz), 2 * (qx * qz - qw * qy))


def test_aero_attitude_to_enu_known_values() -> None:
    # Heading east, 10 deg nose up: the nose points east and up.
    fwd = _forward_enu(0.0, math.radians(10.0), math.pi / 2)
    assert fwd == pytest.approx((math.cos(math.radians(10)), 0.0, math.sin(math.radians(10))),
                                abs=1e-12)
    # Heading north, level: the nose points north.
    assert _forward_enu(0.3, 0.0, 0.0) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
    # Right wing down (positive aerospace roll) stays positive ROS roll.
    assert frames.aero_to_enu_attitude(0.5, 0.2, 0.0)[0] == 0.5
    rpb = (0.4, -0.3, 2.0)
    assert frames.enu_to_aero_attitude(*frames.aero_to_enu_attitude(*rpb)) == \
        pytest.approx(rpb)
