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

The bag is read by :mod:`~bvr_nodes.analysis.bag_reader`, the figures drawn by
:mod:`~bvr_nodes.analysis.report_plots`; this module writes the ACMI, the markdown and the JSON.

``bvr-report --check BAG [--changes TOPIC FIELD]`` writes nothing: it decodes every message
with rosbags' strict decoder and prints the count per topic and the failures
(:mod:`~bvr_nodes.analysis.bag_check`).

Exit status: 0 written (``--check``: every message decodes); 1 (``--check`` only) some
messages fail to decode; 2 the bag cannot be read.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.analysis.acmi import (
    AcmiObject,
    RunRecord,
    aircraft_object_id,
    missile_object_id,
    write_acmi,
)
from bvr_nodes.analysis.bag_reader import BagError, Engagement, maneuver_shares, read_bag
from bvr_nodes.analysis.report_plots import plot_flight, plot_tactics, plot_tracks
from bvr_nodes.core.common import frames
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES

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
    """Console script ``bvr-report BAG [-o OUT]`` and ``bvr-report --check BAG [--changes
    TOPIC FIELD]`` (module docstring)."""
    p = argparse.ArgumentParser(prog="bvr-report", description="Plots, a Tacview ACMI and a "
                                "markdown summary of a recorded engagement (rosbag2 bag).")
    p.add_argument("bag", type=Path, help="bag directory (e.g. <bvr-engage --out>/bag)")
    p.add_argument("-o", "--out", type=Path, default=None,
                   help="output folder (default: report/ beside the bag)")
    p.add_argument("--check", action="store_true",
                   help="write nothing: decode every message with rosbags, print the count "
                   "per topic and the failures; exit 1 if any fails")
    p.add_argument("--changes", nargs=2, metavar=("TOPIC", "FIELD"), default=None,
                   help="with --check: every sim time at which FIELD of the JointState "
                   "TOPIC changes (e.g. /red/situation c_contact)")
    args = p.parse_args(argv)
    if args.changes and not args.check:
        p.error("--changes goes with --check")
    if args.check:
        return _check(args.bag, args.changes)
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


def _check(bag: Path, changes: list[str] | None) -> int:
    """``bvr-report --check``: :func:`~bvr_nodes.analysis.bag_check.check_bag`, printed."""
    from bvr_nodes.analysis.bag_check import check_bag

    pair = (changes[0], changes[1]) if changes else None
    try:
        found = check_bag(bag, pair)
    except BagError as exc:
        print(f"bvr-report --check: {exc}", file=sys.stderr)
        return 2
    print("\n".join(found.lines(pair)))
    return 0 if found.ok else 1


if __name__ == "__main__":
    sys.exit(main())
