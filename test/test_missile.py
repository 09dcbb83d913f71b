"""Missile physics: atmosphere, motor, top speed, kinematic ranges, guidance phases, accuracy.

Shots against aircraft use real JSBSim F-16s in the World; range sweeps use straight-flying
point targets (a bisection needs dozens of shots) with the same missile code.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bvr_nodes.core.common.config import Scenario, WeaponsConfig, from_dict
from bvr_nodes.core.common.frames import G0_MPS2, LocalTangentPlane
from bvr_nodes.core.flight.aircraft import FRAMES_PER_STEP, SIM_RATE_HZ, Aircraft, InitialConditions
from bvr_nodes.core.simulation.world import World
from bvr_nodes.core.weapons.engagement import hold_command
from bvr_nodes.core.weapons.launch_zones import default_zones
from bvr_nodes.core.weapons.missile import MissileBank, isa

pytestmark = pytest.mark.unit

ALT_M = 10000.0
MACH09_MPS = 265.0  # Mach 0.9 at 10 km (a = 299.5 m/s)
DT_S = FRAMES_PER_STEP / SIM_RATE_HZ


# ------------------------------------------------------------------ straight-target harness
def straight_shot(cfg: WeaponsConfig, range_m: float, altitude_m: float = ALT_M,
                  aspect: str = "head", shooter_mps: float = MACH09_MPS,
                  target_mps: float = MACH09_MPS, shooter_vel=None, dt: float = DT_S,
                  target_pos=None):
    """One missile from a shooter at the origin flying north, at a target ``range_m`` north
    flying straight (``head``: towards the shooter, ``tail``: away). The shooter keeps its
    radar track. Returns (final event, bank peak Mach)."""
    bank = MissileBank(cfg)
    ps = np.array([0.0, 0.0, altitude_m])
    vs = np.array([0.0, shooter_mps, 0.0]) if shooter_vel is None else np.asarray(shooter_vel)
    pt = np.array([0.0, range_m, altitude_m]) if target_pos is None else np.asarray(target_pos)
    vt = np.array([0.0, -target_mps if aspect == "head" else target_mps, 0.0])
    bank.launch(1, 0, 1, 0.0, ps, vs, pt, vt)
    alive, track_of = np.array([True, True]), np.array([1, -1])
    t, events = 0.0, []
    while bank.n:
        p0 = np.stack([ps + vs * t, pt + vt * t], axis=1)
        p1 = np.stack([ps + vs * (t + dt), pt + vt * (t + dt)], axis=1)
        track = np.concatenate([p0[:, ::-1], np.stack([vt, vs], axis=1)])
        events += bank.step(t, dt, np.stack([p0, p1]), alive, track_of, track)
        t += dt
    end = next(e for e in events if e.kind in ("hit", "miss"))
    return end, events


def max_range_m(cfg: WeaponsConfig, **kw) -> float:
    """Largest launch range that still hits (bisection to 1 km)."""
    lo, hi = 5000.0, 160000.0
    while hi - lo > 1000.0:
        mid = (lo + hi) / 2.0
        end, _ = straight_shot(cfg, mid, **kw)
        lo, hi = (mid, hi) if end.kind == "hit" else (lo, mid)
    return lo


def test_isa_matches_standard_atmosphere_tables():
    rho, a = isa(np.array([0.0, 5000.0, 11000.0, 20000.0]))
    # US Standard Atmosphere 1976 (= ICAO below 32 km) at geometric altitude.
    assert rho == pytest.approx([1.2250, 0.73643, 0.36480, 0.08891], rel=1e-3)
    assert a == pytest.approx([340.29, 320.55, 295.07, 295.07], rel=1e-3)


def test_motor_follows_rocket_equation_in_thin_air():
    """Boost + sustain at 30 km (rho = 0.018): speed gain ~ Isp g0 ln(m0 / m_burnout)."""
    cfg = WeaponsConfig()
    m0 = cfg.launch_mass_kg
    m1 = m0 - cfg.boost_propellant_kg - cfg.sustain_propellant_kg
    dv = cfg.isp_s * G0_MPS2 * math.log(m0 / m1)
    bank = MissileBank(cfg)
    bank.launch(1, 0, 1, 0.0, np.array([0, 0, 30000.0]), np.array([0, MACH09_MPS, 0.0]),
                np.array([0, 150000.0, 30000.0]), np.zeros(3))
    pos = np.array([[0.0, 0.0], [0.0, 150000.0], [30000.0, 30000.0]])
    track = np.concatenate([pos[:, ::-1], np.zeros((3, 2))])
    t = 0.0
    while t < cfg.boost_time_s + cfg.sustain_time_s - 1e-9:
        bank.step(t, DT_S, np.stack([pos, pos]), np.array([True, True]), np.array([1, -1]),
                  track)
        t += DT_S
    speed = float(np.linalg.norm(bank.v[:, 0]))
    assert bank.mass_kg(t)[0] == pytest.approx(m1)
    # Thin-air drag costs a few per cent of the ideal gain, never adds to it.
    assert 0.93 * dv < speed - MACH09_MPS < dv


def test_top_speed_near_mach_3_to_4():
    end, _ = straight_shot(WeaponsConfig(), 40000.0)
    assert end.kind == "hit"
    assert 3.0 <= end.detail["max_mach"] <= 4.0


def test_kinematic_range_head_on_in_band_tail_much_shorter():
    """Open literature quotes ~50-100 km for AIM-120B/C-class head-on shots at altitude
    (Wikipedia "AIM-120 AMRAAM": 55-75 km for A/B, >105 km for C-5; FAS); the tail-chase
    range of a boost-coast missile is a fraction of that."""
    cfg = WeaponsConfig()
    head = max_range_m(cfg, aspect="head")
    tail = max_range_m(cfg, aspect="tail")
    assert 50000.0 <= head <= 100000.0
    assert tail < 0.5 * head


@pytest.mark.parametrize("altitude_m", [3000.0, 6000.0, 10000.0])
@pytest.mark.parametrize("aspect", ["head", "tail"])
def test_shot_at_the_launch_zone_edge_hits(altitude_m, aspect):
    """The shipped launch-zone table is the model's own: a shot just inside R_max hits a
    straight-flying target at the table's speed, one 10 % beyond it does not (this harness
    keeps the datalink whatever the radar limits, the sweep's shooter only inside them)."""
    zones = default_zones()
    r = zones.r_max_m(altitude_m, MACH09_MPS, 0.0 if aspect == "head" else math.pi)
    kw = {"altitude_m": altitude_m, "aspect": aspect, "target_mps": zones.target_speed_mps}
    inside, _ = straight_shot(WeaponsConfig(), 0.98 * r, **kw)
    beyond, _ = straight_shot(WeaponsConfig(), 1.1 * r, **kw)
    assert (inside.kind, beyond.kind) == ("hit", "miss"), (inside.detail, beyond.detail)


def test_miss_reasons_time_of_flight_speed_floor_ground():
    cfg = WeaponsConfig()
    end, _ = straight_shot(dataclasses.replace(cfg, max_flight_time_s=5.0), 60000.0)
    assert (end.kind, end.detail["reason"]) == ("miss", "time of flight")
    end, _ = straight_shot(cfg, 60000.0, aspect="tail")
    assert (end.kind, end.detail["reason"]) == ("miss", "speed floor")
    # Launched in a steep dive close to the ground: the lift limit cannot pull out in time.
    end, _ = straight_shot(cfg, 30000.0, altitude_m=150.0, shooter_vel=(0.0, 200.0, -250.0),
                           target_pos=(0.0, 30000.0, 150.0))
    assert (end.kind, end.detail["reason"]) == ("miss", "ground")


# ------------------------------------------------------------------ JSBSim engagements
def head_on_scenario(range_m: float, **extra) -> Scenario:
    """red at the west end flying east, blue at the east end flying west, 10 km, Mach 0.9."""
    dlon = math.degrees(range_m / (6378137.0 * math.cos(math.radians(30.0))))
    side = {"lat_deg": 30.0, "altitude_m": ALT_M, "speed_mps": MACH09_MPS}
    return from_dict(Scenario, {"aircraft": [
        {"name": "red", "coalition": "red", "lon_deg": 120.0 - dlon / 2, "heading_deg": 90.0,
         **side},
        {"name": "blue", "coalition": "blue", "lon_deg": 120.0 + dlon / 2,
         "heading_deg": 270.0, **side}], **extra})


def fly(world: World, red_plan, blue_plan, max_time_s: float = 150.0) -> list:
    """Red fires once at t = 0; both follow (bearing_deg, altitude_m, speed_mps) plans of t.

    Returns the events until the missile is resolved."""
    fired = False
    while world.time_s < max_time_s:
        t = world.time_s
        cmds = {n: hold_command(world.states[n], math.radians(p(t)[0]), *p(t)[1:])
                for n, p in (("red", red_plan), ("blue", blue_plan)) if world.alive[n]}
        world.step(cmds, {"red": not fired})
        fired = True
        if world.bank.n == 0:
            break
    return world.events


def kinds(events) -> list[str]:
    return [e.kind for e in events if e.kind not in ("launch_denied",)]


def test_head_on_straight_target_hit_from_40_km():
    world = World(head_on_scenario(40000.0))
    events = fly(world, lambda t: (90.0, ALT_M, MACH09_MPS), lambda t: (270.0, ALT_M, MACH09_MPS))
    assert kinds(events) == ["launch", "seeker_active", "hit", "outcome"]
    hit = next(e for e in events if e.kind == "hit")
    assert hit.aircraft == "red" and hit.detail["target"] == "blue"
    assert hit.detail["miss_distance_m"] <= world.scenario.weapons.fuze_radius_m
    assert world.status["blue"] == "destroyed" and not world.alive["blue"]
    assert world.outcome == {"red": "win", "blue": "loss"}


def test_target_turning_tail_at_launch_survives_40_km_shot():
    world = World(head_on_scenario(40000.0))
    # Blue breaks into a 180 deg turn at launch and runs in afterburner.
    events = fly(world, lambda t: (90.0, ALT_M, MACH09_MPS), lambda t: (90.0, ALT_M, 400.0))
    miss = [e for e in events if e.kind == "miss"]
    assert len(miss) == 1 and miss[0].detail["reason"] in ("speed floor", "time of flight")
    assert world.alive["blue"] and world.status["blue"] == "alive"
    assert world.outcome is None


def test_long_shot_needs_datalink_support():
    """A 40 km shot at a target that turns to the beam (crossing north) at launch: with the
    launcher keeping its radar on the target the datalinked missile hits; with the launcher
    turning away at launch (track lost long before the seeker goes active) the missile flies
    to the last known point, its seeker finds nothing there, and it misses."""
    def beam(t: float) -> tuple[float, float, float]:
        return (0.0, ALT_M, MACH09_MPS)

    supported = fly(World(head_on_scenario(40000.0)), lambda t: (90.0, ALT_M, MACH09_MPS), beam)
    assert "hit" in kinds(supported) and "datalink_lost" not in kinds(supported)

    world = World(head_on_scenario(40000.0))
    events = fly(world, lambda t: (270.0, ALT_M, MACH09_MPS), beam)
    k = kinds(events)
    assert k.index("datalink_lost") < k.index("seeker_active")
    miss = next(e for e in events if e.kind == "miss")
    assert miss.detail["reason"] == "seeker found no target"
    assert world.alive["blue"]


def test_world_scheme_matches_per_frame_reference():
    """The world's scheme (missiles integrated at 10 Hz against the target's chord between
    0.2 s states, datalink at 5 Hz) against a per-frame reference (guidance, integration and
    datalink every 60 Hz JSBSim frame, target state read every frame), for a shot at an F-16
    that breaks into a hard turn 30 s after launch, ~6 s before intercept (end-game)."""
    plane = LocalTangentPlane(math.radians(30.0), math.radians(120.0))
    target = Aircraft("f16", plane)
    target.reset(InitialConditions(30.0, 120.0, ALT_M, math.radians(270.0), MACH09_MPS))
    frames_p, frames_v = [], []
    cmd = None
    for k in range(int(70.0 * SIM_RATE_HZ) + 1):
        s = target.read_state()
        frames_p.append((s.east_m, s.north_m, s.up_m))
        frames_v.append((s.v_east_mps, s.v_north_mps, s.v_up_mps))
        if k % FRAMES_PER_STEP == 0:
            bearing = 270.0 if k < 30.0 * SIM_RATE_HZ else 0.0
            cmd = hold_command(s, math.radians(bearing), ALT_M, MACH09_MPS)
            target.apply(cmd)
        target.advance(1)
    tp, tv = np.array(frames_p).T, np.array(frames_v).T
    shooter0 = np.array([-36000.0, 0.0, tp[2, 0]])
    shooter_v = np.array([MACH09_MPS, 0.0, 0.0])

    def run(substeps: int, frames_per_call: int) -> tuple:
        cfg = dataclasses.replace(WeaponsConfig(), substeps=substeps, fuze_radius_m=0.01,
                                  lethal_radius_m=0.0)
        bank = MissileBank(cfg)
        bank.launch(1, 0, 1, 0.0, shooter0, shooter_v, tp[:, 0], tv[:, 0])
        dt, k, track_of, alive = frames_per_call / SIM_RATE_HZ, 0, np.array([1, -1]),\
            np.array([True, True])
        path, events = {}, []
        while bank.n and k + frames_per_call < tp.shape[1]:
            t = k / SIM_RATE_HZ
            sh0, sh1 = shooter0 + shooter_v * t, shooter0 + shooter_v * (t + dt)
            pos = np.stack([np.stack([sh0, tp[:, k]], axis=1),
                            np.stack([sh1, tp[:, k + frames_per_call]], axis=1)])
            track = np.zeros((6, 2))
            track[:, 0] = np.concatenate([tp[:, k], tv[:, k]])
            events += bank.step(t, dt, pos, alive, track_of, track)
            k += frames_per_call
            if bank.n and k % FRAMES_PER_STEP == 0:
                path[k] = bank.p[:, 0].copy()
        end = next(e for e in events if e.kind in ("hit", "miss"))
        return end.detail["miss_distance_m"], path

    miss_ref, path_ref = run(substeps=1, frames_per_call=1)
    miss_fast, path_fast = run(substeps=WeaponsConfig().substeps, frames_per_call=FRAMES_PER_STEP)
    fuze = WeaponsConfig().fuze_radius_m
    assert miss_ref < fuze and miss_fast < fuze  # both hit with the real fuze
    assert abs(miss_fast - miss_ref) < 3.0  # seen: 0.04 vs 0.02 m
    common = sorted(set(path_ref) & set(path_fast))
    assert len(common) > 150  # > 30 s of flight compared
    dev = max(float(np.linalg.norm(path_fast[k] - path_ref[k])) for k in common)
    assert dev < 25.0  # metres over a ~35 km flight; seen: 6.5 m
