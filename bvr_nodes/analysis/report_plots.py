"""The figures of ``bvr-report``: tracks, flight against setpoints, the tactic posterior."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from bvr_nodes.analysis.bag_reader import GATE_DEFAULTS, Engagement, flown_maneuvers
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES

COLOURS = {"red": "tab:red", "blue": "tab:blue"}
MANEUVER_COLOURS = ("tab:orange", "tab:green", "tab:red", "tab:purple", "tab:cyan", "tab:brown")
#: Events drawn on the time plots and the tracks: kind -> (marker, label).
EVENT_MARKS = {"launch": ("^", "launch"), "hit": ("*", "hit"), "miss": ("o", "miss"),
               "crash": ("X", "crash"), "out_of_area": ("s", "out of area")}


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
