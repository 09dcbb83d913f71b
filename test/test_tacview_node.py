"""tacview_node: the real-time telemetry protocol (pure), and a real node streaming a lockstep
round to clients written here, read back with the independent ACMI parser ``pyacmi``.

The graph: ``simulator_node`` (lockstep, ``wait_for_nodes:=none``) flown by
:class:`live_graph.ClockPilot` with constant commands (red holds the trigger), ``recorder_node``
(the bag) and ``tacview_node``; the received stream must hold the objects and tracks of the
``.acmi`` that ``bvr-report`` exports from the bag of the same round, and the states the pilot
heard.
"""

from __future__ import annotations

import math
import socket
import threading
import time
from pathlib import Path

import pytest
from live_graph import NAMES, ClockPilot, free_port, scenario_file, start
from pyacmi.acmi import Acmi

from bvr_nodes.analysis.acmi import write_acmi
from bvr_nodes.analysis.report import acmi_record, read_bag
from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.live.tacview import LiveAcmi
from bvr_nodes.live.tacview_server import (
    HandshakeError,
    TelemetryServer,
    client_handshake,
    crc64_we,
    host_handshake,
    parse_client_handshake,
    password_accepted,
    password_hash,
)
from bvr_nodes.nodes import convert

pytestmark = [pytest.mark.graph, pytest.mark.slow]

END_MARK = b"round ended"


# --- protocol (pure) -------------------------------------------------------------------------

def test_password_hashes_match_the_published_vectors() -> None:
    assert crc64_we(b"123456789") == 0x62EC59E3F1A4F00A  # CRC-64/WE check value
    assert password_hash("local") == "16d6497244e5930b"
    assert password_hash("zerosugar") == "b8cd9b02e5dcacbd"
    assert password_hash("") == "0" == password_hash("", "crc32")
    assert password_accepted("anything", "")  # no password: anyone
    assert password_accepted("16D6497244E5930B", "local")
    assert password_accepted(password_hash("local", "crc32"), "local")  # older Tacview
    assert not password_accepted("0", "local")


def test_handshakes_round_trip_and_bad_ones_are_named() -> None:
    assert host_handshake("bvr") == b"XtraLib.Stream.0\nTacview.RealTimeTelemetry.0\nbvr\n\0"
    assert parse_client_handshake(client_handshake("Tacview", "local")) == (
        "Tacview", "16d6497244e5930b")
    with pytest.raises(HandshakeError, match="protocol"):
        parse_client_handshake(b"XtraLib.Stream.1\nTacview.RealTimeTelemetry.0\nx\n0\0")
    with pytest.raises(HandshakeError, match="lines"):
        parse_client_handshake(b"XtraLib.Stream.0\0")


def _state(t_s: float, east_m: float) -> AircraftState:
    values = dict.fromkeys(convert.STATE_FIELDS, 0.0)
    values.update(time_s=t_s, lat_rad=math.radians(30.0),
                  lon_rad=math.radians(120.0 + east_m / 96_000.0), east_m=east_m,
                  altitude_m=9000.0, up_m=9000.0, heading_rad=math.pi / 2, v_east_mps=300.0)
    return AircraftState(**values)


def test_stream_frames_launch_removal_and_a_late_snapshot() -> None:
    live = LiveAcmi([("red", "red", "f16"), ("blue", "blue", "f16")], 30.0, 120.0)
    out = ""
    for k in range(6):
        t = round(0.2 * k, 1)
        out += live.aircraft("red", t, _state(t, -10_000.0 + 60.0 * k))
        out += live.aircraft("blue", t, _state(t, 10_000.0 - 60.0 * k))
        if k == 1:  # a step's launch event carries the time of the step before
            out += live.missiles(t, {1: (-9_900.0, 0.0, 9000.0)})
            out += live.event({"time_s": 0.0, "kind": "launch", "aircraft": "red",
                               "missile_id": 1, "target": "blue", "range_m": 20_000.0})
        elif k > 1:
            out += live.missiles(t, {1: (-9_900.0 + 800.0 * k, 0.0, 9000.0)})
        if k == 3:
            snapshot = live.snapshot()
            out_then = len(out)
    out += live.event({"time_s": 0.8, "kind": "hit", "aircraft": "red", "missile_id": 1,
                       "target": "blue"})
    out += live.event({"time_s": 1.0, "kind": "end", "reason": "outcome"})
    frames = out.split("#")[1:]
    assert frames[0].startswith("0.00\n") and "1001,T=" in frames[0]  # launched at t = 0
    assert "Parent=101" in frames[0] and "CallSign=red-1" in frames[0]
    assert "Message|101|1001|red launches missile 1 at blue" in frames[0]
    hit = next(f for f in frames if f.startswith("0.80"))
    assert "102,T=" in hit and "Destroyed|102|1001|" in hit and hit.endswith("-102\n-1001\n")
    assert "102,T=" not in frames[-1] and "round ended: outcome" in frames[-1]
    # The late client's snapshot: header, then every object present with all its properties.
    assert snapshot.startswith("FileType=text/acmi/tacview\nFileVersion=2.2\n")
    frame = snapshot.split("#", 1)[1]
    assert all(f"CallSign={c}" in frame for c in ("red", "blue", "red-1"))
    assert "Type=" not in out[out_then:].split("#0.60")[1]  # nothing introduced twice


def test_without_clients_no_text_is_built_yet_a_late_client_gets_every_object() -> None:
    live = LiveAcmi([("red", "red", "f16"), ("blue", "blue", "f16")], 30.0, 120.0)
    live.emit = False  # what the node sets while nobody is connected
    out = ""
    for k in range(4):
        t = round(0.2 * k, 1)
        out += live.aircraft("red", t, _state(t, -10_000.0))
        out += live.aircraft("blue", t, _state(t, 10_000.0))
    out += live.event({"time_s": 0.6, "kind": "crash", "aircraft": "blue", "reason": "floor"})
    out += live.aircraft("red", 1.0, _state(1.0, -9_000.0))
    assert out == ""
    frames = live.snapshot().split("#")[1:]
    assert len(frames) == 1 and frames[0].startswith("0.60\n")  # red, at its last sample sent
    assert "CallSign=red" in frames[0] and "CallSign=blue" not in frames[0]  # blue crashed
    # The round ends; the next one (a new simulator) starts a new stream.
    live.event({"time_s": 1.0, "kind": "end", "reason": "all_down"})
    assert live.ended and live.round == 0
    live.event({"time_s": 0.0, "kind": "start"})
    assert live.round == 1 and not live.ended and live.present == {}


def _parse(text: str, path: Path) -> Acmi:
    path.write_text(text, encoding="utf-8")
    acmi = Acmi()
    acmi.load_acmi(str(path))
    return acmi


def test_server_refuses_a_wrong_password_and_serves_the_right_one(tmp_path: Path) -> None:
    log: list[str] = []
    server = TelemetryServer(lambda: "FileType=text/acmi/tacview\nFileVersion=2.2\n",
                             port=0, password="local", log=log.append)
    server.start()
    try:
        for pw, served in (("wrong", False), ("local", True)):
            client = TacviewClient(server.port, password=pw)
            text = client.read_until(b"FileVersion=2.2", timeout_s=5.0)
            assert (b"FileVersion=2.2" in text) == served, (pw, text, log)
            client.close()
        assert any("wrong password" in line for line in log), log
    finally:
        server.stop()


# --- a test client ---------------------------------------------------------------------------

class TacviewClient:
    """A Tacview stand-in: handshake, then collect the stream in a thread (or never read)."""

    def __init__(self, port: int, name: str = "pytest", password: str = "",
                 read: bool = True, rcvbuf: int = 0) -> None:
        self.sock = socket.socket()
        if rcvbuf:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        self.sock.settimeout(10.0)
        self.sock.connect(("127.0.0.1", port))
        greeting = b""
        while b"\0" not in greeting:
            chunk = self.sock.recv(1)
            assert chunk, "host closed during the handshake"
            greeting += chunk
        assert greeting == host_handshake("bvr_nodes"), greeting
        self.sock.sendall(client_handshake(name, password))
        self.data = bytearray()
        self.closed = threading.Event()
        if read:
            threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        try:
            while chunk := self.sock.recv(65536):
                self.data += chunk
        except OSError:
            pass
        self.closed.set()

    def read_until(self, mark: bytes, timeout_s: float) -> bytes:
        deadline = time.monotonic() + timeout_s
        while mark not in self.data and not self.closed.is_set() and time.monotonic() < deadline:
            time.sleep(0.02)
        return bytes(self.data)

    def text(self) -> str:
        return bytes(self.data).decode("utf-8")

    def close(self) -> None:
        self.sock.close()


# --- the node in a round ---------------------------------------------------------------------

@pytest.fixture
def pilot(ros_context):
    # Answering states, not /clock: every state the node streams is one the pilot heard.
    node = ClockPilot(ros_context, buttons={"red": 1}, answer_states=True)
    yield node
    node.close()


def _wait_for_readers(pilot: ClockPilot, readers: int, sim) -> None:
    """Until ``readers`` other nodes hear every aircraft's state, the markers and the events
    (the pilot hears states and events itself), so that nothing misses step 0."""
    topics = {**{f"/{n}/state": readers + 1 for n in NAMES}, "/visualization/markers": readers,
              "/engagement/events": readers + 1}
    assert pilot.spin_until(lambda: pilot.states_matched() and all(
        pilot.subscribers(t) >= k for t, k in topics.items()), 30.0), {
        t: pilot.subscribers(t) for t in topics} | {"own readers matched": pilot.states_matched(),
        "sim": sim.stderr()[-2000:]}


def _fly_round(pilot: ClockPilot, sim, timeout_s: float = 120.0) -> dict:
    pilot.take_off()
    assert pilot.spin_until(lambda: pilot.end() is not None, timeout_s), sim.stderr()[-3000:]
    assert sim.wait(20.0) == 0, sim.stderr()[-3000:]
    return pilot.end()


def _tracks(acmi: Acmi) -> dict[str, dict]:
    """Per object id: its properties, removal time and samples ``{t: (lon, lat, alt, roll,
    pitch, yaw)}``."""
    out = {}
    for oid, o in acmi.objects.items():
        lon = o.data.get("Longitude", {})
        samples = {round(t, 2): (v, o.data["Latitude"][t], o.data["Altitude"][t],
                                 o.data["Roll"][t], o.data["Pitch"][t], o.data["Yaw"][t])
                   for t, v in lon.items()}
        out[oid] = {"props": (o.name, o.coalition(), o.call_sign(), o.tags, o.parent()),
                    "removed_at": o.removed_at, "samples": samples}
    return out


def test_a_client_gets_the_round_as_the_bag_export_and_the_states_show_it(
        tmp_path: Path, ros_domain: int, pilot: ClockPilot) -> None:
    scenario = scenario_file(tmp_path / "scenario.yaml", range_m=25_000.0, max_time_s=40.0)
    port = free_port()
    tacview = start("tacview_node", "-p", f"scenario:={scenario}", "-p", f"port:={port}",
                    domain=ros_domain, log_dir=tmp_path)
    recorder = start("recorder_node", "-p", f"bag_path:={tmp_path / 'bag'}", "-p",
                     "log_time:=clock_topic", domain=ros_domain, log_dir=tmp_path)
    sim = start("simulator_node", "-p", f"scenario:={scenario}", "-p", "wait_for_nodes:=none",
                "-p", "startup_timeout_s:=60.0", domain=ros_domain, log_dir=tmp_path)
    try:
        client = _connect(port, tacview)
        _wait_for_readers(pilot, 2, sim)
        late: list[TacviewClient] = []
        pilot.on_step = lambda ns: late.append(TacviewClient(port, "late")) if (
            ns == 10 * convert.NS_PER_S) else None
        end = _fly_round(pilot, sim)
        text = client.read_until(END_MARK, 20.0)
        assert END_MARK in text, (text[-500:], tacview.stderr()[-2000:])
        assert late and END_MARK in late[0].read_until(END_MARK, 20.0)
    finally:
        assert recorder.stop() == 0, recorder.stderr()[-2000:]
        code = tacview.stop()
    assert code == 0 and "Traceback" not in tacview.stderr(), tacview.stderr()[-3000:]
    assert end["reason"] == "outcome", end
    assert recorder.returncode == 0

    live = _parse(_acmi_text(client), tmp_path / "live.acmi")
    eng = read_bag(tmp_path / "bag")  # the bag's scenario.yaml: beside it, as bvr-engage's
    write_acmi(acmi_record(eng, "bag export"), tmp_path / "export.acmi")
    export = _parse((tmp_path / "export.acmi").read_text(), tmp_path / "export_copy.acmi")
    got, want = _tracks(live), _tracks(export)

    # The same objects with the same properties and removals.
    assert set(got) == set(want) and {"101", "102", "1001"} <= set(got)
    assert {k: v["props"] for k, v in got.items()} == {k: v["props"] for k, v in want.items()}
    assert {k: v["removed_at"] for k, v in got.items()} == {
        k: v["removed_at"] for k, v in want.items()}
    assert got["102"]["removed_at"] == pytest.approx(end["stats"]["sim_time_s"])  # blue hit
    # The same samples: aircraft to the last digit written, missiles in position (their
    # attitude comes from the previous point live, from the next one in the export).
    checked = 0
    for oid, track in want.items():
        assert sorted(got[oid]["samples"]) == sorted(track["samples"]), oid
        n = 6 if int(oid, 16) < 0x1000 else 3
        for t, sample in track["samples"].items():
            assert got[oid]["samples"][t][:n] == pytest.approx(sample[:n], abs=1e-6), (oid, t)
            checked += 1
    assert checked > 250  # 2 aircraft x 108 steps, 4 missiles at the marker rate

    # And what the simulator published: every aircraft state up to its removal.
    for i, name in enumerate(NAMES):
        samples = got[f"{0x101 + i:x}"]["samples"]
        removed = got[f"{0x101 + i:x}"]["removed_at"] or math.inf
        stamps = [ns for ns in pilot.states[name] if ns / 1e9 <= removed + 1e-6]
        assert sorted(samples) == [round(ns / 1e9, 2) for ns in sorted(stamps)]
        for ns in stamps:
            s = convert.joint_state_to_state(pilot.states[name][ns])
            lon, lat, alt, roll, pitch, yaw = samples[round(ns / 1e9, 2)]
            assert alt == pytest.approx(s.altitude_m, abs=0.05)
            assert lon == pytest.approx(math.degrees(s.lon_rad), abs=1e-7)
            assert lat == pytest.approx(math.degrees(s.lat_rad), abs=1e-7)
            assert yaw == pytest.approx(math.degrees(s.heading_rad) % 360.0, abs=0.06)
            assert (roll, pitch) == pytest.approx(
                (math.degrees(s.roll_rad), math.degrees(s.pitch_rad)), abs=0.06)

    # The late client: the header and every object present, then the same live samples.
    joined = _parse(_acmi_text(late[0]), tmp_path / "late.acmi")
    assert {o.call_sign() for o in joined.objects.values()} >= {"red", "blue", "red-1"}
    aircraft_from = min(t for o in ("101", "102") for t in _tracks(joined)[o]["samples"])
    assert 9.0 <= aircraft_from <= 10.2
    for oid, track in _tracks(joined).items():
        assert track["props"] == got[oid]["props"]
        for t, sample in track["samples"].items():
            assert sample == got[oid]["samples"][t], (oid, t)
    (tmp_path / "received.acmi").write_text(_acmi_text(client))


def _connect(port: int, tacview) -> TacviewClient:
    deadline = time.monotonic() + 30.0
    while True:
        try:
            return TacviewClient(port)
        except (ConnectionRefusedError, AssertionError) as exc:
            if time.monotonic() > deadline or tacview.returncode is not None:
                raise AssertionError(
                    f"tacview_node not listening: {tacview.stderr()[-2000:]}") from exc
            time.sleep(0.1)


def _acmi_text(client: TacviewClient) -> str:
    return client.text().split("\0", 1)[0]


def test_a_client_that_never_reads_is_dropped_and_does_not_stall_the_round(
        tmp_path: Path, ros_domain: int, ros_context) -> None:
    scenario = scenario_file(tmp_path / "scenario.yaml", range_m=60_000.0, max_time_s=60.0)
    for stuck in (False, True):
        pilot = ClockPilot(ros_context)
        port = free_port()
        tacview = start("tacview_node", "-p", f"scenario:={scenario}", "-p", f"port:={port}",
                        "-p", "max_lag_bytes:=4096", "-p", "send_buffer_bytes:=4096",
                        domain=ros_domain, log_dir=tmp_path)
        sim = start("simulator_node", "-p", f"scenario:={scenario}", "-p",
                    "wait_for_nodes:=none", "-p", "startup_timeout_s:=60.0",
                    domain=ros_domain, log_dir=tmp_path)
        try:
            probe = _connect(port, tacview)  # the node is up; then the one under test
            probe.close()
            client = TacviewClient(port, read=False, rcvbuf=4096) if stuck else None
            _wait_for_readers(pilot, 1, sim)
            end = _fly_round(pilot, sim)  # the whole round, within _fly_round's limit
            assert end["stats"]["steps"] == 300
            if stuck:
                deadline = time.monotonic() + 10.0
                while "dropped" not in tacview.stderr() and time.monotonic() < deadline:
                    time.sleep(0.1)
                log = tacview.stderr()
                assert "client pytest" in log and "dropped: fell behind" in log, log[-2000:]
                # The host closed it: what was sent before the drop, then the end of stream.
                client.sock.settimeout(10.0)
                try:
                    while client.sock.recv(65536):
                        pass
                except ConnectionResetError:
                    pass  # closed with data still unsent: as good as an end of stream
        finally:
            tacview.stop()
            pilot.close()
