"""Situation awareness: scores vs hand-computed values, the ±180° wrap, NaN without a track."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.core.sensing.situation import (
    EARTH_RADIUS_M,
    SITUATION_FIELDS,
    Situation,
    assess,
    paper_wrap_deg,
)

pytestmark = pytest.mark.unit

D = math.radians


def own_state(east=0.0, north=0.0, up=6000.0, track_deg=0.0, speed=250.0, v_up=0.0,
              heading_deg=None) -> AircraftState:
    ve = speed * math.sin(D(track_deg))
    vn = speed * math.cos(D(track_deg))
    heading = D(track_deg if heading_deg is None else heading_deg)
    return AircraftState(
        time_s=12.4, lat_rad=0.0, lon_rad=0.0, east_m=east, north_m=north, up_m=up,
        altitude_m=up, roll_rad=0.0, pitch_rad=0.0, heading_rad=heading, u_mps=speed,
        v_mps=0.0, w_mps=0.0, v_east_mps=ve, v_north_mps=vn, v_up_mps=v_up, p_radps=0.0,
        q_radps=0.0, r_radps=0.0, airspeed_mps=speed, mach=speed / 316.0, load_factor_g=1.0,
        alpha_rad=0.03)


def tracked(own: AircraftState, bearing_deg: float, ground_range: float, dh: float,
            track_deg: float, speed: float, v_up: float = 0.0, give_range=True,
            give_bearing=True, **flags) -> SensorReport:
    e = own.east_m + ground_range * math.sin(D(bearing_deg))
    n = own.north_m + ground_range * math.cos(D(bearing_deg))
    return SensorReport(
        time_s=own.time_s, radar_track=True, target_east_m=e, target_north_m=n,
        target_up_m=own.up_m + dh,
        target_v_east_mps=speed * math.sin(D(track_deg)),
        target_v_north_mps=speed * math.cos(D(track_deg)), target_v_up_mps=v_up,
        target_range_m=math.hypot(ground_range, dh) if give_range else math.nan,
        target_bearing_rad=D(bearing_deg) if give_bearing else math.nan,
        target_elevation_rad=math.atan2(dh, ground_range), **flags)


def symmetric_pair(bearing_deg=10.0, ground_range=60_000.0):
    """Own and target at the same distance from the origin: no curvature term in ΔH."""
    e = -0.5 * ground_range * math.sin(D(bearing_deg))
    n = -0.5 * ground_range * math.cos(D(bearing_deg))
    return e, n


def test_paper_wrap_cases():
    assert paper_wrap_deg(200.0) == pytest.approx(-160.0)
    assert paper_wrap_deg(-200.0) == pytest.approx(160.0)
    assert paper_wrap_deg(180.0) == 180.0  # boundaries stay: "> 180" and "< -180"
    assert paper_wrap_deg(-180.0) == -180.0
    assert paper_wrap_deg(90.0) == 90.0
    assert paper_wrap_deg(-359.0) == pytest.approx(1.0)


def test_scores_hand_computed_with_negative_wrap():
    # T_az = 10°, own track 330° → φA = wrap(10 − 330) = +40°; target track 170° →
    # φT = wrap(10 − 170) = −160°. φT − φA = −200° → the paper's wrap gives +160°.
    e, n = symmetric_pair()
    own = own_state(east=e, north=n, track_deg=330.0, speed=250.0)
    rep = tracked(own, 10.0, 60_000.0, 1500.0, 170.0, 300.0, v_up=10.0, mwr_warning=True,
                  datalink_active=False, inside_area=True, launch_cue=True, missiles_left=3,
                  missile_bearing_rad=2.0)
    s = assess(own, rep)
    assert s.delta_d_m == pytest.approx(math.hypot(60_000.0, 1500.0))
    assert s.delta_h_m == pytest.approx(1500.0, abs=1e-6)
    assert math.degrees(s.phi_a_rad) == pytest.approx(40.0)
    assert math.degrees(s.phi_t_rad) == pytest.approx(-160.0)
    assert math.degrees(s.delta_phi_rad) == pytest.approx(160.0)
    assert s.v_a_mps == pytest.approx(250.0)
    assert s.v_t_mps == pytest.approx(math.hypot(300.0, 10.0))
    assert s.s_d == pytest.approx(60018.7470 / 100_000.0, rel=1e-6)
    assert s.s_h == pytest.approx(0.15)
    assert s.s_v == pytest.approx((math.hypot(300.0, 10.0) - 250.0) / 340.0)
    assert s.s_a == pytest.approx(1.0 - (40.0 + 160.0) / 180.0)
    assert (s.w_missile_warning, s.s_radar_track, s.g_datalink_guidance, s.f_inside_area,
            s.l_launch_cue) == (True, True, False, True, True)
    assert s.target_bearing_rad == pytest.approx(D(10.0))
    assert s.missile_bearing_rad == 2.0 and s.missiles_left == 3 and s.time_s == 12.4
    assert s.own_altitude_m == 6000.0 and s.own_heading_rad == pytest.approx(D(330.0))


def test_positive_wrap_and_relative_heading():
    # φA = −40° (own track 50°, T_az 10°), φT = +160° (target track 210°): +200° → −160°.
    e, n = symmetric_pair()
    own = own_state(east=e, north=n, track_deg=50.0)
    s = assess(own, tracked(own, 10.0, 60_000.0, 0.0, 210.0, 250.0))
    assert math.degrees(s.phi_a_rad) == pytest.approx(-40.0)
    assert math.degrees(s.phi_t_rad) == pytest.approx(160.0)
    assert math.degrees(s.delta_phi_rad) == pytest.approx(-160.0)
    assert s.s_a == pytest.approx(1.0 - (40.0 + 160.0) / 180.0)
    # Δφ is the relative heading wrap(psi_A − psi_T) = 50 − 210 = −160°.
    assert s.s_v == pytest.approx(0.0, abs=1e-12)


def test_no_wrap_in_between():
    own = own_state(track_deg=0.0)
    s = assess(own, tracked(own, 30.0, 40_000.0, -800.0, 45.0, 260.0))
    assert math.degrees(s.phi_a_rad) == pytest.approx(30.0)
    assert math.degrees(s.phi_t_rad) == pytest.approx(-15.0)
    assert math.degrees(s.delta_phi_rad) == pytest.approx(-45.0)
    assert s.s_a == pytest.approx(1.0 - (30.0 + 15.0) / 180.0)


@pytest.mark.parametrize("own_track, target_track, bearing, want", [
    (0.0, 0.0, 0.0, 1.0),      # behind it, nose on: offensive
    (180.0, 180.0, 0.0, -1.0),  # it is behind us, nose on us: defensive
    (0.0, 180.0, 0.0, 0.0),    # head-on
    (180.0, 0.0, 0.0, 0.0),    # both cold
    (90.0, 0.0, 0.0, 0.5),     # we are abeam its tail, it flies away
])
def test_angle_advantage_tells_attack_from_defence(own_track, target_track, bearing, want):
    # The paper's Δφ is 0 both in a tail chase and when being chased; S_A is not.
    own = own_state(track_deg=own_track)
    s = assess(own, tracked(own, bearing, 30_000.0, 0.0, target_track, 250.0))
    assert s.s_a == pytest.approx(want, abs=1e-9)


def test_scores_clip_to_unit_interval():
    e, n = symmetric_pair(0.0, 180_000.0)
    own = own_state(east=e, north=n, up=14_000.0, speed=180.0)
    s = assess(own, tracked(own, 0.0, 180_000.0, -12_000.0, 0.0, 600.0))
    assert s.delta_d_m > 100_000.0 and s.s_d == 1.0
    assert s.delta_h_m == pytest.approx(-12_000.0, abs=1e-6) and s.s_h == -1.0
    assert s.v_t_mps - s.v_a_mps > 340.0 and s.s_v == 1.0


def test_no_track_is_nan_not_zero():
    own = own_state(east=1000.0, north=-2000.0, track_deg=90.0)
    rep = SensorReport(time_s=3.0, radar_track=False, inside_area=False, missiles_left=2)
    s = assess(own, rep)
    for name in ("delta_d_m", "delta_h_m", "phi_a_rad", "phi_t_rad", "v_t_mps", "s_d", "s_h",
                 "s_v", "s_a", "delta_phi_rad", "target_bearing_rad", "missile_bearing_rad",
                 "guided_missile_bearing_rad"):
        assert math.isnan(getattr(s, name)), name
    assert s.v_a_mps == pytest.approx(250.0)
    assert not s.s_radar_track and not s.f_inside_area and not s.l_launch_cue
    assert (s.own_east_m, s.own_north_m) == (1000.0, -2000.0)


def test_range_and_bearing_from_positions_when_the_report_lacks_them():
    own = own_state(track_deg=0.0)
    s = assess(own, tracked(own, 45.0, 30_000.0, 0.0, 225.0, 250.0, give_range=False,
                            give_bearing=False))
    assert s.delta_d_m == pytest.approx(30_000.0)
    assert math.degrees(s.target_bearing_rad) == pytest.approx(45.0)
    assert math.degrees(s.phi_a_rad) == pytest.approx(45.0)


def test_altitude_difference_corrects_tangent_plane_curvature():
    # Own at the origin, target 100 km north at the same ENU "up": the tangent plane lies
    # r²/2R below the sphere there, so the target is that much higher above MSL.
    own = own_state(track_deg=0.0)
    s = assess(own, tracked(own, 0.0, 100_000.0, 0.0, 180.0, 250.0))
    assert s.delta_h_m == pytest.approx(100_000.0 ** 2 / (2.0 * EARTH_RADIUS_M))
    assert s.delta_h_m == pytest.approx(784.8, abs=0.1)


def test_track_bearing_falls_back_to_heading_when_hovering_still():
    own = own_state(track_deg=0.0, speed=0.0, heading_deg=90.0)
    s = assess(own, tracked(own, 90.0, 30_000.0, 0.0, 0.0, 250.0))
    assert s.phi_a_rad == pytest.approx(0.0)


def test_jointstate_round_trip():
    e, n = symmetric_pair()
    own = own_state(east=e, north=n, track_deg=330.0)
    s = assess(own, tracked(own, 10.0, 60_000.0, 1500.0, 170.0, 300.0, launch_cue=True,
                            missiles_left=4))
    names = Situation.field_names()
    assert names == SITUATION_FIELDS and len(set(names)) == len(names)
    assert names[:15] == ("delta_d_m", "delta_h_m", "phi_a_rad", "phi_t_rad", "v_a_mps",
                          "v_t_mps", "s_d", "s_h", "s_v", "s_a", "w_missile_warning",
                          "s_radar_track", "g_datalink_guidance", "f_inside_area",
                          "l_launch_cue")
    back = Situation.from_floats(names, s.as_floats())
    # Compare as floats: NaN (no guided missile) must come back NaN.
    np.testing.assert_array_equal(back.as_floats(), s.as_floats())
    assert back.l_launch_cue is True and back.missiles_left == 4
    blank = Situation()
    again = Situation.from_floats(names, blank.as_floats())
    assert math.isnan(again.s_d) and again.missiles_left == 0 and again.f_inside_area
    with pytest.raises(ValueError, match="unknown situation field"):
        Situation.from_floats(["bogus"], [1.0])
