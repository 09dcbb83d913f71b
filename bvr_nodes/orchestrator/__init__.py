"""``bvr-engage``: a full 1v1 engagement as a graph of node processes, supervised to the end.

Starts the same executables ``ros2 run bvr_nodes <exe>`` starts (resolved with
:func:`bvr_nodes.nodes.executable`), each as its own process in its own session, in an isolated
graph: a free ``ROS_DOMAIN_ID`` (probed, in :data:`DOMAIN_RANGE`) and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in every child's environment.

| process | namespace | parameters (``<out>/params.yaml``) |
| --- | --- | --- |
| ``recorder_node`` | ``/`` | ``bag_path=<out>/bag``, sim-time log times from the ``/clock`` it records (``log_time:=clock_topic``), deep queues (all topics) |
| ``situation_node`` | ``/<ac>`` | - |
| ``tactics_node`` | ``/<ac>`` | ``policy`` (``bayes`` / ``expert``), ``network_path`` |
| ``actor_node`` | ``/<ac>`` | ``model_path`` (``--actor-model``; ``pid`` for the scripted seat) |
| ``teleop_node`` | ``/<ac>`` | human seat only: runs in the foreground terminal, ``use_sim_time`` |
| ``simulator_node`` | ``/`` | ``scenario=<out>/scenario.yaml`` (seed, time limit, mode, seats applied) |

No node but the teleop seat gets ``use_sim_time``: situation, tactics and actor stamp each
output with its input's stamp and read no clock, and rclpy's time source would take every
``/clock`` in each of them through a Python callback, one more message per step per node
(README, "Full engagement"). They accept it if a user sets it.

``params.yaml`` is one ROS 2 parameter file keyed by fully qualified node name: the
``ros__parameters`` of every parameter file in the package's ``config/`` (by node name), then
this run's values; every process gets ``--params-file <out>/params.yaml`` and, per aircraft,
``-r __ns:=/<ac>``.

Seats (``--red``, default ``bayes``: the AI; ``--blue``, default ``expert``):

| seat | the aircraft's processes | mode |
| --- | --- | --- |
| ``expert`` | situation, tactics (``policy:=expert``), actor | lockstep |
| ``bayes`` | situation, tactics (``policy:=bayes``, the same network), actor: the mirror AI | lockstep |
| ``aggressive``, ``disciplined``, ``defensive`` | situation, tactics (``policy:=<doctrine>``, :mod:`bvr_nodes.core.tactics.doctrines`), actor: opponents nobody fitted the AI to | lockstep |
| ``scripted`` | an actor on the PID autopilot and no tactics: it holds its initial heading, altitude and speed (a non-manoeuvring target) | lockstep |
| ``human`` | ``teleop_node`` in this terminal (keyboard); blue is ``ai: false`` | realtime (×1) |
| ``external`` | an actor only; its setpoints come from any ROS node the user starts (``<ac>/setpoint``, stamped like ``<ac>/state``). The orchestrator prints the domain to use and waits (``--startup-timeout``) for that publisher before step 0 | lockstep |

Sequence of one round:

| # | what | why |
| --- | --- | --- |
| 1 | write ``scenario.yaml``, ``params.yaml`` and ``fastdds.xml``; pick the domain | the Fast DDS profile (:data:`FASTDDS_PROFILE`) bounds discovery to ~0.4 s |
| 2 | announce every contract topic from this process (publishers that never publish) | the recorder subscribes to a topic once another node publishes it: now it does before the first message |
| 3 | start the recorder and every per-aircraft node together; wait until the recorder has subscribed to every announced topic and every node's endpoints are in the graph | |
| 4 | send each tactical actor one priming setpoint (its hold setpoint, stamped -0.2 s); drop the announcements | the actor then waits for the setpoint of every state from step 0 on (:meth:`~bvr_nodes.orchestrator.ros_side._RosSide.prime`); the simulator must not take an announcement for a seat |
| 5 | start the simulator; it waits for the actors (lockstep) and publishes ``start`` | it comes last: everyone else is long matched with each other; a late match with it is repaired by its resend |
| 6 | wait for the ``end`` event on ``/engagement/events`` (transient local) or its exit | |
| 7 | wait until the graph idles (the recorder has written what it was sent), SIGINT the per-aircraft nodes, then the recorder (finalises the bag); SIGTERM / SIGKILL for stragglers | publishers outlive the recorder's last repair |

Supervision: a child that exits before the shutdown (a crash, ``kill -9``, a start-up error)
ends the round: the message names the node and its log, every other child is stopped (the
recorder with SIGINT, so the bag is still readable) and ``bvr-engage`` exits 1. SIGINT or
SIGTERM to ``bvr-engage`` stops everything within 5 s (bag finalised) and exits 130.

| fault | seen by | what happens (exit status 1, ``summary.json`` with ``end_reason``) |
| --- | --- | --- |
| a node that stops answering (``kill -STOP``, a hang) | the simulator's ``lockstep_timeout`` events | one line at the first time-out names the aircraft and its node (a stopped process by pid); after ``--hang-grace`` (30 s) without an answer the round ends naming it (``node_hung``) |
| another round on the domain (``--force-domain``, or two started at once) | every event carries its round's id (drawn per round, ``summary.json`` ``round_id``); the graph listing a node of this round twice | the round ends naming the other simulator or the doubled nodes (``foreign_round``) |
| the recorder killed (``kill -9``) | its exit | the round ends (``node_failed``); the bag is repaired in place before ``bvr-engage`` exits (:func:`bvr_nodes.bags.repair_bag`, one line, ``summary.json`` ``bag_repair``), unless the disk has no room for the copy |

Before anything starts: every flag against the limits the simulator applies
(:mod:`bvr_nodes.nodes.limits`), the scenario (names ROS accepts, JSBSim model names that JSBSim
has, no duplicate keys, at most :data:`~bvr_nodes.core.common.config.MAX_AIRCRAFT` aircraft),
the actor model loaded as ``actor_node`` loads it, and a ``--domain-id`` on which this host
already runs another round (a ``/bvr_engage`` or ``/simulator_node`` seen there) is refused
unless ``--force-domain``; each is one line and exit status 2.

Children die with the orchestrator, whatever kills it (``kill -9`` included, during start-up
too): each is started with ``prctl(PR_SET_PDEATHSIG)`` (:func:`~bvr_nodes.orchestrator.supervise._die_with_parent`), SIGTERM for
the recorder (it still closes its bag) and the teleop seat (it restores the terminal), SIGKILL
for the others (they hold nothing worth saving, and an actor may be frozen with SIGSTOP at
that moment: only SIGKILL ends a stopped process that handles SIGTERM). ``graph.json`` then
still says ``running``; its ``orchestrator_pid`` tells whether that is still true.

Writing the results: a full disk (or an output folder that went away) must not cost the
summary. Each small file is written to ``<name>.tmp`` and renamed (the ``.tmp`` removed if the
write fails); a nameless file in ``<out>`` (:func:`hold_reserve`) holds space from the start
and is released before the round's last files are written. What still cannot be written is
named on stderr and the summary goes to stdout as JSON instead; the exit status is then 1.
An ``--out`` that cannot be written at all is one line on stderr and exit status 2, before
any node starts.

Flags:

| flag | default | meaning |
| --- | --- | --- |
| ``--scenario`` | the package's ``config/scenario_default.yaml`` | scenario YAML |
| ``--out`` | ``runs/engage__<red>-vs-<blue>__s<seed>__<time>`` | output folder (must not hold a bag yet) |
| ``--seed`` | the scenario's | seed of the run; round ``i`` uses ``seed + i`` |
| ``--max-time`` | the scenario's ``max_time_s`` | engagement time limit (sim s) |
| ``--actor-model`` | the shipped ``php_row.pt`` | ``actor_node`` ``model_path``; ``pid`` flies the PID baseline |
| ``--network`` | the shipped ``tactics.bif`` | tactic network of the ``bayes`` seats |
| ``--blue`` | ``expert`` | blue seat (table above) |
| ``--rounds`` | 1 | seeded rounds, with a progress bar and a Table 5-style summary |
| ``--no-record`` | off | no recorder, no bag |
| ``--crew`` | off | every AI aircraft's situation, tactics and actor nodes in one ``crew_node`` process (same node names, topics and parameters; one Python and torch: 2v2 / 4v4) |
| ``--random-geometry`` | off | each round starts in a geometry drawn from its seed (:mod:`bvr_nodes.core.simulation.geometry`, the expert dataset's ranges) |
| ``--domain-id`` | probed | ``ROS_DOMAIN_ID`` of the graph; refused when another round runs there |
| ``--force-domain`` | off | use ``--domain-id`` even so (the rounds' ids still tell them apart: the round ends) |
| ``--startup-timeout`` | 120 | wall s for the graph to reach step 0 (0 < s ≤ 600, the simulator's limit) |
| ``--hang-grace`` | 30 | wall s an aircraft may go without answering a lockstep step before the round ends naming its node |

Outputs (``<out>``; with ``--rounds N`` one ``round_<i>/`` each, plus the tables):

| path | content |
| --- | --- |
| ``summary.json`` | :func:`summarise`: outcome, per team (``teams``: result, kills, losses, missiles), kills, crashes, missiles fired, sim / wall time, real-time factor, start-up time, peak RSS per node; ``simulator_counters`` and each actor's ``actor_counters`` (rejected, clamped, wait_timeouts); ``round_id``; ``bag_repair`` when the bag was repaired |
| ``events.jsonl`` | every ``/engagement/events`` message, as received |
| ``bag/`` | rosbag2 (MCAP) of every topic (``recorder_node``) |
| ``scenario.yaml``, ``params.yaml``, ``fastdds.xml`` | exactly what the nodes were given (the profile only if the environment names none) |
| ``graph.json`` | domain id and per node its pid, command line and log (rewritten as the round goes) |
| ``logs/<node>.log`` | stdout and stderr of each node |
| ``rounds.json``, ``table5.md`` | ``--rounds``: every round's summary, the per-side table |

Exit status: 0 every round ended; 1 a node failed, hung past ``--hang-grace`` or met another
round on its domain, or the round's results could not be written; 2 bad arguments, scenario,
missing or unloadable model, a domain another round uses, or an ``--out`` that cannot be
written; 130 interrupted.

Modules (each imports only those above it in this table):

| module | role | public names |
| --- | --- | --- |
| :mod:`~bvr_nodes.orchestrator.graph` | the round as data: settings, seats, processes, parameters | ``SEATS``, ``RED_SEAT``, ``SEAT_NODES``, ``TACTICAL_SEATS``, ``RECORDER_QUEUE_DEPTH``, ``EngageError``, ``Interrupted``, ``NodeDied``, ``NodeHung``, ``ForeignRound``, ``StartupTimeout``, ``EngageOptions``, ``NodeSpec``, ``seats_of``, ``round_scenario``, ``graph_nodes``, ``start_phases``, ``endpoints``, ``base_parameters``, ``node_parameters``, ``check_artifacts`` |
| :mod:`~bvr_nodes.orchestrator.environment` | the isolated DDS graph: domain probing, Fast DDS profile, the children's environment | ``DOMAIN_RANGE``, ``domain_in_use``, ``free_domain``, ``FASTDDS_PROFILE``, ``FASTDDS_PROFILE_VARS``, ``graph_env``, ``child_env`` |
| :mod:`~bvr_nodes.orchestrator.supervise` | node processes (death signal, signals, reaping, idling) and the round's files (atomic writes, disk reserve) | ``DRAIN_WINDOW_S``, ``DRAIN_IDLE_SHARE``, ``DRAIN_MAX_S``, ``RESERVE_BYTES``, ``RESERVE_NAME``, ``DISK_LOW_BYTES``, ``PDEATHSIG``, ``PR_SET_PDEATHSIG``, ``Child``, ``signal_all``, ``wait_all``, ``escalate``, ``wait_for_idle``, ``write_atomic``, ``os_error_text``, ``disk_note``, ``hold_reserve``, ``release_reserve`` |
| :mod:`~bvr_nodes.orchestrator.summary` | what the event log says: summary, deterministic events, Table 5, the printed lines | ``WALL_CLOCK_STATS``, ``DELIVERY_COUNTERS``, ``summarise``, ``deterministic_events``, ``table5``, ``markdown_table``, ``summary_text`` |
| :mod:`~bvr_nodes.orchestrator.ros_side` | the orchestrator's own rclpy participant; the probe for another round on a domain | ``_RosSide``, ``ROUND_NODES``, ``rounds_on_domain`` |
| :mod:`~bvr_nodes.orchestrator.round` | one round, start to summary | ``JOIN_SETTLE_S``, ``JOIN_FROZEN_MAX_S``, ``END_EVENT_GRACE_S``, ``Round`` |
| :mod:`~bvr_nodes.orchestrator.shutdown` | stopping the graph: signal order and escalation | ``ESCALATE_S``, ``SIM_EXIT_WAIT_S``, ``SIM_END_EXIT_S``, ``stop_graph`` |
| :mod:`~bvr_nodes.orchestrator.help_text` | the lines printed for the user | ``live_help``, ``external_seat_help`` |
| :mod:`~bvr_nodes.orchestrator.cli` | the console script: flags, rounds loop, exit status, Table 5 files | ``parse_args``, ``main`` |

This package re-exports every public name of its modules (``from bvr_nodes import
orchestrator as orch; orch.table5(...)``); ``python -m bvr_nodes.orchestrator`` runs ``main``.
"""

from __future__ import annotations

from bvr_nodes.orchestrator.cli import (
    main,
    parse_args,
)
from bvr_nodes.orchestrator.environment import (
    DOMAIN_RANGE,
    FASTDDS_PROFILE,
    FASTDDS_PROFILE_VARS,
    child_env,
    domain_in_use,
    free_domain,
    graph_env,
)
from bvr_nodes.orchestrator.graph import (
    RECORDER_QUEUE_DEPTH,
    RED_SEAT,
    SEAT_NODES,
    SEATS,
    TACTICAL_SEATS,
    EngageError,
    EngageOptions,
    ForeignRound,
    Interrupted,
    NodeDied,
    NodeHung,
    NodeSpec,
    StartupTimeout,
    base_parameters,
    check_artifacts,
    endpoints,
    graph_nodes,
    node_parameters,
    round_scenario,
    seats_of,
    start_phases,
)
from bvr_nodes.orchestrator.help_text import external_seat_help, live_help
from bvr_nodes.orchestrator.ros_side import ROUND_NODES, rounds_on_domain
from bvr_nodes.orchestrator.round import (
    END_EVENT_GRACE_S,
    JOIN_FROZEN_MAX_S,
    JOIN_SETTLE_S,
    Round,
)
from bvr_nodes.orchestrator.shutdown import ESCALATE_S, SIM_END_EXIT_S, SIM_EXIT_WAIT_S, stop_graph
from bvr_nodes.orchestrator.summary import (
    DELIVERY_COUNTERS,
    WALL_CLOCK_STATS,
    deterministic_events,
    markdown_table,
    summarise,
    summary_text,
    table5,
)
from bvr_nodes.orchestrator.supervise import (
    DISK_LOW_BYTES,
    DRAIN_IDLE_SHARE,
    DRAIN_MAX_S,
    DRAIN_WINDOW_S,
    PDEATHSIG,
    PR_SET_PDEATHSIG,
    RESERVE_BYTES,
    RESERVE_NAME,
    Child,
    disk_note,
    escalate,
    hold_reserve,
    os_error_text,
    release_reserve,
    signal_all,
    wait_all,
    wait_for_idle,
    write_atomic,
)

__all__ = [
    "DELIVERY_COUNTERS",
    "DISK_LOW_BYTES",
    "DOMAIN_RANGE",
    "DRAIN_IDLE_SHARE",
    "DRAIN_MAX_S",
    "DRAIN_WINDOW_S",
    "END_EVENT_GRACE_S",
    "ESCALATE_S",
    "FASTDDS_PROFILE",
    "FASTDDS_PROFILE_VARS",
    "JOIN_FROZEN_MAX_S",
    "JOIN_SETTLE_S",
    "PDEATHSIG",
    "PR_SET_PDEATHSIG",
    "RECORDER_QUEUE_DEPTH",
    "RED_SEAT",
    "RESERVE_BYTES",
    "RESERVE_NAME",
    "ROUND_NODES",
    "SEATS",
    "SEAT_NODES",
    "SIM_END_EXIT_S",
    "SIM_EXIT_WAIT_S",
    "StartupTimeout",
    "TACTICAL_SEATS",
    "WALL_CLOCK_STATS",
    "Child",
    "EngageError",
    "EngageOptions",
    "ForeignRound",
    "Interrupted",
    "NodeDied",
    "NodeHung",
    "NodeSpec",
    "Round",
    "base_parameters",
    "check_artifacts",
    "child_env",
    "deterministic_events",
    "disk_note",
    "domain_in_use",
    "endpoints",
    "escalate",
    "external_seat_help",
    "live_help",
    "free_domain",
    "graph_env",
    "graph_nodes",
    "hold_reserve",
    "main",
    "markdown_table",
    "node_parameters",
    "os_error_text",
    "parse_args",
    "release_reserve",
    "round_scenario",
    "rounds_on_domain",
    "seats_of",
    "signal_all",
    "start_phases",
    "stop_graph",
    "summarise",
    "summary_text",
    "table5",
    "wait_all",
    "wait_for_idle",
    "write_atomic",
]
