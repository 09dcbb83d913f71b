"""Reading the records of an MCAP file that may end mid-record (what a killed recorder leaves).

MCAP records are ``opcode u8 + length u64 LE + body`` after the magic ``\\x89MCAP0\\r\\n``;
schemas ``0x03``, channels ``0x04``, messages ``0x05``, chunks ``0x06`` (uncompressed, lz4 or
zstd). Every overrun or malformed field raises :class:`BadRecord`, so that
:func:`~bvr_nodes.bags.repair.repair_bag` stops at the first record it cannot trust.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from pathlib import Path

#: MCAP magic, at both ends of a closed file.
MAGIC = b"\x89MCAP0\r\n"
#: MCAP opcodes this module reads (the others are skipped).
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL = 0x01, 0x02, 0x03, 0x04
OP_MESSAGE, OP_CHUNK, OP_METADATA, OP_DATA_END = 0x05, 0x06, 0x0C, 0x0F
#: Footer record: opcode, length 20, summary start, summary offset start, summary crc.
FOOTER_SIZE = 1 + 8 + 20

U16, U32, U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


class BadRecord(ValueError):
    """A record is truncated or malformed."""


class Cursor:
    """Little-endian reader over one record body; every overrun raises :class:`BadRecord`."""

    def __init__(self, buf: bytes | memoryview) -> None:
        self.buf = memoryview(buf)
        self.pos = 0

    def take(self, n: int) -> memoryview:
        if n < 0 or self.pos + n > len(self.buf):
            raise BadRecord(f"field of {n} bytes overruns the record at {self.pos}")
        out = self.buf[self.pos:self.pos + n]
        self.pos += n
        return out

    def u16(self) -> int:
        return U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return U64.unpack(self.take(8))[0]

    def string(self) -> str:
        try:
            return bytes(self.take(self.u32())).decode()
        except UnicodeDecodeError as exc:
            raise BadRecord(f"string is not UTF-8 ({exc})") from None

    def rest(self) -> memoryview:
        return self.take(len(self.buf) - self.pos)


def records(buf: memoryview) -> Iterator[tuple[int, memoryview]]:
    """The records of a chunk's decompressed content, in order (raises :class:`BadRecord`)."""
    cur = Cursor(buf)
    while cur.pos < len(buf):
        op = cur.take(1)[0]
        yield op, cur.take(cur.u64())


def read_map(cur: Cursor) -> dict[str, str]:
    """An MCAP ``Map<string, string>`` field at the cursor (u32 byte length, then pairs)."""
    body = Cursor(cur.take(cur.u32()))
    out = {}
    while body.pos < len(body.buf):
        key = body.string()
        out[key] = body.string()
    return out


def decompress_chunk(compression: str, data: memoryview, size: int, crc: int) -> memoryview:
    """A chunk's records, decompressed and CRC-checked by rosbags (:class:`BadRecord` if not)."""
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.storage_mcap import decompress

    try:
        return memoryview(decompress(bytes(data), compression, size, crc))
    except ReaderError as exc:
        raise BadRecord(str(exc)) from None
    except Exception as exc:  # lz4 / zstd raise their own error types on damaged frames
        raise BadRecord(f"{compression} chunk does not decompress ({exc})") from exc


def has_footer(path: Path) -> bool:
    """The file ends in a footer record and the magic: it was closed."""
    try:
        with open(path, "rb") as fh:
            size = fh.seek(0, os.SEEK_END)
            if size < len(MAGIC) * 2 + FOOTER_SIZE:
                return False
            fh.seek(-(FOOTER_SIZE + len(MAGIC)), os.SEEK_END)
            tail = fh.read()
    except OSError:
        return False
    return tail[0] == OP_FOOTER and tail[-len(MAGIC):] == MAGIC
