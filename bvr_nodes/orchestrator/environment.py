"""The isolated DDS graph of a round: a free ``ROS_DOMAIN_ID``, localhost discovery, the Fast DDS
profile, and the environment every node process gets.

| name | what |
| --- | --- |
| ``DOMAIN_RANGE`` | the ``ROS_DOMAIN_ID`` values probed |
| ``domain_in_use``, ``free_domain`` | whether a participant of this host holds a domain; a free one |
| ``FASTDDS_PROFILE``, ``FASTDDS_PROFILE_VARS`` | the graph's Fast DDS profile (``<out>/fastdds.xml``); the variables through which a user sets their own |
| ``graph_env`` | the isolated graph's DDS settings applied to an environment |
| ``child_env`` | the environment of every node process |
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

from bvr_nodes.orchestrator.graph import EngageError

#: ``ROS_DOMAIN_ID`` values the orchestrator probes: the top of ROS 2's documented safe range
#: for Linux (0..101), reserved for it; the tests allocate 1..79 (``test/conftest.py``).
DOMAIN_RANGE = (80, 101)


# --------------------------------------------------------------------------- domain

def domain_in_use(domain_id: int) -> bool:
    """Whether a DDS participant of this host holds ``domain_id``: Fast DDS binds the unicast
    metatraffic port ``7400 + 250 d + 10`` of participant 0 without address reuse."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("0.0.0.0", 7410 + 250 * domain_id))
        except OSError:
            return True
    return False


def free_domain(lo: int = DOMAIN_RANGE[0], hi: int = DOMAIN_RANGE[1]) -> int:
    """A ``ROS_DOMAIN_ID`` in [lo, hi] nobody on this host uses, starting at a pid-derived one
    (so that concurrent orchestrators rarely probe the same id first)."""
    span = hi - lo + 1
    start = os.getpid() % span
    for k in range(span):
        d = lo + (start + k) % span
        if not domain_in_use(d):
            return d
    raise EngageError(f"no free ROS_DOMAIN_ID in [{lo}, {hi}]")


#: Fast DDS profile of the graph (``<out>/fastdds.xml``): participants announce themselves
#: every 250 ms (default 3 s) and a new one 20 times at 50 ms. With the defaults, a node that
#: joins a running graph of ten participants on this host was matched by the others only
#: 2-5 s later (measured); with this profile within 0.4 s. Everything else stays Fast DDS's
#: and rmw_fastrtps's (the localhost-only transports of ``ROS_AUTOMATIC_DISCOVERY_RANGE``).
FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<!-- written by bvr-engage: fast discovery for its localhost graph (orchestrator.py) -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="bvr_engage_graph" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>20</count>
              <period><sec>0</sec><nanosec>50000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
"""
#: Environment variables through which a user gives Fast DDS a profile of their own (kept).
FASTDDS_PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def graph_env(domain_id: int, profile: Path | None, base: dict[str, str] | None = None
              ) -> dict[str, str]:
    """The DDS settings of the isolated graph applied to ``base`` (default ``os.environ``):
    the domain, localhost-only discovery, the Fast DDS ``profile`` unless the user set one."""
    env = dict(os.environ if base is None else base)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_LOCALHOST_ONLY", None)  # deprecated; conflicts with the discovery range
    env.pop("ROS_STATIC_PEERS", None)
    if profile is not None and not any(env.get(k) for k in FASTDDS_PROFILE_VARS):
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


def child_env(domain_id: int, profile: Path | None = None) -> dict[str, str]:
    """Environment of every node process: the isolated graph (:func:`graph_env`), unbuffered
    output, one thread per math library (one small MLP per step gains nothing from threads
    on 2 cores)."""
    env = graph_env(domain_id, profile)
    env["PYTHONUNBUFFERED"] = "1"
    for key, value in (("JSBSIM_DEBUG", "0"), ("OMP_NUM_THREADS", "1"),
                       ("MKL_NUM_THREADS", "1")):
        env.setdefault(key, value)
    return env
