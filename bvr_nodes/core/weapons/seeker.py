"""The seeker and the end of a flight: switch-on, lock, the Doppler notch, kill or miss.

The methods of :class:`SeekerEndgame` run at the end of each
:meth:`~bvr_nodes.core.weapons.missile.MissileBank.step`, on the bank's arrays (it is a base
class of the bank, not a bank of its own). The guidance phases and the search cone:
:mod:`bvr_nodes.core.weapons.missile`.

Doppler notch (pulse-Doppler seeker against ground clutter):

| rule | model |
| --- | --- |
| in the notch | ``abs(v_T . los) / norm(los) < notch_gate_mps``: the target's own (ground-referenced) velocity along the missile's line of sight is as slow as the clutter's, and the line of sight points below ``notch_max_elevation_deg`` (default -3 deg: look-down, the ground behind the target in the main beam; co-altitude and look-up shots see it against the sky) |
| acquisition | a target in the notch cannot be acquired (seeker on, target in view: the flight keeps its aim point) |
| lock lost | a locked target that stays in the notch longer than ``notch_time_s`` is lost (``seeker_notched`` event); the tracker coasts through shorter passes |
| after a loss | the aim point is the target's last seen position (or the launcher's datalink, if it still tracks); the seeker keeps searching and reacquires (``seeker_lock``) once the target leaves the notch inside range, gimbal and search cone |
| no lock, no kill | the fuze needs the seeker locked: a datalink or memory estimate alone is taken to miss by more than the lethal radius |

The target velocity is the chord of its positions over the step, so the notch is decided at
the 5 Hz step rate. What the target's missile-warning receiver hears follows from
``seeker_on``: the active seeker radiates from switch-on to the end of the flight, locked,
searching or notched (:mod:`~bvr_nodes.core.sensing.sensors`), bearing only.

End game: a locked missile whose closest approach in a step is within ``fuze_radius_m``
(after ``arm_time_s``) detonates; the miss distance (extrapolated past the step's end if the
missile is still closing there) gives :func:`kill_probability` (1 up to ``lethal_radius_m``,
linear to 0 at ``fuze_radius_m``), and one uniform draw seeded from the scenario seed and the
missile id (:func:`survival_draw`) decides: ``hit`` if below pk, else a ``miss``. Misses
(``miss`` events, ``reason``):

| reason | when |
| --- | --- |
| ``fuzed, target survived (pk P)`` | the warhead went off, the draw was >= pk |
| ``target lost`` | the target is already down (destroyed or crashed) |
| ``ground`` | altitude below 0 m MSL |
| ``seeker lost target`` | locked, then the target leaves seeker range or gimbal (incl. overshoot) |
| ``notch`` | seeker on, not locked, the aim point is behind the missile, and the notch broke a lock or hid the target from acquisition during the flight |
| ``seeker found no target`` | the same without the notch |
| ``time of flight`` | flight time beyond ``max_flight_time_s`` |
| ``speed floor`` | motor burnt out and speed below ``min_speed_mps`` |
"""

from __future__ import annotations

import math

import numpy as np

from bvr_nodes.core.weapons.missile_state import MissileEvent
from bvr_nodes.core.weapons.warhead import kill_probability, survival_draw

# np.dot(J3, x) puts the column sums of a (3, n) array on every row (a dot product that stays
# replicated on the 3 rows of the bank's vectors).
J3 = np.ones((3, 3))


def detail_value(x: float, digits: int = 3) -> float:
    """Round for an event's JSON detail (a plain float, never a numpy scalar)."""
    return round(float(x), digits)


class SeekerEndgame:
    """The seeker logic and the end of flight of :class:`~bvr_nodes.core.weapons.missile.MissileBank`
    (its arrays: ``owner``, ``target``, ``locked``, ``seeker_on``, ``notched``, ...)."""

    def _logic(self, events: list[MissileEvent], tof1: np.ndarray, dt: float, alt: np.ndarray,
               v: np.ndarray, speed: np.ndarray, to_aim: np.ndarray, los: np.ndarray,
               rt2: np.ndarray, tp0: np.ndarray, tp1: np.ndarray, t_alive: np.ndarray,
               fuzed: np.ndarray | None) -> list[MissileEvent]:
        """Seeker switching, lock, notch, and the end of flight (kill or miss), end of a step.

        ``alt`` is the mid-step altitude (the ground test needs no better), ``to_aim`` and
        ``los`` the vectors to the aim point and to the target at the end of the step, ``tp0``
        and ``tp1`` the target positions at both ends (their chord is the target velocity the
        Doppler notch reads). Tests that can only matter in some phase are skipped while
        no missile is in it (the common case costs about ten array operations).
        """
        cfg, j3 = self.cfg, J3
        own, tgt = self.owner, self.target
        rs2 = cfg.seeker_range_m * cfg.seeker_range_m
        locked, seeker_on = self.locked, self.seeker_on
        all_alive = np.count_nonzero(t_alive) == t_alive.shape[0]
        turn_on = np.dot(j3, to_aim * to_aim)[0] <= rs2
        if self._n_seeker_on:
            turn_on &= ~seeker_on
        n_turn_on = np.count_nonzero(turn_on)
        in_fov = None
        if n_turn_on or self._n_seeker_on:
            # Inside the seeker cone: range, and look angle from the velocity within the gimbal.
            look = np.dot(j3, los * v)[0]
            in_fov = (rt2 <= rs2) & (look >= self._cos_gimbal * np.sqrt(rt2) * speed) & t_alive
            seeker_on = seeker_on | turn_on
            # Acquisition also needs the target inside the search cone about the aim point.
            ta = np.sqrt(np.dot(j3, to_aim * to_aim)[0] * rt2)
            acquire = seeker_on & ~locked & in_fov & (
                np.dot(j3, los * to_aim)[0] >= self._cos_search * ta)
            if cfg.notch_gate_mps > 0.0:
                tvel = (tp1 - tp0) * (1.0 / dt)
                notch = self._in_notch(los, rt2, tvel) & seeker_on
                # A target in the notch cannot be acquired (it hides in the clutter filter)...
                hidden = acquire & notch
                if np.count_nonzero(hidden):
                    self.notched = self.notched | hidden
                    acquire &= ~notch
                # ... and a locked seeker coasts through a short notch, then loses it.
                self.notch_s = np.where(locked & notch, self.notch_s + dt, 0.0)
                broken = locked & (self.notch_s > cfg.notch_time_s)
                if np.count_nonzero(broken):
                    self._notch_break(events, broken, tof1, rt2, tp1, tvel)
                    locked = locked & ~broken
            for i in np.flatnonzero(turn_on | acquire):
                detail = {"time_of_flight_s": detail_value(tof1[i]), "range_m": detail_value(math.sqrt(rt2[i]), 1)}
                if turn_on[i]:
                    events.append(MissileEvent("seeker_active", int(self.ids[i]), int(own[i]),
                                               int(tgt[i]), {**detail, "locked": bool(acquire[i])}))
                else:
                    events.append(MissileEvent("seeker_lock", int(self.ids[i]), int(own[i]),
                                               int(tgt[i]), detail))
            self.seeker_on = seeker_on
            self.locked = locked | acquire
            self._n_seeker_on = int(np.count_nonzero(seeker_on))
            self._n_locked = int(np.count_nonzero(self.locked))

        # End of flight. The common tests first; phase-specific ones only when they can apply.
        ended = (alt < 0.0) | (tof1 >= cfg.max_flight_time_s) | (
            (speed < cfg.min_speed_mps) & (tof1 > self.burn_time_s))
        if fuzed is not None:
            ended |= fuzed
        if not all_alive:
            ended |= ~t_alive
        lost = searching = None
        if in_fov is not None:
            lost = locked & ~in_fov
            searching = seeker_on & ~self.locked
            if np.count_nonzero(searching):
                searching &= np.dot(j3, to_aim * v)[0] < 0.0  # aim point now behind us
            ended |= lost | searching
        if not np.count_nonzero(ended):
            return events
        for i in np.flatnonzero(ended):
            detail = {"time_of_flight_s": detail_value(tof1[i]),
                      "miss_distance_m": detail_value(self.min_dist[i], 2),
                      "max_mach": detail_value(self.max_mach[i], 3), "speed_mps": detail_value(speed[i], 1)}
            if fuzed is not None and fuzed[i]:
                pk = kill_probability(float(self.min_dist[i]), cfg)
                detail["pk"] = detail_value(pk, 3)
                if survival_draw(self.seed, int(self.ids[i])) < pk:
                    events.append(MissileEvent("hit", int(self.ids[i]), int(own[i]), int(tgt[i]),
                                               detail))
                    continue
                reason = f"fuzed, target survived (pk {pk:.2f})"
            # The first matching reason wins (module table order).
            elif not t_alive[i]:
                reason = "target lost"
            elif alt[i] < 0.0:
                reason = "ground"
            elif lost is not None and lost[i]:
                reason = "seeker lost target"
            elif searching is not None and searching[i]:
                reason = "notch" if self.notched[i] else "seeker found no target"
            elif tof1[i] >= cfg.max_flight_time_s and speed[i] >= cfg.min_speed_mps:
                reason = "time of flight"
            else:
                reason = "speed floor"
            events.append(MissileEvent("miss", int(self.ids[i]), int(own[i]), int(tgt[i]),
                                       {"reason": reason, **detail}))
        self._remove(ended)
        return events

    def _in_notch(self, los: np.ndarray, rt2: np.ndarray, tvel: np.ndarray) -> np.ndarray:
        """Which targets sit in their missile's Doppler notch now (module table, ``notch``).

        The clutter filter rejects Doppler near the ground's along the line of sight, i.e. a
        target whose own velocity component along it, ``abs(v_T . los) / norm(los)``, is below
        ``notch_gate_mps``; main-beam clutter needs the line of sight below
        ``notch_max_elevation_deg`` (elevation from the missile's horizon).
        """
        cfg = self.cfg
        radial = np.dot(J3, tvel * los)[0]
        gate2 = cfg.notch_gate_mps * cfg.notch_gate_mps
        return (radial * radial < gate2 * rt2) & (los[2] <= self._sin_notch_el * np.sqrt(rt2))

    def _notch_break(self, events: list[MissileEvent], broken: np.ndarray, tof1: np.ndarray,
                     rt2: np.ndarray, tp1: np.ndarray, tvel: np.ndarray) -> None:
        """Locks lost in the notch: back to searching about the seeker's last track.

        The aim point becomes the target's last seen position (the ``memory`` phase, unless
        the launcher's datalink resumes it at the next step); the seeker keeps radiating and
        searching, and reacquires when the target leaves the notch inside range, gimbal and
        search cone.
        """
        self.notched = self.notched | broken
        self.notch_s = np.where(broken, 0.0, self.notch_s)
        self.dl = np.where(broken, np.concatenate([tp1, tvel]), self.dl)
        for i in np.flatnonzero(broken):
            events.append(MissileEvent("seeker_notched", int(self.ids[i]), int(self.owner[i]),
                                       int(self.target[i]),
                                       {"time_of_flight_s": detail_value(tof1[i]),
                                        "range_m": detail_value(math.sqrt(rt2[i]), 1)}))
