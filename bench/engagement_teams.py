"""1v1, 2v2 and 4v4 through the ROS 2 graph (``bvr-engage``, lockstep) in one run: real-time
factor and summed peak RSS, with a process per node and with ``--crew`` (every AI aircraft's
situation, tactics and actor nodes in one ``crew_node`` process).

Each case flies ``config/scenario_default.yaml``, ``scenario_2v2.yaml`` or ``scenario_4v4.yaml``
for ``--max-time`` s (red on the Bayesian tactics, blue on the expert's, the shipped actor,
the same seed), one after the other on the same machine, alternating the two layouts.

| figure | how | target (4v4) |
| --- | --- | --- |
| real-time factor | sim s / wall s from step 0 to the end (the simulator's clock, ``summary.json``) | >= 15 |
| summed peak RSS | the sum over the graph's processes of their peak RSS (``wait4`` ``ru_maxrss``) | <= 3 GiB |
| start-up | first child launched -> step 0 | - |
| same events | the crew round's event log equals the per-process round's | - |

``--baseline DIR``: every case is also flown by the code of another checkout (``DIR``, e.g.
``git archive main | tar -x -C DIR``; its ``bvr_nodes`` first on ``PYTHONPATH`` and its own
``config/`` scenario), right after this checkout's, so a before / after pair shares the
machine's load; the 1v1's event logs must then be equal (the team layer leaves a 1v1 alone).

The machine is shared: the load average is printed with the figures.

Usage::

    .venv/bin/python bench/engagement_teams.py                     # 120 s each, no recorder
    .venv/bin/python bench/engagement_teams.py --max-time 300 --record
    .venv/bin/python bench/engagement_teams.py --layouts crew --baseline /tmp/main_tree
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from bvr_nodes.models import default_actor_path, model_path
from bvr_nodes.nodes import share_path
from bvr_nodes.orchestrator import deterministic_events

CASES = (("1v1", "scenario_default.yaml"), ("2v2", "scenario_2v2.yaml"),
         ("4v4", "scenario_4v4.yaml"))
TARGETS = {"rtf": 15.0, "rss_mib": 3072.0}


def one_round(cmd: list[str], out: Path, code: str | None = None
              ) -> tuple[dict, list[dict]] | None:
    """One ``bvr-engage`` round: (summary, events), or ``None`` (its stderr printed);
    ``code``: a checkout whose ``bvr_nodes`` runs instead of this one's."""
    env = dict(os.environ)
    if code is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(code).resolve()), *filter(None, [env.get("PYTHONPATH")])])
    done = subprocess.run(cmd + ["--out", str(out)], capture_output=True, text=True,
                          check=False, env=env)
    if done.returncode != 0:
        print(done.stderr[-3000:], file=sys.stderr)
        return None
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    return json.loads((out / "summary.json").read_text()), events


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-time", type=float, default=120.0, help="sim s per round")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--record", action="store_true", help="run the recorder too")
    ap.add_argument("--cases", default="1v1,2v2,4v4", help="comma-separated, of 1v1,2v2,4v4")
    ap.add_argument("--layouts", default="processes,crew",
                    help="comma-separated, of processes (a process per node) and crew")
    ap.add_argument("--baseline", type=Path, default=None, metavar="DIR",
                    help="also fly every case with the code of this checkout (module doc)")
    args = ap.parse_args(argv)
    if args.baseline is not None and not (args.baseline / "bvr_nodes").is_dir():
        ap.error(f"--baseline: {args.baseline} holds no bvr_nodes package")
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    actor = default_actor_path() if os.path.isfile(default_actor_path()) else "pid"
    base = [str(Path(sys.executable).with_name("bvr-engage")), "--seed", str(args.seed),
            "--max-time", str(args.max_time), "--actor-model", actor,
            "--network", model_path("tactics.bif"), "--blue", "expert"]
    if not args.record:
        base.append("--no-record")
    cases = [c for c in CASES if c[0] in args.cases.split(",")]
    layouts = args.layouts.split(",")
    load_before = os.getloadavg()[0]
    rows = []
    with tempfile.TemporaryDirectory(prefix="bvr_teams_") as tmp:
        for label, file in cases:
            logs = {}
            for layout in layouts:
                for code in ("this", "baseline") if args.baseline else ("this",):
                    where = (share_path("config", file) if code == "this"
                             else args.baseline / "config" / file)
                    cmd = base + ["--scenario", str(where)]
                    cmd += ["--crew"] if layout == "crew" else []
                    r = one_round(cmd, Path(tmp) / f"{label}_{layout}_{code}",
                                  None if code == "this" else str(args.baseline))
                    if r is None:
                        return 1
                    s, events = r
                    logs[layout, code] = json.dumps(deterministic_events(events)[1:-1])
                    name = layout if code == "this" else f"{layout}, baseline"
                    rows.append((label, name, s, len(s["peak_rss_mb"])))
            same = len({v for (_l, c), v in logs.items() if c == "this"}) == 1
            rows.append((label, "same", same, 0))
            if args.baseline:
                rows.append((label, "same as baseline", len(set(logs.values())) == 1, 0))
    print("command: " + shlex.join([sys.executable, *sys.argv]))
    if args.baseline:
        print(f"baseline: the code in {args.baseline}")
    print(f"red bayes vs blue expert, actor {actor}, seed {args.seed}, {args.max_time:g} s "
          f"sim each; recorder {'on' if args.record else 'off'}; load average "
          f"{load_before:.1f} before, {os.getloadavg()[0]:.1f} after, on {os.cpu_count()} "
          "cores")
    print()
    print("| case | layout | processes | real-time factor | summed peak RSS | start-up | "
          "outcome | target (4v4) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for label, layout, s, procs in rows:
        if layout == "same":
            if len(layouts) > 1:
                print(f"| {label} | same event log in every layout | | {'yes' if s else 'NO'} "
                      "| | | | |")
            continue
        if layout == "same as baseline":
            print(f"| {label} | same event log as the baseline | | {'yes' if s else 'no'} "
                  "| | | | |")
            continue
        rtf, rss = s["real_time_factor"], s["graph_peak_rss_mb"]
        verdict = ""
        if label == "4v4" and "baseline" not in layout:
            ok = rtf >= TARGETS["rtf"] and rss <= TARGETS["rss_mib"]
            verdict = (f">= x{TARGETS['rtf']:.0f}, <= {TARGETS['rss_mib']:.0f} MiB: "
                       f"{'met' if ok else 'NOT met'}")
        outcome = ", ".join(f"{k} {v}" for k, v in (s["outcome"] or {}).items()) or "undecided"
        print(f"| {label} | {layout} | {procs} | x{rtf:.1f} | {rss:.0f} MiB | "
              f"{s['startup_s']:.1f} s | {outcome} ({s['end_reason']}) | {verdict} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
