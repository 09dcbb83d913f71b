"""foxglove_node in a short lockstep round, watched by a Foxglove WebSocket client written here.

The client speaks the Foxglove WebSocket protocol over a plain RFC 6455 socket (no client
library: ``websockets`` is not installed): it offers the subprotocols ``foxglove.sdk.v1``
(what foxglove-sdk 0.30 serves) and ``foxglove.websocket.v1``, reads ``serverInfo`` and
``advertise``, subscribes, and decodes the binary message frames (opcode 0x01) — the scene
with the protobuf schema the server advertises, the plots as JSON. The pilot flies both
aircraft with constant commands and publishes a tactic posterior and a setpoint each step (as
tactics_node would); the scene must show where the simulator put every aircraft.
"""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from live_graph import NAMES, ClockPilot, free_port, scenario_file, start
from sensor_msgs.msg import JointState

from bvr_nodes.core.tactics.maneuvers import MANEUVER_NAMES
from bvr_nodes.nodes import convert, qos, share_path

pytestmark = [pytest.mark.graph, pytest.mark.slow]

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")


class FoxgloveClient:
    """A minimal Foxglove WebSocket client: handshake, JSON ops, binary message frames."""

    def __init__(self, port: int, timeout_s: float = 10.0) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: {', '.join(SUBPROTOCOLS)}\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise ConnectionError(f"closed during the upgrade: {head!r}")
            head += chunk
        self.response = head.decode()
        self._buf = b""
        self.ops: list[dict] = []
        self.channels: dict[int, dict] = {}
        self.messages: dict[int, list[tuple[int, bytes]]] = {}  # subscription -> (ns, payload)
        self.times: list[int] = []
        self.error: BaseException | None = None

    @property
    def subprotocol(self) -> str:
        return next((line.split(":", 1)[1].strip() for line in self.response.splitlines()
                     if line.lower().startswith("sec-websocket-protocol:")), "")

    def _read(self, n: int) -> bytes:
        while len(self._buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self._buf += chunk
        out, self._buf = self._buf[:n], self._buf[n:]
        return out

    def recv_frame(self) -> tuple[int, bytes]:
        b0, b1 = self._read(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", self._read(2))[0]
        elif n == 127:
            n = struct.unpack(">Q", self._read(8))[0]
        assert not b1 & 0x80, "a server frame must not be masked"
        return b0 & 0x0F, self._read(n)

    def send_json(self, op: dict) -> None:
        data, mask = json.dumps(op).encode(), os.urandom(4)
        n = len(data)
        head = bytes([0x81]) + (bytes([0x80 | n]) if n < 126 else
                                bytes([0x80 | 126]) + struct.pack(">H", n))
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def handle(self, opcode: int, data: bytes) -> None:
        if opcode == 0x1:  # text: a JSON op
            op = json.loads(data)
            self.ops.append(op)
            if op.get("op") == "advertise":
                self.channels.update({c["id"]: c for c in op["channels"]})
        elif opcode == 0x2 and data[0] == 0x01:  # binary: message data
            sub, log_ns = struct.unpack_from("<IQ", data, 1)
            self.messages.setdefault(sub, []).append((log_ns, data[13:]))
        elif opcode == 0x2 and data[0] == 0x02:  # binary: time
            self.times.append(struct.unpack_from("<Q", data, 1)[0])

    def read_until(self, done, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while not done():
            self.sock.settimeout(max(deadline - time.monotonic(), 0.01))
            self.handle(*self.recv_frame())

    def run_in_background(self) -> None:
        def loop():
            self.sock.settimeout(None)
            try:
                while True:
                    self.handle(*self.recv_frame())
            except Exception as exc:  # noqa: BLE001 — kept for the test to report
                self.error = exc
        threading.Thread(target=loop, daemon=True).start()

    def subscribe(self, topics: list[str]) -> dict[str, int]:
        by_topic = {c["topic"]: cid for cid, c in self.channels.items()}
        subs = {t: i + 1 for i, t in enumerate(topics)}
        self.send_json({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": by_topic[t]} for t, i in subs.items()]})
        return subs

    def channel(self, topic: str) -> dict:
        return next(c for c in self.channels.values() if c["topic"] == topic)

    def close(self) -> None:
        self.sock.close()


def _protobuf_class(channel: dict):
    """The message class of a protobuf channel, from the schema the server advertised."""
    assert channel["encoding"] == "protobuf" and channel["schemaEncoding"] == "protobuf"
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


class ChainPilot(ClockPilot):
    """Also publishes each aircraft's tactic posterior and setpoint, stamped like the step."""

    def __init__(self, context) -> None:
        super().__init__(context, buttons={"red": 1})
        self.tactic_pub = {n: self.create_publisher(JointState, f"/{n}/tactic", qos.CHAIN_QOS)
                           for n in NAMES}
        self.setpoint_pub = {n: self.create_publisher(JointState, f"/{n}/setpoint",
                                                      qos.CHAIN_QOS) for n in NAMES}
        self.on_step = self._chain

    def _chain(self, stamp_ns: int) -> None:
        k = stamp_ns // convert.STEP_NS
        for n in NAMES:
            p = [1.0 / 12.0] * 6
            p[k % 6] = 7.0 / 12.0
            self.tactic_pub[n].publish(convert.named_vector_to_joint_state(
                MANEUVER_NAMES, p, stamp_ns))
            self.setpoint_pub[n].publish(convert.named_vector_to_joint_state(
                ("heading_rad", "altitude_m", "speed_mps", "row", "fire"),
                (1.5707963267948966, 9000.0 + k, 300.0, 0.5, 0.0), stamp_ns))


@pytest.fixture
def pilot(ros_context):
    node = ChainPilot(ros_context)
    yield node
    node.close()


def test_a_client_subscribes_and_sees_the_round(tmp_path: Path, ros_domain: int,
                                                pilot: ChainPilot) -> None:
    scenario = scenario_file(tmp_path / "scenario.yaml", range_m=25_000.0, max_time_s=40.0)
    port = free_port()
    fox = start("foxglove_node", "-p", f"scenario:={scenario}", "-p", f"port:={port}",
                domain=ros_domain, log_dir=tmp_path)
    sim = start("simulator_node", "-p", f"scenario:={scenario}", "-p", "wait_for_nodes:=none",
                "-p", "startup_timeout_s:=60.0", domain=ros_domain, log_dir=tmp_path)
    try:
        client = _connect(port, fox)
        assert client.subprotocol in SUBPROTOCOLS, client.response
        client.read_until(lambda: len(client.channels) >= 2 + 3 * len(NAMES) + 1, 20.0)
        assert client.ops[0]["op"] == "serverInfo" and "time" in client.ops[0]["capabilities"]
        topics = ["/scene", "/tf", "/red/tactic", "/red/setpoint", "/red/flight",
                  "/engagement/events"]
        subs = client.subscribe(topics)
        client.run_in_background()
        needed = {"/red/state": 2, "/blue/state": 2, "/red/sensors": 1,
                  "/visualization/markers": 1, "/red/tactic": 1, "/red/setpoint": 1}
        assert pilot.spin_until(lambda: all(pilot.subscribers(t) >= k
                                            for t, k in needed.items()), 30.0), fox.stderr()
        pilot.spin_until(lambda: False, 0.5)  # the subscription reaches the server
        pilot.take_off()
        assert pilot.spin_until(lambda: pilot.end() is not None, 120.0), sim.stderr()[-3000:]
        assert sim.wait(20.0) == 0
        pilot.spin_until(lambda: False, 1.0)  # the last messages reach the client
    finally:
        code = fox.stop()
    assert code == 0 and "Traceback" not in fox.stderr(), fox.stderr()[-3000:]
    assert client.error is None or isinstance(client.error, (OSError, ConnectionError))
    end = pilot.end()
    steps = int(end["stats"]["steps"])

    scene_cls = _protobuf_class(client.channel("/scene"))
    updates = [(ns, scene_cls.FromString(data)) for ns, data in client.messages[subs["/scene"]]]
    entities: dict[str, list] = {}
    deleted: set[str] = set()
    for ns, u in updates:
        for e in u.entities:
            assert e.frame_id == "map"
            assert e.timestamp.seconds * 10**9 + e.timestamp.nanos == ns  # logged at its stamp
            entities.setdefault(e.id, []).append((ns, e))
        deleted |= {d.id for d in u.deletions}
    assert {"aircraft/red", "aircraft/blue", "missile/1", "track/red"} <= set(entities), \
        sorted(entities)
    assert "missile/1" in deleted  # it hit blue: gone from the scene
    for name in NAMES:  # every step, at exactly the position the simulator published
        seen = entities[f"aircraft/{name}"]
        assert len({ns for ns, _ in seen}) == steps + 1
        for ns, e in seen:
            s = convert.joint_state_to_state(pilot.states[name][ns])
            p = e.arrows[0].pose.position
            assert (p.x, p.y, p.z) == (s.east_m, s.north_m, s.up_m)
            assert e.texts[0].text.startswith(f"{name} ")
    red_missile = entities["missile/1"][0][1].spheres[0].color
    assert red_missile.r > 0.9 and red_missile.b < 0.5  # red's colour

    tf_cls = _protobuf_class(client.channel("/tf"))
    frames = {tf_cls.FromString(d).child_frame_id for _, d in client.messages[subs["/tf"]]}
    assert frames == {"red/base_link", "blue/base_link"}

    tactic = [(ns, json.loads(d)) for ns, d in client.messages[subs["/red/tactic"]]]
    assert len(tactic) >= steps and set(tactic[0][1]) == set(MANEUVER_NAMES)
    assert all(sum(p.values()) == pytest.approx(1.0) for _, p in tactic)
    assert [ns for ns, _ in tactic][:3] == [0, convert.STEP_NS, 2 * convert.STEP_NS]
    setpoint = json.loads(client.messages[subs["/red/setpoint"]][3][1])
    assert setpoint["heading_deg"] == pytest.approx(90.0) and setpoint["altitude_m"] == 9003.0
    flight = json.loads(client.messages[subs["/red/flight"]][0][1])
    assert flight["altitude_m"] == pytest.approx(9000.0, abs=1.0)
    kinds = [json.loads(d)["kind"] for _, d in client.messages[subs["/engagement/events"]]]
    assert "launch" in kinds and "hit" in kinds and kinds[-1] == "end"
    assert client.times and max(client.times) == steps * convert.STEP_NS  # sim time announced

    # The shipped layout plots channels the node advertises, by fields their schemas name.
    layout = json.loads(share_path("config", "foxglove_layout.json").read_text())
    by_topic = {c["topic"]: c for c in client.channels.values()}
    plotted = [p["value"] for key, cfg in layout["configById"].items()
               if key.startswith("Plot!") for p in cfg["paths"]]
    assert len(plotted) >= 18
    for value in plotted:
        topic, field = value.split(".", 1)
        schema = json.loads(by_topic[topic]["schema"])
        assert field in schema["properties"], value
    three_d = next(cfg for key, cfg in layout["configById"].items() if key.startswith("3D!"))
    assert set(three_d["topics"]) <= set(by_topic) and three_d["followTf"] == "map"


def _connect(port: int, fox) -> FoxgloveClient:
    deadline = time.monotonic() + 30.0
    while True:
        try:
            return FoxgloveClient(port)
        except (ConnectionRefusedError, ConnectionError) as exc:
            if time.monotonic() > deadline or fox.returncode is not None:
                raise AssertionError(
                    f"foxglove_node not listening: {fox.stderr()[-2000:]}") from exc
            time.sleep(0.2)
