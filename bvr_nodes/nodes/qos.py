"""Named QoS profiles of the bvr_nodes graph: one constant per kind of topic.

Publishers and subscribers of a topic import the same constant, so that they always match.

| constant | reliability | durability | history | topics |
| --- | --- | --- | --- | --- |
| ``CLOCK_QOS`` | reliable | volatile | keep last 100 | ``/clock`` (a reliable writer also serves rclpy's best-effort ``use_sim_time`` reader) |
| ``STATE_QOS`` | reliable | volatile | keep last 100 | ``<ac>/odom``, ``<ac>/state``, ``<ac>/sensors`` |
| ``CHAIN_QOS`` | reliable | volatile | keep last 100 | ``<ac>/situation``, ``<ac>/setpoint``, ``<ac>/tactic`` |
| ``CONTROL_QOS`` | reliable | volatile | keep last 100 | ``<ac>/control`` |
| ``EVENTS_QOS`` | reliable | transient local | keep last 1000 | ``/engagement/events`` (a late joiner still gets ``start``) |
| ``MARKER_QOS`` | reliable | volatile | keep last 100 | ``/visualization/markers`` |
| ``STATS_QOS`` | reliable | transient local | keep last 1 | ``/simulator/stats``, ``<ac>/actor_stats`` (latest counters for a late joiner) |

Every profile is reliable because lockstep must not lose a step; a transient-local
publisher also serves volatile subscribers, the reverse does not connect. A reliable keep-last
writer drops its oldest sample for every reader once ``depth`` samples are unacknowledged, so
the depth is how far a reader (the recorder, on a busy machine) may fall behind without a
loss: 100 steps, 0.4 s of wall time at the graph's 50x.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: History depth of the per-step topics' writers (and readers): see the module docstring.
PUBLISHER_DEPTH = 100


def _profile(depth: int, transient_local: bool = False) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local
        else DurabilityPolicy.VOLATILE,
    )


CLOCK_QOS = _profile(PUBLISHER_DEPTH)
STATE_QOS = _profile(PUBLISHER_DEPTH)
CHAIN_QOS = _profile(PUBLISHER_DEPTH)
CONTROL_QOS = _profile(PUBLISHER_DEPTH)
EVENTS_QOS = _profile(1000, transient_local=True)
MARKER_QOS = _profile(PUBLISHER_DEPTH)
STATS_QOS = _profile(1, transient_local=True)
