"""Tacview real-time telemetry, the host side: the handshake and the TCP server.

ROS-free, as :mod:`bvr_nodes.live.tacview` (which builds the ACMI text this serves); the
test's client and any script can use the handshake functions.

Protocol (Tacview's published *real-time telemetry* protocol, version 0; Tacview is the
client, this module the host):

| step | who | bytes |
| --- | --- | --- |
| 1 | host | ``XtraLib.Stream.0\\nTacview.RealTimeTelemetry.0\\n<host name>\\n\\0`` |
| 2 | client | ``XtraLib.Stream.0\\nTacview.RealTimeTelemetry.0\\n<client name>\\n<password hash>\\0`` |
| 3 | host | uncompressed ACMI text: the header (``FileType``, ``FileVersion=2.2``, ``0,ReferenceTime``, reference point, title), then ``#t`` frames with object lines, events and removals, line after line, for as long as the round goes on |

The password hash is the lower-case hex, without leading zeros, of a CRC of the password's
UTF-16LE bytes: CRC-64/WE (poly ``0x42F0E1EBA9EA3693``, init and final XOR all ones, not
reflected) in current Tacview, CRC-32/ISO-HDLC (zlib's ``crc32``) in older releases; an empty
password hashes to ``0``. The host accepts either; with no password set it accepts any hash.
(The CRC-64/WE values were checked against the published vectors ``local`` ->
``16d6497244e5930b`` and ``zerosugar`` -> ``b8cd9b02e5dcacbd``; a CRC is no protection against
anyone who can read the traffic: keep the default loopback bind for anything that matters.)

Server (:class:`TelemetryServer`): a listening socket served by an accept thread; each
client's handshake and writes run in a thread of its own from a bounded buffer, so the
caller (a ROS callback) never waits on a socket. A client whose unsent bytes exceed
``max_lag_bytes``, or whose socket accepts nothing for ``stall_timeout_s``, is dropped and
logged; a client that disconnects is removed.
"""

from __future__ import annotations

import collections
import socket
import threading
import time
import zlib
from collections.abc import Callable

DEFAULT_PORT = 42674
LOW_LEVEL_PROTOCOL = "XtraLib.Stream.0"
HIGH_LEVEL_PROTOCOL = "Tacview.RealTimeTelemetry.0"
#: Wall seconds a client has to answer the handshake.
HANDSHAKE_TIMEOUT_S = 10.0
#: Longest client handshake accepted (bytes up to the terminating NUL).
MAX_HANDSHAKE_BYTES = 4096


class HandshakeError(ValueError):
    """The peer's handshake is not Tacview real-time telemetry version 0."""


def _crc64_we_table() -> list[int]:
    poly, mask, table = 0x42F0E1EBA9EA3693, (1 << 64) - 1, []
    for i in range(256):
        c = i << 56
        for _ in range(8):
            c = ((c << 1) ^ poly) & mask if c & (1 << 63) else (c << 1) & mask
        table.append(c)
    return table


_CRC64_TABLE = _crc64_we_table()


def crc64_we(data: bytes) -> int:
    """CRC-64/WE of ``data`` (check value of ``b"123456789"``: ``0x62EC59E3F1A4F00A``)."""
    mask, c = (1 << 64) - 1, (1 << 64) - 1
    for b in data:
        c = _CRC64_TABLE[((c >> 56) ^ b) & 0xFF] ^ ((c << 8) & mask)
    return c ^ mask


def password_hash(password: str, algorithm: str = "crc64") -> str:
    """The handshake's hash of ``password``: ``crc64`` (CRC-64/WE, current Tacview) or
    ``crc32`` (CRC-32/ISO-HDLC, older Tacview) of its UTF-16LE bytes, lower-case hex."""
    data = password.encode("utf-16-le")
    if algorithm == "crc64":
        return format(crc64_we(data), "x")
    if algorithm == "crc32":
        return format(zlib.crc32(data), "x")
    raise ValueError(f"unknown password hash algorithm {algorithm!r} (crc64, crc32)")


def password_accepted(given_hash: str, password: str) -> bool:
    """Whether a client's hash matches ``password`` (either algorithm; no password: any)."""
    if not password:
        return True
    given = given_hash.strip().lower().lstrip("0") or "0"
    return given in (password_hash(password, "crc64"), password_hash(password, "crc32"))


def host_handshake(host_name: str) -> bytes:
    """What the host sends first."""
    return f"{LOW_LEVEL_PROTOCOL}\n{HIGH_LEVEL_PROTOCOL}\n{_one_line(host_name)}\n\0".encode()


def client_handshake(client_name: str, password: str = "") -> bytes:
    """What a client (Tacview) answers: its name and the CRC-64/WE hash of the password."""
    return (f"{LOW_LEVEL_PROTOCOL}\n{HIGH_LEVEL_PROTOCOL}\n{_one_line(client_name)}\n"
            f"{password_hash(password)}\0").encode()


def parse_client_handshake(data: bytes) -> tuple[str, str]:
    """``(client name, password hash)`` of a client handshake (up to and without the NUL);
    raises :class:`HandshakeError` naming what is wrong."""
    try:
        text = data.split(b"\0", 1)[0].decode("utf-8")
    except UnicodeDecodeError as exc:
        raise HandshakeError(f"not UTF-8: {exc}") from None
    lines = text.split("\n")
    if len(lines) < 4:
        raise HandshakeError(f"{len(lines)} lines, expected 4")
    if lines[0] != LOW_LEVEL_PROTOCOL or lines[1] != HIGH_LEVEL_PROTOCOL:
        raise HandshakeError(f"protocol {lines[0]!r} / {lines[1]!r}, expected "
                             f"{LOW_LEVEL_PROTOCOL} / {HIGH_LEVEL_PROTOCOL}")
    return lines[2], lines[3]


def _one_line(name: str) -> str:
    return "".join(c for c in name if c.isprintable()) or "bvr_nodes"


class _Client:
    """One connected client: a byte buffer the caller fills and the client's thread drains."""

    def __init__(self, sock: socket.socket, peer: str, name: str) -> None:
        self.sock, self.peer, self.name = sock, peer, name
        self.cond = threading.Condition()
        self.chunks: collections.deque[bytes] = collections.deque()
        self.unsent_bytes = 0  # queued + being written
        self.closed = False
        self.reason = ""

    def push(self, data: bytes) -> int:
        """Queue ``data``; the client's unsent bytes after it."""
        with self.cond:
            if not self.closed:
                self.chunks.append(data)
                self.unsent_bytes += len(data)
                self.cond.notify()
            return self.unsent_bytes

    def close(self, reason: str) -> None:
        with self.cond:
            if self.closed:
                return
            self.closed, self.reason = True, reason
            self.cond.notify()
        try:  # wakes a send blocked in the client's thread
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def write_loop(self, stall_timeout_s: float) -> None:
        """Send what is queued until closed (runs in the client's thread)."""
        self.sock.settimeout(stall_timeout_s)
        while True:
            with self.cond:
                while not self.chunks and not self.closed:
                    self.cond.wait()
                if self.closed:
                    return
                data = b"".join(self.chunks)
                self.chunks.clear()
            try:
                self.sock.sendall(data)
            except TimeoutError:
                self.close(f"accepted nothing for {stall_timeout_s:g} s")
                return
            except OSError as exc:
                self.close(f"disconnected ({exc.strerror or exc})")
                return
            with self.cond:
                self.unsent_bytes -= len(data)


class TelemetryServer:
    """The real-time telemetry host (module docstring).

    ``snapshot()`` gives a new client its first bytes (after the handshake); it is called, like
    :meth:`broadcast`, under :attr:`lock`, so that a client joins between two broadcasts and
    misses or repeats nothing. ``log`` receives one line per connection, refusal and drop.
    """

    def __init__(self, snapshot: Callable[[], str], bind_address: str = "127.0.0.1",
                 port: int = DEFAULT_PORT, host_name: str = "bvr_nodes", password: str = "",
                 max_lag_bytes: int = 8 << 20, send_buffer_bytes: int = 0,
                 stall_timeout_s: float = 10.0,
                 log: Callable[[str], None] = lambda _line: None) -> None:
        self.snapshot, self.bind_address, self.requested_port = snapshot, bind_address, port
        self.host_name, self.password, self.log = host_name, password, log
        self.max_lag_bytes, self.send_buffer_bytes = max_lag_bytes, send_buffer_bytes
        self.stall_timeout_s = stall_timeout_s
        self.lock = threading.Lock()
        self.clients: list[_Client] = []
        self.dropped = 0
        self._listener: socket.socket | None = None
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []

    @property
    def port(self) -> int:
        """The bound port (the requested one, or the one the OS chose for port 0)."""
        return self._listener.getsockname()[1] if self._listener else self.requested_port

    def start(self) -> None:
        """Bind and listen (``OSError`` if the address is taken), then accept in a thread."""
        family = socket.AF_INET6 if ":" in self.bind_address else socket.AF_INET
        self._listener = socket.create_server((self.bind_address, self.requested_port),
                                              family=family)
        self._listener.settimeout(0.2)
        self._spawn(self._accept_loop, "tacview-accept")

    def has_clients(self) -> bool:
        return bool(self.clients)

    def broadcast(self, text: str) -> None:
        """Queue ``text`` for every client (call with :attr:`lock` held); drop the clients
        that fell more than ``max_lag_bytes`` behind. Never blocks on a socket."""
        if not text or not self.clients:
            return
        data = text.encode("utf-8")
        for c in list(self.clients):
            if c.push(data) > self.max_lag_bytes:
                self._drop(c, f"fell behind by more than {self.max_lag_bytes} bytes")

    def close_clients(self, reason: str) -> None:
        """Disconnect every client (call with :attr:`lock` held)."""
        for c in list(self.clients):
            self._drop(c, reason)

    def stop(self) -> None:
        """Close the listener and every client; wait briefly for the threads."""
        self._stop.set()
        with self.lock:
            self.close_clients("server stopped")
        if self._listener is not None:
            self._listener.close()
        for t in self._threads:
            t.join(timeout=1.0)

    def _drop(self, client: _Client, reason: str) -> None:
        if client in self.clients:
            self.clients.remove(client)
            self.dropped += 1
            self.log(f"client {client.name} ({client.peer}) dropped: {reason}")
        client.close(reason)

    def _spawn(self, target, name: str, *args) -> None:
        t = threading.Thread(target=target, name=name, args=args, daemon=True)
        self._threads = [x for x in self._threads if x.is_alive()] + [t]
        t.start()

    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                sock, addr = self._listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return  # the listener was closed
            self._spawn(self._serve, f"tacview-client-{addr[1]}", sock, f"{addr[0]}:{addr[1]}")

    def _serve(self, sock: socket.socket, peer: str) -> None:
        """Handshake, then write this client's stream until it is closed."""
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            if self.send_buffer_bytes > 0:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, self.send_buffer_bytes)
            sock.settimeout(HANDSHAKE_TIMEOUT_S)
            sock.sendall(host_handshake(self.host_name))
            name, given = parse_client_handshake(_read_until_nul(sock))
        except (OSError, HandshakeError) as exc:
            self.log(f"client {peer} refused: handshake failed ({exc})")
            sock.close()
            return
        if not password_accepted(given, self.password):
            self.log(f"client {name} ({peer}) refused: wrong password")
            sock.close()
            return
        client = _Client(sock, peer, name)
        with self.lock:
            if self._stop.is_set():
                sock.close()
                return
            client.push(self.snapshot().encode("utf-8"))
            self.clients.append(client)
        self.log(f"client {name} connected from {peer}")
        started = time.monotonic()
        try:
            client.write_loop(self.stall_timeout_s)
        finally:
            with self.lock:
                if client in self.clients:  # it went away by itself
                    self.clients.remove(client)
                    self.log(f"client {name} ({peer}) left after "
                             f"{time.monotonic() - started:.1f} s: {client.reason}")
            sock.close()


def _read_until_nul(sock: socket.socket) -> bytes:
    data = b""
    while b"\0" not in data:
        chunk = sock.recv(512)
        if not chunk:
            raise HandshakeError("connection closed during the handshake")
        data += chunk
        if len(data) > MAX_HANDSHAKE_BYTES:
            raise HandshakeError(f"no NUL within {MAX_HANDSHAKE_BYTES} bytes")
    return data
