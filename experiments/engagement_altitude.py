"""Altitude tracking in full engagements (issue 10): mean |altitude − setpoint| over the steps
where the setpoint altitude has been constant for at least 30 s, per aircraft and overall.

    .venv/bin/python experiments/engagement_altitude.py [actor.pt] [--rounds 20]

Flies the default scenario and ``--rounds`` random-geometry rounds (seeds 0..N-1) of the AI
(``bayes``) against the ``expert`` in the in-process runner (bit for bit the graph's
engagement, ``test/test_parity.py``) with the given actor on both aircraft.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from bvr_nodes.analysis.tournament import Settings, make_pilot
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.simulation.geometry import random_scenario
from bvr_nodes.core.simulation.runner import run_engagement
from bvr_nodes.models import default_actor_path
from bvr_nodes.paths import share_path

HOLD_S = 30.0


def tracking_errors(trace, name: str) -> list[float]:
    """|altitude − setpoint| at the steps whose setpoint altitude is ≥ 30 s unchanged."""
    out, since, last = [], None, None
    for rec in trace:
        sp = rec.setpoints.get(name)
        if sp is None:
            continue
        if last is None or abs(sp.altitude_m - last) > 1e-6:
            since, last = rec.time_s, sp.altitude_m
        if rec.time_s - since >= HOLD_S:
            out.append(abs(rec.states[name].altitude_m - sp.altitude_m))
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("actor", nargs="?", default=default_actor_path())
    p.add_argument("--rounds", type=int, default=20)
    args = p.parse_args()
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    settings = Settings(base=base, max_time_s=base.max_time_s, actor_model=args.actor)
    rows = []
    for label, scenario in [("default", base)] + [
            (f"random {s}", random_scenario(base, s)[0]) for s in range(args.rounds)]:
        pilots = {"red": make_pilot("bayes", scenario, settings),
                  "blue": make_pilot("expert", scenario, settings)}
        res = run_engagement(scenario, pilots, record=True)
        errs = {n: tracking_errors(res.trace, n) for n in ("red", "blue")}
        rows.append({"round": label, "steps": len(res.trace),
                     **{f"{n}_mean_m": float(np.mean(e)) if e else math.nan
                        for n, e in errs.items()},
                     "samples": sum(len(e) for e in errs.values()), "all": errs})
        print(f"{label:10s} steps {len(res.trace):5d}  red {rows[-1]['red_mean_m']:7.1f} m  "
              f"blue {rows[-1]['blue_mean_m']:7.1f} m")
    allv = [x for r in rows for e in r["all"].values() for x in e]
    print(json.dumps({"actor": args.actor, "rounds": len(rows), "samples": len(allv),
                      "mean_abs_altitude_error_m": float(np.mean(allv)),
                      "p90_m": float(np.percentile(allv, 90))}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
