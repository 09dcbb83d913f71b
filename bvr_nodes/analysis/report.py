"""``bvr-report BAG``: plots, a Tacview ACMI and a markdown summary of a recorded engagement.

Reads a rosbag2 bag (MCAP or SQLite, as ``bvr-engage`` / ``recorder_node`` write it) with the
``rosbags`` library: every message is deserialised with the Jazzy typestore (types the store
lacks are registered from the bag's own message definitions). Nothing here needs ROS running.

| input topic | used for |
| --- | --- |
| ``<ac>/state`` (``<ac>/odom`` if absent) | tracks, altitude / speed / heading, the ACMI aircraft |
| ``<ac>/setpoint`` | setpoints against the flown values (negative stamps — ``bvr-engage``'s priming message — are left out) |
| ``<ac>/tactic`` | the posterior of the six maneuvers over time; the flown maneuver (see below) |
| ``/visualization/markers`` | missile positions (namespace ``missiles``, id = missile id) |
| ``/engagement/events`` | events, outcome, missile launch / end times |

Messages are placed on the time axis by their ``header.stamp`` (sim time), never by the log
time; a state sent twice (a lockstep resend) counts once. The flown maneuver is not on a
topic: it is replayed with the core's :class:`~bvr_nodes.core.tactics.tactics.DecisionGate` over the
recorded posteriors, with the ``decision_period_s`` and ``hysteresis`` of ``params.yaml``
beside the bag (``bvr-engage`` writes it; the node defaults otherwise) — the gate is
deterministic, so this is what ``tactics_node`` flew.

Outputs (``-o OUT``, default ``<bag>/../report``):

| file | content |
| --- | --- |
| ``tracks.png`` | plan view (east / north) and side view (distance along the line between the starting points / altitude) of every aircraft and missile, events marked |
| ``flight_<ac>.png`` | altitude, true airspeed and heading against their setpoints over time, events marked |
| ``tactics_<ac>.png`` | the tactic posterior over time as a stacked area (as the paper's Fig 15), the flown maneuver above it, events marked |
| ``engagement.acmi`` | Tacview ACMI 2.2 (written by :func:`bvr_nodes.analysis.acmi.write_acmi`) |
| ``report.md`` | outcome, per-aircraft results, events table, maneuver time shares, the figures |
| ``report.json`` | the same figures, machine-readable |

Exit status: 0 written; 2 the bag cannot be read.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bvr_nodes.analysis.acmi import (
    AcmiObject,
    RunRecord,
    aircraft_object_id,
    missile_object_id,
    write_acmi,
)
from bvr_nodes.core.common import frames
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.core.tactics.tactics import NS_PER_S, DecisionGate

COLOURS = {"red": "tab:red", "blue": "tab:blue"}
MANEUVER_COLOURS = ("tab:orange", "tab:green", "tab:red", "tab:purple", "tab:cyan", "tab:brown")
#: Events drawn on the time plots and the tracks: kind -> (marker, label).
EVENT_MARKS = {"launch": ("^", "launch"), "hit": ("*", "hit"), "miss": ("o", "miss"),
               "crash": ("X", "crash"), "out_of_area": ("s", "out of area")}
#: Node defaults of the decision gate (tactics_node), used without a params.yaml.
GATE_DEFAULTS = {"decision_period_s": 1.0, "hysteresis": 0.1}


class BagError(RuntimeError):
    """The bag cannot be read."""


@dataclass
class Series:
    """A named float vector over time: ``t_s`` (sim s, increasing) and ``values[name]``."""

    t_s: np.ndarray
    values: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.t_s)


@dataclass
class Engagement:
    """What a bag says, per aircraft and per missile (see the module table)."""

    names: list[str]
    coalition: dict[str, str]
    origin_lat_deg: float
    origin_lon_deg: float
    states: dict[str, Series] = field(default_factory=dict)
    setpoints: dict[str, Series] = field(default_factory=dict)
    tactics: dict[str, Series] = field(default_factory=dict)
    missiles: dict[int, list[tuple[float, float, float, float]]] = field(default_factory=dict)
    events: list[dict] = field(default_factory=list)
    topic_counts: dict[str, int] = field(default_factory=dict)
    gate: dict[str, dict[str, float]] = field(default_factory=dict)


# --------------------------------------------------------------------------- reading

def deserialize(typestore: Any, raw: bytes | memoryview, msgtype: str) -> Any:
    """``typestore.deserialize_cdr``, tolerant of trailing padding.

    Bags recorded before bvr_nodes 0.2 hold pre-serialised ``JointState`` s cut from rclpy's
    ``serialize_message``, which may end a message whose last field is an empty ``float64[]``
    with up to 8 bytes more than its encoding; rosbags refuses them. (Now every encoder is cut
    to the exact CDR, :func:`bvr_nodes.nodes.convert.exact_cdr`.) The fields are all read
    correctly either way, so such a message is decoded field by field and the tail ignored.
    """
    from rosbags.serde import SerdeError

    try:
        return typestore.deserialize_cdr(raw, msgtype)
    except SerdeError as exc:
        if "size mismatch" not in str(exc) or bytes(raw[:2]) not in (b"\x00\x00", b"\x00\x01"):
            raise
        msgdef = typestore.get_msgdef(msgtype)
        func = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
        msg, pos = func(raw[4:], 0, msgdef.cls, typestore)
        if len(raw) - 4 - pos > 8:
            raise
        return msg


def _stamp_s(msg: Any) -> float:
    return (msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec) / NS_PER_S


def _series(rows: dict[float, dict[str, float]]) -> Series:
    times = sorted(rows)
    names = sorted({k for r in rows.values() for k in r})
    return Series(np.array(times, dtype=float),
                  {n: np.array([rows[t].get(n, math.nan) for t in times]) for n in names})


def _odom_row(msg: Any) -> dict[str, float]:
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    roll, pitch, yaw = frames.quaternion_to_euler(q.x, q.y, q.z, q.w)
    aero_roll, aero_pitch, bearing = frames.enu_to_aero_attitude(roll, pitch, yaw)
    v = msg.twist.twist.linear
    return {"east_m": p.x, "north_m": p.y, "up_m": p.z, "altitude_m": p.z,
            "heading_rad": bearing, "roll_rad": aero_roll, "pitch_rad": aero_pitch,
            "airspeed_mps": math.sqrt(v.x * v.x + v.y * v.y + v.z * v.z)}


def _run_files(bag: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """``scenario.yaml`` and ``params.yaml`` beside the bag (``bvr-engage``), if there."""
    out = []
    for name in ("scenario.yaml", "params.yaml"):
        path = bag.parent / name
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) if path.is_file() else {}
        except (OSError, yaml.YAMLError):
            data = {}
        out.append(data if isinstance(data, dict) else {})
    return out[0], out[1]


def open_bag(bag: Path, repair: bool = True) -> Any:
    """An open ``rosbags`` Reader on ``bag``; raises :class:`BagError`.

    A bag whose recorder died before closing it (``kill -9``, a full disk: the MCAP file has
    no footer, or ``metadata.yaml`` is missing) is unreadable as it stands. With ``repair`` it
    is repaired *in place* first (:func:`bvr_nodes.bags.repair_bag`: the rebuilt
    file takes the bag's place, the source stays beside it as ``<name>.mcap.unterminated``) and
    one line on stderr says so and how many messages were kept — so the next reader, and
    ``ros2 bag play``, find a plain bag.
    """
    from rosbags.rosbag2 import Reader

    from bvr_nodes import bags

    try:
        reader = Reader(bag)
        reader.open()
        return reader
    except Exception as exc:  # rosbags raises its own error types for every kind of bad bag
        if not (repair and bags.needs_repair(bag)):
            raise BagError(f"{bag}: not a readable rosbag2 bag ({exc})") from exc
        first = exc
    try:
        report = bags.repair_bag(bag)
    except bags.RepairError as exc:
        raise BagError(f"{bag}: not a readable rosbag2 bag ({first}); repairing it failed: "
                       f"{exc}") from exc
    print(f"bvr-report: {report.summary()}", file=sys.stderr)
    try:
        reader = Reader(bag)
        reader.open()
    except Exception as exc:
        raise BagError(f"{bag}: not readable even after its repair ({exc})") from exc
    return reader


def read_bag(bag: str | Path, repair: bool = True) -> Engagement:
    """Read a recorded engagement (module table). Raises :class:`BagError`.

    ``repair``: repair an unterminated bag in place first (:func:`open_bag`).
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    bag = Path(bag)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    scenario, params = _run_files(bag)
    rows: dict[str, dict[str, dict[float, dict[str, float]]]] = {
        "state": {}, "odom": {}, "setpoint": {}, "tactic": {}}
    missiles: dict[int, dict[float, tuple[float, float, float]]] = {}
    events: list[dict] = []
    counts: dict[str, int] = {}
    reader = open_bag(bag, repair)
    try:
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
            if c.msgtype not in typestore.fielddefs and c.msgdef.data:
                typestore.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        wanted = [c for c in reader.connections if c.topic in (
            "/engagement/events", "/visualization/markers")
            or c.topic.rsplit("/", 1)[-1] in rows and c.topic.count("/") == 2]
        for conn, _t, raw in reader.messages(connections=wanted):
            msg = deserialize(typestore, raw, conn.msgtype)
            if conn.topic == "/engagement/events":
                events.append(json.loads(msg.data))
            elif conn.topic == "/visualization/markers":
                for m in msg.markers:
                    if m.ns == "missiles" and m.action == 0:  # ADD
                        p = m.pose.position
                        missiles.setdefault(int(m.id), {})[_stamp_s(m)] = (p.x, p.y, p.z)
            else:
                _, ac, kind = conn.topic.split("/")
                t = _stamp_s(msg)
                if t < 0.0:
                    continue  # bvr-engage's priming setpoint, before step 0
                store = rows[kind].setdefault(ac, {})
                if t in store:
                    continue  # a lockstep resend
                store[t] = _odom_row(msg) if kind == "odom" else dict(
                    zip(msg.name, (float(v) for v in msg.position)))
    except Exception as exc:
        raise BagError(f"{bag}: cannot read its messages ({exc})") from exc
    finally:
        reader.close()
    start = next((e for e in events if e.get("kind") == "start"), {})
    names = list(start.get("aircraft") or sorted(set(rows["state"]) | set(rows["odom"])))
    coalition = {a["name"]: a.get("coalition", "red") for a in scenario.get("aircraft", [])}
    coalition = {n: coalition.get(n, n if n in COLOURS else "red") for n in names}
    eng = Engagement(names, coalition, float(scenario.get("origin_lat_deg", 30.0)),
                     float(scenario.get("origin_lon_deg", 120.0)), events=events,
                     topic_counts=counts)
    for n in names:
        source = rows["state"].get(n) or rows["odom"].get(n)
        if source:
            eng.states[n] = _series(source)
        if rows["setpoint"].get(n):
            eng.setpoints[n] = _series(rows["setpoint"][n])
        if rows["tactic"].get(n):
            eng.tactics[n] = _series(rows["tactic"][n])
        node = (params.get(f"/{n}/tactics_node") or {}).get("ros__parameters", {})
        eng.gate[n] = {k: float(node.get(k, v)) for k, v in GATE_DEFAULTS.items()}
    eng.missiles = {mid: [(t, *p) for t, p in sorted(track.items())]
                    for mid, track in sorted(missiles.items())}
    return eng


# --------------------------------------------------------------------------- figures

def flown_maneuvers(tactic: Series, decision_period_s: float, hysteresis: float) -> list[str]:
    """The maneuver flown at each posterior sample: the core's DecisionGate replayed."""
    gate = DecisionGate(round(decision_period_s * NS_PER_S), hysteresis)
    out = []
    for i, t in enumerate(tactic.t_s):
        posterior = {m: float(tactic.values.get(m, np.zeros(len(tactic)))[i])
                     for m in MANEUVER_NAMES}
        out.append(gate.update(round(t * NS_PER_S), posterior)[0].value)
    return out


def maneuver_shares(eng: Engagement) -> dict[str, dict[str, dict[str, float]]]:
    """Per aircraft and maneuver: ``flown`` share of the time, ``mean_posterior``."""
    shares = {}
    for n, tac in eng.tactics.items():
        flown = flown_maneuvers(tac, **eng.gate.get(n, GATE_DEFAULTS))
        shares[n] = {m: {"flown": flown.count(m) / max(len(flown), 1),
                         "mean_posterior": float(np.nanmean(tac.values[m]))
                         if m in tac.values else 0.0} for m in MANEUVER_NAMES}
    return shares


def _events_on(ax: Any, events: list[dict], name: str | None = None) -> None:
    """Vertical lines at the events (of aircraft ``name``, or any), labelled once per kind."""
    seen = set()
    for e in events:
        kind = e.get("kind")
        if kind not in EVENT_MARKS and kind != "outcome":
            continue
        if name is not None and name not in (e.get("aircraft"), e.get("target")) \
                and kind != "outcome":
            continue
        style = {"launch": "C1", "hit": "k", "miss": "0.6", "crash": "m",
                 "out_of_area": "y", "outcome": "g"}[kind]
        ax.axvline(e["time_s"], color=style, lw=0.8, ls="--",
                   label=None if kind in seen else kind.replace("_", " "))
        seen.add(kind)


def plot_tracks(eng: Engagement, path: Path) -> None:
    """Plan and side view of every aircraft and missile (module table)."""
    import matplotlib.pyplot as plt

    fig, (plan, side) = plt.subplots(1, 2, figsize=(14, 6))
    starts = [np.array([s.values["east_m"][0], s.values["north_m"][0]])
              for s in eng.states.values() if len(s)]
    axis = starts[-1] - starts[0] if len(starts) > 1 else np.array([1.0, 0.0])
    axis = axis / (np.linalg.norm(axis) or 1.0)
    origin = starts[0] if starts else np.zeros(2)

    def along(e: np.ndarray, n: np.ndarray) -> np.ndarray:
        return ((e - origin[0]) * axis[0] + (n - origin[1]) * axis[1]) / 1e3

    for n, s in eng.states.items():
        c = COLOURS.get(eng.coalition[n], "grey")
        e, no, h = s.values["east_m"], s.values["north_m"], s.values["altitude_m"]
        plan.plot(e / 1e3, no / 1e3, color=c, label=n)
        side.plot(along(e, no), h / 1e3, color=c, label=n)
        for ax, x, y in ((plan, e / 1e3, no / 1e3), (side, along(e, no), h / 1e3)):
            ax.plot(x[0], y[0], "o", color=c, ms=6)
    owners = {e["missile_id"]: e["aircraft"] for e in eng.events if e.get("kind") == "launch"}
    launches = {e["missile_id"]: e for e in eng.events if e.get("kind") == "launch"}
    for mid, track in eng.missiles.items():
        owner = owners.get(mid, "")
        c = COLOURS.get(eng.coalition.get(owner, ""), "grey")
        pts = list(track)
        if mid in launches and owner in eng.states:  # start the line at the launcher
            s = eng.states[owner]
            i = int(np.searchsorted(s.t_s, launches[mid]["time_s"]))
            i = min(i, len(s) - 1)
            pts.insert(0, (s.t_s[i], s.values["east_m"][i], s.values["north_m"][i],
                           s.values["altitude_m"][i]))
        _, e, no, up = (np.array(v) for v in zip(*pts))
        plan.plot(e / 1e3, no / 1e3, ls="--", lw=1, color=c)
        side.plot(along(e, no), up / 1e3, ls="--", lw=1, color=c)
    for ev in eng.events:
        kind = ev.get("kind")
        if kind not in EVENT_MARKS:
            continue
        who = ev.get("target") if kind == "hit" else ev.get("aircraft")
        if kind in ("miss",):
            track = eng.missiles.get(ev.get("missile_id"), [])
            if not track:
                continue
            _, e, no, h = track[-1]
        elif who in eng.states:
            s = eng.states[who]
            i = min(int(np.searchsorted(s.t_s, ev["time_s"])), len(s) - 1)
            e, no, h = (s.values[k][i] for k in ("east_m", "north_m", "altitude_m"))
        else:
            continue
        marker, _ = EVENT_MARKS[kind]
        colour = COLOURS.get(eng.coalition.get(ev.get("aircraft", ""), ""), "k")
        plan.plot(e / 1e3, no / 1e3, marker, color=colour, mec="k", ms=9)
        side.plot(along(np.array(e), np.array(no)), h / 1e3, marker, color=colour, mec="k",
                  ms=9)
    handles = [plt.Line2D([], [], ls="", marker=m, color="w", mec="k", label=lab)
               for m, lab in EVENT_MARKS.values()]
    plan.set(xlabel="east (km)", ylabel="north (km)", title="plan view (o start, -- missiles)")
    plan.set_aspect("equal", adjustable="datalim")
    side.set(xlabel="distance along the start line (km)", ylabel="altitude MSL (km)",
             title="side view")
    for ax in (plan, side):
        ax.grid(True)
        ax.legend(handles=ax.get_legend_handles_labels()[0] + handles, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def break_at_wraps(t: np.ndarray, y: np.ndarray, period: float = 360.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """An angle series wrapped to ``[0, period)``, with a NaN point inserted wherever two
    consecutive samples differ by more than ``period / 2`` (a wrap, 359° -> 1°).

    Matplotlib draws a line (or a ``step``'s riser) between every two finite points, so a
    heading crossing north became a line across the whole plot. The NaN goes *between* the
    samples, at the later one's time: no sample is lost, and a ``step(where="post")`` still
    holds the value before the wrap up to that time.
    """
    t = np.asarray(t, dtype=float)
    y = np.mod(np.asarray(y, dtype=float), period)
    if len(y) < 2:
        return t, y
    at = np.flatnonzero(np.abs(np.diff(y)) > period / 2.0) + 1
    return np.insert(t, at, t[at]), np.insert(y, at, np.nan)


def plot_flight(eng: Engagement, name: str, path: Path) -> None:
    """Altitude, airspeed and heading of ``name`` against its setpoints."""
    import matplotlib.pyplot as plt

    s, sp = eng.states[name], eng.setpoints.get(name)
    c = COLOURS.get(eng.coalition[name], "grey")
    fig, axes = plt.subplots(3, 1, figsize=(12, 9), sharex=True)
    panels = (("altitude_m", "altitude_m", "altitude MSL (m)", 1.0),
              ("airspeed_mps", "speed_mps", "true airspeed (m/s)", 1.0),
              ("heading_rad", "heading_rad", "heading (deg)", 180.0 / math.pi))
    for ax, (key, sp_key, label, scale) in zip(axes, panels):
        # headings (flown and setpoint) break at 360 -> 0 instead of crossing the plot
        xy = break_at_wraps if key == "heading_rad" else lambda t, y: (t, y)
        if key in s.values:
            ax.plot(*xy(s.t_s, s.values[key] * scale), color=c, label="flown")
        if sp is not None and sp_key in sp.values:
            ax.step(*xy(sp.t_s, sp.values[sp_key] * scale), where="post",
                    color="k", lw=1, ls=":", label="setpoint")
        _events_on(ax, eng.events, name)
        ax.set_ylabel(label)
        ax.grid(True)
    axes[0].legend(fontsize=8, ncol=4)
    axes[0].set_title(f"{name}: flown against setpoints")
    axes[-1].set_xlabel("sim time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_tactics(eng: Engagement, name: str, path: Path) -> None:
    """The posterior of the six maneuvers as a stacked area, the flown maneuver on top."""
    import matplotlib.pyplot as plt

    tac = eng.tactics[name]
    flown = flown_maneuvers(tac, **eng.gate.get(name, GATE_DEFAULTS))
    fig, (band, area) = plt.subplots(2, 1, figsize=(12, 6), sharex=True,
                                     gridspec_kw={"height_ratios": [1, 6]})
    stack = [np.nan_to_num(tac.values.get(m, np.zeros(len(tac)))) for m in MANEUVER_NAMES]
    labels = [m.replace("_", " ") for m in MANEUVER_NAMES]
    area.stackplot(tac.t_s, stack, labels=labels, colors=MANEUVER_COLOURS, alpha=0.85)
    index = {m: i for i, m in enumerate(MANEUVER_NAMES)}
    dt = float(np.median(np.diff(tac.t_s))) if len(tac) > 1 else 0.2
    for t, m in zip(tac.t_s, flown):
        band.axvspan(t, t + dt, color=MANEUVER_COLOURS[index[m]], lw=0)
    band.set(yticks=[], ylabel="flown")
    band.set_title(f"{name}: tactic posterior P(maneuver | situation) (cf. paper Fig 15)")
    _events_on(area, eng.events, name)
    area.set(xlabel="sim time (s)", ylabel="posterior", ylim=(0.0, 1.0))
    area.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# --------------------------------------------------------------------------- ACMI

def acmi_record(eng: Engagement, title: str) -> RunRecord:
    """A :class:`~bvr_nodes.analysis.acmi.RunRecord` from the bag: aircraft every step,
    missiles at the marker rate (from their launcher's position at launch), removals at
    the hit / miss / crash / out-of-area events."""
    plane = frames.LocalTangentPlane(math.radians(eng.origin_lat_deg),
                                     math.radians(eng.origin_lon_deg))
    rec = RunRecord(eng.origin_lat_deg, eng.origin_lon_deg, title)
    gone: dict[int, float] = {}
    index = {n: i for i, n in enumerate(eng.names)}
    for e in eng.events:
        kind = e.get("kind")
        if kind == "hit" and e.get("target") in index:
            gone.setdefault(aircraft_object_id(index[e["target"]]), e["time_s"])
        if kind in ("crash", "out_of_area") and e.get("aircraft") in index:
            gone.setdefault(aircraft_object_id(index[e["aircraft"]]), e["time_s"])
        if kind in ("hit", "miss") and "missile_id" in e:
            gone.setdefault(missile_object_id(e["missile_id"]), e["time_s"])
    samples: dict[float, list[list[float]]] = {}
    for n, s in eng.states.items():
        oid = aircraft_object_id(index[n])
        colour = eng.coalition[n].capitalize()
        rec.objects[oid] = AcmiObject(oid, "F-16C", "Air+FixedWing", colour, colour, n)
        v = s.values
        for i, t in enumerate(s.t_s):
            if t > gone.get(oid, math.inf):
                break
            if "lat_rad" in v:
                lat, lon = math.degrees(v["lat_rad"][i]), math.degrees(v["lon_rad"][i])
            else:
                lat, lon, _ = (math.degrees(x) for x in plane.enu_to_geodetic(
                    v["east_m"][i], v["north_m"][i], v["up_m"][i]))
            samples.setdefault(round(float(t), 6), []).append(
                [oid, lon, lat, float(v["altitude_m"][i]), math.degrees(v["roll_rad"][i]),
                 math.degrees(v["pitch_rad"][i]), math.degrees(v["heading_rad"][i]) % 360.0])
    for e in eng.events:
        if e.get("kind") != "launch" or e.get("aircraft") not in index:
            continue
        mid, owner = e["missile_id"], e["aircraft"]
        oid, parent = missile_object_id(mid), rec.objects.get(aircraft_object_id(index[owner]))
        if parent is None:
            continue
        rec.objects[oid] = AcmiObject(oid, "AIM-120C", "Weapon+Missile", parent.coalition,
                                      parent.color, f"{owner}-{mid}", parent.obj_id)
        s = eng.states[owner]
        i = min(int(np.searchsorted(s.t_s, e["time_s"])), len(s) - 1)
        pts = [(float(e["time_s"]), s.values["east_m"][i], s.values["north_m"][i],
                s.values["up_m"][i] if "up_m" in s.values else s.values["altitude_m"][i])]
        pts += [p for p in eng.missiles.get(mid, []) if p[0] > e["time_s"]]
        for k, (t, east, north, up) in enumerate(pts):
            if t > gone.get(oid, math.inf):
                break
            # Course and climb from the next point (the last one: from the one before).
            a, b = (pts[k], pts[k + 1]) if k + 1 < len(pts) else (pts[max(k - 1, 0)], pts[k])
            de, dn, du = b[1] - a[1], b[2] - a[2], b[3] - a[3]
            lat, lon, alt = plane.enu_to_geodetic(east, north, up)
            samples.setdefault(round(t, 6), []).append(
                [oid, math.degrees(lon), math.degrees(lat), alt, 0.0,
                 math.degrees(math.atan2(du, math.hypot(de, dn))),
                 math.degrees(math.atan2(de, dn)) % 360.0])
    rec.samples = [[t, rows] for t, rows in sorted(samples.items())]
    rec.removals = sorted([t, oid] for oid, t in gone.items() if oid in rec.objects)
    rec.events = [e for e in eng.events if e.get("kind") not in ("start", "end")
                  and isinstance(e.get("aircraft", ""), str)]
    return rec


# --------------------------------------------------------------------------- markdown

def _detail(e: dict) -> str:
    skip = {"time_s", "kind", "aircraft", "stats", "status", "round"}  # round: the run id
    parts = []
    for k, v in e.items():
        if k in skip:
            continue
        if isinstance(v, float):
            v = f"{v:.1f}"
        elif isinstance(v, dict):
            v = ", ".join(f"{a} {b}" for a, b in v.items())
        parts.append(f"{k} {v}")
    return "; ".join(str(p) for p in parts).replace("|", "/")


def shots(eng: Engagement) -> list[dict[str, Any]]:
    """Every launch with its end: who shot whom, from where (range, own altitude and speed at
    launch), and how it ended (hit, or the miss's reason and miss distance)."""
    ends = {e["missile_id"]: e for e in eng.events
            if e.get("kind") in ("hit", "miss") and "missile_id" in e}
    out = []
    for e in eng.events:
        if e.get("kind") != "launch":
            continue
        shooter, t = e.get("aircraft"), float(e.get("time_s", 0.0))
        altitude = speed = math.nan
        st = eng.states.get(shooter)
        if st is not None and len(st):
            i = min(int(np.searchsorted(st.t_s, t)), len(st) - 1)
            altitude = float(st.values["altitude_m"][i]) if "altitude_m" in st.values else math.nan
            speed = float(st.values["airspeed_mps"][i]) if "airspeed_mps" in st.values \
                else math.nan
        end = ends.get(e.get("missile_id"), {})
        result = "in flight at the end" if not end else "hit" if end["kind"] == "hit" else \
            f"miss: {end.get('reason', '?')}"
        out.append({"missile_id": e.get("missile_id"), "time_s": t, "shooter": shooter,
                    "target": e.get("target"), "range_m": e.get("range_m"),
                    "shooter_altitude_m": altitude, "shooter_speed_mps": speed,
                    "result": result, "end_time_s": end.get("time_s"),
                    "miss_distance_m": end.get("miss_distance_m")})
    return out


def shots_text(rows: list[dict[str, Any]]) -> list[str]:
    """One line per shot (what ``bvr-report`` prints)."""
    lines = []
    for r in rows:
        where = f"{(r['range_m'] or math.nan) / 1000:.1f} km"
        if math.isfinite(r["shooter_altitude_m"]):
            where += f", own altitude {r['shooter_altitude_m'] / 1000:.1f} km, " \
                     f"{r['shooter_speed_mps']:.0f} m/s"
        md = r["miss_distance_m"]
        tail = f" (closest {md:.0f} m)" if isinstance(md, (int, float)) and math.isfinite(md) \
            and r["result"].startswith("miss") else ""
        lines.append(f"t={r['time_s']:6.1f} s  {r['shooter']} -> {r['target']} from {where}: "
                     f"{r['result']}{tail}")
    return lines


def summary(eng: Engagement) -> dict[str, Any]:
    """Machine-readable figures of the report."""
    outcome = next((e for e in eng.events if e.get("kind") == "outcome"), None)
    end = next((e for e in eng.events if e.get("kind") == "end"), None)
    per = {}
    for n in eng.names:
        per[n] = {"coalition": eng.coalition[n],
                  "status": (outcome or {}).get("status", {}).get(n, "alive"),
                  "missiles_fired": sum(e.get("kind") == "launch" and e.get("aircraft") == n
                                        for e in eng.events),
                  "kills": sum(e.get("kind") == "hit" and e.get("aircraft") == n
                               for e in eng.events),
                  "crashes": sum(e.get("kind") == "crash" and e.get("aircraft") == n
                                 for e in eng.events)}
    sim_t = max((float(s.t_s[-1]) for s in eng.states.values() if len(s)), default=0.0)
    return {"outcome": (outcome or {}).get("result"), "reason": (outcome or {}).get("reason"),
            "end_reason": (end or {}).get("reason"), "sim_time_s": sim_t, "aircraft": per,
            "maneuver_shares": maneuver_shares(eng), "topic_counts": eng.topic_counts,
            "shots": shots(eng)}


def markdown(eng: Engagement, figs: dict[str, Any], bag: Path) -> str:
    s = figs
    result = ", ".join(f"{k} **{v}**" for k, v in (s["outcome"] or {}).items()) or "undecided"
    lines = [f"# Engagement report: `{bag}`", "",
             (f"Outcome: {result} ({s['reason'] or s['end_reason'] or 'no end event'}); "
             f"{s['sim_time_s']:.1f} s of sim time."), "",
             "| aircraft | coalition | status | missiles fired | kills | crashes |",
             "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {n} | {a['coalition']} | {a['status']} | {a['missiles_fired']} | "
              f"{a['kills']} | {a['crashes']} |" for n, a in s["aircraft"].items()]
    lines += ["", "## Shots", "", "Who shot whom from where, and how each missile ended.", "",
              ("| time (s) | shooter → target | range (km) | own altitude (km) | own speed (m/s) "
              "| result | closest (m) |"), "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in s["shots"]:
        md = r["miss_distance_m"]
        lines.append(f"| {r['time_s']:.1f} | {r['shooter']} → {r['target']} | "
                     f"{(r['range_m'] or math.nan) / 1000:.1f} | "
                     f"{r['shooter_altitude_m'] / 1000:.1f} | {r['shooter_speed_mps']:.0f} | "
                     f"{r['result']} | {md if md is not None else ''} |")
    lines += ["", "## Events", "", "| time (s) | kind | aircraft | detail |",
              "| --- | --- | --- | --- |"]
    lines += [f"| {e.get('time_s', 0.0):.1f} | {e.get('kind')} | "
              f"{e.get('aircraft') if isinstance(e.get('aircraft'), str) else ''} | "
              f"{_detail(e)} |" for e in eng.events]
    if s["maneuver_shares"]:
        names = list(s["maneuver_shares"])
        lines += ["", "## Maneuver time shares", "",
                  ("Flown: the share of steps each maneuver was flown (the decision gate "
                  "replayed over the recorded posteriors); mean P: the mean posterior."), "",
                  "| maneuver | " + " | ".join(f"{n} flown | {n} mean P" for n in names) + " |",
                  "| --- |" + " --- | --- |" * len(names)]
        for m in MANEUVER_NAMES:
            cells = " | ".join(f"{s['maneuver_shares'][n][m]['flown']:.0%} | "
                               f"{s['maneuver_shares'][n][m]['mean_posterior']:.2f}"
                               for n in names)
            lines.append(f"| {m.replace('_', ' ')} | {cells} |")
    lines += ["", "## Figures", "", "![tracks](tracks.png)", ""]
    lines += [f"![{n} flight](flight_{n}.png)\n" for n in eng.names if n in eng.states]
    lines += [f"![{n} tactics](tactics_{n}.png)\n" for n in eng.names if n in eng.tactics]
    lines += ["Tacview: `engagement.acmi`.", "", "## Topics in the bag", "",
              "| topic | messages |", "| --- | --- |"]
    lines += [f"| `{t}` | {c} |" for t, c in sorted(s["topic_counts"].items())]
    return "\n".join(lines) + "\n"


def write_report(bag: str | Path, out: str | Path) -> dict[str, Path]:
    """Read ``bag`` and write every output of the module table into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    bag, out = Path(bag), Path(out)
    eng = read_bag(bag)
    if not eng.states:
        raise BagError(f"{bag}: no <ac>/state or <ac>/odom messages")
    out.mkdir(parents=True, exist_ok=True)
    files = {"tracks": out / "tracks.png"}
    plot_tracks(eng, files["tracks"])
    for n in eng.names:
        if n in eng.states:
            files[f"flight_{n}"] = out / f"flight_{n}.png"
            plot_flight(eng, n, files[f"flight_{n}"])
        if n in eng.tactics:
            files[f"tactics_{n}"] = out / f"tactics_{n}.png"
            plot_tactics(eng, n, files[f"tactics_{n}"])
    files["acmi"] = out / "engagement.acmi"
    write_acmi(acmi_record(eng, f"bvr_nodes engagement {bag.parent.name}"), files["acmi"])
    figs = summary(eng)
    files["json"] = out / "report.json"
    files["json"].write_text(json.dumps(figs, indent=1))
    files["markdown"] = out / "report.md"
    files["markdown"].write_text(markdown(eng, figs, bag))
    return files


def _num(x: Any) -> float:
    return float(x) if isinstance(x, (int, float)) else math.nan


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-report BAG [-o OUT]`` (module docstring)."""
    p = argparse.ArgumentParser(prog="bvr-report", description="Plots, a Tacview ACMI and a "
                                "markdown summary of a recorded engagement (rosbag2 bag).")
    p.add_argument("bag", type=Path, help="bag directory (e.g. <bvr-engage --out>/bag)")
    p.add_argument("-o", "--out", type=Path, default=None,
                   help="output folder (default: report/ beside the bag)")
    args = p.parse_args(argv)
    out = args.out or args.bag.resolve().parent / "report"
    try:
        files = write_report(args.bag, out)
    except BagError as exc:
        print(f"bvr-report: {exc}", file=sys.stderr)
        return 2
    figs = json.loads(files["json"].read_text())
    for line in shots_text([{**r, "shooter_altitude_m": _num(r["shooter_altitude_m"]),
                             "shooter_speed_mps": _num(r["shooter_speed_mps"])}
                            for r in figs["shots"]]):
        print(f"  {line}")
    print(f"bvr-report: wrote {len(files)} files into {out}: "
          + ", ".join(p.name for p in files.values()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
