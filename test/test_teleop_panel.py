"""teleop_node's instrument panel in a terminal, next to a real simulator.

Blue is the human seat (``ai: false``), red holds the trigger (:class:`live_graph.ClockPilot`),
the simulator runs in ``realtime`` at 4x. The teleop node runs in a tmux pane (a real terminal
multiplexer: the test reads the screen as a user would see it), in a bare pseudo-terminal
(``pty.openpty``: the bytes it writes, frame by frame), and with stdout on a file (one status
line a second, no control characters).
"""

from __future__ import annotations

import fcntl
import os
import pty
import re
import shlex
import shutil
import struct
import subprocess
import termios
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from live_graph import ClockPilot, node_command, scenario_file, start

pytestmark = [pytest.mark.graph, pytest.mark.slow]

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
TITLE = re.compile(r"^blue   t = +([0-9.]+) s", re.MULTILINE)
FIELDS = ("HDG ", "ALT ", "TAS ", "MACH ", "G ", "missiles left", "RADAR", "MWS", "DLINK",
          "LAST KNOWN", "STICK")


def _env(domain: int) -> dict[str, str]:
    return {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
            "PYTHONUNBUFFERED": "1", "JSBSIM_DEBUG": "0"}


TELEOP_ARGS = ("--ros-args", "-r", "__ns:=/blue", "-p", "panel_rate_hz:=20.0")


class TmuxPane:
    """The teleop node alone in a detached tmux session on a server of its own."""

    def __init__(self, domain: int, log_dir: Path) -> None:
        self.socket = f"bvr-test-{os.getpid()}-{domain}"
        env = " ".join(f"{k}={shlex.quote(v)}" for k, v in _env(domain).items())
        cmd = f"env {env} {shlex.join(node_command('teleop_node') + list(TELEOP_ARGS))}"
        cmd += f" 2>{shlex.quote(str(log_dir / 'teleop.err'))}"
        self._tmux("new-session", "-d", "-s", "panel", "-x", "100", "-y", "30", cmd)

    def _tmux(self, *args: str) -> str:
        return subprocess.run(["tmux", "-L", self.socket, "-f", "/dev/null", *args],
                              capture_output=True, text=True, timeout=10, check=True).stdout

    def screen(self) -> str:
        return self._tmux("capture-pane", "-p", "-t", "panel")

    def keys(self, keys: str) -> None:
        self._tmux("send-keys", "-t", "panel", *keys)

    def close(self) -> None:
        subprocess.run(["tmux", "-L", self.socket, "kill-server"], capture_output=True,
                       timeout=10, check=False)


class PtyTerminal:
    """The teleop node on a bare pseudo-terminal; the screen is the last frame it drew."""

    def __init__(self, domain: int, log_dir: Path) -> None:
        self.master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, 100, 0, 0))
        with open(log_dir / "teleop.err", "wb") as err:
            self.proc = subprocess.Popen(node_command("teleop_node") + list(TELEOP_ARGS),
                                         stdin=slave, stdout=slave, stderr=err,
                                         env={**os.environ, **_env(domain)})
        os.close(slave)
        self.data = bytearray()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        try:
            while chunk := os.read(self.master, 65536):
                self.data += chunk
        except OSError:
            pass

    def screen(self) -> str:
        frames = bytes(self.data).decode("utf-8", errors="replace").split("\x1b[H")
        return ANSI.sub("", frames[-2]) if len(frames) > 2 else ""

    def keys(self, keys: str) -> None:
        os.write(self.master, keys.encode())

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        os.close(self.master)


def _watch(pilot: ClockPilot, screen: Callable[[], str], keys: Callable[[str], None],
           timeout_s: float = 60.0) -> dict:
    """Watch the screen until the panel has shown every field, moved on in time, shown the
    missile warning and answered two throttle keys."""
    seen = {"times": set(), "warning": False, "throttle": False, "screens": []}
    sent = False
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        pilot.spin_until(lambda: False, 0.05)
        text = screen()
        m = TITLE.search(text)
        if not m or not all(f in text for f in FIELDS):
            continue
        seen["times"].add(float(m.group(1)))
        seen["screens"].append(text)
        seen["warning"] |= "MWS   MISSILE WARNING  brg" in text
        seen["throttle"] |= "thr 0.70" in text
        if not sent:
            keys("rr")
            sent = True
        if seen["warning"] and seen["throttle"] and len(seen["times"]) >= 3:
            break
    return seen


@pytest.fixture
def human_round(tmp_path: Path, ros_domain: int, ros_context):
    """A realtime round in which blue is the human seat; yields (pilot, start_simulator)."""
    scenario = scenario_file(tmp_path / "scenario.yaml", range_m=25_000.0, max_time_s=30.0,
                             aircraft={"blue": {"ai": False}}, mode="realtime",
                             realtime_factor=4.0)
    pilot = ClockPilot(ros_context, buttons={"red": 1}, fly=("red",))
    pilot.take_off()
    procs = []

    def start_simulator():
        procs.append(start("simulator_node", "-p", f"scenario:={scenario}", domain=ros_domain,
                           log_dir=tmp_path))
        return procs[-1]

    try:
        yield pilot, start_simulator
    finally:
        for p in procs:
            p.stop()
        pilot.close()


@pytest.mark.parametrize("terminal", ["tmux", "pty"])
def test_the_panel_redraws_in_place_and_follows_the_round(terminal: str, tmp_path: Path,
                                                          ros_domain: int, human_round) -> None:
    if terminal == "tmux" and shutil.which("tmux") is None:
        pytest.skip("tmux is not installed")
    pilot, start_simulator = human_round
    term = (TmuxPane if terminal == "tmux" else PtyTerminal)(ros_domain, tmp_path)
    try:
        sim = start_simulator()
        seen = _watch(pilot, term.screen, term.keys)
        log = (tmp_path / "teleop.err").read_text(errors="replace")
        assert len(seen["times"]) >= 3, (seen["screens"][-1:], log[-2000:], sim.stderr()[-1000:])
        assert seen["warning"], seen["screens"][-1]
        assert seen["throttle"], seen["screens"][-1]
        last = seen["screens"][-1]
        # Redrawn in place: the panel starts at the top row and is there once, not scrolled.
        assert last.splitlines()[0].startswith("blue   t = "), last
        assert last.count("HDG ") == 1 and "RADAR CONTACT  brg 270" in seen["screens"][0]
    finally:
        term.close()


def test_without_a_terminal_it_prints_one_status_line_a_second(tmp_path: Path, ros_domain: int,
                                                               human_round) -> None:
    pilot, start_simulator = human_round
    out_path = tmp_path / "teleop.out"
    with open(out_path, "wb") as out, open(tmp_path / "teleop.err", "wb") as err:
        teleop = subprocess.Popen(node_command("teleop_node") + list(TELEOP_ARGS),
                                  stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                  env={**os.environ, **_env(ros_domain)})
    try:
        t0 = time.monotonic()
        sim = start_simulator()
        assert pilot.spin_until(lambda: pilot.end() is not None, 60.0), sim.stderr()[-2000:]
        pilot.spin_until(lambda: False, 1.5)
        wall_s = time.monotonic() - t0
    finally:
        teleop.terminate()
        teleop.wait(timeout=10)
    text = out_path.read_text()
    lines = text.splitlines()
    assert 1 <= len(lines) <= wall_s + 2.0, lines  # once a second, not a flood
    status = [line for line in lines if line.startswith("blue t=")]
    assert len(status) >= 2 and "\x1b" not in text and "\r" not in text
    assert any("radar contact 270/" in line for line in status), status
    assert any("MISSILE WARNING" in line for line in status), status
