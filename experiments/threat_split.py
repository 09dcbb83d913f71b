"""Policy-teacher candidates applied only inside, or only outside, the opponent's launch zone.

A check of an eleventh parent before building it (docs/tactics.md): would "we are
inside the tracked opponent's R_max" (its nose-on R_max at its altitude and speed, the
``defensive`` doctrine's :func:`~bvr_nodes.core.tactics.doctrines.threat_range_m`; from own
sensors) separate the opponents against which a key's best maneuver differs? This flies
``experiments.policy_candidates`` with the candidates' overrides applied only where the
threat condition is ``--inside Y`` (ΔD ≤ that range) or ``N``, everywhere else the network's
own choice, so the two halves of a key are scored apart:

    .venv/bin/python -m experiments.threat_split --inside N runs/policy_teacher_c \\
        --seed 600 'Z|Z|Z|L|N|Y|N|Y|N|Y=directional_attack'

Every other argument is ``policy_candidates``'; the cache defaults to
``RUN/threat_split_<Y|N>``. The split is put into the learner by patching
:meth:`~experiments.teachers.improve_tactics.ExploringTactician.posterior` at import, so the
spawned workers, which import this module as their main module, fly it too.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from bvr_nodes.core.tactics.doctrines import threat_range_m
from experiments import policy_candidates
from experiments.teachers import improve_tactics as it

ENV = "BVR_THREAT_SPLIT"
_posterior = it.ExploringTactician.posterior


def _split_posterior(self: it.ExploringTactician, situation) -> dict[str, float]:
    """The learner's posterior, the overrides only where the threat condition is the one asked."""
    want = os.environ.get(ENV)
    if want and self.overrides:
        inside = bool(situation.delta_d_m <= threat_range_m(situation))  # False without a track
        if inside != (want == "Y"):
            return super(it.ExploringTactician, self).posterior(situation)
    return _posterior(self, situation)


it.ExploringTactician.posterior = _split_posterior


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--inside", required=True, choices=("Y", "N"),
                   help="apply the candidates inside (Y) or outside (N) the opponent's R_max")
    a, rest = p.parse_known_args()
    os.environ[ENV] = a.inside  # the spawned workers inherit it
    if "--out" not in rest:
        run = next((x for x in rest if (Path(x) / "summary.json").is_file()), None)
        if run is None:
            p.error("no policy teacher run folder (with its summary.json) among the arguments")
        rest += ["--out", str(Path(run) / f"threat_split_{a.inside}")]
    sys.argv = [sys.argv[0], *rest]
    return policy_candidates.main()


if __name__ == "__main__":
    raise SystemExit(main())
