"""The node processes and the round's files: start, watch, signal and reap children that die
with the orchestrator; write small files atomically and hold disk space for the last ones.

| name | what |
| --- | --- |
| ``DRAIN_WINDOW_S``, ``DRAIN_IDLE_SHARE``, ``DRAIN_MAX_S`` | when the graph counts as idle (:func:`wait_for_idle`) |
| ``RESERVE_BYTES``, ``RESERVE_NAME``, ``DISK_LOW_BYTES`` | the disk reserve of a round; below what free space a death is the disk's |
| ``PDEATHSIG``, ``PR_SET_PDEATHSIG`` | the signal a node gets when the orchestrator dies; ``prctl``'s option |
| ``Child`` | one node process: own session, log file, peak RSS, CPU time, last error |
| ``signal_all``, ``wait_all``, ``escalate`` | signal children (then SIGCONT); wait for them; SIGTERM / SIGKILL stragglers |
| ``wait_for_idle`` | wait until every running child idles |
| ``write_atomic`` | a small file through ``<path>.tmp`` and a rename |
| ``os_error_text``, ``disk_note`` | ``<path>: <strerror>``; the note that a disk is full |
| ``hold_reserve``, ``release_reserve`` | take / give back the space of the round's last files |
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bvr_nodes.orchestrator.graph import NodeSpec

#: The graph has drained (the recorder has written what it was sent) when no node's CPU time
#: grows by more than this share of ``DRAIN_WINDOW_S`` (idle nodes use ~1 %); at most
#: ``DRAIN_MAX_S``.
DRAIN_WINDOW_S, DRAIN_IDLE_SHARE, DRAIN_MAX_S = 0.3, 0.1, 20.0


#: Bytes a nameless file in ``<out>`` holds (:func:`hold_reserve`) from the start of a round
#: until its last files (graph, events, summary: a few KiB each) are written, so that a disk
#: the recorder filled up still takes them. ``RESERVE_NAME``: its name where the file system
#: has no ``O_TMPFILE`` (unlinked at once).
RESERVE_BYTES = 256 * 1024
RESERVE_NAME = ".bvr-engage.reserve"
#: With less than this free on the output's file system, a node's death is reported as the
#: disk being full (its log may not even hold its traceback then).
DISK_LOW_BYTES = 1 << 20
#: Signal a node gets when the orchestrator dies (``prctl(PR_SET_PDEATHSIG)``), SIGKILL if not
#: named: the recorder closes its bag on SIGTERM, the teleop seat restores the terminal; the
#: others hold nothing, and SIGKILL also ends an actor frozen with SIGSTOP.
PDEATHSIG = {"recorder_node": signal.SIGTERM, "teleop_node": signal.SIGTERM}
PR_SET_PDEATHSIG = 1


# --------------------------------------------------------------------------- processes

def _describe(rc: int) -> str:
    if rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exited with code {rc}"


_PRCTL: list[Any] = []  # libc's prctl, looked up once (before any fork)


def _die_with_parent(sig: int) -> Callable[[], None] | None:
    """A ``preexec_fn`` that has the kernel send ``sig`` to the child when this process dies.

    Without it a ``kill -9`` of the orchestrator leaves the whole graph running under PID 1
    (each child is in its own session, so nothing else reaches it). ``PR_SET_PDEATHSIG`` fires
    when the *thread* that forked the child ends: children must be started from a thread that
    lives as long as the orchestrator (``bvr-engage`` starts them from its main thread). If
    the orchestrator died between the fork and the ``prctl`` (the child's parent is no longer
    it), the child exits at once instead of starting. Everything is looked up before the fork;
    the child only calls ``prctl`` and ``getppid``. ``None`` where libc has no ``prctl``.
    """
    if not _PRCTL:
        try:
            _PRCTL.append(ctypes.CDLL(None, use_errno=True).prctl)
        except (OSError, AttributeError):
            _PRCTL.append(None)
    prctl = _PRCTL[0]
    if prctl is None:
        return None
    parent = os.getpid()
    args = (ctypes.c_int(PR_SET_PDEATHSIG), ctypes.c_ulong(int(sig)), ctypes.c_ulong(0),
            ctypes.c_ulong(0), ctypes.c_ulong(0))

    def preexec() -> None:
        prctl(*args)
        if os.getppid() != parent:
            os._exit(1)

    return preexec


class Child:
    """One node process: own session (a terminal's Ctrl-C reaches only the orchestrator),
    output to a log file, reaped with ``wait4`` for its peak RSS, and killed by the kernel if
    the orchestrator dies (:func:`_die_with_parent`, :data:`PDEATHSIG`)."""

    def __init__(self, spec: NodeSpec, args: list[str], env: dict[str, str],
                 log_path: Path) -> None:
        self.spec = spec
        self.args = args
        self.log_path = log_path
        self.rc: int | None = None
        self.maxrss_kb = 0
        self.expected_exit = False  # the simulator's own end, or our shutdown
        self.signals_sent: list[str] = []  # shutdown signals it got while running (summary)
        self.started_at = time.monotonic()
        # preexec_fn in a process with threads (DDS's, in C++): safe here, the child runs only
        # prctl and getppid (no lock another thread may hold) before its exec.
        preexec = _die_with_parent(PDEATHSIG.get(spec.exe, signal.SIGKILL))
        if spec.foreground:
            self.proc = subprocess.Popen(args, env=env, start_new_session=True,
                                         preexec_fn=preexec)  # noqa: PLW1509
        else:
            with open(log_path, "wb") as log:
                self.proc = subprocess.Popen(args, env=env, stdin=subprocess.DEVNULL,
                                             stdout=log, stderr=subprocess.STDOUT,
                                             start_new_session=True,
                                             preexec_fn=preexec)  # noqa: PLW1509
        self.pid = self.proc.pid

    def poll(self) -> int | None:
        """Exit code (negative: the signal) once it has ended, else ``None``."""
        if self.rc is None:
            try:
                pid, status, usage = os.wait4(self.pid, os.WNOHANG)
            except ChildProcessError:
                pid, status, usage = self.pid, 0, None
            if pid == self.pid:
                self.rc = os.waitstatus_to_exitcode(status) if usage is not None else 0
                self.maxrss_kb = usage.ru_maxrss if usage is not None else 0
                self.proc.returncode = self.rc  # Popen must not reap it again
        return self.rc

    def signal(self, sig: int) -> None:
        if self.poll() is None:
            if sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                self.signals_sent.append(signal.Signals(sig).name)
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.pid, sig)  # its session's process group: it and any child

    def proc_state(self) -> str:
        """Its state letter in ``/proc/<pid>/stat`` (``T``: stopped), ``""`` once gone."""
        try:
            with open(f"/proc/{self.pid}/stat", encoding="ascii") as fh:
                return fh.read().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            return ""

    def cpu_ticks(self) -> int:
        """User + system CPU time in clock ticks (``/proc/<pid>/stat``), 0 once gone."""
        try:
            with open(f"/proc/{self.pid}/stat", encoding="ascii") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            return int(fields[11]) + int(fields[12])
        except (OSError, IndexError, ValueError):
            return 0

    def last_error(self, max_chars: int = 300) -> str:
        """The last error its log holds: an ``[ERROR]`` / ``[FATAL]`` record's message or a
        traceback's exception line (``OSError: [Errno 28] No space left on device``), else
        ``""``; what the one-line failure message quotes."""
        if self.spec.foreground:
            return ""
        try:
            text = self.log_path.read_text(errors="replace").splitlines()[-40:]
        except OSError:
            return ""
        for line in reversed(text):
            line = line.strip()
            record = re.match(r"\[(ERROR|FATAL)\] \[[^]]*\] \[[^]]*\]: (.*)", line)
            if record:
                line = record.group(2)
            elif not re.match(r"[\w.]+(Error|Exception)\b", line):
                continue
            return line if len(line) <= max_chars else line[:max_chars - 3] + "..."
        return ""

    def log_tail(self, lines: int = 8) -> str:
        if self.spec.foreground:
            return ""
        try:
            text = self.log_path.read_text(errors="replace").rstrip().splitlines()
        except OSError:
            return ""
        return "\n".join("    " + (ln if len(ln) <= 200 else ln[:197] + "...")
                         for ln in text[-lines:])


def signal_all(children: list[Child], sig: int) -> None:
    """``sig`` to every child, then SIGCONT: a child frozen with SIGSTOP (an actor while the
    simulator joins) takes a handled signal only once it runs again, so it would never act on
    a SIGINT or SIGTERM without it. Their exits are expected now."""
    for c in children:
        c.expected_exit = True
        c.signal(sig)
        if sig != signal.SIGKILL:
            c.signal(signal.SIGCONT)


def wait_all(children: list[Child], until: float) -> bool:
    """Poll until every child has ended or ``time.monotonic() >= until``; all ended?"""
    while any(c.poll() is None for c in children):
        if time.monotonic() >= until:
            return False
        time.sleep(0.02)
    return True


def escalate(children: list[Child], t0: float, sigterm_at: float, sigkill_at: float) -> None:
    """After a SIGINT at ``t0``: SIGTERM at ``t0 + sigterm_at``, SIGKILL at ``t0 + sigkill_at``
    to whoever is still running; reaps every child."""
    for sig, at in ((signal.SIGTERM, sigterm_at), (signal.SIGKILL, sigkill_at)):
        if wait_all(children, t0 + at):
            return
        signal_all([c for c in children if c.poll() is None], sig)
    wait_all(children, time.monotonic() + 5.0)


def wait_for_idle(children: list[Child], max_s: float = DRAIN_MAX_S) -> bool:
    """Wait until every running child idles (its CPU time grows by less than
    ``DRAIN_IDLE_SHARE`` of a ``DRAIN_WINDOW_S`` window); ``False`` after ``max_s``."""
    tick_s = 1.0 / os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + max_s
    last = [c.cpu_ticks() for c in children]
    while time.monotonic() < deadline:
        time.sleep(DRAIN_WINDOW_S)
        now = [c.cpu_ticks() for c in children]
        busy = [c for c, a, b in zip(children, last, now) if c.poll() is None
                and (b - a) * tick_s >= DRAIN_IDLE_SHARE * DRAIN_WINDOW_S]
        if not busy:
            return True
        last = now
    return False


# --------------------------------------------------------------------------- files

def write_atomic(path: Path, text: str) -> None:
    """``text`` to ``path`` through ``<path>.tmp`` and a rename: a reader never sees half a
    file, and a write that fails (a full disk) leaves neither a ``.tmp`` nor a truncated
    ``path`` behind. Raises the ``OSError``."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def os_error_text(exc: OSError) -> str:
    """``<path>: <strerror>``: the one line that says what could not be done where."""
    what = exc.strerror or str(exc)
    return f"{exc.filename}: {what}" if exc.filename is not None else what


def disk_note(path: Path) -> str:
    """``; the disk of <path> is full (<n> KiB free)`` if it has less than
    :data:`DISK_LOW_BYTES` left, else ``""``: a node that died of a full disk may not even have
    its traceback in its log."""
    try:
        st = os.statvfs(path)
    except OSError:
        return ""
    free = st.f_bavail * st.f_frsize
    return f"; the disk of {path} is full ({free // 1024} KiB free)" \
        if free < DISK_LOW_BYTES else ""


def hold_reserve(out: Path) -> int:
    """Take :data:`RESERVE_BYTES` on ``out``'s file system for the round's last files; the
    descriptor to give to :func:`release_reserve`.

    The space is held by a file without a name (``O_TMPFILE``, else unlinked at once), written
    with zeros so that the blocks are really taken: closing the descriptor frees it, and so
    does the kernel when this process dies, ``kill -9`` included: nothing is ever left behind.
    Raises the ``OSError``.
    """
    try:
        fd = os.open(out, os.O_TMPFILE | os.O_WRONLY, 0o600)
    except (OSError, AttributeError):  # a file system (or platform) without O_TMPFILE
        path = out / RESERVE_NAME
        fd = os.open(path, os.O_CREAT | os.O_WRONLY | os.O_TRUNC, 0o600)
        with contextlib.suppress(OSError):
            path.unlink()
    try:
        view = memoryview(bytes(RESERVE_BYTES))
        while view:
            view = view[os.write(fd, view):]
    except BaseException:
        os.close(fd)
        raise
    return fd


def release_reserve(fd: int | None) -> None:
    if fd is not None:
        with contextlib.suppress(OSError):
            os.close(fd)
