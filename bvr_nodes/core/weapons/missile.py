"""AIM-120-class active-radar missiles, integrated together as numpy arrays.

Model (one row per missile, all missiles in flight advanced by the same array operations):

| part | model |
| --- | --- |
| body | 3-DOF point mass in the ENU ``map`` frame, gravity -g0 along up |
| motor | boost then sustain grain, constant mass flow each, thrust = mdot * isp * g0 |
| mass | launch mass minus burnt propellant (exact piecewise-linear in time) |
| atmosphere | ISA density and speed of sound at the altitude above MSL (:func:`isa`) |
| drag | ``q S (cd0(Mach) + k cn^2)``, ``cn = m a_lift / (q S)`` (drag due to lift) |
| lift | guidance command plus gravity compensation, limited to ``min(g_limit, cn_max q S / m)`` |
| guidance | pure proportional navigation ``a = N (omega x v_m)`` on an aim point (below) |
| fuze | closest approach to the target within each step <= ``fuze_radius_m`` (after arming, seeker locked) |
| warhead | kill with probability :func:`~bvr_nodes.core.weapons.warhead.kill_probability` of the miss distance, one seeded draw per missile |

Guidance phases (what the aim point is):

| phase | condition | aim point / velocity |
| --- | --- | --- |
| ``datalink`` | launcher still tracks the target | launcher's radar track predicted to now / its velocity |
| ``memory`` | launcher lost the track (or died) | last datalinked target position / zero |
| ``search`` | range-to-go <= seeker range, no lock yet | as ``datalink`` or ``memory`` |
| ``terminal`` | seeker locked | the target itself |

The seeker switches on when the missile's own estimate of range-to-go (to its aim point)
falls below ``seeker_range_m``. It locks when the target is inside seeker range, inside the
gimbal limit from the velocity vector and inside the search cone (``seeker_search_deg``)
about the direction of the aim point, and outside the Doppler notch
(:mod:`~bvr_nodes.core.weapons.seeker`); once locked it
tracks within range and gimbal. In ``memory`` the aim point is the last known position, not
extrapolated: a target that manoeuvres or crosses after the datalink is lost ends up outside
the search cone.

The seeker, the Doppler notch and the end game (kills and misses): :mod:`~bvr_nodes.core.weapons.seeker`;
the warhead: :mod:`~bvr_nodes.core.weapons.warhead`.

Integration scheme (why it is fast, and why it is accurate enough)
------------------------------------------------------------------
LAG's per-missile, per-frame Python update costs ~150 us per missile per frame; two F-16 cost
~250 us per 12-frame agent step, so 8 such missiles would make a step ~60x slower. Here the
world first advances the aircraft over the whole agent step, then :meth:`MissileBank.step`
advances every missile over the same interval ``[t0, t0 + dt]``:

1. The target's motion inside the step is the chord between its positions at both ends
   (aircraft do not feel missiles until a hit, so the end state is known before the missiles
   move). For a 9 g target the chord is within ``a dt^2 / 8`` = 0.45 m of the true path.
2. Every missile is integrated with a fixed number of substeps: ``substeps`` (default 2,
   10 Hz) once any missile is within ``endgame_range_m`` of its target, else
   ``midcourse_substeps`` (default 1, 5 Hz = the datalink rate) while all are in a smooth
   midcourse. Each substep evaluates guidance, lift limit and drag once (zero-order hold, like
   a sampled autopilot), advances the speed along the velocity, turns the velocity by the held
   normal acceleration without changing its length (no spurious energy from the turn) and the
   position by the trapezoidal rule.
3. Motor thrust is averaged exactly over each substep from the cumulative-impulse table, so a
   burn-out inside a substep delivers the right impulse.
4. The fuze checks the closest approach of the missile-target relative motion, linear inside
   each substep, so no pass-through is missed at closing speeds of 2 km/s.

All of it is array arithmetic with the per-missile scalars replicated on the 3 rows of the
``(3, n)`` vectors (no broadcasting; a dot product is ``np.dot(ones(3, 3), a * b)``), about 55
numpy calls per substep whatever the number of missiles, and a dozen per step for seeker and
end-of-flight tests, most of them skipped while no missile is in the phase they concern.
``test/test_missile.py`` compares the scheme with a per-frame reference (guidance, datalink and
integration at 60 Hz against the target state read every JSBSim frame): closest approach
within 0.1 m of the reference, paths within ~7 m over a 35 km flight.
"""

from __future__ import annotations

import math

import numpy as np

from bvr_nodes.core.common.config import WeaponsConfig
from bvr_nodes.core.common.frames import G0_MPS2
from bvr_nodes.core.weapons.missile_state import MissileEvent, MissileState
from bvr_nodes.core.weapons.seeker import J3, SeekerEndgame, detail_value

#: Mean Earth radius, used only for the curvature correction of a tangent-plane altitude.
EARTH_RADIUS_M = 6371000.0

_R_AIR = 287.05287  # J/(kg K), ISA specific gas constant of dry air
_GAMMA_AIR = 1.4


def isa(altitude_m: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """ISA (ICAO 1993) density (kg/m^3) and speed of sound (m/s) at ``altitude_m`` above MSL.

    | layer | altitude | temperature |
    | --- | --- | --- |
    | troposphere | 0-11 km | 288.15 K - 6.5 K/km |
    | tropopause | 11-20 km | 216.65 K |
    | stratosphere | 20-32 km | 216.65 K + 1 K/km |

    Layers are in geopotential altitude H = R h / (R + h), R = 6356.766 km, from the geometric
    ``altitude_m``; clamped to [-1 km, 32 km].
    """
    z = np.clip(np.asarray(altitude_m, dtype=float), -1000.0, 32000.0)
    h = 6356766.0 * z / (6356766.0 + z)
    t = np.where(h < 11000.0, 288.15 - 0.0065 * h,
                 np.where(h < 20000.0, 216.65, 216.65 + 0.001 * (h - 20000.0)))
    p = np.where(
        h < 11000.0, 101325.0 * (t / 288.15) ** 5.255877,
        np.where(h < 20000.0, 22632.06 * np.exp(-(h - 11000.0) / 6341.62),
                 5474.889 * (t / 216.65) ** -34.16319))
    return p / (_R_AIR * t), np.sqrt(_GAMMA_AIR * _R_AIR * t)


# Tabulated ISA, interpolated linearly inside the step: two np.interp calls instead of a dozen
# ufuncs; the interpolation error on a 50 m grid is < 1e-5 relative.
_ATM_H = np.arange(-1000.0, 32000.0 + 1.0, 50.0)
_ATM_RHO, _ATM_A = isa(_ATM_H)

PHASES = ("datalink", "memory", "search", "terminal")

# Upper bound of missile-target closing speed, to decide cheaply who needs the exact fuze test.
_FUZE_GATE_SPEED_MPS = 3000.0


# Constant matrices: np.dot(J3, x) (:data:`~bvr_nodes.core.weapons.seeker.J3`) puts the column
# sums of a (3, n) array on every row; _UP3 / _HORIZ3 / _GZ3 pick components the same way.
_UP3 = np.array([[0.0, 0.0, 1.0]] * 3)
_HORIZ3 = np.array([[1.0, 1.0, 0.0]] * 3)
_GZ3 = _UP3 * G0_MPS2

# np.interp without its Python-level argument checks (~0.5 us saved per call, several calls
# per substep); falls back to the public function if numpy moves it.
try:
    from numpy._core.multiarray import interp as _interp
except ImportError:  # pragma: no cover - depends on the numpy version
    _interp = np.interp


# Per-missile arrays, in one place so that launch and removal treat them all alike.
_VEC = {"p": 3, "v": 3, "dl": 6, "_speed3": 3, "_t_launch3": 3}
_SCALAR = ("ids", "owner", "target", "t_launch", "supported", "seeker_on", "locked",
           "min_dist", "max_mach", "notch_s", "notched")
_DTYPE = {"ids": np.int64, "owner": np.intp, "target": np.intp, "supported": bool,
          "seeker_on": bool, "locked": bool, "notched": bool}


class MissileBank(SeekerEndgame):
    """All missiles in flight, as arrays (``(3, n)`` vectors, ``(n,)`` scalars).

    Aircraft are referred to by index; the caller (the world) passes, for every aircraft,
    its positions at both ends of the step, whether it is alive and what its radar tracks
    (see :meth:`step`). ``seed`` (the scenario seed) seeds the kill draws
    (:func:`~bvr_nodes.core.weapons.warhead.survival_draw`).
    """

    def __init__(self, cfg: WeaponsConfig, seed: int = 0) -> None:
        self.cfg = cfg
        self.seed = seed
        self.substeps = cfg.substeps
        self.midcourse_substeps = cfg.midcourse_substeps
        self.area_m2 = math.pi * cfg.diameter_m ** 2 / 4.0
        self.burn_time_s = cfg.boost_time_s + cfg.sustain_time_s
        # Cumulative impulse and mass are piecewise linear in time since launch.
        tb, ts = cfg.boost_time_s, cfg.boost_time_s + cfg.sustain_time_s
        ib = cfg.boost_propellant_kg * cfg.isp_s * G0_MPS2
        isus = cfg.sustain_propellant_kg * cfg.isp_s * G0_MPS2
        self._t_tab = np.array([0.0, tb, ts])
        self._imp_tab = np.array([0.0, ib, ib + isus])
        m0 = cfg.launch_mass_kg
        self._mass_tab = np.array([m0, m0 - cfg.boost_propellant_kg,
                                   m0 - cfg.boost_propellant_kg - cfg.sustain_propellant_kg])
        self._cd_mach = np.asarray(cfg.drag_mach, dtype=float)
        self._cd0 = np.asarray(cfg.drag_cd0, dtype=float)
        self._cos_gimbal = math.cos(math.radians(cfg.seeker_gimbal_deg))
        self._cos_search = math.cos(math.radians(cfg.seeker_search_deg))
        self._sin_notch_el = math.sin(math.radians(cfg.notch_max_elevation_deg))
        self._endgame_r2 = cfg.endgame_range_m * cfg.endgame_range_m
        # Substep fractions of the step, shaped for broadcasting, for each allowed substep count.
        self._nodes_s, self._imp_s, self._mid_s = {}, {}, {}
        for k in (1, 2, 3, 4, 6, 12):
            s = np.linspace(0.0, 1.0, k + 1)
            self._nodes_s[k] = s.reshape(-1, 1, 1)
            self._imp_s[k] = s.reshape(-1, 1, 1)
            self._mid_s[k] = ((s[:-1] + s[1:]) / 2.0).reshape(-1, 1, 1)
        self._g_up_cache: dict[int, np.ndarray] = {}
        self._coast_cache: dict[tuple[int, int], tuple] = {}
        self.clear()

    def _coast_constants(self, n: int, k_sub: int) -> tuple:
        """(inv_m, thrust/m, cn_max/m, k m^2) after burn-out, (K, 3, n), cached per shape."""
        key = (n, k_sub)
        c = self._coast_cache.get(key)
        if c is None:
            m = float(self._mass_tab[-1])
            shape = (k_sub, 3, n)
            c = (np.full(shape, 1.0 / m), np.zeros(shape), np.full(shape, self.cfg.cn_max / m),
                 np.full(shape, self.cfg.induced_drag_k * m * m))
            self._coast_cache[key] = c
        return c

    def _g_up(self, n: int) -> np.ndarray:
        """(3, n) array of the gravity magnitude on the up row, cached per missile count."""
        g = self._g_up_cache.get(n)
        if g is None:
            g = np.zeros((3, n))
            g[2] = G0_MPS2
            self._g_up_cache[n] = g
        return g

    # ----------------------------------------------------------------- bookkeeping
    def clear(self) -> None:
        """Remove every missile."""
        for name, rows in _VEC.items():
            setattr(self, name, np.zeros((rows, 0)))
        for name in _SCALAR:
            setattr(self, name, np.zeros(0, dtype=_DTYPE.get(name, float)))
        self._n_locked = 0
        self._n_seeker_on = 0
        self._endgame = False
        self._all_supported = True
        self._last_launch_s = -math.inf

    @property
    def n(self) -> int:
        """Number of missiles in flight."""
        return int(self.ids.shape[0])

    def launch(self, missile_id: int, owner: int, target: int, time_s: float,
               pos: np.ndarray, vel: np.ndarray, track_pos: np.ndarray,
               track_vel: np.ndarray) -> None:
        """Add a missile leaving ``owner`` at ``pos``/``vel`` (ENU) towards ``target``.

        ``track_pos``/``track_vel`` are the launcher's radar track of the target at ``time_s``
        (the first datalink message). Launches are rare; the arrays are simply extended.
        """
        vel = np.asarray(vel, dtype=float)
        new = {"p": pos, "v": vel, "dl": np.concatenate([track_pos, track_vel]),
               "_speed3": np.full(3, math.sqrt(float(vel @ vel))), "_t_launch3": np.full(3, time_s)}
        for name, rows in _VEC.items():
            col = np.asarray(new[name], dtype=float).reshape(rows, 1)
            setattr(self, name, np.concatenate([getattr(self, name), col], axis=1))
        vals = {"ids": missile_id, "owner": owner, "target": target, "t_launch": time_s,
                "supported": True, "seeker_on": False, "locked": False,
                "min_dist": math.inf, "max_mach": 0.0, "notch_s": 0.0, "notched": False}
        for name in _SCALAR:
            arr = getattr(self, name)
            setattr(self, name, np.concatenate([arr, np.array([vals[name]], dtype=arr.dtype)]))
        self._all_supported = bool(self.supported.all())
        self._last_launch_s = max(self._last_launch_s, time_s)
        d = np.asarray(track_pos, dtype=float) - np.asarray(pos, dtype=float)
        self._endgame |= float(d @ d) < self._endgame_r2

    def _remove(self, gone: np.ndarray) -> None:
        keep = ~gone
        for name in _VEC:
            setattr(self, name, getattr(self, name)[:, keep])
        for name in _SCALAR:
            setattr(self, name, getattr(self, name)[keep])
        self._n_locked = int(np.count_nonzero(self.locked))
        self._n_seeker_on = int(np.count_nonzero(self.seeker_on))
        self._all_supported = bool(self.supported.all())

    def mass_kg(self, time_s: float) -> np.ndarray:
        """Current mass of every missile."""
        return np.interp(time_s - self.t_launch, self._t_tab, self._mass_tab)

    def phases(self) -> list[str]:
        """Guidance phase of every missile (module table)."""
        return [PHASES[3] if lk else PHASES[2] if on else PHASES[0] if sup else PHASES[1]
                for sup, on, lk in zip(self.supported, self.seeker_on, self.locked)]

    def snapshot(self, time_s: float, names: list[str]) -> list[MissileState]:
        """Missiles in flight as :class:`MissileState` (``names`` maps aircraft index -> name)."""
        if self.n == 0:
            return []
        p, v = self.p, self.v
        speed = np.sqrt((v * v).sum(axis=0))
        alt = p[2] + (p[0] ** 2 + p[1] ** 2) / (2.0 * EARTH_RADIUS_M)
        _, a = isa(alt)
        mass = self.mass_kg(time_s)
        out = []
        for i, phase in enumerate(self.phases()):
            out.append(MissileState(
                missile_id=int(self.ids[i]), owner=names[self.owner[i]],
                target=names[self.target[i]], launch_time_s=float(self.t_launch[i]),
                east_m=float(p[0, i]), north_m=float(p[1, i]), up_m=float(p[2, i]),
                v_east_mps=float(v[0, i]), v_north_mps=float(v[1, i]), v_up_mps=float(v[2, i]),
                speed_mps=float(speed[i]), mach=float(speed[i] / a[i]), mass_kg=float(mass[i]),
                phase=phase, seeker_on=bool(self.seeker_on[i])))
        return out

    # ----------------------------------------------------------------- dynamics
    def step(self, t0: float, dt: float, ac_pos: np.ndarray, ac_alive: np.ndarray,
             track_of: np.ndarray, track_pv: np.ndarray) -> list[MissileEvent]:
        """Advance every missile from ``t0`` to ``t0 + dt`` (see module docstring).

        | argument | shape | meaning |
        | --- | --- | --- |
        | ac_pos | (2, 3, A) | aircraft ENU positions (m) at t0 and at t0 + dt |
        | ac_alive | (A,) bool | aircraft still in the fight (a hit needs a live target) |
        | track_of | (A,) int | aircraft index each aircraft's radar tracks at t0, -1 if none |
        | track_pv | (6, A) | that track's ENU position (m) and velocity (m/s) at t0 |

        Returns the events; missiles that hit or missed are removed.
        """
        n = self.n
        if n == 0:
            return []
        cfg, dot, j3 = self.cfg, np.dot, J3
        k_sub = self.substeps if self._endgame else self.midcourse_substeps
        h = dt / k_sub
        nodes_s = self._nodes_s[k_sub]
        tgt, own = self.target, self.owner
        events: list[MissileEvent] = []

        # Datalink: the launcher's current track of this missile's target, if it has one.
        sup = track_of[own] == tgt
        n_sup = np.count_nonzero(sup)
        if n_sup != n or not self._all_supported:
            changed = sup ^ self.supported
            for i in np.flatnonzero(changed & ~self.locked):
                kind = "datalink_resumed" if sup[i] else "datalink_lost"
                events.append(MissileEvent(kind, int(self.ids[i]), int(own[i]), int(tgt[i]),
                                           {"time_of_flight_s": detail_value(t0 - self.t_launch[i])}))
            self.supported = sup
            self._all_supported = n_sup == n
        if n_sup == n:
            self.dl = track_pv[:, own]
        elif n_sup:
            self.dl = np.where(sup, track_pv[:, own], self.dl)

        # Target motion inside the step: the chord between its end positions. Against a 9 g
        # target that is within a_T dt^2 / 8 = 0.45 m of the true path, far inside the fuze
        # radius, and needs neither velocities nor a dozen Hermite array operations.
        tp = ac_pos[:, :, tgt]
        tp0, tp1 = tp[0], tp[1]
        # Aim point, linear in time over the step (module table): datalink -> the track at t0
        # moving with its velocity; memory -> the last track position; locked -> the target.
        aim0 = self.dl[:3]
        aim_v = self.dl[3:] if n_sup == n else np.where(sup, self.dl[3:], 0.0)
        if self._n_locked:
            aim_v = np.where(self.locked, (tp1 - tp0) * (1.0 / dt), aim_v)
            aim0 = np.where(self.locked, tp0, aim0)
        aim = aim0 + nodes_s * (aim_v * dt)

        # Per-missile scalars are kept replicated on the 3 rows, (K, 3, n), so that the
        # loop below never broadcasts (a broadcast costs ~3x a same-shape operation).
        tof0 = t0 - self._t_launch3
        if t0 - self._last_launch_s < self.burn_time_s:
            imp = _interp(tof0 + self._imp_s[k_sub] * dt, self._t_tab, self._imp_tab)
            mass = _interp(tof0 + self._mid_s[k_sub] * dt, self._t_tab, self._mass_tab)
            inv_m = 1.0 / mass
            thr_m = (imp[1:] - imp[:-1]) * inv_m * (1.0 / h)
            cn_m = cfg.cn_max * inv_m
            kim2 = cfg.induced_drag_k * mass * mass
        else:
            # Every motor has burnt out: mass is constant, thrust zero (most of a flight).
            inv_m, thr_m, cn_m, kim2 = self._coast_constants(n, k_sub)

        # Atmosphere at the mid-step altitude (curvature-corrected tangent-plane height).
        p, v, speed = self.p, self.v, self._speed3
        alt = dot(_UP3, p + v * (0.5 * dt)) + dot(_HORIZ3, p * p) * (0.5 / EARTH_RADIUS_M)
        half_rho_s = _interp(alt, _ATM_H, _ATM_RHO) * (0.5 * self.area_m2)
        inv_a = 1.0 / _interp(alt, _ATM_H, _ATM_A)

        n_pn, g_lim = cfg.nav_constant, cfg.g_limit * G0_MPS2
        cd_m, cd0 = self._cd_mach, self._cd0
        g_up = self._g_up(n)
        nodes = np.empty((k_sub + 1, 3, n))
        nodes[0] = p
        for k in range(k_sub):
            r = aim[k] - p
            vr = aim_v - v
            # Pure PN: a = N omega x v_m, omega = r x v_r / |r|^2, written with dot products
            # only: (r x v_r) x v = v_r (r.v) - r (v_r.v).
            lift = vr * dot(j3, r * v)
            lift -= r * dot(j3, vr * v)
            lift *= n_pn / (dot(j3, r * r) + 1e-6)
            # Gravity: lift compensates its normal part g_n; its tangential part g_t slows a climb.
            inv_s = 1.0 / speed
            vh = v * inv_s
            g_t = dot(_GZ3, vh)
            g_n = vh * g_t - g_up
            lift -= g_n
            # Lift limit: structure / autopilot, and cn_max at the current dynamic pressure.
            qs = half_rho_s * speed * speed
            lift2 = dot(j3, lift * lift)
            scale = np.minimum(1.0, np.minimum(g_lim, cn_m[k] * qs) / np.sqrt(lift2 + 1e-12))
            lift *= scale
            drag = qs * _interp(speed * inv_a, cd_m, cd0) + kim2[k] * (lift2 * scale * scale) / qs
            new_speed = speed + (thr_m[k] - drag * inv_m[k] - g_t) * h
            # Turn the velocity by the normal acceleration, keeping its length = new speed.
            lift += g_n
            d = vh + lift * (h * inv_s)
            v_new = d * (new_speed / np.sqrt(dot(j3, d * d)))
            p = p + (v + v_new) * (0.5 * h)
            v, speed = v_new, new_speed
            nodes[k + 1] = p
        self.p, self.v, self._speed3 = p, v, speed
        self.max_mach = np.maximum(self.max_mach, (speed * inv_a)[0])

        # Fuze: only missiles that can have come within the fuze radius during this step get
        # the exact closest-approach test (relative motion linear inside each substep).
        los = tp1 - p
        rt2 = dot(j3, los * los)[0]
        self._endgame = bool(np.count_nonzero(rt2 < self._endgame_r2))
        gate = cfg.fuze_radius_m + _FUZE_GATE_SPEED_MPS * dt
        tof1 = tof0[0] + dt
        t_alive = ac_alive[tgt]
        fuzed = None
        if np.count_nonzero(rt2 < gate * gate):
            rel = nodes - (tp0 + nodes_s * (tp1 - tp0))
            d_rel = rel[1:] - rel[:-1]
            frac = np.minimum(1.0, np.maximum(0.0, -(rel[:-1] * d_rel).sum(axis=1)
                                              / ((d_rel * d_rel).sum(axis=1) + 1e-9)))
            closest = rel[:-1] + frac[:, None, :] * d_rel
            dist = np.sqrt((closest * closest).sum(axis=1).min(axis=0))
            self.min_dist = np.minimum(self.min_dist, dist)
            # The fuze needs the seeker: without a lock the missile has only the datalink or
            # its memory, whose error (radar track, latency) is taken to exceed the lethal
            # radius, so an unlocked pass is no kill.
            fuzed = (dist <= cfg.fuze_radius_m) & (tof1 >= cfg.arm_time_s) & t_alive & self.locked
            if np.count_nonzero(fuzed):
                # A closest approach just after the step's end (the missile still closing at
                # it) is extrapolated along the last substep's relative motion, so that the
                # kill probability reads the true miss distance.
                r_end, d_end = rel[-1], d_rel[-1]
                ahead = np.maximum(0.0, -(r_end * d_end).sum(axis=0) / ((d_end * d_end).sum(
                    axis=0) + 1e-9))
                ext = r_end + np.minimum(ahead, 1.0) * d_end
                self.min_dist = np.where(fuzed, np.minimum(self.min_dist, np.sqrt(
                    (ext * ext).sum(axis=0))), self.min_dist)
        return self._logic(events, tof1, dt, alt[0], v, speed[0], aim[k_sub] - p, los, rt2,
                           tp0, tp1, t_alive, fuzed)
