"""``bvr-engage``, the console script: its flags, the rounds loop (progress bar, one
:class:`~bvr_nodes.orchestrator.round.Round` each), the exit status, and the rounds' Table 5.

| name | what |
| --- | --- |
| ``parse_args`` | the flags (table in :mod:`bvr_nodes.orchestrator`) |
| ``main`` | the console script (``bvr-engage = bvr_nodes.orchestrator:main``); returns the exit status |
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from types import FrameType

from bvr_nodes.core.common.config import ConfigError, load_scenario
from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.nodes import limits
from bvr_nodes.orchestrator.environment import DOMAIN_RANGE, domain_in_use
from bvr_nodes.orchestrator.graph import (
    RED_SEAT,
    SEATS,
    EngageError,
    EngageOptions,
    Interrupted,
    new_round_id,
)
from bvr_nodes.orchestrator.round import Round
from bvr_nodes.orchestrator.summary import _jsonable, markdown_table, summary_text, table5
from bvr_nodes.orchestrator.supervise import os_error_text, write_atomic
from bvr_nodes.paths import share_path


def _default_out(blue: str, seed: int | None, red: str = RED_SEAT) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"engage__{red}-vs-{blue}__s{'x' if seed is None else seed}__{stamp}"


class _OneLineParser(argparse.ArgumentParser):
    """Bad flags are one line naming the flag and exit status 2 (argparse's usage block
    buries the reason)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: {message} (bvr-engage --help lists the flags)\n")


def _in_range(flag: str, value: float, lo: float, hi: float, what: str,
              low_open: bool = False) -> str:
    """``""`` if ``lo <= value <= hi`` (``lo < value`` with ``low_open``), else the error."""
    ok = math.isfinite(value) and (value > lo if low_open else value >= lo) and value <= hi
    return "" if ok else (f"{flag}: {value:g} is outside {'(' if low_open else '['}{lo:g}, "
                          f"{hi:g}] ({what})")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = _OneLineParser(
        prog="bvr-engage", description="A full BVR 1v1 engagement as a graph of ROS 2 node "
        "processes (lockstep), recorded to a rosbag2 bag and summarised.")
    p.add_argument("--scenario", type=Path, default=None,
                   help="scenario YAML (default: the package's config/scenario_default.yaml)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default: runs/...)")
    p.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's); "
                   "round i uses seed + i")
    p.add_argument("--max-time", type=float, default=None, dest="max_time_s",
                   help="time limit in sim s (default: the scenario's max_time_s)")
    p.add_argument("--fly-on", type=float, default=None, dest="fly_on_s",
                   help="sim s the survivors keep flying after the outcome is decided, the "
                   "outcome standing (rules.fly_on_s; default: the scenario's, 0)")
    p.add_argument("--actor-model", default=default_actor_path(),
                   help="actor state_dict for actor_node (default: shipped php_row.pt); 'pid' "
                   "flies the PID baseline")
    p.add_argument("--network", default=model_path("tactics.bif"),
                   help="tactic network of the bayes seats (default: shipped tactics.bif)")
    p.add_argument("--blue", choices=SEATS, default="expert", help="blue seat (default expert)")
    p.add_argument("--red", choices=SEATS, default=RED_SEAT,
                   help=f"red seat (default {RED_SEAT}, the AI under test)")
    p.add_argument("--rounds", type=int, default=1, help="seeded rounds (default 1)")
    p.add_argument("--no-record", action="store_true", help="no recorder, no bag")
    p.add_argument("--random-geometry", action="store_true",
                   help="start each round in a geometry drawn from its seed (ranges of the "
                   "expert dataset) instead of the scenario's positions; a team scenario's "
                   "formations are placed at the drawn points, each turned with its heading")
    p.add_argument("--live", action="store_true",
                   help="also start the live viewers: Tacview real-time telemetry on "
                   "127.0.0.1:42674 (tacview_node) and Foxglove on ws://localhost:8765 "
                   "(foxglove_node); lockstep is paced at 1x real time unless --pace says")
    p.add_argument("--pace", type=float, default=None,
                   help="lockstep: fly at most this multiple of real time (e.g. 10); "
                   "default: as fast as it goes, 1 with --live")
    p.add_argument("--crew", action="store_true",
                   help="run every AI aircraft's situation, tactics and actor nodes in one "
                   "crew_node process (one Python and torch for all: less memory and CPU "
                   "for 2v2 / 4v4); default: a process per node")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: a "
                   f"free one in {DOMAIN_RANGE[0]}..{DOMAIN_RANGE[1]})")
    p.add_argument("--force-domain", action="store_true",
                   help="use --domain-id even when a participant of this host already holds "
                   "it (another round, a node started by hand); refused without it")
    p.add_argument("--startup-timeout", type=float, default=120.0, dest="startup_timeout_s",
                   help="wall s for the graph to reach step 0 (default 120; at most "
                   f"{limits.STARTUP_TIMEOUT_S[1]:g}, the simulator's limit)")
    p.add_argument("--hang-grace", type=float, default=30.0, dest="hang_grace_s",
                   help="wall s an aircraft may go without answering a lockstep step (a hung "
                   "node) before the round ends naming it (default 30; the first time-out "
                   "is reported at once)")
    args = p.parse_args(argv)
    # Every start-up value against the limits the nodes would apply, before anything starts.
    problems = [
        "" if args.rounds >= 1 else "--rounds: must be at least 1",
        _in_range("--startup-timeout", args.startup_timeout_s, *limits.STARTUP_TIMEOUT_S,
                  "the simulator's startup_timeout_s", low_open=True),
        _in_range("--pace", args.pace, *limits.PACE, "the simulator's pace")
        if args.pace is not None else "",
        _in_range("--hang-grace", args.hang_grace_s, 0.0, 86400.0, "wall s", low_open=True),
        "" if args.domain_id is None or 0 <= args.domain_id <= 232
        else f"--domain-id: {args.domain_id} is outside 0..232 (Fast DDS's port mapping)",
        "" if args.seed is None or 0 <= args.seed <= limits.SEED[1] - args.rounds + 1
        else f"--seed: {args.seed} is outside 0..{limits.SEED[1] - args.rounds + 1} "
             f"(the scenario's seed range, for {args.rounds} round(s))",
    ]
    problem = next((x for x in problems if x), "")
    if problem:
        p.error(problem)
    return args


def _refuse(message: str) -> None:
    """Bad input: one line on stderr (nothing has started, nothing is written)."""
    print(f"bvr-engage: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Console script ``bvr-engage`` (:mod:`bvr_nodes.orchestrator`)."""
    args = parse_args(argv)
    scenario = args.scenario or share_path("config", "scenario_default.yaml")
    out = args.out or _default_out(args.blue, args.seed, args.red)
    stop: list[int] = []

    def on_signal(signum: int, _frame: FrameType | None) -> None:
        stop.append(signum)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    if args.seed is None:
        try:
            seed0 = load_scenario(scenario).seed
        except ConfigError as exc:
            _refuse(str(exc))
            return 2
    else:
        seed0 = args.seed
    if args.domain_id is not None and not args.force_domain and domain_in_use(args.domain_id):
        # Two rounds on one domain mix silently (each takes the other's messages); a user's
        # own node there (an external seat's tactics, started first) is no other round.
        from bvr_nodes.orchestrator.ros_side import rounds_on_domain

        others = rounds_on_domain(args.domain_id)
        if others:
            _refuse(f"--domain-id {args.domain_id}: another round uses ROS_DOMAIN_ID "
                    f"{args.domain_id} on this host ({', '.join(others)} there); choose "
                    "another, leave --domain-id out for a free one, or pass --force-domain "
                    "to share it")
            return 2
    rounds = args.rounds
    bar = None
    if rounds > 1:
        from tqdm import tqdm

        bar = tqdm(total=rounds, desc="rounds", unit="round", file=sys.stderr)
    log: Callable[[str], None] = (bar.write if bar is not None
                                  else lambda m: print(f"bvr-engage: {m}", file=sys.stderr))
    summaries: list[dict] = []
    code = 0
    try:
        for i in range(rounds):
            opts = EngageOptions(
                scenario=Path(scenario), out=out / f"round_{i:02d}" if rounds > 1 else out,
                seed=seed0 + i, max_time_s=args.max_time_s, fly_on_s=args.fly_on_s,
                actor_model=args.actor_model,
                network=args.network, blue=args.blue, red=args.red,
                record=not args.no_record,
                domain_id=args.domain_id, startup_timeout_s=args.startup_timeout_s,
                random_geometry=args.random_geometry, live=args.live,
                pace=args.pace if args.pace is not None else (1.0 if args.live else 0.0),
                round_id=new_round_id(), hang_grace_s=args.hang_grace_s, crew=args.crew)
            rnd = Round(opts, lambda: bool(stop), log if rounds == 1 else _quiet, log)
            try:
                s = rnd.run()
            except ConfigError as exc:
                _refuse(str(exc))
                return 2
            except EngageError as exc:
                print(f"bvr-engage: round {i}: {exc}", file=sys.stderr)
                where = _report_unwritten(rnd)
                print(f"bvr-engage: round {i} failed: {str(exc).splitlines()[0]}; summary of "
                      f"what was seen {where}", file=sys.stderr)
                code = 1
                break
            except Interrupted:
                where = _report_unwritten(rnd)
                print(f"bvr-engage: interrupted; graph stopped, partial summary {where}",
                      file=sys.stderr)
                code = 130
                break
            summaries.append(s)
            if bar is None:
                print(summary_text(s))
            else:
                result = ", ".join(f"{k} {v}" for k, v in (s["outcome"] or {}).items())
                bar.write(f"round {i} (seed {s['seed']}): {result or 'undecided'}; "
                          f"{s['sim_time_s']:.0f} s sim, x{s['real_time_factor']:.0f}")
                bar.update(1)
            if rnd.write_errors:
                where = _report_unwritten(rnd)
                why = rnd.write_errors.get(s["summary_path"]) \
                    or next(iter(rnd.write_errors.values()))
                print(f"bvr-engage: round {i} ended but its results could not be written "
                      f"({why}); summary {where}", file=sys.stderr)
                code = 1
                break
    finally:
        if bar is not None:
            bar.close()
    if rounds > 1 and summaries:
        header, rows = table5(summaries)
        table = markdown_table(header, rows)
        print(table, end="")
        print(f"rounds: {out / 'rounds.json'}, table: {out / 'table5.md'}")
        try:
            write_atomic(out / "rounds.json", json.dumps(summaries, indent=1, default=_jsonable))
            write_atomic(out / "table5.md",
                         f"# {len(summaries)} rounds, red {args.red} vs blue {args.blue}, seeds "
                         f"{seed0}..{seed0 + len(summaries) - 1}\n\n{table}")
        except OSError as exc:
            print(f"bvr-engage: the rounds' tables could not be written (cannot write "
                  f"{os_error_text(exc)}); the table is printed above", file=sys.stderr)
            code = code or 1
    return code


def _report_unwritten(rnd: Round) -> str:
    """Say on stderr which of the round's files could not be written; where its summary is
    (``in <path>``, or ``on stdout``: when ``summary.json`` could not be written the summary
    is printed there as JSON, so that a full disk never costs the result)."""
    path = str(rnd.opts.out / "summary.json")
    for where, why in rnd.write_errors.items():
        if where != path:
            print(f"bvr-engage: not written: {why}", file=sys.stderr)
    if rnd.summary is None:
        return f"(none made) in {path}"
    if path not in rnd.write_errors:
        return f"in {path}"
    print(f"bvr-engage: not written: {rnd.write_errors[path]}; the summary follows on stdout",
          file=sys.stderr)
    print(json.dumps(rnd.summary, indent=1, default=_jsonable), flush=True)
    return "on stdout"


def _quiet(_msg: str) -> None:
    """Rounds mode: the progress bar says enough."""

