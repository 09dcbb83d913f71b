"""How often the AI is without a track, flown by one network or another (docs/tactics_history.md, session 9).

Flies 40 rounds against ``expert`` (seeds 600-619, both colours) per network and prints the
record, the share of the learner's samples without a radar track and in the no-track key.

    .venv/bin/python scripts/teacher_shift.py  # needs runs/teacher_keys, runs/rollout_s9_fit
"""

from bvr_nodes.models import default_actor_path
from bvr_nodes.training import improve_tactics as it
from bvr_nodes.training.parallel import map_jobs

base = it.load_base_scenario(None)
KEY = "||||N|N|N|Y|N|0"
if __name__ == "__main__":
    for net in ("runs/teacher_keys/net_none/tactics.bif", "runs/rollout_s9_fit/tactics.bif"):
        jobs = it._jobs(0, 40, 600, ["expert"], net, 0.0, 10.0, base, 600.0, default_actor_path())
        res = map_jobs(it.play, jobs, 2)
        n = sum(len(r["samples"]) for r in res)
        k = sum(s[0] == KEY for r in res for s in r["samples"])
        nt = sum(s[4]["S"] != "Y" for r in res for s in r["samples"])
        print(net, "W/D/L", it.record(res), f"samples {n}, no track {nt / n:.3f}, in the key {k / n:.3f}")
