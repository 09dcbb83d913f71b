"""``bvr-eval-actor``: seeded evaluation of actors and the PID baseline.

Metrics (all over the same fixed, seeded case set; a case = initial condition + one target):

| metric | definition |
| --- | --- |
| success | no crash and ``|Δψ| ≤ 10°`` at the end of the 250-step PHP window |
| crash | any limit of :class:`~bvr_nodes.training.env.EnvConfig` violated in the window |
| settle steps | first step after which ``|Δψ(t)| / |Δψ(0)| ≤ 0.1`` holds to the end (Fig. 11) |
| settle 90° | mean settle steps over the cases with ``80° ≤ |Δψ(0)| ≤ 100°`` |
| altitude / speed error | mean ``|ΔH|``, ``|ΔV|`` over the last 50 steps of the window |
| rolls in level flight | Table 4 col. 1: rolls past 30° that start after the turn has rolled out (``|Δψ| < 5°`` and ``|φ| ≤ 30°``; :func:`rolls_in_level_flight`), per case |
| roll in high-curvature turns | Table 4 col. 2: mean ``|φ|`` (rad) while ``|Δψ| > 30°`` in cases with ``|Δψ(0)| > 90°`` |
| altitude steps | level at 6000 m and 280 m/s, heading held, altitude setpoint −500 / +500 / +1500 m: altitude minus setpoint after 300 steps (m), a hold bias shows as the same sign everywhere |

Experiment 1 (paper 5.2): four waypoints 2/4/6/8 km north of the start on a line, switched every
400 steps, 3000 steps at 20,000 ft and 300 m/s, start heading east. Pursuit (Fig. 10): a PID-flown
target flies a triangle; the actor steers at the bearing to it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass

import numpy as np
import torch

from bvr_nodes.core.common import frames
from bvr_nodes.core.flight.aircraft import Aircraft, AircraftState, InitialConditions
from bvr_nodes.core.flight.observation import heading_error_rad
from bvr_nodes.core.flight.pid import PidAutopilot
from bvr_nodes.core.flight.policy import ActorController, metadata_path
from bvr_nodes.core.simulation.world import limit_violation
from bvr_nodes.training.env import EnvConfig

WINDOW_STEPS = 250
SUCCESS_TOL_RAD = math.radians(10.0)
LIMITS = EnvConfig().limits
MIN_AIRSPEED_MPS = EnvConfig().min_airspeed_mps


@dataclass(frozen=True)
class Case:
    """One evaluation case: start state and a target."""

    ic: InitialConditions
    heading_rad: float
    altitude_m: float
    speed_mps: float
    row: float


def make_cases(n: int = 200, seed: int = 2025) -> list[Case]:
    """The fixed case set: headings changes spread uniformly over ±180°."""
    rng = np.random.default_rng(seed)
    cases = []
    for i in range(n):
        h0 = float(rng.uniform(0, 2 * math.pi))
        alt0 = float(rng.uniform(3000, 10000))
        dpsi = -math.pi + (i + 0.5) * 2 * math.pi / n  # even coverage, including ±90° and ±180°
        cases.append(Case(
            InitialConditions(30.0, 120.0, alt0, h0, float(rng.uniform(200, 340))),
            (h0 + dpsi) % (2 * math.pi),
            float(np.clip(alt0 + rng.uniform(-1500, 1500), 2000, 11000)),
            float(rng.uniform(200, 380)),
            float(rng.uniform(0, 1))))
    return cases


def _crashed(s: AircraftState) -> str | None:
    reason = limit_violation(s, LIMITS)
    if reason is None and s.airspeed_mps < MIN_AIRSPEED_MPS:
        reason = "airspeed below minimum"
    return reason


def run_case(controller, aircraft: Aircraft, case: Case) -> dict:
    """Fly one case for a PHP window; return the trace-derived figures."""
    s = aircraft.reset(case.ic)
    controller.reset()
    err0 = abs(heading_error_rad(case.heading_rad, s.heading_rad))
    errs, rolls, dh, dv = [], [], [], []
    crash = None
    for _ in range(WINDOW_STEPS):
        s = aircraft.step(controller.act(s, case.heading_rad, case.altitude_m, case.speed_mps,
                                         case.row))
        crash = _crashed(s)
        if crash:
            break
        errs.append(abs(heading_error_rad(case.heading_rad, s.heading_rad)))
        rolls.append(abs(s.roll_rad))
        dh.append(abs(case.altitude_m - s.altitude_m))
        dv.append(abs(case.speed_mps - s.airspeed_mps))
    out = {"err0_rad": err0, "crash": crash is not None, "crash_reason": crash}
    if crash:
        out.update(success=False, settle=None, rolls_level=0, roll_turn=[])
        return out
    e = np.array(errs)
    norm = e / max(err0, 1e-6)
    settle = settle_step(norm)
    out["settle"] = settle if settle < len(e) else None
    out["success"] = bool(e[-1] <= SUCCESS_TOL_RAD)
    out["altitude_error_m"] = float(np.mean(dh[-50:]))
    out["speed_error_mps"] = float(np.mean(dv[-50:]))
    r = np.array(rolls)
    out["rolls_level"] = rolls_in_level_flight(e, r)
    out["roll_turn"] = list(r[e > math.radians(30.0)]) if err0 > math.pi / 2 else []
    return out


def settle_step(normalized_error: np.ndarray) -> int:
    """Fig 11's settle: the first step after which |Δψ(t)|/|Δψ(0)| ≤ 0.1 holds to the end of
    the window (the window's length when it never does)."""
    above = np.nonzero(normalized_error > 0.1)[0]
    return int(above[-1] + 1) if len(above) else 0


def rolls_in_level_flight(heading_error_rad: np.ndarray, roll_rad: np.ndarray) -> int:
    """Table 4's "rolls during level flight": rolls past 30° that *start* in level flight.

    Level flight begins at the first step with |Δψ| < 5° and |φ| ≤ 30°: the bank still held
    while the heading comes within 5° is the turn rolling out, not a roll (counting it would make every
    turn that ends steep count one roll).
    """
    level = np.nonzero((heading_error_rad < math.radians(5.0))
                       & (np.abs(roll_rad) <= math.radians(30.0)))[0]
    if not len(level):
        return 0
    banked = np.abs(roll_rad[level[0]:]) > math.radians(30.0)
    return int(np.sum(banked[1:] & ~banked[:-1]))


def _mean_or_none(values: list) -> float | None:
    return float(np.mean(values)) if values else None


def evaluate(controller, cases: list[Case]) -> dict:
    aircraft = Aircraft()
    res = [run_case(controller, aircraft, c) for c in cases]
    settle90 = [r["settle"] for r in res if math.radians(80) <= r["err0_rad"] <= math.radians(100)
                and r["settle"] is not None]
    ok = [r for r in res if not r["crash"]]
    roll_turn = [x for r in res for x in r["roll_turn"]]
    return {
        "cases": len(res),
        "success_rate": float(np.mean([r["success"] for r in res])),
        "crash_rate": float(np.mean([r["crash"] for r in res])),
        "settle_steps_mean": _mean_or_none([r["settle"] for r in ok if r["settle"] is not None]),
        "settle_90deg_steps": float(np.mean(settle90)) if settle90 else None,
        "altitude_error_m": float(np.mean([r["altitude_error_m"] for r in ok])) if ok else None,
        "speed_error_mps": float(np.mean([r["speed_error_mps"] for r in ok])) if ok else None,
        "rolls_level_flight": float(np.mean([r["rolls_level"] for r in res])),
        "roll_high_curvature_rad": float(np.mean(roll_turn)) if roll_turn else None,
        "crash_reasons": sorted({r["crash_reason"] for r in res if r["crash_reason"]}),
    }


def experiment1(controller, row: float = 0.5) -> dict:
    """Waypoints 2/4/6/8 km north, 400-step switches, 3000 steps; returns the track."""
    ac = Aircraft()
    s = ac.reset(InitialConditions(30.0, 120.0, 20000 * frames.FT_TO_M, math.pi / 2, 300.0))
    controller.reset()
    wps = [(0.0, 2000.0 * k) for k in (1, 2, 3, 4)]
    track, min_dist = [], [math.inf] * 4
    alt_sp = 20000 * frames.FT_TO_M
    for t in range(3000):
        k = min(t // 400, 3)
        de, dn = wps[k][0] - s.east_m, wps[k][1] - s.north_m
        min_dist[k] = min(min_dist[k], math.hypot(de, dn))
        s = ac.step(controller.act(s, frames.bearing_of_enu_vector(de, dn), alt_sp, 300.0, row))
        track.append((s.east_m, s.north_m, s.altitude_m, s.roll_rad, s.airspeed_mps))
        if _crashed(s):
            break
    tr = np.array(track)
    return {"track": track, "waypoints": wps, "min_distance_m": min_dist,
            "crashed": bool(_crashed(s)), "steps": len(track),
            "mean_altitude_error_m": float(np.mean(np.abs(tr[:, 2] - alt_sp))),
            "min_altitude_m": float(np.min(tr[:, 2])),
            "speed_error_mps": float(np.mean(np.abs(tr[:, 4] - 300.0)))}


ORBIT_ALTITUDES_M = (3000.0, 6000.0, 9000.0)


def orbit(controller, altitude_m: float, row: float = 0.5, steps: int = 600,
          speed_mps: float = 280.0) -> dict:
    """A sustained maximum-rate turn: the heading setpoint stays 90° right of the nose.

    Returns the altitude lost (start minus lowest altitude, m), the mean |altitude error| and
    whether it crashed.
    """
    ac = Aircraft()
    s = ac.reset(InitialConditions(30.0, 120.0, altitude_m, 0.0, speed_mps))
    controller.reset()
    alts = []
    for _ in range(steps):
        s = ac.step(controller.act(s, (s.heading_rad + math.pi / 2) % (2 * math.pi), altitude_m,
                                   speed_mps, row))
        alts.append(s.altitude_m)
        if _crashed(s):
            break
    a = np.array(alts)
    return {"altitude_loss_m": float(max(altitude_m - a.min(), 0.0)),
            "mean_altitude_error_m": float(np.mean(np.abs(a - altitude_m))),
            "crashed": bool(_crashed(s))}


ALTITUDE_STEPS_M = (-500.0, 500.0, 1500.0)


def altitude_steps(controller, row: float = 0.5, steps: int = 300) -> list[float]:
    """Altitude minus setpoint after ``steps`` for each step of :data:`ALTITUDE_STEPS_M`."""
    ac, out = Aircraft(), []
    for dh in ALTITUDE_STEPS_M:
        s = ac.reset(InitialConditions(30.0, 120.0, 6000.0, 1.0, 280.0))
        controller.reset()
        for _ in range(steps):
            s = ac.step(controller.act(s, 1.0, 6000.0 + dh, 280.0, row))
        out.append(s.altitude_m - (6000.0 + dh))
    return out


def pursuit(controller, row: float = 0.5, steps: int = 1500) -> dict:
    """The actor chases a PID-flown target flying a triangle (legs of 300 steps)."""
    plane = frames.LocalTangentPlane(math.radians(30.0), math.radians(120.0))
    chaser, target = Aircraft(plane=plane), Aircraft(plane=plane)
    tpid = PidAutopilot()
    alt = 6000.0
    s = chaser.reset(InitialConditions(30.0, 120.0, alt, 0.0, 300.0))
    lat_t = 30.0 + 8000.0 / 111_000.0
    st = target.reset(InitialConditions(lat_t, 120.0, alt, math.pi / 2, 250.0))
    controller.reset()
    track_c, track_t, dist = [], [], []
    for t in range(steps):
        leg_heading = (math.pi / 2 + (t // 300) * 2 * math.pi / 3) % (2 * math.pi)
        st = target.step(tpid.act(st, leg_heading, alt, 250.0))
        de, dn = st.east_m - s.east_m, st.north_m - s.north_m
        s = chaser.step(controller.act(s, frames.bearing_of_enu_vector(de, dn), st.altitude_m,
                             300.0, row))
        track_c.append((s.east_m, s.north_m))
        track_t.append((st.east_m, st.north_m))
        dist.append(math.hypot(de, dn))
        if _crashed(s):
            break
    return {"chaser": track_c, "target": track_t, "distance_m": dist,
            "mean_distance_m": float(np.mean(dist)), "final_distance_m": dist[-1]}


LEVEL_TURNS_DEG = (-90.0, 90.0)


def level_turns(controller, rows: tuple[float, ...] = (0.0, 0.5, 1.0)) -> dict:
    """Fig 11's setting: 90° heading changes at the waypoint task's 20,000 ft and 300 m/s, the
    altitude and speed setpoints held; settle step as in :func:`run_case` (the first step after
    which |Δψ(t)|/|Δψ(0)| ≤ 0.1 to the end of the window). ``normalized_error`` is Fig 11's
    curve: |Δψ(t)|/|Δψ(0)| per step, the mean over the turns."""
    ac, settles, traces, crashed = Aircraft(), [], [], False
    alt = 20000 * frames.FT_TO_M
    for row in rows:
        for turn in LEVEL_TURNS_DEG:
            s = ac.reset(InitialConditions(30.0, 120.0, alt, 1.0, 300.0))
            controller.reset()
            target = (1.0 + math.radians(turn)) % (2 * math.pi)
            err = []
            for _ in range(WINDOW_STEPS):
                s = ac.step(controller.act(s, target, alt, 300.0, row))
                crashed |= _crashed(s) is not None
                err.append(abs(heading_error_rad(target, s.heading_rad)))
            norm = np.array(err) / math.radians(abs(turn))
            traces.append(norm)
            settles.append(settle_step(norm))
    return {"settle_steps": settles, "settle_steps_mean": float(np.mean(settles)),
            "crashed": crashed,
            "normalized_error": [round(float(x), 4) for x in np.mean(traces, axis=0)]}


#: The targets of :func:`flight_checks` (issue 10).
CHECK_TARGETS = {"experiment1_mean_altitude_error_m": 150.0, "experiment1_min_altitude_m": 3000.0,
                 "orbit_altitude_loss_m": 150.0, "altitude_step_offset_m": 60.0,
                 "level_turn_settle_steps": 40.0}


def flight_checks(controller) -> dict:
    """Experiment 1 at ROW 0 / 0.5 / 1, the orbits and the altitude steps, against
    :data:`CHECK_TARGETS`; ``passed`` is True only when every figure meets its target and
    nothing crashed.

    | figure | definition | target |
    | --- | --- | --- |
    | experiment1 | all 3000 steps; mean |altitude − 6096 m|; lowest altitude; closest approach to each waypoint | no crash, ≤ 150 m, ≥ 3 km, waypoints 2–4 ≤ 300 m, waypoint 1 ≤ 1 km |
    | orbit | 600 steps with the heading setpoint 90° right of the nose at 3 / 6 / 9 km: altitude lost | ≤ 150 m |
    | altitude steps | level flight, setpoint −500 / +500 / +1500 m: offset after 300 steps | ≤ 60 m |
    | level turns | Fig 11's setting (:func:`level_turns`): 90° left and right at ROW 0 / 0.5 / 1, mean settle | ≤ 40 steps |
    """
    out: dict = {"experiment1": {}, "orbit": {}}
    ok = True
    for row in (0.0, 0.5, 1.0):
        e = experiment1(controller, row)
        wp = e["min_distance_m"]
        fig = {"steps": e["steps"], "crashed": e["crashed"],
               "mean_altitude_error_m": e["mean_altitude_error_m"],
               "min_altitude_m": e["min_altitude_m"], "speed_error_mps": e["speed_error_mps"],
               "min_distance_m": wp}
        fig["passed"] = bool(
            not e["crashed"] and e["steps"] == 3000
            and e["mean_altitude_error_m"] <= CHECK_TARGETS["experiment1_mean_altitude_error_m"]
            and e["min_altitude_m"] >= CHECK_TARGETS["experiment1_min_altitude_m"]
            and wp[0] <= 1000.0 and max(wp[1:]) <= 300.0)
        ok &= fig["passed"]
        out["experiment1"][f"row_{row:g}"] = fig
    for alt in ORBIT_ALTITUDES_M:
        o = orbit(controller, alt)
        o["passed"] = bool(not o["crashed"]
                           and o["altitude_loss_m"] <= CHECK_TARGETS["orbit_altitude_loss_m"])
        ok &= o["passed"]
        out["orbit"][f"{alt:.0f}_m"] = o
    steps = altitude_steps(controller)
    out["altitude_steps_m"] = steps
    ok &= all(abs(x) <= CHECK_TARGETS["altitude_step_offset_m"] for x in steps)
    turns = level_turns(controller)
    turns["passed"] = bool(not turns["crashed"] and turns["settle_steps_mean"]
                           <= CHECK_TARGETS["level_turn_settle_steps"])
    ok &= turns["passed"]
    out["level_turns"] = turns
    out["passed"] = bool(ok)
    return out


def plot(name: str, exp1: dict, pe: dict, out_dir: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    tr = np.array(exp1["track"])
    ax[0].plot(tr[:, 0] / 1000, tr[:, 1] / 1000, lw=1, label="track")
    w = np.array(exp1["waypoints"])
    ax[0].scatter(w[:, 0] / 1000, w[:, 1] / 1000, c="r", marker="x", label="waypoints")
    ax[0].set(xlabel="east (km)", ylabel="north (km)", title=f"{name}: experiment 1")
    ax[0].axis("equal")
    ax[0].legend()
    ax[1].plot(np.arange(len(tr)) * 0.2, np.degrees(tr[:, 3]), lw=0.8)
    ax[1].set(xlabel="time (s)", ylabel="roll (deg)", title="roll angle")
    fig.tight_layout()
    p = os.path.join(out_dir, f"{name}_experiment1.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    fig, ax = plt.subplots(figsize=(6, 5))
    c, t = np.array(pe["chaser"]), np.array(pe["target"])
    ax.plot(t[:, 0] / 1000, t[:, 1] / 1000, "r", lw=1, label="target (PID, triangle)")
    ax.plot(c[:, 0] / 1000, c[:, 1] / 1000, "b", lw=1, label=f"{name}")
    ax.set(xlabel="east (km)", ylabel="north (km)", title=f"pursuit, mean range "
           f"{pe['mean_distance_m'] / 1000:.1f} km")
    ax.axis("equal")
    ax.legend()
    p = os.path.join(out_dir, f"{name}_pursuit.png")
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


def _store_evaluation(model: str, figures: dict, args: argparse.Namespace) -> None:
    meta_path = metadata_path(model)
    meta = {}
    if os.path.isfile(meta_path):
        with open(meta_path, encoding="utf-8") as fh:
            meta = json.load(fh)
    meta["evaluation"] = {
        "command": f"bvr-eval-actor {model} --cases {args.cases} --seed {args.seed} "
                   f"--row {args.row}",
        **{k: v for k, v in figures.items() if k != "plots"}}
    with open(meta_path, "w", encoding="utf-8") as fh:
        json.dump(meta, fh, indent=2, sort_keys=True)


def _model_name(m: str) -> str:
    """Name of a model in the results and plot files: the file stem, or the folder of a
    ``<run>/actor.pt``."""
    if m == "pid":
        return "pid"
    if os.path.basename(m) == "actor.pt":
        return os.path.basename(os.path.dirname(m))
    return os.path.splitext(os.path.basename(m))[0]


def _load_controllers(models: list[str]) -> list[tuple[str, str, object]]:
    """(model argument, name, controller) of every model, all loaded before anything runs or is
    written: a missing or corrupt last model must not cost the evaluation of the others, nor
    leave an empty ``--out``. Raises :class:`ModelLoadError`."""
    return [(m, _model_name(m), PidAutopilot() if m == "pid" else ActorController.from_file(m))
            for m in models]


def _prepare_out(out: str) -> None:
    """Create ``--out`` and prove it writable (a file made and removed there), so an unwritable
    folder fails at once instead of after minutes of evaluation (``os.access`` would not do:
    it says yes to root everywhere). Raises ``OSError``."""
    import tempfile

    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryFile(dir=out):
        pass


def _fail(message: str, code: int = 2) -> int:
    """Print one line ``bvr-eval-actor: <message>`` on stderr; returns the exit status."""
    print(f"bvr-eval-actor: {' '.join(message.split())}", file=sys.stderr)
    return code


def _os_reason(exc: OSError) -> str:
    """``<path>: <reason>`` of an ``OSError`` (its ``str`` repeats the errno)."""
    return f"{exc.filename}: {exc.strerror}" if exc.filename and exc.strerror else str(exc)


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-eval-actor``: 0 when evaluated, 2 on a bad model or ``--out`` (one
    line on stderr, nothing written), 1 when writing a result fails mid-way."""
    from bvr_nodes.core.flight.policy import (
        ModelLoadError,  # here: the module head is not this CLI's
    )

    parser = argparse.ArgumentParser(prog="bvr-eval-actor", description=__doc__.split("\n")[0])
    parser.add_argument("models", nargs="*", help="actor .pt files (name = file stem); 'pid' for "
                        "the baseline")
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--seed", type=int, default=2025)
    parser.add_argument("--out", default="out/eval")
    parser.add_argument("--row", type=float, default=0.5, help="ROW given to ROW-observing actors")
    parser.add_argument("--write-metadata", action="store_true",
                        help="store the figures under 'evaluation' in each model's .json")
    args = parser.parse_args(argv)
    if args.cases < 1:
        parser.error("--cases must be at least 1")
    torch.set_num_threads(1)  # a small MLP per step: more threads only add contention
    try:
        controllers = _load_controllers(args.models or ["pid"])
    except ModelLoadError as exc:
        return _fail(str(exc))
    try:
        _prepare_out(args.out)
    except FileExistsError:
        return _fail(f"--out: {args.out} exists and is not a folder")
    except OSError as exc:
        return _fail(f"--out: cannot write to {_os_reason(exc)}")
    cases = make_cases(args.cases, args.seed)
    results = {}
    try:
        for m, name, ctrl in controllers:
            r = evaluate(ctrl, cases)
            e1, pe = experiment1(ctrl, args.row), pursuit(ctrl, args.row)
            r["experiment1_min_distance_m"] = e1["min_distance_m"]
            r["experiment1_crashed"] = e1["crashed"]
            r["pursuit_mean_distance_m"] = pe["mean_distance_m"]
            r["altitude_step_offsets_m"] = altitude_steps(ctrl, args.row)
            r["flight_checks"] = flight_checks(ctrl)
            r["plots"] = plot(name, e1, pe, args.out)
            results[name] = r
            if args.write_metadata and m != "pid":
                _store_evaluation(m, r, args)
            print(json.dumps({name: {k: v for k, v in r.items() if k != "plots"}}, indent=1))
        with open(os.path.join(args.out, "evaluation.json"), "w", encoding="utf-8") as fh:
            json.dump(results, fh, indent=2)
    except OSError as exc:  # a disk filling up, a metadata file made read-only meanwhile
        return _fail(f"cannot write {_os_reason(exc)}", 1)
    return 0

if __name__ == "__main__":
    sys.exit(main())
