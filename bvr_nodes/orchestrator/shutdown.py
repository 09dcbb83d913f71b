"""Stopping a round's graph: the order of the signals and the SIGTERM / SIGKILL schedule.

| name | what |
| --- | --- |
| ``ESCALATE_S`` | wall s after the SIGINT at which stragglers get SIGTERM, then SIGKILL, per mode |
| ``SIM_EXIT_WAIT_S`` | ``stopped``: the wait for the simulator before the recorder's SIGINT |
| ``SIM_END_EXIT_S`` | ``normal``: the wait for the simulator to exit by itself after its ``end`` event |
| ``stop_graph`` | stop the children of a round (``normal`` or ``stopped``) |
"""

from __future__ import annotations

import signal
import time

from bvr_nodes.orchestrator.supervise import Child, escalate, signal_all, wait_all, wait_for_idle

#: Shutdown escalation: wall s after the SIGINT at which stragglers get SIGTERM, then SIGKILL
#: (a node with torch and pgmpy loaded needs 1-2 s to exit on a busy machine). ``stopped``
#: (interrupted, or a node failed): the whole graph, recorder included, within 5 s.
ESCALATE_S = {"normal": (4.0, 6.0), "stopped": (2.5, 3.5)}
#: ``stopped``: wall s to wait for the simulator to exit before the recorder gets its SIGINT
#: (the others may still be exiting: nothing they send now matters).
SIM_EXIT_WAIT_S = 0.8
#: ``normal``: wall s the simulator may take to exit by itself after its ``end`` event (it
#: waits up to 1 s for the event's acknowledgements, then tears down) before it is signalled
#: with the others. A SIGINT in its teardown could end it with an unclean status: one CI run
#: on a loaded machine reported one; an unloaded exit takes ~1 s.
SIM_END_EXIT_S = 10.0


def stop_graph(children: list[Child], mode: str) -> None:
    """Stop a round's node processes; the recorder's SIGINT comes last.

    ``normal`` (the engagement ended): let the simulator exit by itself (at most
    :data:`SIM_END_EXIT_S`), wait until the
    graph idles — the recorder has written everything it was sent and the per-aircraft
    nodes have answered the last state, while their publishers still exist to repair a
    lost sample — then SIGINT the per-aircraft nodes and, once they are gone, the
    recorder. ``stopped`` (interrupted, a node failed): SIGINT to everything but the
    recorder at once, the recorder's as soon as the simulator has exited (at most
    :data:`SIM_EXIT_WAIT_S`), so that the bag is closed well within 5 s. Stragglers:
    :func:`escalate`.
    """
    recorder = [c for c in children if c.spec.exe == "recorder_node"]
    others = [c for c in children if c.spec.exe != "recorder_node"]
    sim = [c for c in others if c.spec.exe == "simulator_node"]
    sigterm_at, sigkill_at = ESCALATE_S[mode]
    if mode == "normal":
        wait_all(sim, time.monotonic() + SIM_END_EXIT_S)
        wait_for_idle(children)
        t0 = time.monotonic()
        signal_all(others, signal.SIGINT)
        escalate(others, t0, sigterm_at, sigkill_at)
    else:
        t0 = time.monotonic()
        signal_all(others, signal.SIGINT)
        wait_all(sim, t0 + SIM_EXIT_WAIT_S)
    signal_all(recorder, signal.SIGINT)
    escalate(others + recorder, t0 if mode != "normal" else time.monotonic(),
             sigterm_at, sigkill_at)
