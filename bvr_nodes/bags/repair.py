"""Recover a rosbag2 MCAP bag after a crash: ``bvr-repair-bag``.

:func:`repair_bag` reads the unterminated MCAP file record by record
(:mod:`bvr_nodes.bags.mcap`), stops at the first truncated or malformed record, and writes the
messages before it into a new, closed bag with ``rosbags``' :class:`~rosbags.rosbag2.Writer`
(same topics, types, definitions, offered QoS, type hashes, log times and bytes). In place (the
default) the rebuilt file takes the source's name and the source is kept beside it as
``<name>.mcap.unterminated`` (``<name>.mcap.orig`` if it was complete); with ``out`` the source
is left untouched. ``bvr-report`` runs it by itself on such a bag
(:func:`bvr_nodes.analysis.report.read_bag`), and ``bvr-engage`` when it sees its recorder die.

Command line: ``bvr-repair-bag BAG [-o OUT] [--force]``; exit status
0 repaired (or nothing to repair), 2 the bag cannot be repaired.
"""

from __future__ import annotations

import argparse
import errno
import fcntl
import os
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from bvr_nodes.bags import mcap

if TYPE_CHECKING:
    from rosbags.rosbag2 import Writer

#: Suffix of the source file kept beside an in-place repair (``ORIG_SUFFIX``: it was complete).
KEPT_SUFFIX, ORIG_SUFFIX = ".unterminated", ".orig"
#: Custom-data key of a repaired bag: what was kept of which file.
REPAIRED_KEY = "bvr_nodes.repaired"
#: Scratch folder of an in-place repair, inside the bag directory.
SCRATCH = ".repair"


class RepairError(RuntimeError):
    """The bag cannot be repaired; the message says why."""


@dataclass
class RepairReport:
    """What :func:`repair_bag` did."""

    bag: Path  #: the repaired (readable) bag directory
    source: Path  #: the MCAP file that was read (its path before the repair)
    kept_as: Path | None  #: where the source file is now (in place), None when untouched
    messages: int  #: messages written into the repaired bag
    topics: dict[str, int]  #: message count per topic
    valid_bytes: int  #: length of the source's readable prefix
    total_bytes: int  #: the source's size
    stop: str  #: why the scan stopped
    complete: bool  #: the source had reached its data-end record (nothing was lost)
    dropped: int = 0  #: messages on a channel that could not be rebuilt
    skipped_topics: list[str] = field(default_factory=list)

    def summary(self) -> str:
        """One line for a log or a terminal."""
        kept = f"; source file kept as {self.kept_as.name}" if self.kept_as else ""
        dropped = f"; dropped {self.dropped} on {self.skipped_topics}" if self.dropped else ""
        return (f"repaired {self.bag}: kept {self.messages} messages on {len(self.topics)} "
                f"topics from {self.source.name} ({self.valid_bytes} of {self.total_bytes} bytes "
                f"readable; {self.stop}){dropped}{kept}")


def _load_metadata(bag: Path) -> dict[str, Any]:
    try:
        data = YAML(typ="safe").load((bag / "metadata.yaml").read_text())
        info = data["rosbag2_bagfile_information"]
        return info if isinstance(info, dict) else {}
    except (OSError, YAMLError, KeyError, TypeError):  # absent or damaged: the MCAP file is enough
        return {}


def _source(bag: Path) -> Path:
    """The MCAP file of a bag directory: as ``metadata.yaml`` lists it, else the one there."""
    listed = [bag / Path(p).name for p in _load_metadata(bag).get("relative_file_paths") or []]
    found = [p for p in listed if p.is_file()] or sorted(bag.glob("*.mcap"))
    if not found:  # an in-place repair interrupted after it moved the source aside
        found = sorted(bag.glob(f"*.mcap{KEPT_SUFFIX}")) or sorted(
            bag.glob(f"*.mcap{ORIG_SUFFIX}"))
    if not found:
        raise RepairError(f"{bag}: no MCAP file in it")
    if len(found) > 1:
        raise RepairError(f"{bag}: several MCAP files {[p.name for p in found]}; repair each "
                          "one with repair_bag(<file>, out=...)")
    return found[0]


def needs_repair(bag: str | Path) -> bool:
    """True when ``bag`` holds an MCAP file that was never closed, or has no ``metadata.yaml``.

    That is what a killed recorder leaves (and, until it closes, a live one: :func:`repair_bag`
    then refuses, naming the recorder's lock). Other unreadable bags (a bad version, a foreign
    format) are not this module's business.
    """
    bag = Path(bag)
    if not bag.is_dir():
        return False
    try:
        src = _source(bag)
    except RepairError:
        return False
    if not (bag / "metadata.yaml").is_file() or not src.name.endswith(".mcap"):
        return True
    return not mcap.has_footer(src)


class _Rebuild:
    """Feeds scanned records into a rosbags ``Writer``, connection by connection."""

    def __init__(self, writer: Writer, digests: dict[tuple[str, str], str]) -> None:
        self.writer = writer
        self.digests = digests
        self.schemas: dict[int, tuple[str, str, str]] = {}
        self.conns: dict[int, Any] = {}
        self.skipped: dict[int, str] = {}
        self.counts: dict[str, int] = {}
        self.dropped = 0
        self.custom: dict[str, str] = {}

    def record(self, op: int, body: memoryview) -> None:
        cur = mcap.Cursor(body)
        if op == mcap.OP_SCHEMA:
            sid = cur.u16()
            self.schemas[sid] = (cur.string(), cur.string(), bytes(cur.take(cur.u32())).decode())
        elif op == mcap.OP_CHANNEL:
            cid, sid = cur.u16(), cur.u16()
            topic, encoding = cur.string(), cur.string()
            meta = bytes(cur.take(cur.u32()))
            self.channel(cid, sid, topic, encoding, meta)
        elif op == mcap.OP_MESSAGE:
            cid, _seq, log_time, _pub = cur.u16(), cur.u32(), cur.u64(), cur.u64()
            data = cur.rest()
            conn = self.conns.get(cid)
            if conn is None:
                self.dropped += 1
                return
            self.writer.write(conn, log_time, bytes(data))
            self.counts[conn.topic] += 1
        elif op == mcap.OP_CHUNK:
            _start, _end, size, crc = cur.u64(), cur.u64(), cur.u64(), cur.u32()
            compression = cur.string()
            content = mcap.decompress_chunk(compression, cur.take(cur.u64()), size, crc)
            for inner, rec in mcap.records(content):
                if inner == mcap.OP_CHUNK:
                    raise mcap.BadRecord("nested chunk")
                self.record(inner, rec)
        elif op == mcap.OP_METADATA and cur.string() == "rosbag2":  # rosbags writes it at close
            text = mcap.read_map(cur).get("serialized_metadata", "")
            try:
                custom = YAML(typ="safe").load(text).get("custom_data") or {}
            except (YAMLError, AttributeError):
                custom = {}
            self.custom.update({str(k): str(v) for k, v in custom.items()})

    def channel(self, cid: int, sid: int, topic: str, encoding: str, meta: bytes) -> None:
        from rosbags.rosbag2 import ReaderError, WriterError
        from rosbags.rosbag2.storage_mcap import get_qos

        if cid in self.conns:
            return
        if sid not in self.schemas:
            self.skipped[cid] = topic
            return
        msgtype, _fmt, msgdef = self.schemas[sid]
        digest = self.digests.get((topic, msgtype)) or _rihs01(msgtype, msgdef)
        if not digest:
            self.skipped[cid] = topic
            return
        try:
            qos = get_qos(meta)
        except (ReaderError, KeyError, ValueError, TypeError):  # damaged QoS: keep the data
            qos = []
        try:
            conn = self.writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=digest,
                                              serialization_format=encoding,
                                              offered_qos_profiles=qos)
        except WriterError:  # the same connection twice: one in the output
            conn = next(c for c in self.writer.connections
                        if c.topic == topic and c.msgtype == msgtype)
        self.conns[cid] = conn
        self.counts.setdefault(topic, 0)


def _rihs01(msgtype: str, msgdef: str) -> str:
    """Type hash from the stored definition, else from the Jazzy store; '' if neither works.

    Only needed when ``metadata.yaml`` (which states the recorder's hashes) is gone.
    """
    from rosbags.typesys import (
        Stores,
        TypesysError,
        get_types_from_idl,
        get_types_from_msg,
        get_typestore,
    )

    for store_name in (Stores.EMPTY, Stores.ROS2_JAZZY):
        store = get_typestore(store_name)
        try:
            if store_name == Stores.EMPTY:
                idl = msgdef.startswith("=" * 80 + "\nIDL: ")
                store.register(get_types_from_idl(msgdef) if idl
                               else get_types_from_msg(msgdef, msgtype))
            return store.hash_rihs01(msgtype)
        except (TypesysError, KeyError, ValueError):  # unparsable or unknown: try the next
            continue
    return ""


def _scan(fh: IO[bytes], size: int, rebuild: _Rebuild) -> tuple[int, str, bool]:
    """Feed every whole record to ``rebuild``; (readable prefix, why it stopped, complete)."""
    magic = fh.read(len(mcap.MAGIC))
    if magic != mcap.MAGIC:
        if mcap.MAGIC.startswith(magic):  # a recorder without checkpoints, killed early
            raise RepairError(f"the file holds {size} bytes, not even the MCAP header: no data "
                              "ever reached it")
        raise RepairError("not an MCAP file (bad magic)")
    pos = len(mcap.MAGIC)
    while True:
        head = fh.read(9)
        if not head:
            return pos, "end of file", False
        if len(head) < 9:
            return pos, f"truncated record header at offset {pos}", False
        op, length = head[0], mcap.U64.unpack_from(head, 1)[0]
        if op == 0x00:
            return pos, f"invalid opcode 0x00 at offset {pos}", False
        if pos + 9 + length > size:
            return pos, f"truncated record (opcode 0x{op:02x}, {length} bytes) at offset {pos}", \
                False
        if op in (mcap.OP_SCHEMA, mcap.OP_CHANNEL, mcap.OP_MESSAGE, mcap.OP_CHUNK, mcap.OP_METADATA):
            body = fh.read(length)
            try:
                rebuild.record(op, memoryview(body))
            except mcap.BadRecord as exc:
                return pos, f"malformed record (opcode 0x{op:02x}) at offset {pos}: {exc}", False
        else:
            fh.seek(length, os.SEEK_CUR)
        pos += 9 + length
        if op in (mcap.OP_DATA_END, mcap.OP_FOOTER):
            return pos, "end of the data section (the file was complete)", True


def _stem(src: Path) -> str:
    """``bag.mcap`` (or a kept ``bag.mcap.unterminated``) -> ``bag``."""
    name = src.name.removesuffix(KEPT_SUFFIX).removesuffix(ORIG_SUFFIX)
    return name.removesuffix(".mcap")


def _kept_name(src: Path, complete: bool) -> Path:
    if not src.name.endswith(".mcap"):
        return src  # already moved aside by an interrupted repair
    base = src.with_name(src.name + (ORIG_SUFFIX if complete else KEPT_SUFFIX))
    path, n = base, 1
    while path.exists() and path != src:
        path, n = base.with_name(f"{base.name}.{n}"), n + 1
    return path


def repair_bag(path: str | Path, out: str | Path | None = None) -> RepairReport:
    """Rebuild a readable bag from an unterminated (or any) MCAP bag; see the module docstring.

    ``path``: the bag directory (or one MCAP file in it). ``out``: a new directory for the
    repaired bag, the source left untouched; None repairs in place: the rebuilt
    ``<name>.mcap`` and ``metadata.yaml`` take the bag's place and the source file is renamed
    ``<name>.mcap.unterminated`` (``.orig`` if it was complete; kept, never deleted).

    Raises :class:`RepairError` when the bag is still being recorded, is not MCAP, or the
    output cannot be written (a full disk: the in-place repair needs about the bag's size
    free; give ``out`` on another disk then).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    path = Path(path)
    bag = path.parent if path.is_file() else path
    src = path if path.is_file() else _source(bag)
    info = _load_metadata(bag)  # the recorder's interim file: type hashes and custom data
    metas = [t.get("topic_metadata") for t in info.get("topics_with_message_count") or []
             if isinstance(t, dict)]
    digests = {(m.get("name"), m.get("type")): str(m.get("type_description_hash") or "")
               for m in metas if isinstance(m, dict)}
    custom_data = info.get("custom_data")
    custom = ({str(k): str(v) for k, v in custom_data.items()}
              if isinstance(custom_data, dict) else {})
    in_place = out is None
    scratch = bag / SCRATCH
    stem = _stem(src) or bag.name
    dest = scratch / stem if in_place else Path(out)  # rosbags names the file <dir>.mcap
    if not in_place and dest.exists():
        raise RepairError(f"{dest} exists already; a bag is never overwritten")
    try:
        fh = open(src, "rb")  # noqa: SIM115 (closed in the finally below)
    except OSError as exc:
        raise RepairError(f"{src}: cannot open it ({exc})") from None
    writer = None
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RepairError(f"{src} is being recorded right now (a live recorder holds its "
                              "lock); stop the recorder first") from None
        size = os.fstat(fh.fileno()).st_size
        if in_place and scratch.exists():
            shutil.rmtree(scratch)  # left by an interrupted repair
        writer = Writer(dest, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        rebuild = _Rebuild(writer, digests)
        valid, stop, complete = _scan(fh, size, rebuild)
        for key, value in {**rebuild.custom, **custom}.items():
            writer.set_custom_data(key, value)
        total = sum(rebuild.counts.values())
        writer.set_custom_data(REPAIRED_KEY, f"{src.name}: kept {total} messages, "
                                             f"{valid} of {size} bytes readable ({stop})")
        writer.close()
        writer = None
    except OSError as exc:
        name = errno.errorcode.get(exc.errno or 0)
        raise RepairError(f"cannot write the repaired bag {dest}: {exc}"
                          + (f" ({name})" if name else "")) from None
    finally:
        fh.close()
        if writer is not None:
            writer.abort()
            shutil.rmtree(scratch if in_place else dest, ignore_errors=True)
    kept_as = None
    if in_place:
        kept_as = _kept_name(src, complete)
        try:
            if kept_as != src:
                src.rename(kept_as)
            (dest / f"{stem}.mcap").rename(bag / f"{stem}.mcap")
            (dest / "metadata.yaml").replace(bag / "metadata.yaml")
            shutil.rmtree(scratch)
        except OSError as exc:
            raise RepairError(f"{bag}: cannot move the repaired files into place ({exc}); "
                              f"they are in {dest}") from None
        dest = bag
    skipped = sorted(set(rebuild.skipped.values()))
    return RepairReport(bag=dest, source=src, kept_as=kept_as, messages=total,
                        topics=dict(rebuild.counts), valid_bytes=valid, total_bytes=size,
                        stop=stop, complete=complete, dropped=rebuild.dropped,
                        skipped_topics=skipped)


def main(argv: list[str] | None = None) -> int:
    """``bvr-repair-bag BAG [-o OUT] [--force]`` (module docstring)."""
    p = argparse.ArgumentParser(prog="bvr-repair-bag", description="Rebuild a readable rosbag2 "
                                "bag from one whose recorder was killed or ran out of disk.")
    p.add_argument("bag", type=Path, help="bag directory")
    p.add_argument("-o", "--out", type=Path, default=None,
                   help="write the repaired bag here (new directory); default: in place, the "
                        "unterminated file kept as <name>.mcap.unterminated")
    p.add_argument("--force", action="store_true",
                   help="rebuild even a bag that was closed properly")
    args = p.parse_args(argv)
    if not args.force and not needs_repair(args.bag):
        print(f"bvr-repair-bag: {args.bag}: closed properly (or no MCAP bag); nothing to do")
        return 0
    try:
        report = repair_bag(args.bag, args.out)
    except RepairError as exc:
        print(f"bvr-repair-bag: {exc}", file=sys.stderr)
        return 2
    print(f"bvr-repair-bag: {report.summary()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
