"""Threat awareness an aircraft can really have: the radar warning receiver and a shot belief.

A missile in its datalink midcourse does not radiate, so the missile-warning receiver (W)
hears it only once its seeker goes active, ~15 km and ~25 s before impact: too late to defeat
a shot fired from 30 km. Pilots fly against that with two other sources, both modelled here
from what the aircraft itself observes (never the opponent's ground truth):

| source | what it gives | model |
| --- | --- | --- |
| radar warning receiver (RWR) | the opponent's fire-control radar has us in its volume; its bearing | on when an opponent's radar track is on us (the same radar limits as own radar: :func:`~bvr_nodes.core.sensing.sensors.radar_track`), bearing of the nearest such emitter |
| RWR launch indication | "launch" from the shooter's bearing, for ``rwr_launch_share`` of launches | one seeded draw per missile (scenario seed, missile id); shown for ``rwr_launch_hold_s`` after the launch |
| shot belief (:class:`ShotBelief`) | P(an opponent missile is in the air at us), an estimated time to impact | below |

The shot belief is the timeline discipline of a trained pilot, as a probability: while an
emitter holds us (RWR) and we are inside its missile range (its R_max at us for the aspect we
show it, from its altitude and speed as own radar last saw them; the range is own track's,
else the last one; unknown counts as inside), the opponent is taken to fire at a rate of
``threat_shot_rate_per_s``. A fired shot that the RWR would have indicated and did not is
ruled out, so the unseen hazard is that rate × (1 − ``rwr_launch_share``). A shot stays in the
air for the flight time of its launch range at ``threat_missile_speed_mps`` (the mean speed of
the missile model over a typical BVR flight, from the fly-outs of ``bvr-missile-defence``),
at most ``threat_memory_s``.

| quantity | formula |
| --- | --- |
| hazard Λ(t) of unseen shots still in the air | Σ over exposed steps τ with t − τ < TOF(τ): λ (1 − p_launch) Δt |
| P(unseen shot in the air) | 1 − exp(−Λ) |
| P(shot in the air) | 1 when a launch was indicated less than its TOF ago, or a seeker is heard (W); else the line above |
| time to impact | a heard seeker: ``mwr_range_m`` / missile speed, at most; an indicated launch: TOF(R₀) − age; an assumed shot: TOF(R at the first exposed step in the window) − its age; the soonest of those; NaN with no threat |
| known time to impact | the same over the evidence alone, without the assumed shots: a heard seeker, or an indicated launch less than its TOF ago; NaN with neither (the network parent K sets when it is due soon) |

TOF(R) = R / ``threat_missile_speed_mps``; R is own radar range to the emitter when tracked,
else the emitter's last tracked range, else ``threat_default_range_m``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

NAN = math.nan


@dataclass(frozen=True, slots=True)
class ThreatParams:
    """Parameters of the shot belief (the scenario's ``sensors`` keys of the same names).

    | field | unit | meaning |
    | --- | --- | --- |
    | shot_rate_per_s | 1/s | λ: assumed rate of fire of an emitter that holds us inside its range |
    | launch_share | - | share of launches the RWR indicates (so that an unindicated shot is less likely) |
    | missile_speed_mps | m/s | mean missile speed over a flight: TOF = R / this |
    | memory_s | s | longest time an assumed shot is kept in the air |
    | default_range_m | m | launch range assumed when the emitter's range was never tracked |
    | mwr_range_m | m | the missile-warning receiver's range (time to impact of a heard seeker) |
    """

    shot_rate_per_s: float
    launch_share: float
    missile_speed_mps: float
    memory_s: float
    default_range_m: float
    mwr_range_m: float


@dataclass(frozen=True, slots=True)
class ThreatEstimate:
    """What :meth:`ShotBelief.update` returns: the belief after one step."""

    shot_probability: float
    time_to_impact_s: float
    known_time_to_impact_s: float = NAN


class ShotBelief:
    """The shot belief of one aircraft (module table), updated once per agent step."""

    def __init__(self, params: ThreatParams) -> None:
        self.params = params
        self.reset()

    def reset(self) -> None:
        """A new engagement: no exposure, no indicated launch."""
        # (time, hazard, TOF of a shot fired then) per exposed step still in the window.
        self._exposed: deque[tuple[float, float, float]] = deque()
        self._hazard = 0.0
        self._launches: list[tuple[float, float]] = []  # (time, TOF) of indicated launches
        self._last_range_m = NAN
        self._last_time_s: float | None = None

    def _tof_s(self, range_m: float) -> float:
        p = self.params
        r = range_m if math.isfinite(range_m) else (
            self._last_range_m if math.isfinite(self._last_range_m) else p.default_range_m)
        return min(r / p.missile_speed_mps, p.memory_s)

    def update(self, time_s: float, rwr_on: bool, emitter_range_m: float,
               threat_range_m: float, launch_indicated: bool,
               warned: bool) -> ThreatEstimate:
        """Advance to ``time_s`` with this step's observations and return the estimate.

        | argument | meaning |
        | --- | --- |
        | rwr_on | an opponent radar holds us now |
        | emitter_range_m | own radar range to that emitter (NaN: not tracked; the last range is kept) |
        | threat_range_m | its R_max at us for the aspect we show (NaN: unknown, counts as inside) |
        | launch_indicated | a launch indication began this step |
        | warned | the missile-warning receiver hears a seeker (W) |
        """
        p = self.params
        dt = 0.0 if self._last_time_s is None else max(time_s - self._last_time_s, 0.0)
        self._last_time_s = time_s
        if math.isfinite(emitter_range_m):
            self._last_range_m = emitter_range_m
        r = self._last_range_m  # untracked now: the last range we had
        inside = not (math.isfinite(r) and math.isfinite(threat_range_m)) or r <= threat_range_m
        if rwr_on and inside and dt > 0.0:
            h = p.shot_rate_per_s * (1.0 - p.launch_share) * dt
            self._exposed.append((time_s, h, self._tof_s(emitter_range_m)))
            self._hazard += h
        while self._exposed and time_s - self._exposed[0][0] >= self._exposed[0][2]:
            self._hazard -= self._exposed.popleft()[1]
        if not self._exposed:
            self._hazard = 0.0  # no drift from the running sum
        if launch_indicated:
            self._launches.append((time_s, self._tof_s(emitter_range_m)))
        self._launches = [(t, tof) for t, tof in self._launches if time_s - t < tof]
        # Evidence first (indicated launches, a heard seeker), then the assumed shots.
        known = [tof - (time_s - t) for t, tof in self._launches]
        if warned:
            known.append(p.mwr_range_m / p.missile_speed_mps)
        times = list(known)
        if self._exposed:
            t0, _, tof0 = self._exposed[0]
            times.append(tof0 - (time_s - t0))
        if warned or self._launches:
            prob = 1.0
        else:
            prob = 1.0 - math.exp(-max(self._hazard, 0.0))
        tti = max(min(times), 0.0) if times and prob > 0.0 else NAN
        return ThreatEstimate(prob, tti, max(min(known), 0.0) if known else NAN)
