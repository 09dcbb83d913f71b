"""Target sorting: per coalition, whom each aircraft engages, from the aircraft's own pictures.

Every ``team.sort_period_s`` (and at once when the held assignment is stale: see
:class:`~bvr_nodes.core.common.team.TeamConfig`), for each coalition, every live aircraft ``a``
scores every track ``t`` of its own picture (:mod:`~bvr_nodes.core.sensing.datalink`); a greedy
assignment on those scores decides its target, held between sortings (the world re-reads each
step's track of the held target). The sensor report's single-target fields (``target_*``, ``radar_track``,
``launch_cue``) then describe the assigned target, so the paper's per-aircraft situation and
network are unchanged; the threat inputs (RWR, shot belief, missile warning) stay over all
opponents.

| term | value in [0, 1] | from |
| --- | --- | --- |
| shot | mean of: own radar holds t; t inside own launch zone (the launch cue's rule); 1 − off-boresight / π; 1 − range / radar range | own state, the track, the launch-zone table |
| threat | mean of: 1 − aspect / π (t's nose on us: 1); 1 − range / radar range | the track's velocity and range |

| score | |
| --- | --- |
| ``shot_weight`` × shot + ``threat_weight`` × threat | the engagement value |
| + ``keep_target_bonus`` | t was a's target until now (no flip-flop) |
| + :data:`GUIDING_BONUS` | a guides an own missile at t (its datalink needs a's track: keep it) |
| − :data:`BLOCKED_PENALTY` | t is under a wingman's shot in progress and ``wingman_shots_on_supported`` is off |

Greedy (deterministic; ties go to the scenario order of the aircraft, then the track number):
take the best-scoring pair whose aircraft has no target yet and whose target nobody has; when
every remaining aircraft sees only taken targets, the second pass gives each its best-scoring
track anyway (more aircraft than targets: two on one). With at most four aircraft a side the
greedy pass is the auction's result for these scores in all but near-tie cases, and needs no
solver (scipy is not a dependency).

A shot in progress on a target: one of the coalition's missiles is in flight at it and either
its seeker is locked or its launcher is alive and holds the target on radar (the datalink
supports it). A missile that lost both is not counted: a wingman may shoot again.

| name | what |
| --- | --- |
| ``GUIDING_BONUS``, ``BLOCKED_PENALTY`` | the two fixed score terms |
| ``score`` | one aircraft's score of one track |
| ``assign`` | the greedy assignment of one coalition |
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet

from bvr_nodes.core.common.config import RulesConfig
from bvr_nodes.core.common.team import TeamConfig
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.sensing.datalink import RADAR, PictureTrack
from bvr_nodes.core.weapons.engagement import in_launch_envelope, target_aspect_rad
from bvr_nodes.core.weapons.launch_zones import LaunchZones

#: Keep the target of an own missile that needs our track: above any engagement value (≤ 2).
GUIDING_BONUS = 4.0
#: A target a wingman's shot already covers: below every open target.
BLOCKED_PENALTY = 10.0


def score(own: AircraftState, pt: PictureTrack, radar_range_m: float, rules: RulesConfig,
          zones: LaunchZones, team: TeamConfig, kept: bool, guiding: bool,
          blocked: bool) -> float:
    """Aircraft ``own``'s score of track ``pt`` (module table)."""
    tr = pt.track
    near = 1.0 - min(tr.range_m / radar_range_m, 1.0)
    radar = pt.source == RADAR
    zone = radar and in_launch_envelope(own, tr, rules, zones)
    shot = (float(radar) + float(zone) + 1.0 - tr.off_boresight_rad / math.pi + near) / 4.0
    threat = (1.0 - target_aspect_rad(own, tr) / math.pi + near) / 2.0
    value = team.shot_weight * shot + team.threat_weight * threat
    value += team.keep_target_bonus * kept + GUIDING_BONUS * guiding
    return value - BLOCKED_PENALTY * (blocked and not team.wingman_shots_on_supported)


def assign(aircraft: Sequence[str], states: Mapping[str, AircraftState],
           pictures: Mapping[str, Sequence[PictureTrack]], previous: Mapping[str, str | None],
           guiding: Mapping[str, AbstractSet[str]], blocked: Mapping[str, AbstractSet[str]],
           radar_range_m: float, rules: RulesConfig, zones: LaunchZones,
           team: TeamConfig) -> dict[str, PictureTrack | None]:
    """Whom each of ``aircraft`` (live, one coalition, scenario order) engages: its assigned
    track of its own picture, or ``None`` with an empty picture (module table).

    ``previous``: the targets held until now; ``guiding``: per aircraft, targets of its own
    missiles that need its track; ``blocked``: per aircraft, targets under a wingman's shot.
    """
    pairs = []
    for i, a in enumerate(aircraft):
        for pt in pictures[a]:
            s = score(states[a], pt, radar_range_m, rules, zones, team,
                      previous.get(a) == pt.target, pt.target in guiding.get(a, ()),
                      pt.target in blocked.get(a, ()))
            pairs.append((-s, i, pt.number, a, pt))
    pairs.sort(key=lambda p: p[:3])
    out: dict[str, PictureTrack | None] = dict.fromkeys(aircraft)
    taken: set[str] = set()
    for _s, _i, _n, a, pt in pairs:  # first pass: one aircraft per target
        if out[a] is None and pt.target not in taken:
            out[a] = pt
            taken.add(pt.target)
    for _s, _i, _n, a, pt in pairs:  # second pass: the rest double up on their best
        if out[a] is None:
            out[a] = pt
    return out
