"""The team layer's configuration (``team`` of a scenario): coalition datalink, target sorting,
team outcome.

A scenario without a ``team`` section gets these defaults, under which a 1v1 flies exactly as
before (no wingman: nothing is shared, the only opponent is the only target; the two outcome
keys below are off). The layer itself: :mod:`~bvr_nodes.core.sensing.datalink` (the shared
picture) and :mod:`~bvr_nodes.core.weapons.sorting` (who engages whom).

It lives in ``core.common`` beside :mod:`~bvr_nodes.core.common.config` because the scenario
holds it and ``common`` imports no higher room; it imports nothing of ``config`` either (that
module imports this one), so the field limits are written as ``from_dict`` reads them.

| key | unit | meaning |
| --- | --- | --- |
| datalink_range_m | m | a wingman's tracks reach an aircraft only while the two are at most this far apart |
| datalink_latency_s | s | a shared track arrives this late (rounded to whole 0.2 s steps); it is dead-reckoned over that time |
| wingman_shots_on_supported | - | whether an aircraft may fire at a target already under a wingman's supported shot (false: the sorting gives it another target and the world refuses that launch) |
| threat_weight | - | sorting score: weight of how much a target threatens the aircraft (closing, pointing at it, near) |
| shot_weight | - | sorting score: weight of the shot quality (own radar track, inside the launch zone, near the nose) |
| keep_target_bonus | - | sorting score: bonus for the target assigned the step before (no flip-flop between equal targets) |
| sort_period_s | s | the sorting runs every this long (whole 0.2 s steps, at least one) and holds its assignment between; it runs at once when the held one is stale (a held target left the picture, an aircraft without a target has tracks, a coalition member is lost, a shot in progress starts or ends) |
| end_when_spent | - | decide the round when every coalition still flying is out of missiles (none left, none in flight) and disengaged |
| disengage_range_m | m | a coalition out of missiles is disengaged when no live opponent with missiles is this close to any of its aircraft |
"""

from __future__ import annotations

from dataclasses import dataclass, field


def _limits(lo: float, hi: float) -> dict:
    return {"lo": lo, "hi": hi}  # the metadata config.from_dict checks


@dataclass(frozen=True)
class TeamConfig:
    """See the module table; unknown keys are an error (``config.from_dict``)."""

    # Link-16-class nets reach several hundred km between aircraft at altitude; 150 km keeps
    # two wingmen linked anywhere in the default 100 km-radius area, but not across the map.
    datalink_range_m: float = field(default=150000.0, metadata=_limits(0.0, 1000000.0))
    # A fighter-to-fighter link relays a track in about a second (slot, relay, processing);
    # surveillance-net updates are slower, so this is the short end.
    datalink_latency_s: float = field(default=1.0, metadata=_limits(0.0, 30.0))
    # One shooter per target while its shot is supported: the doctrine of a sorted section.
    wingman_shots_on_supported: bool = False
    threat_weight: float = field(default=1.0, metadata=_limits(0.0, 100.0))
    shot_weight: float = field(default=1.0, metadata=_limits(0.0, 100.0))
    keep_target_bonus: float = field(default=0.3, metadata=_limits(0.0, 100.0))
    # A section re-sorts on the flight lead's call, not at 5 Hz: 1 s holds an assignment long
    # enough to matter and costs a fifth of the per-step sorting (the launch-zone lookups).
    sort_period_s: float = field(default=1.0, metadata=_limits(0.0, 60.0))
    # Off by default: a 1v1 (and every shipped figure) ends as it always did.
    end_when_spent: bool = False
    # Beyond the launch-zone table's R_max at altitude against a cold target: out of reach.
    disengage_range_m: float = field(default=60000.0, metadata=_limits(0.0, 1000000.0))
