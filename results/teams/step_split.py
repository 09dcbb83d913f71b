"""Where an in-process step goes: wall clock around ``World.step``, its sensing
(``World._update_sensors``: radar, datalink, sorting, reports) and JSBSim's ``advance``, per
0.2 s step of one runner round (red ``bayes``, blue ``expert``, the shipped actor, 120 s).

    .venv/bin/python results/teams/step_split.py config/scenario_4v4.yaml
    PYTHONPATH=/tmp/base .venv/bin/python results/teams/step_split.py /tmp/base/config/scenario_4v4.yaml

(the second: the code of another checkout, e.g. ``git archive 3f36067 | tar -x -C /tmp/base``).
No profiler: cProfile inflates the many small Python calls of the sensing several times.
"""

from __future__ import annotations

import dataclasses
import sys
import time

from bvr_nodes.analysis.tournament import Settings, make_pilot
from bvr_nodes.core.common.config import load_scenario
from bvr_nodes.core.flight import aircraft
from bvr_nodes.core.simulation import world
from bvr_nodes.core.simulation.runner import run_engagement
from bvr_nodes.training.parallel import single_thread_torch

spent = {"step": 0.0, "sensing": 0.0, "jsbsim": 0.0}


def timed(cls: type, name: str, key: str) -> None:
    f = getattr(cls, name)

    def g(*a, **k):
        t = time.perf_counter()
        out = f(*a, **k)
        spent[key] += time.perf_counter() - t
        return out

    setattr(cls, name, g)


def main() -> int:
    single_thread_torch()
    timed(world.World, "step", "step")
    timed(world.World, "_update_sensors", "sensing")
    timed(aircraft.Aircraft, "advance", "jsbsim")
    sc = dataclasses.replace(load_scenario(sys.argv[1]), max_time_s=120.0)
    st = Settings(sc, 120.0)
    pilots = {a.name: make_pilot("bayes" if a.coalition == "red" else "expert", sc, st)
              for a in sc.aircraft}
    t = time.perf_counter()
    n = run_engagement(sc, pilots).steps
    wall = time.perf_counter() - t
    print(f"per step ms: runner {wall / n * 1e3:.2f}, World.step {spent['step'] / n * 1e3:.2f}, "
          f"sensing {spent['sensing'] / n * 1e3:.2f}, JSBSim {spent['jsbsim'] / n * 1e3:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
