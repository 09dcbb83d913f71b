"""One round: write its files, start the graph, supervise it to the end, stop it, summarise
(the sequence is the table in :mod:`bvr_nodes.orchestrator`; the graph is stopped by
:mod:`~bvr_nodes.orchestrator.shutdown`, the printed help is :mod:`~bvr_nodes.orchestrator.help_text`).

| name | what |
| --- | --- |
| ``JOIN_SETTLE_S``, ``JOIN_FROZEN_MAX_S``, ``END_EVENT_GRACE_S`` | how long the actors stay frozen after the simulator joined; how long at most while it joins (then they are thawed); the wait for the ``end`` event |
| ``Round`` | one engagement: ``run()`` returns its summary, or raises after stopping the graph |
"""

from __future__ import annotations

import json
import math
import os
import resource
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from bvr_nodes.core.common.config import ConfigError, load_scenario, load_yaml
from bvr_nodes.orchestrator.environment import FASTDDS_PROFILE, child_env, free_domain
from bvr_nodes.orchestrator.graph import (
    SEAT_NODES,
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
    graph_nodes,
    node_parameters,
    round_scenario,
    seats_of,
    start_phases,
)
from bvr_nodes.orchestrator.help_text import external_seat_help, live_help
from bvr_nodes.orchestrator.ros_side import _RosSide
from bvr_nodes.orchestrator.shutdown import stop_graph
from bvr_nodes.orchestrator.summary import _jsonable, summarise
from bvr_nodes.orchestrator.supervise import (
    DISK_LOW_BYTES,
    Child,
    _describe,
    disk_note,
    hold_reserve,
    os_error_text,
    release_reserve,
    write_atomic,
)
from bvr_nodes.paths import executable, share_path

#: Lockstep start: wall s the actors stay frozen after this process has matched the joining
#: simulator, so that the other participants match it too (3 announcement periods of
#: :data:`FASTDDS_PROFILE`).
JOIN_SETTLE_S = 0.75
#: Wall s the simulator may take to join while the actors are frozen; then they are thawed and
#: the join is awaited for the rest of the startup timeout. A stopped process can hold a Fast
#: DDS shared-memory port lock that the joining participant then waits on (one CI run
#: timed out here after 120 s; a normal join takes well under a second).
JOIN_FROZEN_MAX_S = 15.0
#: Wall s to wait for the ``end`` event after the simulator exited 0.
END_EVENT_GRACE_S = 2.0


# --------------------------------------------------------------------------- one round

def _check_world(scenario: dict[str, Any], path: Path) -> None:
    """Build the World the simulator will build (JSBSim aircraft, launch-zone table, ...), so
    that a value only the core checks fails here, in one line, before any node starts (it
    cost a graph start-up and a misleading message). ~0.5 s."""
    from bvr_nodes.core.common.config import Scenario, from_dict
    from bvr_nodes.core.simulation.world import World

    os.environ.setdefault("JSBSIM_DEBUG", "0")  # no JSBSim banner on this process's stdout
    try:
        World(from_dict(Scenario, scenario))
    except (ConfigError, ValueError) as exc:
        raise ConfigError(f"{path}: {exc}") from None


class Round:
    """One engagement: start the graph, supervise it, stop it, summarise (the sequence in
    :mod:`bvr_nodes.orchestrator`)."""

    def __init__(self, opts: EngageOptions, stop_flag: Callable[[], bool],
                 log: Callable[[str], None], warn: Callable[[str], None] | None = None
                 ) -> None:
        self.opts = opts
        self.stop_flag = stop_flag
        self.log = log
        self.warn = warn or log  # what must reach the user even when ``log`` is quiet
        self.children: list[Child] = []
        self.events: list[dict] = []
        self.t_start_event: float | None = None
        self.t_end_event: float | None = None
        self.startup: dict[str, float] = {}  # wall s after the first launch
        self.sim: Child | None = None
        #: The round's summary once made (also when ``run`` raises).
        self.summary: dict[str, Any] | None = None
        #: Path → why it could not be written, for the files whose last write failed.
        self.write_errors: dict[str, str] = {}
        self.reserve: int | None = None  # hold_reserve's descriptor
        self.fault: EngageError | None = None  # found by an event callback, raised by _wait
        self.stalled: dict[str, float] = {}  # aircraft flagged as not answering: stall s
        self.actor_counters: dict[str, dict[str, float]] = {}
        self.bag_repair: str = ""  # the line saying the bag was repaired (or why not)

    # -- set-up -------------------------------------------------------------------------------
    def prepare(self) -> tuple[dict[str, Any], dict[str, str], list[NodeSpec]]:
        out = self.opts.out
        if (out / "bag").exists() or (out / "summary.json").exists():
            raise ConfigError(f"--out: {out} holds a run already; choose a new folder")
        load_scenario(self.opts.scenario)  # validates (size, aliases, keys), naming the problem
        base = load_yaml(self.opts.scenario, "scenario file")
        seats = seats_of(base, self.opts.blue, self.opts.red)
        check_artifacts(seats, self.opts, base)
        scenario = round_scenario(base, seats, self.opts.seed, self.opts.max_time_s,
                                  random_geometry=self.opts.random_geometry,
                                  fly_on_s=self.opts.fly_on_s)
        _check_world(scenario, self.opts.scenario)
        nodes = graph_nodes(seats, self.opts.record, self.opts.live, self.opts.crew)
        try:
            config_dir: Path | None = share_path("config")
        except FileNotFoundError:
            config_dir = None
        params = node_parameters(nodes, scenario, self.opts, base_parameters(config_dir))
        # An --out that cannot be written fails here, in one line, before any node starts.
        try:
            (out / "logs").mkdir(parents=True, exist_ok=True)
            self.reserve = hold_reserve(out)
            write_atomic(out / "scenario.yaml", yaml.safe_dump(scenario, sort_keys=False))
            write_atomic(out / "params.yaml",
                         "# ROS 2 parameter file written by bvr-engage for this round\n"
                         + yaml.safe_dump(params, sort_keys=False))
            write_atomic(out / "fastdds.xml", FASTDDS_PROFILE)
        except OSError as exc:
            release_reserve(self.reserve)
            self.reserve = None
            raise ConfigError(f"--out {out}: cannot write {os_error_text(exc)}") from exc
        return scenario, seats, nodes

    def _start(self, spec: NodeSpec, env: dict[str, str]) -> Child:
        args = [str(executable(spec.exe)), "--ros-args", "--params-file",
                str((self.opts.out / "params.yaml").resolve())]
        if spec.namespace:
            args += ["-r", f"__ns:=/{spec.namespace}"]
        log = self.opts.out / "logs" / f"{spec.label.replace('/', '.')}.log"
        child = Child(spec, args, env, log)
        self.children.append(child)
        return child

    def _write_graph(self, domain_id: int, state: str) -> None:
        data = {"domain_id": domain_id, "state": state, "orchestrator_pid": os.getpid(),
                "nodes": [{"node": c.spec.fqn, "pid": c.pid, "args": c.args,
                           "log": str(c.log_path) if not c.spec.foreground else None}
                          for c in self.children]}
        self._save(self.opts.out / "graph.json", json.dumps(data, indent=1),
                   say=state != "stopped")

    def _save(self, path: Path, text: str, say: bool = False) -> bool:
        """Write a small result file (:func:`write_atomic`); a failure is kept in
        :attr:`write_errors` instead of raised (``say``: and logged at once, the first time;
        :func:`~bvr_nodes.orchestrator.cli.main` reports the last files): a full disk must not
        stop the shutdown, nor cost the summary. Whether it was written."""
        try:
            write_atomic(path, text)
        except OSError as exc:
            why = f"{path}: {exc.strerror or exc}"
            if say and str(path) not in self.write_errors:
                self.log(f"cannot write {why} (the round goes on)")
            self.write_errors[str(path)] = why
            return False
        self.write_errors.pop(str(path), None)
        return True

    # -- supervision --------------------------------------------------------------------------
    def _check_children(self) -> None:
        for c in self.children:
            rc = c.poll()
            if rc is None or c.expected_exit:
                continue
            if c.spec.exe == "simulator_node" and rc == 0:
                c.expected_exit = True  # the engagement ended
                continue
            tail, last = c.log_tail(), c.last_error() if rc > 0 else ""  # a kill says itself
            error = f": {last}" if last else ""
            raise NodeDied(f"{c.spec.fqn} (pid {c.pid}) died unexpectedly ({_describe(rc)})"
                              f"{error}{disk_note(self.opts.out)}"
                              + (f"\nlog {c.log_path}:\n{tail}" if tail else ""))

    def _wait(self, done: Callable[[], bool], timeout_s: float, what: str,
              spin: Callable[[float], None]) -> None:
        """Spin until ``done()``; raises on a signal, a dead node, a fault an event or the
        graph revealed (:meth:`_check_graph`, about once a wall second), or ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        next_check = time.monotonic() + 1.0
        while not done():
            if time.monotonic() >= next_check:
                next_check = time.monotonic() + 1.0
                self._check_graph()
            if self.stop_flag():
                raise Interrupted("interrupted")
            self._check_children()
            if self.fault is not None:
                raise self.fault
            if time.monotonic() > deadline:
                raise StartupTimeout(f"timed out after {timeout_s:.0f} s waiting for {what}")
            spin(0.05)

    def run(self) -> dict[str, Any]:
        """Fly the round; returns its summary (also written to ``summary.json``). Raises
        :class:`EngageError` / :class:`Interrupted` after stopping the graph and writing the
        summary of what was seen."""
        t0 = time.monotonic()
        scenario, seats, nodes = self.prepare()
        profile = self.opts.out / "fastdds.xml"
        try:
            domain = self.opts.domain_id if self.opts.domain_id is not None else free_domain()
            env = child_env(domain, profile.resolve())
            ros = self.ros = _RosSide(domain, self._on_event, profile.resolve())
            ros.watch_actors([a["name"] for a in scenario["aircraft"]
                              if "actor_node" in SEAT_NODES[seats[a["name"]]]])
        except BaseException:
            release_reserve(self.reserve)
            self.reserve = None
            raise
        failure: BaseException | None = None
        t_launch = time.monotonic()
        try:
            announced = ros.announce(seats, scenario) if self.opts.record else []
            first, last = start_phases(nodes)
            t_launch = time.monotonic()
            for spec in first:
                self._start(spec, env)
            self._write_graph(domain, "starting")
            if announced:
                self._wait(lambda: ros.recorder_subscribed(announced),
                           self.opts.startup_timeout_s, "the recorder to subscribe", ros.spin)
            self._wait(lambda: all(ros.node_up(c.spec) for c in self.children),
                       self.opts.startup_timeout_s, "the nodes to come up", ros.spin)
            external = [a["name"] for a in scenario["aircraft"]
                        if seats[a["name"]] == "external"]
            if external:
                self.log(external_seat_help(external, domain))
                self._wait(lambda: ros.external_publishers(external),
                           self.opts.startup_timeout_s,
                           f"a setpoint publisher on {', '.join(f'/{n}/setpoint' for n in external)}"
                           " (the external tactics node)", ros.spin)
            primed = [a for a in scenario["aircraft"] if seats[a["name"]] in TACTICAL_SEATS]
            pubs = ros.priming_publishers([a["name"] for a in primed])
            self._wait(lambda: all(ros.all_matched(p) for p in pubs), self.opts.startup_timeout_s,
                       "the actors to match the priming setpoint", ros.spin)
            ros.prime(pubs, primed)
            ros.unannounce()  # before the simulator: it must not mistake one for a seat
            self.startup["nodes_up_s"] = round(time.monotonic() - t_launch, 3)
            # Lockstep: freeze the actors while the simulator joins, so that it cannot pass
            # its start gate (it waits for them) before the rest of the graph has matched it.
            frozen = [c for c in self.children if c.spec.exe in ("actor_node", "crew_node")] \
                if scenario["mode"] == "lockstep" else []
            for c in frozen:
                c.signal(signal.SIGSTOP)
            self.sim = self._start(last[0], env)
            self._write_graph(domain, "starting")
            if frozen:
                def joined() -> bool:
                    return ros.node_up(last[0]) and ros.events_matched()

                try:
                    self._wait(joined, min(JOIN_FROZEN_MAX_S, self.opts.startup_timeout_s),
                               "the simulator to join", ros.spin)
                except StartupTimeout:  # only a slow join: a simulator that died says so
                    for c in frozen:
                        c.signal(signal.SIGCONT)
                    self.log(f"the simulator had not joined after {JOIN_FROZEN_MAX_S:.0f} s "
                             "with the actors frozen; thawed them and waiting on")
                    self._wait(joined, self.opts.startup_timeout_s, "the simulator to join",
                               ros.spin)
                settle = time.monotonic() + JOIN_SETTLE_S
                self._wait(lambda: time.monotonic() >= settle, math.inf, "", ros.spin)
                for c in frozen:
                    c.signal(signal.SIGCONT)
            try:
                self._wait(lambda: self.t_start_event is not None or self.sim.poll() == 0,
                           self.opts.startup_timeout_s, "the first step", ros.spin)
            except StartupTimeout as exc:
                raise StartupTimeout(f"{exc} ({ros.events_diagnosis()})") from exc
            if self.t_start_event is None:  # it ran and ended, and this process never heard it
                raise EngageError("simulator_node ended without this process hearing its "
                                  f"events ({ros.events_diagnosis()})")
            startup_s = self.t_start_event - t_launch
            self.startup["first_step_s"] = round(startup_s, 3)
            self._write_graph(domain, "running")
            self.log(f"graph of {len(self.children)} nodes on ROS_DOMAIN_ID {domain} up in "
                     f"{startup_s:.1f} s; engagement running")
            if self.opts.live:
                for line in live_help(self.opts.pace):
                    self.log(line)
            self._wait(self._ended, math.inf, "the end", ros.spin)
        except (EngageError, Interrupted, OSError) as exc:
            if isinstance(exc, OSError):  # a node's log could not be created (a full disk)
                exc = EngageError(f"cannot write {os_error_text(exc)}"
                                  f"{disk_note(self.opts.out)}")
            failure = exc
            startup_s = (self.t_start_event - t_launch) if self.t_start_event else math.nan
        finally:
            mode = "normal" if failure is None else "stopped"
            stop_graph(self.children, mode)
            self.actor_counters = dict(ros.actor_stats)
            ros.close()
            release_reserve(self.reserve)  # room for the last files: the recorder is gone
            self.reserve = None
            self._write_graph(domain, "stopped")
        summary = self._summary(scenario, seats, domain, startup_s, time.monotonic() - t0,
                                failure)
        if self._repair_bag_of_a_dead_recorder():  # after the summary: it needs disk space
            summary["bag_repair"] = self.bag_repair
            self._save(self.opts.out / "summary.json",
                       json.dumps(summary, indent=1, default=_jsonable))
        if failure is not None:
            raise failure
        return summary

    def _ended(self) -> bool:
        if self.t_end_event is not None:
            return True
        sim = self.sim
        if sim is not None and sim.poll() == 0:  # ended; its end event may still be in flight
            deadline = time.monotonic() + END_EVENT_GRACE_S
            while self.t_end_event is None and time.monotonic() < deadline:
                self.ros.spin(0.05)
            return True
        return False

    def _on_event(self, data: str) -> None:
        try:
            event = json.loads(data)
        except json.JSONDecodeError:
            event = {"kind": "unparsed", "data": data}
        if not isinstance(event, dict):
            event = {"kind": "unparsed", "data": data}
        # The round id tells this round's simulator from another's on the same domain.
        round_id = event.get("round", "")
        if round_id != self.opts.round_id:
            if self.fault is None:
                self.fault = ForeignRound(
                    f"another round's simulator_node (round {round_id or 'without an id'}, "
                    f"{event.get('kind')} event, seed {event.get('seed', '?')}) publishes on "
                    f"/engagement/events of ROS_DOMAIN_ID {self.ros.domain_id}: two rounds "
                    "share this domain and would mix; give each its own --domain-id")
            return
        self.events.append(event)
        if event.get("kind") == "start" and self.t_start_event is None:
            self.t_start_event = time.monotonic()
        elif event.get("kind") == "end":
            self.t_end_event = time.monotonic()
        elif event.get("kind") == "lockstep_timeout":
            self._on_stall(event)

    def _stalled_nodes(self, aircraft: str) -> str:
        """The aircraft's nodes, the stopped ones (SIGSTOP, a debugger) named as such."""
        mine = [c for c in self.children if c.spec.namespace == aircraft]
        stopped = [c for c in mine if c.proc_state() in ("T", "t")]
        if stopped:
            return ", ".join(f"{c.spec.fqn} (pid {c.pid}) is stopped" for c in stopped)
        return f"one of {', '.join(c.spec.fqn for c in mine)} is not answering"

    def _on_stall(self, event: dict) -> None:
        """A lockstep time-out: say so on this process's output at once (once per stall of
        an aircraft), and end the round once an aircraft has not answered for
        ``hang_grace_s``."""
        stalled = event.get("stalled_s") or {}
        for name in event.get("aircraft") or []:
            s = float(stalled.get(name, 0.0))
            who = self._stalled_nodes(name)
            if s >= self.opts.hang_grace_s and self.fault is None:
                self.fault = NodeHung(
                    f"{who}: no command from {name} for {s:.0f} s (lockstep time-outs, "
                    f"--hang-grace {self.opts.hang_grace_s:g} s); the round was ended")
            elif s < self.stalled.get(name, math.inf):  # a new stall (it answered since)
                self.warn(f"no command from {name} for {s:.1f} s at t={event.get('time_s')} s "
                          f"sim: {who}; the round ends if it stays silent for "
                          f"{self.opts.hang_grace_s:g} s (--hang-grace)")
            self.stalled[name] = s

    def _check_graph(self) -> None:
        """About once a second from start-up on: a node of this round's name that is not
        this round's (the graph lists the name twice) means another round's graph."""
        twice = self.ros.duplicated_nodes([c.spec for c in self.children])
        if twice and self.fault is None:
            self.fault = ForeignRound(
                f"{', '.join(twice)} appear{'s' if len(twice) == 1 else ''} twice on "
                f"ROS_DOMAIN_ID {self.ros.domain_id}: a node of another round (or started by "
                "hand) shares this domain and would mix with this one; give each round its "
                "own --domain-id")

    def _repair_bag_of_a_dead_recorder(self) -> bool:
        """A recorder that died (``kill -9``) leaves a bag without its footer: repair it in
        place (:func:`bvr_nodes.bags.repair_bag`), so that any reader opens it as it
        is, and say so in one line (:attr:`bag_repair`). Not on a disk without room for a
        copy of the bag (a full disk killed the recorder): the line then says to run
        ``bvr-repair-bag`` once there is room. Whether there was anything to say."""
        if not self.opts.record:
            return False
        from bvr_nodes import bags

        bag = self.opts.out / "bag"
        if not bags.needs_repair(bag):  # closed by its recorder: the normal case
            return False
        recorder = next((c for c in self.children if c.spec.exe == "recorder_node"), None)
        why = f"the recorder {_describe(recorder.rc)}" if recorder is not None \
            and recorder.rc not in (None, 0) else "the recorder did not close its bag"
        try:
            size = sum(f.stat().st_size for f in bag.iterdir() if f.is_file())
            st = os.statvfs(bag)
            room = st.f_bavail * st.f_frsize
        except OSError:
            size, room = 0, 0
        if room < size + DISK_LOW_BYTES:
            self.bag_repair = (f"{why}; its bag {bag} is unterminated and the disk has no "
                               f"room to repair it ({room // 1024} KiB free); run "
                               f"bvr-repair-bag {bag} once there is")
        else:
            try:
                self.bag_repair = f"{why}; {bags.repair_bag(bag).summary()}"
            except (bags.RepairError, OSError) as exc:
                self.bag_repair = (f"{why} and its bag could not be repaired ({exc}); try "
                                   f"bvr-repair-bag {bag}")
        self.warn(self.bag_repair)
        return True

    def _summary(self, scenario: dict[str, Any], seats: dict[str, str], domain: int,
                 startup_s: float, total_s: float, failure: BaseException | None) -> dict:
        coalitions = {a["name"]: a.get("coalition", "red") for a in scenario["aircraft"]}
        s = summarise(self.events, coalitions, self.ros.stats, scenario.get("max_time_s"))
        if failure is not None:
            s["end_reason"] = ("interrupted" if isinstance(failure, Interrupted)
                               else "node_hung" if isinstance(failure, NodeHung)
                               else "foreign_round" if isinstance(failure, ForeignRound)
                               else "node_failed")
            s["error"] = str(failure).splitlines()[0]
        s["actor_counters"] = {name: {k: int(v) for k, v in c.items()}
                               for name, c in self.actor_counters.items()}

        rss = {c.spec.fqn: round(c.maxrss_kb / 1024.0, 1) for c in self.children}
        out = self.opts.out
        s.update({
            "seats": seats, "seed": scenario.get("seed"), "mode": scenario.get("mode"),
            "max_time_s": scenario.get("max_time_s"),
            "scenario": str(self.opts.scenario), "actor_model": self.opts.actor_model,
            "network": self.opts.network, "domain_id": domain, "round_id": self.opts.round_id,
            "startup_s": round(startup_s, 3), "startup_breakdown_s": self.startup,
            "total_wall_time_s": round(total_s, 3),
            "peak_rss_mb": rss, "graph_peak_rss_mb": round(sum(rss.values()), 1),
            "orchestrator_peak_rss_mb": round(
                resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
            "exit_codes": {c.spec.fqn: c.rc for c in self.children},
            "shutdown_signals": {c.spec.fqn: c.signals_sent for c in self.children},
            "bag": str(out / "bag") if self.opts.record else None,
            "events_path": str(out / "events.jsonl"),
            "summary_path": str(out / "summary.json"),
        })
        self.summary = s
        self._save(out / "events.jsonl", "".join(json.dumps(e) + "\n" for e in self.events))
        if self.write_errors:  # the summary says what is missing (graph.json, events.jsonl)
            s["write_errors"] = dict(self.write_errors)
        if not self._save(out / "summary.json", json.dumps(s, indent=1, default=_jsonable)):
            s["write_errors"] = dict(self.write_errors)
        return s
