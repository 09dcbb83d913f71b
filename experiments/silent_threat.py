"""What the AI cannot see in a parent key: an opponent missile already in the air, still silent.

The policy teacher found the far co-altitude key
(``Z|Z|Z|L|N|Y|N|Y|N|Y``) decided best by a different maneuver against different opponents
(docs/tactics.md). This script measures one candidate reason, in the in-process runner: for
each opponent, flown against the shipped AI on tournament geometries (both colours), how much
of the AI's time in a key has an opponent missile in flight at the AI, and how much of that
missile time the AI's missile-warning receiver hears (W: an active seeker in range; a missile
in its datalink midcourse is silent, ``sensors`` module docstring). The AI's parents are
computed from its own sensors, so a missile it does not hear is not in any of them.

    .venv/bin/python experiments/silent_threat.py --seed 800 --games 15 --workers 2 \
        --opponents expert,aggressive,self,NETWORK.bif,...

``self`` is the shipped network in the other seat. Prints one table per key (``--keys``, by
default the far co-altitude key and every key the AI spent more than 2 % of its time in), and
the share over all of the AI's time with a track and no warning.
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing

from bvr_nodes.analysis import tournament
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.fuzzy import hard_states
from bvr_nodes.core.simulation.runner import TacticalPilot, run_engagement
from bvr_nodes.paths import share_path
from bvr_nodes.training.teacher_table import parent_key, teacher_key

FAR_CO_ALTITUDE = "Z|Z|Z|L|N|Y|N|Y|N|Y"


class ThreatLog:
    """Wraps the AI's pilot: per parent key, seconds flown, with an opponent missile at it in
    flight (``threat_s``) and with that missile's seeker heard (``heard_s``)."""

    def __init__(self, pilot: TacticalPilot) -> None:
        self.pilot = pilot
        self.time_s: dict[str, float] = collections.defaultdict(float)
        self.threat_s: dict[str, float] = collections.defaultdict(float)
        self.heard_s: dict[str, float] = collections.defaultdict(float)
        self._last_t: float | None = None

    def reset(self) -> None:
        self.pilot.reset()
        self._last_t = None

    def step(self, state, world, name, stamp_ns):
        out = self.pilot.step(state, world, name, stamp_ns)
        t = out.situation.time_s
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        key = parent_key(teacher_key(hard_states(out.situation), False))
        at_me = [m for m in world.missiles if m.target == name and m.owner != name]
        self.time_s[key] += dt
        if at_me:
            self.threat_s[key] += dt
            if out.situation.w_missile_warning:
                self.heard_s[key] += dt
        return out


def _tracked_unwarned(key: str) -> bool:
    """A parent key with a radar track and no missile warning (S = Y, W = N)."""
    states = dict(zip(fuzzy.VARIABLES, key.split("|")))
    return states["S"] == fuzzy.YES and states["W"] == fuzzy.NO


def fly(job: tuple[str, int, str]) -> tuple[str, dict, dict, dict]:
    opponent, seed, ai = job
    base = load_scenario(share_path("config", "scenario_default.yaml"))
    settings = tournament.Settings(base, 600.0, disengage_when_empty=True)
    scenario, _ = tournament.round_start(seed, settings)
    other = "blue" if ai == "red" else "red"
    seat = "bayes" if opponent == "self" else opponent
    log = ThreatLog(tournament.make_pilot("bayes", scenario, settings))
    run_engagement(scenario, {ai: log, other: tournament.make_pilot(seat, scenario, settings)})
    return opponent, dict(log.time_s), dict(log.threat_s), dict(log.heard_s)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--opponents", default="expert,aggressive,self")
    p.add_argument("--seed", type=int, default=800, help="first geometry seed")
    p.add_argument("--games", type=int, default=15, help="geometries per opponent (×2 colours)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--keys", default="", help="comma-separated parent keys to tabulate")
    args = p.parse_args()
    opponents = args.opponents.split(",")
    jobs = [(o, args.seed + g, ai) for o in opponents for g in range(args.games)
            for ai in ("red", "blue")]
    total = {o: [collections.Counter(), collections.Counter(), collections.Counter()]
             for o in opponents}
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        for opponent, t, th, hd in pool.imap_unordered(fly, jobs):
            for acc, part in zip(total[opponent], (t, th, hd)):
                acc.update(part)
    everything = collections.Counter()
    for o in opponents:
        everything.update(total[o][0])
    grand = sum(everything.values())
    keys = [k for k in args.keys.split(",") if k] or [FAR_CO_ALTITUDE] + [
        k for k, s in everything.most_common() if s > 0.02 * grand and k != FAR_CO_ALTITUDE]
    print(f"{len(jobs)} rounds, seeds {args.seed}-{args.seed + args.games - 1}, both colours\n")
    for key in keys:
        print(f"key {key}: s in key / s with an opponent missile at the AI (share)")
        for o in opponents:
            t, th = total[o][0][key], total[o][1][key]
            print(f"  {o:45s} {t:8.0f} s  {th:7.0f} s ({th / t if t else float('nan'):5.1%})")
        print()
    print("every key with a track and no warning (S = Y, W = N):")
    for o in opponents:
        t = sum(v for k, v in total[o][0].items() if _tracked_unwarned(k))
        th = sum(v for k, v in total[o][1].items() if _tracked_unwarned(k))
        print(f"  {o:45s} {t:8.0f} s  {th:7.0f} s ({th / t if t else float('nan'):5.1%}) silent")
    print("\nall of the AI's time with an opponent missile at it: s, and the share heard (W = Y):")
    for o in opponents:
        th, hd = sum(total[o][1].values()), sum(total[o][2].values())
        print(f"  {o:45s} {th:8.0f} s  heard {hd / th if th else float('nan'):5.1%}")


if __name__ == "__main__":
    main()
