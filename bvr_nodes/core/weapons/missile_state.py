"""What a :class:`~bvr_nodes.core.weapons.missile.MissileBank` reports: snapshots of its
missiles and the events of a step."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class MissileState:
    """Snapshot of one missile in flight (for export, markers and tests).

    | field | unit | meaning |
    | --- | --- | --- |
    | missile_id | - | unique in the run |
    | owner, target | - | aircraft names |
    | launch_time_s | s | sim time of launch |
    | east_m, north_m, up_m | m | ENU ``map`` position |
    | v_east_mps, v_north_mps, v_up_mps | m/s | ENU velocity |
    | speed_mps, mach | m/s, - | speed, Mach number |
    | mass_kg | kg | current mass |
    | phase | - | ``datalink``, ``memory``, ``search`` or ``terminal`` (module table) |
    | seeker_on | - | the active seeker radiates (what a missile-warning receiver hears) |
    """

    missile_id: int
    owner: str
    target: str
    launch_time_s: float
    east_m: float
    north_m: float
    up_m: float
    v_east_mps: float
    v_north_mps: float
    v_up_mps: float
    speed_mps: float
    mach: float
    mass_kg: float
    phase: str
    seeker_on: bool


@dataclass(frozen=True, slots=True)
class MissileEvent:
    """Something that happened to a missile during :meth:`~bvr_nodes.core.weapons.missile.MissileBank.step`.

    ``kind`` is ``hit``, ``miss``, ``seeker_active``, ``seeker_lock``, ``datalink_lost`` or
    ``datalink_resumed``; ``owner``/``target`` are aircraft indices; ``detail`` is JSON-ready.
    """

    kind: str
    missile_id: int
    owner: int
    target: int
    detail: dict
