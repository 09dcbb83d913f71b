"""The world: aircraft and missiles stepped together, 12 JSBSim frames (60 Hz) per 0.2 s step.

One :meth:`World.step` (the one place that changes state):

| order | what | module |
| --- | --- | --- |
| 1 | trigger pulls become launches if physically possible (track, rack, interval) | :meth:`World._launch_refusal` |
| 2 | commands applied, every live aircraft advanced 12 frames | :mod:`~bvr_nodes.core.flight.aircraft` |
| 3 | crash checks against :class:`~bvr_nodes.core.common.config.LimitsConfig` -> ``operator error`` | :func:`limit_violation` |
| 4 | every missile advanced over the same 0.2 s (vectorised), seeker, notch, fuze and kill draw, misses | :mod:`~bvr_nodes.core.weapons.missile` |
| 5 | hits -> ``destroyed``; operational-area boundary -> ``out of area`` | :mod:`~bvr_nodes.core.weapons.engagement` |
| 6 | every aircraft's radar tracks (every opponent inside its limits), the coalition datalink's pictures, the target sorting, then the sensor reports for the new time (the assigned target; launch cue from the launch-zone table) | :mod:`~bvr_nodes.core.sensing.sensors`, :mod:`~bvr_nodes.core.sensing.datalink`, :mod:`~bvr_nodes.core.weapons.sorting`, :mod:`~bvr_nodes.core.weapons.launch_zones` |
| 7 | outcome, once decided | :func:`~bvr_nodes.core.weapons.engagement.decide_outcome` |

Event kinds in :attr:`World.events` (``Event.aircraft`` is the aircraft concerned; for missile
events the launcher, with ``target`` and ``missile_id`` in ``detail``):

| kind | detail |
| --- | --- |
| ``launch`` | missile_id, target, range_m (radar), missiles_left |
| ``launch_denied`` | reason (on the trigger's rising edge only) |
| ``datalink_lost`` / ``datalink_resumed`` | missile_id, target, time_of_flight_s |
| ``seeker_active`` / ``seeker_lock`` | missile_id, target, time_of_flight_s, range_m, locked |
| ``seeker_notched`` | missile_id, target, time_of_flight_s, range_m (lock lost in the Doppler notch) |
| ``hit`` | missile_id, target, time_of_flight_s, miss_distance_m, max_mach, speed_mps, pk |
| ``miss`` | missile_id, target, reason (see :mod:`~bvr_nodes.core.weapons.missile`), ... |
| ``crash`` | reason, status (``operator error``) |
| ``out_of_area`` | east_m, north_m, status |
| ``outcome`` | result (coalition -> win/loss/draw), reason, status (aircraft -> status); in a team scenario (a coalition of two or more) also kills (aircraft -> hits scored) |

Teams (:mod:`~bvr_nodes.core.common.team`): with one aircraft a side nothing below changes a
1v1 (the same radar draws in the same order, no wingman to share with, the only opponent is
the only target, the team outcome keys are off by default).

| what | rule |
| --- | --- |
| radar | every opponent inside own radar limits is a track (drawn in scenario order, as before) |
| picture | own tracks plus the wingmen's, late (:class:`~bvr_nodes.core.sensing.datalink.Datalink`): :meth:`World.picture` |
| assigned target | :func:`~bvr_nodes.core.weapons.sorting.assign` per coalition every ``team.sort_period_s`` (at once when the held assignment is stale), held between as each step's track of the held target: :meth:`World.assigned`; the report's ``target_*`` describe it (own radar's track, else the shared one with ``radar_track`` 0); a launch goes to it and needs own radar's track of it |
| fire discipline | with ``team.wingman_shots_on_supported`` off, a launch at a target under a wingman's shot in progress is refused (``launch_denied``, reason ``target under a wingman's shot``) and its launch cue is off |
| threats | RWR: every opponent whose radar tracks us; the shot belief's emitter range: own nearest track of such an emitter |
| missile support | an aircraft's radar supports its missiles at its assigned target (the sorting keeps an aircraft on the target it guides) |
| outcome | ``team.end_when_spent``: decided when every coalition still flying but one (or all) is out of missiles and disengaged (:func:`~bvr_nodes.core.weapons.engagement.decide_outcome`) |
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.config import ConfigError, LimitsConfig, Scenario
from bvr_nodes.core.flight.aircraft import (
    AGENT_DT_S,
    FRAMES_PER_STEP,
    Aircraft,
    AircraftState,
    Command,
    InitialConditions,
)
from bvr_nodes.core.sensing import sensors
from bvr_nodes.core.sensing.datalink import RADAR, Datalink, PictureTrack
from bvr_nodes.core.sensing.sensors import RadarTrack, SensorReport
from bvr_nodes.core.sensing.situation import height_difference_m
from bvr_nodes.core.sensing.threat import ShotBelief, ThreatParams
from bvr_nodes.core.weapons import engagement
from bvr_nodes.core.weapons.launch_zones import LaunchZones, default_zones, load_zones
from bvr_nodes.core.weapons.missile import MissileBank, MissileState
from bvr_nodes.core.weapons.sorting import assign


def limit_violation(state: AircraftState, limits: LimitsConfig) -> str | None:
    """Why ``state`` counts as crashed / out of envelope, or ``None`` if it is fine."""
    if not state.is_finite():
        return "non-finite state"
    if state.altitude_m < limits.altitude_floor_m:
        return f"altitude {state.altitude_m:.0f} m below floor {limits.altitude_floor_m:.0f} m"
    if state.altitude_m > limits.altitude_ceiling_m:
        return f"altitude {state.altitude_m:.0f} m above ceiling {limits.altitude_ceiling_m:.0f} m"
    if abs(state.load_factor_g) > limits.max_load_factor_g:
        return f"load factor {state.load_factor_g:.1f} g beyond {limits.max_load_factor_g:.1f} g"
    if state.mach > limits.max_mach:
        return f"Mach {state.mach:.2f} beyond {limits.max_mach:.2f}"
    rate = max(abs(state.p_radps), abs(state.q_radps), abs(state.r_radps))
    if rate > limits.max_rate_radps:
        return f"body rate {rate:.1f} rad/s beyond {limits.max_rate_radps:.1f} rad/s"
    return None


@dataclass
class Event:
    """Something that happened in the world, for the event log and ``/engagement/events``."""

    time_s: float
    kind: str
    aircraft: str
    detail: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"time_s": round(self.time_s, 6), "kind": self.kind, "aircraft": self.aircraft,
                **self.detail}


class World:
    """Aircraft and missiles of a scenario, stepped in lockstep.

    ``states`` always holds the last state of every aircraft (dead ones keep their last state);
    ``alive`` says which are still flying; ``status`` why not (:mod:`engagement` table);
    ``events`` is the log of the whole run; ``outcome`` is ``None`` until decided, then
    coalition -> ``win`` / ``loss`` / ``draw``.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.plane = frames.LocalTangentPlane(
            math.radians(scenario.origin_lat_deg), math.radians(scenario.origin_lon_deg))
        self.aircraft: dict[str, Aircraft] = {}
        for i, ac in enumerate(scenario.aircraft):
            try:
                self.aircraft[ac.name] = Aircraft(ac.model, self.plane)
            except ValueError as exc:
                raise ConfigError(f"aircraft[{i}].model: {exc}") from exc
        self.names = [ac.name for ac in scenario.aircraft]
        self.coalition = {ac.name: ac.coalition for ac in scenario.aircraft}
        self._index = {n: i for i, n in enumerate(self.names)}
        self.states: dict[str, AircraftState] = {}
        self.alive: dict[str, bool] = {}
        self.status: dict[str, str] = {}
        self.missiles_left: dict[str, int] = {}
        self.events: list[Event] = []
        self.outcome: dict[str, str] | None = None
        self.outcome_reason = ""  # engagement.decide_outcome's reason (``timeout``, ...)
        self.outcome_step = 0  # step_count when the outcome was decided
        self.zones = self._zones(scenario.rules.launch_zones_file)
        self.bank = MissileBank(scenario.weapons, seed=scenario.seed)
        self.sides = sorted(set(self.coalition.values()))
        self.members = {c: [n for n in self.names if self.coalition[n] == c] for c in self.sides}
        #: A team scenario: some coalition has two or more aircraft (the outcome adds kills).
        self.teams = any(len(m) > 1 for m in self.members.values())
        self.datalink = Datalink(self.names, self.coalition, scenario.team, AGENT_DT_S)
        self._sort_steps = max(1, round(scenario.team.sort_period_s / AGENT_DT_S))
        self.step_count = 0
        self.reset()

    @staticmethod
    def _zones(path: str) -> LaunchZones:
        """The launch cue's table: ``rules.launch_zones_file``, or the shipped one."""
        if not path:
            return default_zones()
        try:
            return load_zones(path)
        except ConfigError as exc:
            raise ConfigError(f"rules.launch_zones_file: {exc}") from exc

    @property
    def time_s(self) -> float:
        return self.step_count * AGENT_DT_S

    def reset(self) -> dict[str, AircraftState]:
        """Every aircraft back to its scenario initial conditions, trimmed; no missiles."""
        self.events.clear()
        self.step_count = 0
        self.outcome = None
        self.outcome_reason = ""
        self.outcome_step = 0
        self.bank.clear()
        self.rng = np.random.default_rng(self.scenario.seed)
        self._next_missile_id = 1
        self._last_launch_s = {n: -math.inf for n in self.names}
        self._trigger = dict.fromkeys(self.names, False)
        self._outside_since: dict[str, float | None] = dict.fromkeys(self.names)
        # Sensor memory (SensorReport.contact): a live opponent tracked since the start.
        self._contact = dict.fromkeys(self.names, False)
        # RWR launch indications by target: (launch time, shooter), and the shot beliefs.
        self._indications: dict[str, list[tuple[float, str]]] = {n: [] for n in self.names}
        self._new_indication = dict.fromkeys(self.names, False)
        self._emitter_seen: dict[str, tuple[float, float]] = {}  # last tracked (altitude, speed)
        cfg = self.scenario.sensors
        params = ThreatParams(cfg.threat_shot_rate_per_s, cfg.rwr_launch_share,
                              cfg.threat_missile_speed_mps, cfg.threat_memory_s,
                              cfg.threat_default_range_m, cfg.mwr_range_m)
        self._beliefs = {n: ShotBelief(params) for n in self.names}
        self.datalink.reset()
        self._target_of: dict[str, str | None] = dict.fromkeys(self.names)  # sorting, last step
        # Per coalition, what its last sorting ran on (live members, guiding, blocked): the
        # assignment is held between sortings only while this is unchanged.
        self._sort_basis: dict[str, tuple] = {}
        self._kills = dict.fromkeys(self.names, 0)
        # Shots in progress at each target: launcher names (sorting module), and those of the
        # step under way (two wingmen pulling the trigger in one step).
        self._shots: dict[str, set[str]] = {}
        rules = self.scenario.rules
        for i, ac in enumerate(self.scenario.aircraft):
            ic = InitialConditions(ac.lat_deg, ac.lon_deg, ac.altitude_m,
                                   math.radians(ac.heading_deg) % (2 * math.pi), ac.speed_mps,
                                   ac.fuel_fraction)
            state = self.aircraft[ac.name].reset(ic)
            if not engagement.inside_area(state.east_m, state.north_m, rules):
                raise ConfigError(f"aircraft[{i}]: starts outside the operational area "
                                  f"(rules.area_shape={rules.area_shape})")
            self.states[ac.name] = state
            self.alive[ac.name] = True
            self.status[ac.name] = engagement.ALIVE
            self.missiles_left[ac.name] = rules.missiles_per_aircraft
        self._alive_arr = np.ones(len(self.names), dtype=bool)
        self._pos = self._positions()
        self._update_sensors()
        return dict(self.states)

    # ------------------------------------------------------------------ queries
    def end_reason(self, max_steps: int) -> str:
        """Why the engagement is over after ``max_steps`` at most, or ``""``
        (:func:`~bvr_nodes.core.weapons.engagement.end_reason`, with ``rules.fly_on_s``)."""
        fly_on = math.ceil(self.scenario.rules.fly_on_s / AGENT_DT_S - 1e-9)
        return engagement.end_reason(self.outcome, self.outcome_reason, self.step_count,
                                     max_steps, any(self.alive.values()),
                                     self.step_count - self.outcome_step, fly_on)

    def sensor_report(self, name: str) -> SensorReport:
        """What ``name``'s own sensors know now (computed once per step; see :mod:`sensors`)."""
        return self._reports[name]

    def picture(self, name: str) -> tuple[PictureTrack, ...]:
        """``name``'s picture now: own radar tracks and the wingmen's (track number order)."""
        return self._pictures[name]

    def assigned(self, name: str) -> PictureTrack | None:
        """The track the sorting gave ``name`` now (``None``: nothing in its picture)."""
        return self._assigned[name]

    def tracks_report(self, name: str) -> dict:
        """``name``'s picture as plain data, for ``<ac>/tracks`` (JSON): no opponent names.

        ``{"time_s", "assigned": track number or null, "tracks": [{"track", "source", "age_s",
        "east_m", "north_m", "up_m", "v_east_mps", "v_north_mps", "v_up_mps", "range_m",
        "bearing_rad", "wingman_shot"}]}``; ``wingman_shot``: a wingman's shot is in progress
        at it.
        """
        assigned = self._assigned[name]
        blocked = self._blocked(name)
        tracks = []
        for pt in self._pictures[name]:
            tr = pt.track
            tracks.append({
                "track": pt.number, "source": pt.source, "age_s": round(pt.age_s, 3),
                "east_m": tr.east_m, "north_m": tr.north_m, "up_m": tr.up_m,
                "v_east_mps": tr.v_east_mps, "v_north_mps": tr.v_north_mps,
                "v_up_mps": tr.v_up_mps, "range_m": tr.range_m, "bearing_rad": tr.bearing_rad,
                "wingman_shot": tr.target in blocked})
        return {"time_s": round(self.time_s, 6),
                "assigned": None if assigned is None else assigned.number, "tracks": tracks}

    @property
    def missiles(self) -> list[MissileState]:
        """Missiles in flight now (a snapshot, for export and markers)."""
        return self.bank.snapshot(self.time_s, self.names)

    # ------------------------------------------------------------------ stepping
    def step(self, commands: dict[str, Command] | None = None,
             fire: dict[str, bool] | None = None) -> list[Event]:
        """Advance one agent step (12 frames); see the module table for the order.

        ``commands``: missing aircraft hold their previous command. ``fire``: trigger pulled
        this step (``<ac>/control`` buttons[0]); the rules decide whether a missile leaves.
        Returns the events of this step (also appended to :attr:`events`).
        """
        commands = commands or {}
        t0 = self.time_s
        new_events: list[Event] = []
        if fire:
            self._launches(t0, fire, new_events)
        live = [(n, a) for n, a in self.aircraft.items() if self.alive[n]]
        for name, ac in live:
            cmd = commands.get(name)
            if cmd is not None:
                ac.apply(cmd)
        for _name, ac in live:
            ac.advance(FRAMES_PER_STEP)
        self.step_count += 1
        t1 = self.time_s
        limits = self.scenario.limits
        for name, ac in live:
            state = ac.read_state()
            self.states[name] = state
            reason = limit_violation(state, limits)
            if reason is not None:
                self._remove(name, engagement.OPERATOR_ERROR)
                new_events.append(Event(t1, "crash", name,
                                        {"reason": reason, "status": engagement.OPERATOR_ERROR}))
        pos0, self._pos = self._pos, self._positions()
        if self.bank.n:
            self._missiles(t0, np.stack([pos0, self._pos]), new_events)
        self._boundary(t1, new_events)
        self._update_sensors()
        if self.outcome is None:
            self._decide(t1, new_events)
        self.events.extend(new_events)
        return new_events

    def _positions(self) -> np.ndarray:
        return np.array([[s.east_m, s.north_m, s.up_m] for s in self.states.values()]).T

    def _remove(self, name: str, status: str) -> None:
        self.alive[name] = False
        self.status[name] = status
        self._alive_arr[self._index[name]] = False

    def _launches(self, t0: float, fire: dict[str, bool], out: list[Event]) -> None:
        unknown = sorted(n for n in fire if n not in self._index)
        if unknown:
            raise KeyError(f"fire: unknown aircraft {unknown}")
        for name, pulled in fire.items():
            edge = bool(pulled) and not self._trigger.get(name, False)
            self._trigger[name] = bool(pulled)
            if not pulled:
                continue
            why = self._launch_refusal(name, t0)
            if why is not None:
                if edge:
                    out.append(Event(t0, "launch_denied", name, {"reason": why}))
                continue
            track = self._tracks[name]
            s = self.states[name]
            mid = self._next_missile_id
            self._next_missile_id += 1
            self.missiles_left[name] -= 1
            self._last_launch_s[name] = t0
            self.bank.launch(
                mid, self._index[name], self._index[track.target], t0,
                np.array([s.east_m, s.north_m, s.up_m]),
                np.array([s.v_east_mps, s.v_north_mps, s.v_up_mps]),
                np.array([track.east_m, track.north_m, track.up_m]),
                np.array([track.v_east_mps, track.v_north_mps, track.v_up_mps]))
            out.append(Event(t0, "launch", name, {
                "missile_id": mid, "target": track.target, "range_m": round(track.range_m, 1),
                "missiles_left": self.missiles_left[name]}))
            self._shots.setdefault(track.target, set()).add(name)
            # Its own stream (seed, missile id): the radar-noise stream stays as it was.
            draw = np.random.default_rng((self.scenario.seed, mid, 0x525752)).random()
            if draw < self.scenario.sensors.rwr_launch_share:
                self._indications[track.target].append((t0, name))
                self._new_indication[track.target] = True

    def _launch_refusal(self, name: str, t0: float) -> str | None:
        """Why a trigger pull of ``name`` now launches nothing, or ``None`` if it launches.

        What is physical: out of the fight, an empty rack, the launch interval, no radar
        track (of the assigned target) to give the missile; and the team's fire discipline (a
        target under a wingman's shot, module table). Range and aspect are the missile's
        business (the launch cue advises, :func:`~bvr_nodes.core.weapons.engagement.in_launch_envelope`).
        """
        if not self.alive[name]:
            return "aircraft is out of the fight"
        if self.missiles_left[name] <= 0:
            return "no missiles left"
        if t0 - self._last_launch_s[name] < self.scenario.rules.min_launch_interval_s - 1e-9:
            return "launch interval"
        track = self._tracks[name]
        if track is None:
            return "no radar track"
        if track.target in self._blocked(name):
            return "target under a wingman's shot"
        return None

    def _blocked(self, name: str) -> set[str]:
        """Targets under a wingman's shot in progress that ``name`` may not add a missile to."""
        if self.scenario.team.wingman_shots_on_supported or not self._shots:
            return set()
        return {t for t, owners in self._shots.items() if owners - {name}}

    def _missiles(self, t0: float, pos: np.ndarray, out: list[Event]) -> None:
        """Advance the missiles over the step just flown by the aircraft (positions ``pos``)."""
        ev = self.bank.step(t0, AGENT_DT_S, pos, self._alive_arr, self._track_of, self._track_pv)
        t1 = self.time_s
        for e in ev:
            owner, target = self.names[e.owner], self.names[e.target]
            out.append(Event(t1, e.kind, owner, {"missile_id": e.missile_id, "target": target,
                                                  **e.detail}))
            if e.kind == "hit" and self.alive[target]:
                self._remove(target, engagement.DESTROYED)
                self._kills[owner] += 1
            if e.kind == "hit":
                self._contact[owner] = False  # the kill is known: the missile reports its hit

    def _boundary(self, t1: float, out: list[Event]) -> None:
        rules = self.scenario.rules
        for name, s in self.states.items():
            if not self.alive[name]:
                continue
            if engagement.inside_area(s.east_m, s.north_m, rules):
                self._outside_since[name] = None
                continue
            since = self._outside_since[name]
            if since is None:
                since = self._outside_since[name] = t1
            if t1 - since >= rules.out_of_area_grace_s - 1e-9:
                self._remove(name, engagement.OUT_OF_AREA)
                out.append(Event(t1, "out_of_area", name, {
                    "east_m": round(s.east_m, 1), "north_m": round(s.north_m, 1),
                    "status": engagement.OUT_OF_AREA}))

    def _update_sensors(self) -> None:
        """Radar tracks, pictures, the sorting and the sensor report of every aircraft for the
        current time (module table, "Teams").

        Also fills the arrays the missiles' datalink reads at the next step: which aircraft
        each one tracks (its assigned target, own radar) and that track's position and velocity.
        """
        cfg, rules, t = self.scenario.sensors, self.scenario.rules, self.time_s
        bank = self.bank
        own_tracks: dict[str, list[RadarTrack]] = {}
        for name in self.names:
            own = self.states[name]
            found: list[RadarTrack] = []
            if self.alive[name]:
                # Every opponent inside the radar's limits (the noise drawn in this order).
                for other in self.names:
                    if self.coalition[other] == self.coalition[name] or not self.alive[other]:
                        continue
                    tr = sensors.radar_track(own, self.states[other], other, cfg, self.rng)
                    if tr is not None:
                        found.append(tr)
            own_tracks[name] = found
        self._own_tracks = own_tracks
        # Who tracks whom, once a step (the RWR of every aircraft reads it), scenario order.
        self._emitters: dict[str, list[str]] = {n: [] for n in self.names}
        for o, trs in own_tracks.items():
            if self.alive[o]:
                for tr in trs:
                    self._emitters[tr.target].append(o)
        self._pictures = self.datalink.pictures(own_tracks, self.states, self.alive)
        self._shots = self._shots_in_progress(own_tracks)
        self._assigned: dict[str, PictureTrack | None] = dict.fromkeys(self.names)
        guiding = self._guiding()
        for side in self.sides:
            live = [n for n in self.members[side] if self.alive[n]]
            if not live:
                continue
            if len(live) == 1 and len(self._pictures[live[0]]) <= 1:
                # One aircraft, at most one track: nothing to sort (every 1v1).
                picture = self._pictures[live[0]]
                self._assigned[live[0]] = picture[0] if picture else None
                continue
            mine = {n: frozenset(guiding.get(n, ())) for n in live}
            blocked = {n: self._blocked(n) for n in live}
            basis = (tuple(live), mine, {n: frozenset(b) for n, b in blocked.items()})
            held = self._held(live) if basis == self._sort_basis.get(side) else None
            if held is None or self.step_count % self._sort_steps == 0:
                held = assign(live, self.states, self._pictures, self._target_of, mine,
                              blocked, cfg.radar_range_m, rules, self.zones, self.scenario.team)
                self._sort_basis[side] = basis
            self._assigned.update(held)
        self._target_of = {n: None if a is None else a.target for n, a in self._assigned.items()}
        self._tracks: dict[str, RadarTrack | None] = {
            n: a.track if a is not None and a.source == RADAR else None
            for n, a in self._assigned.items()}
        self._reports: dict[str, SensorReport] = {}
        self._track_of = np.full(len(self.names), -1, dtype=np.intp)
        self._track_pv = np.zeros((6, len(self.names)))
        seekers = bank.n and bool(np.count_nonzero(bank.seeker_on))
        unlocked = bank.n and bool(np.count_nonzero(~bank.locked))
        for i, name in enumerate(self.names):
            own = self.states[name]
            track = self._tracks[name]
            if own_tracks[name]:
                self._contact[name] = True
            if track is not None:
                self._track_of[i] = self._index[track.target]
                self._track_pv[:, i] = (track.east_m, track.north_m, track.up_m,
                                        track.v_east_mps, track.v_north_mps, track.v_up_mps)
            mwr = guided = math.nan
            supporting = False
            if seekers:
                # The warning receiver hears seekers that illuminate this aircraft.
                aimed = bank.seeker_on & (bank.target == i)
                if np.count_nonzero(aimed):
                    mwr = sensors.nearest_bearing(own, bank.p[:, aimed], cfg.mwr_range_m)
            if unlocked and self.alive[name]:
                needs = np.flatnonzero((bank.owner == i) & ~bank.locked)
                if needs.size:
                    supporting = True
                    k = int(needs[0])  # the oldest: launches are appended in order
                    guided = frames.bearing_of_enu_vector(float(bank.p[0, k] - own.east_m),
                                                          float(bank.p[1, k] - own.north_m))
            cue = track is not None and self._launch_refusal(name, t) is None and \
                engagement.in_launch_envelope(own, track, rules, self.zones)
            assigned = self._assigned[name]
            self._reports[name] = sensors.build_report(
                t, own, None if assigned is None else assigned.track, mwr, guided, supporting,
                engagement.inside_area(own.east_m, own.north_m, rules), cue,
                self.missiles_left[name], self._contact[name],
                self._threat(name, own, own_tracks[name], math.isfinite(mwr)),
                radar=track is not None)

    def _guiding(self) -> dict[str, set[str]]:
        """Per launcher, the targets of its missiles that need its track (seeker not locked)."""
        bank = self.bank
        out: dict[str, set[str]] = {}
        if bank.n:
            for o, t, locked in zip(bank.owner.tolist(), bank.target.tolist(),
                                    bank.locked.tolist()):
                if not locked:
                    out.setdefault(self.names[o], set()).add(self.names[t])
        return out

    def _held(self, live: list[str]) -> dict[str, PictureTrack | None] | None:
        """The last sorting's targets of ``live`` as this step's tracks of them, or ``None``
        when that assignment is stale (a held target left the picture, or an aircraft without
        one now has tracks): then the sorting runs now, off its period."""
        out: dict[str, PictureTrack | None] = {}
        for n in live:
            target, picture = self._target_of[n], self._pictures[n]
            if target is None:
                if picture:
                    return None
                out[n] = None
                continue
            pt = next((p for p in picture if p.target == target), None)
            if pt is None:
                return None
            out[n] = pt
        return out

    def _shots_in_progress(self, own_tracks: dict[str, list[RadarTrack]]) -> dict[str, set[str]]:
        """Target → launchers of missiles at it whose seeker is locked or whose launcher is
        alive and holds the target on radar (:mod:`~bvr_nodes.core.weapons.sorting`)."""
        bank = self.bank
        shots: dict[str, set[str]] = {}
        for k in range(bank.n):
            owner, target = self.names[int(bank.owner[k])], self.names[int(bank.target[k])]
            if bank.locked[k] or (self.alive[owner] and any(
                    tr.target == target for tr in own_tracks[owner])):
                shots.setdefault(target, set()).add(owner)
        return shots

    def _threat(self, name: str, own: AircraftState, tracks: list[RadarTrack],
                warned: bool) -> dict[str, float]:
        """The RWR and shot-belief fields of ``name``'s report (:mod:`~bvr_nodes.core.sensing.threat`):
        every opponent whose radar tracks it, the launch indications, own nearest track of
        such an emitter."""
        t, cfg = self.time_s, self.scenario.sensors
        emitters = self._emitters[name]
        track = min((tr for tr in tracks if tr.target in emitters),
                    key=lambda tr: tr.range_m, default=None)
        rwr_bearing = sensors.nearest_bearing(
            own, np.array([[self.states[o].east_m, self.states[o].north_m,
                            self.states[o].up_m] for o in emitters]).reshape(-1, 3).T)
        shown = [(t0, o) for t0, o in self._indications[name] if t - t0 < cfg.rwr_launch_hold_s]
        self._indications[name] = shown
        launch_bearing = math.nan
        if shown:
            s = self.states[shown[-1][1]]
            launch_bearing = frames.bearing_of_enu_vector(s.east_m - own.east_m,
                                                          s.north_m - own.north_m)
        # Its missile's reach at us: R_max from its altitude and speed (own track of it, else
        # the last one, else ours) against the aspect we show it now (cold: far shorter).
        emitter_range = threat_range = math.nan
        if emitters:
            if track is not None:
                emitter_range = track.range_m
                altitude = own.altitude_m + height_difference_m(
                    own.east_m, own.north_m, own.up_m, track.east_m, track.north_m, track.up_m)
                speed = math.sqrt(track.v_east_mps ** 2 + track.v_north_mps ** 2
                                  + track.v_up_mps ** 2)
                self._emitter_seen[name] = (altitude, speed)
            altitude, speed = self._emitter_seen.get(name, (own.altitude_m, own.airspeed_mps))
            course = frames.bearing_of_enu_vector(own.v_east_mps, own.v_north_mps)
            aspect = abs(frames.wrap_pi(course - rwr_bearing))
            threat_range = self.zones.r_max_m(altitude, speed, aspect)
        new = self._new_indication[name]
        self._new_indication[name] = False
        est = self._beliefs[name].update(t, bool(emitters) and self.alive[name], emitter_range,
                                         threat_range, new, warned)
        return {"rwr_tracked": bool(emitters), "rwr_bearing_rad": rwr_bearing,
                "rwr_launch": bool(shown), "rwr_launch_bearing_rad": launch_bearing,
                "threat_shot_probability": est.shot_probability,
                "threat_time_to_impact_s": est.time_to_impact_s,
                "threat_known_time_to_impact_s": est.known_time_to_impact_s}

    def _decide(self, t1: float, out: list[Event]) -> None:
        spent = self._spent() if self.scenario.team.end_when_spent else set()
        if self._alive_arr.all() and t1 < self.scenario.max_time_s - 1e-9 and not spent:
            return  # nobody is out and there is time left: nothing to decide
        in_flight: dict[str, int] = {}
        for i in self.bank.owner:
            side = self.coalition[self.names[int(i)]]
            in_flight[side] = in_flight.get(side, 0) + 1
        decided = engagement.decide_outcome(self.status, self.coalition, in_flight, t1,
                                            self.scenario.max_time_s, spent)
        if decided is None:
            return
        self.outcome, reason = decided
        self.outcome_reason = reason
        self.outcome_step = self.step_count
        detail = {"result": dict(self.outcome), "reason": reason, "status": dict(self.status)}
        if self.teams:
            detail["kills"] = dict(self._kills)
        out.append(Event(t1, "outcome", "", detail))

    def _spent(self) -> set[str]:
        """Coalitions still flying that are out of missiles (none left, none in flight) and
        disengaged: no live opponent with missiles within ``team.disengage_range_m`` (the
        referee's geometry)."""
        firing = {self.coalition[self.names[int(i)]] for i in self.bank.owner}
        reach2 = self.scenario.team.disengage_range_m ** 2
        out = set()
        for side, members in self.members.items():
            live = [n for n in members if self.alive[n]]
            if not live or side in firing or any(self.missiles_left[n] > 0 for n in live):
                continue
            armed = [o for o in self.names if self.coalition[o] != side and self.alive[o]
                     and self.missiles_left[o] > 0]
            if not any(_dist2(self.states[a], self.states[o]) <= reach2
                       for a in live for o in armed):
                out.add(side)
        return out


def _dist2(a: AircraftState, b: AircraftState) -> float:
    return (a.east_m - b.east_m) ** 2 + (a.north_m - b.north_m) ** 2 + (a.up_m - b.up_m) ** 2
