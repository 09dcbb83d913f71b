"""Ranges of the simulator's start-up parameters, ROS-free: ``simulator_node`` declares its
parameters with them and ``bvr-engage`` checks its flags against them before it starts
anything (a value the simulator would refuse must not cost a graph start-up).

| name | parameter | range |
| --- | --- | --- |
| ``STARTUP_TIMEOUT_S`` | ``startup_timeout_s`` (``--startup-timeout``) | wall s, 0 to 600 |
| ``PACE`` | ``pace`` (``--pace``) | 0 to 10000 times real time |
| ``SEED`` | ``seed`` | -1 (the scenario's) to 2^31 - 1 |
"""

from __future__ import annotations

STARTUP_TIMEOUT_S = (0.0, 600.0)
PACE = (0.0, 10000.0)
SEED = (-1, 2**31 - 1)
