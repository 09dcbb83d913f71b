"""Paired check of policy-teacher candidates on a round set of your choice.

The policy teacher (``experiments.teachers.policy_teacher``) keeps a candidate only if it
passes its selection threshold; this flies named candidates (``KEY=MANEUVER``: the current policy with that parent key decided by
that maneuver) on any geometry seeds, with the run's settings (start network, opponents,
actor, time limit), and prints each one's paired W − L difference per round, overall and per
opponent. The base rounds and every candidate's rounds are cached under ``--out``, as the
teacher caches its own.

    .venv/bin/python -m experiments.policy_candidates runs/policy_teacher_self --seed 700 \\
        'Z|Z|Z|L|N|Y|N|Y|N=directional_attack' 'Z|Z|Z|L|N|Y|N|Y|N=s_maneuver'
    .venv/bin/python -m experiments.policy_candidates runs/policy_teacher_self --seed 800 \\
        'Z|Z|Z|L|N|Y|N|Y|N=s_maneuver' --network runs/s_maneuver/tactics.bif
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.core.tactics.tactic_tables import is_network_file
from bvr_nodes.training import teacher_table as tt
from experiments.teachers import improve_tactics as it
from experiments.teachers import policy_teacher as pt


def _file_tag(path: str) -> str:
    """A network file's path as part of a cache name ('/' → '_', no suffix)."""
    return Path(path).with_suffix("").as_posix().replace("/", "_")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("run", help="a policy teacher --out folder (its summary.json)")
    p.add_argument("candidates", nargs="*", metavar="KEY=MANEUVER")
    p.add_argument("--network", action="append", default=[],
                   help="also fly this network without overrides (self stays on the run's "
                   "start network): does a network fitted to a candidate fly it?")
    p.add_argument("--seed", type=int, required=True, help="first geometry seed of the set")
    p.add_argument("--games", type=int, default=None, help="default: the run's --games")
    p.add_argument("--opponents", default=None,
                   help="comma-separated (default: the run's), e.g. a held-out doctrine or a "
                   "past network's file")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default=None, help="cache folder (default: RUN/candidates)")
    a = p.parse_intermixed_args()
    for cand in a.candidates:
        key, _, maneuver = cand.rpartition("=")
        if len(key.split("|")) not in (len(fuzzy.VARIABLES), len(fuzzy.PAPER_VARIABLES)) \
                or maneuver not in MANEUVER_NAMES:
            p.error(f"candidate {cand!r}: expected the ten hard states (or the paper's nine, "
                    f"for both values of C) joined by '|', '=', and one of "
                    f"{', '.join(MANEUVER_NAMES)}")
    try:
        settings = json.loads((Path(a.run) / "summary.json").read_text())["settings"]
    except (OSError, ValueError, KeyError) as exc:
        p.error(f"{a.run}: not a finished policy teacher run ({exc})")
    games = a.games or settings["games"]
    opponents = a.opponents.split(",") if a.opponents else settings["opponents"]
    tag = "" if opponents == settings["opponents"] else "_".join(
        _file_tag(o) if is_network_file(o) else o for o in opponents) + "_"
    try:
        actor, base_scenario, _flies = it.teacher_inputs(
            settings["start"], opponents, None, settings["actor_model"],
            None if "package default" in settings["scenario"] else settings["scenario"])
    except it.ConfigError as exc:
        p.error(str(exc))
    out = Path(a.out or Path(a.run) / "candidates")
    fly = pt.Search(out, a.workers, None, True).fly
    # The run's own selection / confirmation rounds are read back from its cache.
    own = {settings["seed"]: ("selection_0", 0),
           settings["confirm_seed"]: ("confirmation_0",
                                      2 * settings["games"] * len(settings["opponents"]))}
    name, first = own[a.seed] if (a.seed in own and games == settings["games"]
                                  and opponents == settings["opponents"]) else (
        f"base_{tag}{a.seed}_{games}", 0)
    jobs = pt.round_jobs(first, games, a.seed, opponents, settings["start"], base_scenario,
                         settings["max_time_s"], actor)
    cache = Path(a.run) if name in ("selection_0", "confirmation_0") else out
    base = pt.Search(cache, a.workers, None, True).fly(name, jobs)
    print(f"base, seeds {a.seed}-{a.seed + games - 1}: {pt.record_of(base)}")
    for cand in a.candidates:
        key, _, maneuver = cand.rpartition("=")
        keys = tt.expand_key(key, flagged=False)
        idx = [j for j, r in enumerate(base) if any(pt.met(r, k) for k in keys)]
        safe = cand.replace("|", "").replace("=", "_")
        flown = fly(f"{safe}_{tag}{a.seed}_{games}", pt.with_teacher(
            [jobs[j] for j in idx], dict.fromkeys(keys, maneuver)))
        changed = dict(zip(idx, flown))
        d = pt.paired(base, changed)
        per = [f"{opp} {po.delta:+.3f} ± {po.se:.3f}"
               for opp, po in pt.paired_by_opponent(base, changed).items()]
        print(f"{cand}: Δ {d.delta:+.3f} ± {d.se:.3f} (z {d.z:.2f}; {d.flown} rounds flown "
              f"again of {len(base)}); " + "; ".join(per), flush=True)
        print(f"  its record: {pt.record_of([changed.get(j, r) for j, r in enumerate(base)])}")
    for net in a.network:
        safe = _file_tag(net)
        flown = fly(f"net_{safe}_{tag}{a.seed}_{games}", pt.fitted_jobs(jobs, net, settings["start"]))
        d = pt.paired(base, dict(enumerate(flown)))
        print(f"{net}: {pt.record_of(flown)}; Δ {d.delta:+.3f} ± {d.se:.3f} against the base",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
