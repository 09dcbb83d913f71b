"""An engagement as a recorded bag holds it: what ``bvr-report`` and ``tacview_node``'s test read.

Reads a rosbag2 bag (MCAP or SQLite, as ``bvr-engage`` / ``recorder_node`` write it) with the
``rosbags`` library: every message is deserialised with the Jazzy typestore (types the store
lacks are registered from the bag's own message definitions). Nothing here needs ROS running.
The topics read, the time axis and the replay of the flown maneuver: :mod:`bvr_nodes.analysis.report`.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from bvr_nodes.core.common import frames
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.core.tactics.tactics import NS_PER_S, DecisionGate

#: The coalitions an aircraft named after one belongs to when the scenario does not say.
COALITIONS = ("red", "blue")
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
    coalition = {n: coalition.get(n, n if n in COALITIONS else "red") for n in names}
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
