"""What a round's event log says: its summary, the deterministic part of the log, the rounds'
Table 5, and the lines ``bvr-engage`` prints (no processes, no ROS).

| name | what |
| --- | --- |
| ``WALL_CLOCK_STATS``, ``DELIVERY_COUNTERS`` | the ``end`` event's stats that are timing, not the engagement |
| ``summarise`` | outcome, statuses, kills, crashes, missiles, steps and times from the event log |
| ``deterministic_events`` | the event log without its wall-clock fields (what two same-seed runs agree on) |
| ``table5``, ``markdown_table`` | per side over the rounds, as the paper's Table 5; as Markdown |
| ``summary_text`` | the few lines printed at the end of a round |
"""

from __future__ import annotations

import json
import math
from typing import Any

from bvr_nodes.core.weapons.engagement import DESTROYED, OPERATOR_ERROR, OUT_OF_AREA

#: Keys of the ``end`` event's stats that depend on the wall clock (not on the engagement), and
#: per-aircraft counters of DDS deliveries (a lockstep state sent again after a late match, a
#: duplicate answer): timing, not the engagement.
WALL_CLOCK_STATS = ("wall_time_s", "real_time_factor", "cpu_time_s")
DELIVERY_COUNTERS = ("resent", "stale")


# --------------------------------------------------------------------------- summary

def _count(events: list[dict], kind: str, key: str = "aircraft") -> dict[str, int]:
    counts: dict[str, int] = {}
    for e in events:
        if e.get("kind") == kind:
            counts[e.get(key, "")] = counts.get(e.get(key, ""), 0) + 1
    return counts


def summarise(events: list[dict], coalitions: dict[str, str],
              progress: dict[str, float] | None = None,
              max_time_s: float | None = None) -> dict[str, Any]:
    """What the event log says about the engagement (``progress``: the simulator's latest
    ``/simulator/stats``, for the figures of a run that ended without an ``end`` event;
    ``max_time_s``: the round's time limit).

    The world decides an outcome (a draw, ``timeout``) when the time limit is reached, and the
    simulator names the end after it (``outcome``): an ``end`` of ``outcome`` whose outcome
    was decided at ``max_time_s`` is reported as ``max_time``, what ended the engagement.

    | key | meaning |
    | --- | --- |
    | outcome | coalition → ``win`` / ``loss`` / ``draw``; ``None`` if undecided |
    | outcome_reason, end_reason | the ``outcome`` event's reason; what ended the engagement (``outcome``, ``max_time``, ``all_down``; the ``end`` event's, ``max_time`` for an outcome decided at the time limit) |
    | status | aircraft → ``alive`` / ``destroyed`` / ``operator error`` / ``out of area`` |
    | kills | aircraft → hits its missiles scored |
    | crashes | aircraft → operator-error crashes (0 / 1) |
    | missiles_fired, misses | aircraft → launches / misses of its missiles |
    | teams | coalition → its ``aircraft``, ``result``, ``kills`` (hits its missiles scored), ``losses`` (its aircraft out of the fight), ``missiles_fired`` |
    | steps, sim_time_s | from the ``end`` event |
    | sim_wall_time_s, real_time_factor | the simulator's wall time from step 0 to the end, sim / wall |
    | simulator_counters | lockstep timeouts, stale / rejected commands ... per aircraft |
    """
    names = list(coalitions)
    outcome = next((e for e in events if e.get("kind") == "outcome"), None)
    end = next((e for e in events if e.get("kind") == "end"), None)
    status = {n: "alive" for n in names}
    if outcome is not None:
        status.update(outcome.get("status", {}))
    else:
        for e in events:
            if e.get("kind") == "hit":
                status[e["target"]] = DESTROYED
            elif e.get("kind") == "crash":
                status[e["aircraft"]] = OPERATOR_ERROR
            elif e.get("kind") == "out_of_area":
                status[e["aircraft"]] = OUT_OF_AREA
    stats = (end or {}).get("stats") or dict(progress or {})
    end_reason = (end or {}).get("reason", "")
    if end_reason == "outcome" and outcome is not None and max_time_s is not None \
            and float(outcome.get("time_s", -math.inf)) >= float(max_time_s) - 1e-6:
        end_reason = "max_time"
    hits, crashes = _count(events, "hit"), _count(events, "crash")
    launches, misses = _count(events, "launch"), _count(events, "miss")
    result = outcome.get("result") if outcome else None
    teams = {}
    for side in sorted(set(coalitions.values()), key=lambda c: c != "red"):
        members = [n for n in names if coalitions[n] == side]
        teams[side] = {"aircraft": members, "result": (result or {}).get(side),
                       "kills": sum(hits.get(n, 0) for n in members),
                       "losses": sum(status[n] != "alive" for n in members),
                       "missiles_fired": sum(launches.get(n, 0) for n in members)}
    return {
        "outcome": outcome.get("result") if outcome else None,
        "outcome_reason": outcome.get("reason", "") if outcome else "",
        "end_reason": end_reason,
        "status": status,
        "coalition": dict(coalitions),
        "kills": {n: hits.get(n, 0) for n in names},
        "crashes": {n: crashes.get(n, 0) for n in names},
        "missiles_fired": {n: launches.get(n, 0) for n in names},
        "misses": {n: misses.get(n, 0) for n in names},
        "teams": teams,
        "steps": int(stats.get("steps", 0)),
        "sim_time_s": float(stats.get("sim_time_s", (end or {}).get("time_s", 0.0))),
        "sim_wall_time_s": float(stats.get("wall_time_s", math.nan)),
        "real_time_factor": float(stats.get("real_time_factor", math.nan)),
        "simulator_counters": {k: v for k, v in stats.items() if "/" in k},
    }


def deterministic_events(events: list[dict]) -> list[dict]:
    """The event log without its wall-clock fields (:data:`WALL_CLOCK_STATS` and
    :data:`DELIVERY_COUNTERS` of ``end``) and without each event's ``round`` (the id of the
    run, new every time): what two lockstep runs with the same seed must agree on (lockstep
    timeouts, rejected and clamped commands stay: they change the flight)."""
    out = []
    for e in events:
        e = json.loads(json.dumps(e))
        e.pop("round", None)
        stats = e.get("stats")
        if isinstance(stats, dict):
            e["stats"] = {k: v for k, v in stats.items() if k not in WALL_CLOCK_STATS
                          and k.rsplit("/", 1)[-1] not in DELIVERY_COUNTERS}
        out.append(e)
    return out


def table5(summaries: list[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """Per side (coalition) over the rounds, as the paper's Table 5 (plus outcomes).

    Columns: seat, wins / draws / losses, operator-error crashes per round, engagement losses
    (destroyed by a missile) per round, kills per round, missiles per round, out of area.
    """
    header = ["side", "seat", "rounds", "wins", "draws", "losses",
              "operator errors / round", "engagement losses / round", "kills / round",
              "missiles / round", "out of area / round"]
    rows = []
    sides: dict[str, list[str]] = {}
    for s in summaries:
        for name, side in s["coalition"].items():
            if name not in sides.setdefault(side, []):
                sides[side].append(name)
    n = max(len(summaries), 1)
    for side, names in sorted(sides.items(), key=lambda kv: kv[0] != "red"):
        def total(key: str, names: list[str] = names) -> float:
            return sum(s[key].get(a, 0) for s in summaries for a in names)

        def per_status(st: str, names: list[str] = names) -> float:
            return sum(s["status"].get(a) == st for s in summaries for a in names)

        results = [(s.get("outcome") or {}).get(side, "") for s in summaries]
        seat = sorted({s.get("seats", {}).get(a, "?") for s in summaries for a in names})
        rows.append([side, "/".join(seat), str(len(summaries)), str(results.count("win")),
                     str(results.count("draw")), str(results.count("loss")),
                     f"{per_status(OPERATOR_ERROR) / n:.2f}", f"{per_status(DESTROYED) / n:.2f}",
                     f"{total('kills') / n:.2f}", f"{total('missiles_fired') / n:.2f}",
                     f"{per_status(OUT_OF_AREA) / n:.2f}"])
    return header, rows


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows]) + "\n"


def summary_text(s: dict[str, Any]) -> str:
    """The few lines ``bvr-engage`` prints at the end of a round."""
    def per(key: str) -> str:
        return ", ".join(f"{n} {v}" for n, v in s[key].items())

    seats = ", ".join(f"{n} ({seat})" for n, seat in s.get("seats", {}).items())
    outcome = ", ".join(f"{side} {r}" for side, r in (s["outcome"] or {}).items()) or "undecided"
    reason = s["outcome_reason"] or s["end_reason"]
    end = f"; end: {s['end_reason']}" if s["end_reason"] else ""
    lines = [f"{seats}; seed {s.get('seed')}, {s.get('mode')}",
             f"outcome: {outcome} ({reason}){end}",
             (f"kills: {per('kills')} | crashes: {per('crashes')} | "
              f"missiles fired: {per('missiles_fired')}"),
             *(["teams: " + "; ".join(
                 f"{side} {t['result'] or 'undecided'}: kills {t['kills']}, losses "
                 f"{t['losses']}, missiles {t['missiles_fired']}"
                 for side, t in s["teams"].items())]
               if any(len(t["aircraft"]) > 1 for t in s.get("teams", {}).values()) else []),
             (f"sim {s['sim_time_s']:.1f} s in {s['sim_wall_time_s']:.2f} s wall "
              f"(x{s['real_time_factor']:.1f} real time); start-up {s['startup_s']:.1f} s; "
              f"round {s['total_wall_time_s']:.1f} s; graph peak RSS "
              f"{s['graph_peak_rss_mb']:.0f} MiB")]
    # The counters that mean the graph flew something else than it was asked to.
    odd = [f"{k} {v:g} (simulator)" for k, v in (s.get("simulator_counters") or {}).items()
           if v and k.rsplit("/", 1)[-1] not in DELIVERY_COUNTERS]
    odd += [f"{ac}/{k} {v} (actor)" for ac, c in (s.get("actor_counters") or {}).items()
            for k, v in c.items() if v]
    if odd:
        lines.append(f"counters: {', '.join(odd)}")
    if s.get("bag"):
        lines.append(f"bag: {s['bag']}")
    unwritten = (s.get("write_errors") or {}).get(s["summary_path"])
    lines.append(f"summary: {s['summary_path']}" if unwritten is None
                 else f"summary: not written ({unwritten}); printed below as JSON")
    return "\n".join(lines)


def _jsonable(o: Any) -> Any:
    return o.item() if hasattr(o, "item") else str(o)
