"""The coalition datalink and each aircraft's picture: own radar tracks plus the wingmen's.

Every step each aircraft's radar holds a track of every opponent inside its radar limits
(:func:`~bvr_nodes.core.sensing.sensors.radar_track`, the same rules and noise as ever). The
datalink broadcasts those tracks to the wingmen (same coalition); they arrive
``team.datalink_latency_s`` later (whole 0.2 s steps), only while sender and receiver are at
most ``team.datalink_range_m`` apart (now), and only from a sender alive when it sent. The
receiver dead-reckons a received track over the latency (position + velocity × latency).

| rule | what |
| --- | --- |
| fusion | per opponent: own radar's track if it has one; else the received track of least measured range (the best-placed wingman), ties to the scenario order of the senders |
| correlation | perfect: a wingman's track and an own track of the same opponent are one track (track-to-track association is not modelled: an IFF / Link 16 simplification, see docs/deviations.md) |
| track numbers | per coalition, 1, 2, ... in the order its aircraft first held an opponent on radar (scenario order of the trackers, then of the opponents); never reused. Topics carry the number, never the opponent's name |
| nothing shared | an aircraft without a wingman (any 1v1) has exactly its own radar tracks: nothing here changes it |

The picture holds no ground truth: own radar measurements and wingmen's measurements, late.

| name | what |
| --- | --- |
| ``PictureTrack`` | one track of an aircraft's picture (number, source, age, the track seen from the receiver) |
| ``relative_track`` | a position and velocity as a :class:`~bvr_nodes.core.sensing.sensors.RadarTrack` from own aircraft (range, bearing, elevation, off-boresight) |
| ``Datalink`` | the delay line, the range check, the fusion and the track numbers of one engagement |
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from bvr_nodes.core.common.team import TeamConfig
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.sensors import RadarTrack, line_of_sight_body

RADAR = "radar"
DATALINK = "datalink"


@dataclass(frozen=True, slots=True)
class PictureTrack:
    """One track of an aircraft's picture.

    | field | unit | meaning |
    | --- | --- | --- |
    | number | - | the coalition's track number (what topics carry) |
    | source | - | ``radar`` (own radar, now) or ``datalink`` (a wingman's, late) |
    | age_s | s | how old the measurement is (0 for own radar; the latency for a shared one) |
    | track | - | the track as seen from this aircraft: own measurement, or the received one dead-reckoned and re-expressed from own position |
    """

    number: int
    source: str
    age_s: float
    track: RadarTrack

    @property
    def target(self) -> str:
        """The opponent's name (the rules need it; never put on a topic)."""
        return self.track.target


def relative_track(own: AircraftState, target: str, east_m: float, north_m: float, up_m: float,
                   v_east_mps: float, v_north_mps: float, v_up_mps: float) -> RadarTrack:
    """The ENU position and velocity of ``target`` as a track from ``own`` (range, compass
    bearing, elevation, angle off the nose): the geometry :func:`radar_track` gives."""
    de, dn, du = east_m - own.east_m, north_m - own.north_m, up_m - own.up_m
    r = math.sqrt(de * de + dn * dn + du * du)
    az, el = line_of_sight_body(own, de, dn, du)
    return RadarTrack(
        target=target, east_m=east_m, north_m=north_m, up_m=up_m, v_east_mps=v_east_mps,
        v_north_mps=v_north_mps, v_up_mps=v_up_mps, range_m=r,
        bearing_rad=math.atan2(de, dn) % (2.0 * math.pi),
        elevation_rad=math.asin(max(-1.0, min(1.0, du / r))) if r > 0.0 else 0.0,
        off_boresight_rad=math.acos(max(-1.0, min(1.0, math.cos(az) * math.cos(el)))))


class Datalink:
    """The coalition datalink of one engagement (module table); :meth:`pictures` once a step.

    ``names`` in scenario order, ``coalition`` name → side, ``dt_s`` the agent step.
    """

    def __init__(self, names: Sequence[str], coalition: Mapping[str, str], cfg: TeamConfig,
                 dt_s: float) -> None:
        self.names = list(names)
        self.coalition = dict(coalition)
        self.cfg = cfg
        self.delay_steps = max(0, round(cfg.datalink_latency_s / dt_s))
        self.latency_s = self.delay_steps * dt_s
        self.wingmen = {n: [w for w in self.names if w != n and coalition[w] == coalition[n]]
                        for n in self.names}
        self.reset()

    def reset(self) -> None:
        """A new engagement: nothing sent, no track numbers."""
        # What each aircraft sent, per step, newest last: the delay line.
        self._sent: deque[dict[str, tuple[RadarTrack, ...]]] = deque(
            maxlen=self.delay_steps + 1)
        self._numbers: dict[str, dict[str, int]] = {c: {} for c in self.coalition.values()}

    def number(self, side: str, target: str) -> int | None:
        """The track number ``side`` gave ``target``, or ``None`` while it has none."""
        return self._numbers[side].get(target)

    def pictures(self, own_tracks: Mapping[str, Sequence[RadarTrack]],
                 states: Mapping[str, AircraftState],
                 alive: Mapping[str, bool]) -> dict[str, tuple[PictureTrack, ...]]:
        """Every aircraft's picture now from this step's own radar tracks (module table);
        a dead aircraft's is empty. Call once per step, in step order."""
        for n in self.names:  # track numbers: scenario order of trackers, then of opponents
            numbers = self._numbers[self.coalition[n]]
            for tr in own_tracks[n]:
                if tr.target not in numbers:
                    numbers[tr.target] = len(numbers) + 1
        self._sent.append({n: tuple(own_tracks[n]) for n in self.names if alive[n]})
        late = self._sent[0] if len(self._sent) > self.delay_steps else {}
        out: dict[str, tuple[PictureTrack, ...]] = {}
        reach2 = self.cfg.datalink_range_m ** 2
        for n in self.names:
            if not alive[n]:
                out[n] = ()
                continue
            own = states[n]
            numbers = self._numbers[self.coalition[n]]
            picture = {tr.target: PictureTrack(numbers[tr.target], RADAR, 0.0, tr)
                       for tr in own_tracks[n]}
            received: dict[str, RadarTrack] = {}
            for w in self.wingmen[n]:
                if w not in late or not alive[w]:
                    continue
                ws = states[w]
                d2 = ((ws.east_m - own.east_m) ** 2 + (ws.north_m - own.north_m) ** 2
                      + (ws.up_m - own.up_m) ** 2)
                if d2 > reach2:
                    continue
                for tr in late[w]:
                    if tr.target in picture:
                        continue
                    best = received.get(tr.target)
                    if best is None or tr.range_m < best.range_m:
                        received[tr.target] = tr
            dt = self.latency_s
            for target, tr in sorted(received.items(), key=lambda kv: numbers[kv[0]]):
                picture[target] = PictureTrack(numbers[target], DATALINK, dt, relative_track(
                    own, target, tr.east_m + tr.v_east_mps * dt, tr.north_m + tr.v_north_mps * dt,
                    tr.up_m + tr.v_up_mps * dt, tr.v_east_mps, tr.v_north_mps, tr.v_up_mps))
            out[n] = tuple(sorted(picture.values(), key=lambda p: p.number))
        return out
