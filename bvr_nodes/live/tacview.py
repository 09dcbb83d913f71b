"""Tacview real-time telemetry: a running engagement as a live ACMI 2.2 text stream over TCP.

ROS-free: :mod:`bvr_nodes.nodes.tacview_node` feeds it the graph's messages, and
:mod:`bvr_nodes.live.tacview_server` (the handshake and the TCP server) sends what it builds
to Tacview. The ACMI lines are those of the file export
(:mod:`bvr_nodes.live.acmi_lines`, shared with :mod:`bvr_nodes.analysis.acmi`: the same object
ids, names, types, coalitions, event lines and number formats), so a live session and
``bvr-report``'s ``engagement.acmi`` of the same round show the same objects and tracks.

What a client receives (:class:`LiveAcmi`):

| ACMI | from |
| --- | --- |
| header | the scenario origin (reference point), ``reference_time``, the title |
| late client | the header, then every object present with all its properties, each at the time of its last sample sent (a missile's last marker), then the live frames |
| ``#t`` frame | every message's own ``header.stamp`` (sim time, s), never a clock: what is stamped alike forms one frame; a frame goes out once a stamp more than :data:`WINDOW_S` later has arrived (a step's launch events carry the previous step's time), at ``end``, or when the stream is idle (the node's flush timer) |
| aircraft line | ``<ac>/state``: geodetic position, roll, pitch, heading (deg); removed (``-id``) on its ``hit``, ``crash`` or ``out_of_area`` event, after its sample of that stamp |
| missile line | at its ``launch`` event, from the launcher's state of the launch time (as the file export); then ``/visualization/markers`` (ns ``missiles``, at the marker rate) with pitch and course from the previous point (the file export looks one point ahead, the stream cannot); removed on ``hit`` / ``miss`` |
| ``0,Event=`` | every engagement event (:func:`~bvr_nodes.live.acmi_lines.event_lines`), and ``Message|round ended: <reason>`` at ``end`` |

A sample stamped at or before a frame already sent (a lockstep resend, cross-topic
reordering beyond the window) is dropped and counted (:attr:`LiveAcmi.late`); an event is never
dropped (it joins the oldest open frame). One round per stream: an ``end`` event closes it; a
later ``start`` (or a stamp more than :data:`NEW_ROUND_S` before the last frame sent) begins a
new stream (:attr:`LiveAcmi.round` counts them; the node then drops its clients, which
reconnect to get the new header).

With no client connected (:class:`~bvr_nodes.live.tacview_server.TelemetryServer`),
:class:`LiveAcmi` builds no text (``emit`` false): a message costs a few dictionary updates.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from bvr_nodes.core.common.frames import LocalTangentPlane
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.live.acmi_lines import (
    DEFAULT_REFERENCE_TIME,
    AcmiObject,
    aircraft_object,
    event_lines,
    frame_line,
    header_lines,
    missile_object,
    missile_object_id,
    object_line,
    removal_line,
)

#: A sample this many sim seconds before the last frame sent starts a new round (a new
#: simulator whose ``start`` event has not arrived yet).
NEW_ROUND_S = 1.0
#: Sim seconds a frame stays open after a later stamp arrived (more than one 0.2 s step, less
#: than two: see :class:`LiveAcmi`).
WINDOW_S = 0.3
_EPS_S = 1e-6


Row = tuple[float, float, float, float, float, float]  # lon, lat, alt, roll, pitch, yaw (deg, m)


class _Frame:
    """What arrived for one stamp: aircraft rows, raw missile positions, events."""

    __slots__ = ("enu", "events", "missiles", "rows", "velocity")

    def __init__(self) -> None:
        self.rows: dict[int, Row] = {}
        self.enu: dict[int, tuple[float, float, float]] = {}
        self.velocity: dict[int, tuple[float, float, float]] = {}
        self.missiles: dict[int, tuple[float, float, float]] = {}
        self.events: list[Mapping] = []


class LiveAcmi:
    """A running engagement as ACMI text, frame by frame (module docstring).

    Every input method returns the text to send now (``""`` if nothing is due); with ``emit``
    false it only keeps its state, so that :meth:`snapshot` can bring a late client in.
    ``aircraft`` lists ``(name, coalition, model)`` in scenario order: the object ids follow it,
    as in the file export.

    Frames are held for :data:`WINDOW_S` of sim time after a later stamp arrives: a step's
    ``launch`` event carries the time of the state the launch was decided on (the step
    before the one whose state went out with it), and a step's missile markers go out before
    its events. A frame is sent once a stamp more than ``WINDOW_S`` later has arrived, at an
    ``end`` event, or by :meth:`flush` (the node calls it when the stream has been idle).
    """

    def __init__(self, aircraft: Sequence[tuple[str, str, str]], origin_lat_deg: float,
                 origin_lon_deg: float, title: str = "bvr_nodes live engagement",
                 reference_time: str = DEFAULT_REFERENCE_TIME) -> None:
        self.lat0_deg, self.lon0_deg = origin_lat_deg, origin_lon_deg
        self.title, self.reference_time = title, reference_time
        self.plane = LocalTangentPlane(math.radians(origin_lat_deg), math.radians(origin_lon_deg))
        self.aircraft_objects = {name: aircraft_object(i, name, coalition, model)
                                 for i, (name, coalition, model) in enumerate(aircraft)}
        self.ids = {name: o.obj_id for name, o in self.aircraft_objects.items()}
        self.emit = True
        self.late = 0  # samples dropped: stamped at or before a frame already sent
        self.round = 0  # streams begun after the first (see module docstring)
        self._reset()

    def _reset(self) -> None:
        self.objects: dict[int, AcmiObject] = {o.obj_id: o for o in self.aircraft_objects.values()}
        self.present: dict[int, Row] = {}  # as of the last frame sent
        self._present_t: dict[int, float] = {}  # the time of each present row
        self.gone: set[int] = set()
        self.ended = False
        self.sent_t_s: float | None = None  # the last frame sent
        self._frames: dict[float, _Frame] = {}  # frames not sent yet, by stamp
        self._enu: dict[int, tuple[float, float, float]] = {}  # last point of each missile
        self._launch_s: dict[int, float] = {}

    # --- input -----------------------------------------------------------------------------

    def aircraft(self, name: str, t_s: float, state: AircraftState) -> str:
        """One ``<ac>/state`` stamped ``t_s``."""
        oid = self.ids.get(name)
        frame, out = self._frame(t_s) if oid is not None else (None, "")
        if frame is not None:
            frame.rows[oid] = (math.degrees(state.lon_rad), math.degrees(state.lat_rad),
                               state.altitude_m, math.degrees(state.roll_rad),
                               math.degrees(state.pitch_rad),
                               math.degrees(state.heading_rad) % 360.0)
            frame.enu[oid] = (state.east_m, state.north_m, state.up_m)
            frame.velocity[oid] = (state.v_east_mps, state.v_north_mps, state.v_up_mps)
        return out

    def missiles(self, t_s: float, positions: Mapping[int, tuple[float, float, float]]) -> str:
        """Missile positions (ENU ``map`` m, by missile id) of one marker array stamped ``t_s``;
        a missile is shown from its launch event on (module docstring)."""
        frame, out = self._frame(t_s)
        if frame is not None:
            frame.missiles.update({int(mid): p for mid, p in positions.items()})
        return out

    def event(self, e: Mapping) -> str:
        """One ``/engagement/events`` JSON object (``Event.as_dict()``)."""
        if e.get("kind") == "start":
            if self.ended:
                self._new_round()
            return ""
        if self.ended:
            return ""
        t_s = float(e.get("time_s", 0.0))
        if self.sent_t_s is not None and t_s <= self.sent_t_s + _EPS_S:
            # Its frame went out already: the event joins the oldest frame still open.
            t_s = min(self._frames, default=self.sent_t_s)
        frame, out = self._frame(t_s, is_event=True)
        frame.events.append(e)
        if e.get("kind") == "end":
            out += self.flush()
            self.ended = True
        return out

    def _frame(self, t_s: float, is_event: bool = False) -> tuple[_Frame | None, str]:
        """The open frame of stamp ``t_s`` (``None``: too late, or the round has ended) and
        the text of the frames it pushes out of the window."""
        if self.ended:
            return None, ""
        if self.sent_t_s is not None and not is_event:
            if t_s < self.sent_t_s - NEW_ROUND_S:
                self._new_round()
            elif t_s <= self.sent_t_s + _EPS_S:
                self.late += 1
                return None, ""
        key = round(t_s, 6)
        frame = self._frames.get(key)
        if frame is None:
            frame = self._frames[key] = _Frame()
        newest = max(self._frames)
        return frame, self._send(lambda t: t < newest - WINDOW_S)

    def _new_round(self) -> None:
        self.round += 1
        self._reset()

    # --- output ----------------------------------------------------------------------------

    def flush(self) -> str:
        """Send every open frame (the stream is idle, or the round ended)."""
        return self._send(lambda _t: True)

    def _send(self, due) -> str:
        out = []
        for t in sorted(self._frames):
            if not due(t):
                break
            out.append(self._frame_text(t, self._frames.pop(t)))
            self.sent_t_s = t
        return "".join(out)

    def _frame_text(self, t_s: float, f: _Frame) -> str:
        """Apply one frame (samples, launches, events, removals) and its ACMI text."""
        rows: dict[int, Row] = {oid: r for oid, r in f.rows.items() if oid not in self.gone}
        removals: list[int] = []
        for e in f.events:
            kind, mid = e.get("kind"), e.get("missile_id")
            oid = None if mid is None else missile_object_id(int(mid))
            if kind == "launch" and oid is not None and e.get("aircraft") in self.ids:
                self._launch(t_s, e, oid, f, rows)
            elif kind == "hit":
                removals += [o for o in (self.ids.get(e.get("target", "")), oid) if o is not None]
            elif kind == "miss" and oid is not None:
                removals.append(oid)
            elif kind in ("crash", "out_of_area") and e.get("aircraft") in self.ids:
                removals.append(self.ids[e["aircraft"]])
        for mid, (east, north, up) in sorted(f.missiles.items()):
            oid = missile_object_id(mid)
            if oid in self.gone or oid in rows or t_s <= self._launch_s.get(oid, math.inf):
                continue  # gone, just launched (its launch point), or not launched yet
            lat, lon, alt = self.plane.enu_to_geodetic(east, north, up)
            pe, pn, pu = self._enu.get(oid, (east, north, up))
            de, dn, du = east - pe, north - pn, up - pu
            rows[oid] = (math.degrees(lon), math.degrees(lat), alt, 0.0,
                         math.degrees(math.atan2(du, math.hypot(de, dn))),
                         math.degrees(math.atan2(de, dn)) % 360.0)
            self._enu[oid] = (east, north, up)
        lines = [frame_line(t_s)] if self.emit else []
        for oid in sorted(rows):
            if self.emit:
                new = self.objects[oid] if oid not in self.present else None
                lines.append(object_line(oid, *rows[oid], self.lon0_deg, self.lat0_deg, new))
            self.present[oid] = rows[oid]
            self._present_t[oid] = t_s
        if self.emit:
            for e in f.events:
                if e.get("kind") == "end":
                    reason = str(e.get("reason", "")).replace(",", ";").replace("\n", " ")
                    lines.append(f"0,Event=Message|round ended: {reason}")
                else:
                    lines += event_lines(e, self.ids)
        for oid in dict.fromkeys(removals):
            if oid in self.present:
                if self.emit:
                    lines.append(removal_line(oid))
                del self.present[oid], self._present_t[oid]
            self.gone.add(oid)
        return "".join(line + "\n" for line in lines) if len(lines) > 1 else ""

    def _launch(self, t_s: float, e: Mapping, oid: int, f: _Frame,
                rows: dict[int, Row]) -> None:
        """A new missile: its object, and its first point at the launcher (as the export)."""
        owner = e["aircraft"]
        launcher = self.aircraft_objects[owner]
        self.objects[oid] = missile_object(int(e["missile_id"]), owner, launcher)
        self._launch_s[oid] = t_s
        row = f.rows.get(launcher.obj_id) or self.present.get(launcher.obj_id)
        enu = f.enu.get(launcher.obj_id)
        if row is None or enu is None:
            return  # launcher not seen at its launch: the missile comes in with its marker
        ve, vn, vu = f.velocity[launcher.obj_id]
        rows[oid] = (*row[:3], 0.0, math.degrees(math.atan2(vu, math.hypot(ve, vn))), row[5])
        self._enu[oid] = enu

    def snapshot(self) -> str:
        """What a client that connects now receives first: the header and every present
        object with all its properties, at the time of its last sample sent (frames in time
        order)."""
        lines = header_lines(self.lon0_deg, self.lat0_deg, self.title, self.reference_time)
        frame = None
        for oid in sorted(self.present, key=lambda o: (self._present_t[o], o)):
            if self._present_t[oid] != frame:  # each object at the time of its last sample
                frame = self._present_t[oid]
                lines.append(frame_line(frame))
            lines.append(object_line(oid, *self.present[oid], self.lon0_deg, self.lat0_deg,
                                     self.objects[oid]))
        return "".join(line + "\n" for line in lines)


