"""Keep a rosbag2 MCAP bag recoverable while it is recorded (``recorder_node`` calls these).

Why: ``rosbags``' MCAP writer keeps the current chunk (schemas, channels and up to 1 MiB of
messages) in memory, and only its ``close()`` writes the MCAP summary, the footer and
``metadata.yaml``; :mod:`bvr_nodes.bags` says what each function here adds.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rosbags.rosbag2 import Writer


def _mcap_storage(writer: Writer) -> Any:
    """The rosbags ``McapWriter`` behind ``writer``, checked for what :func:`checkpoint` uses."""
    storage = writer.storage
    if storage is None:
        raise ValueError("the bag is not open")
    missing = [a for a in ("chunk", "close_chunk", "bio", "path") if not hasattr(storage, a)]
    if missing:
        raise RuntimeError(f"rosbags' MCAP writer ({type(storage).__name__}) lacks {missing}: "
                           "this rosbags version cannot be flushed while recording")
    return storage


def check_flushable(writer: Writer) -> None:
    """Raise ``RuntimeError`` now, at start-up, if :func:`checkpoint` would not work later."""
    _mcap_storage(writer)


def checkpoint(writer: Writer) -> bool:
    """Push every message written so far into the MCAP file; True if a chunk was closed.

    The pending chunk (which also carries the schemas and channels added since the last call)
    is closed as rosbags would at 1 MiB, then the file object is flushed to the kernel: from
    then on a ``kill -9`` cannot lose it (a power cut still can: there is no ``fsync``).
    Raises ``OSError`` (ENOSPC, EFBIG, EIO) from the file.
    """
    storage = _mcap_storage(writer)
    closed = False
    if storage.chunk.bio.tell():
        storage.close_chunk()
        closed = True
    storage.bio.flush()
    return closed


def bag_metadata(writer: Writer) -> dict[str, Any]:
    """``metadata.yaml`` content for ``writer`` as it stands, as rosbags' ``close()`` writes it.

    The same keys and values as the final file (rosbags 0.11 ``Writer.close``), so that the
    interim file and the closed one differ only in their counts and times. Only uncompressed
    bags (what ``recorder_node`` writes) are supported.
    """
    from rosbags.interfaces import ConnectionExtRosbag2
    from rosbags.rosbag2.enums import CompressionMode
    from rosbags.rosbag2.metadata import dump_qos_v8, dump_qos_v9

    if writer.compression_mode != CompressionMode.NONE:
        raise ValueError("interim metadata is only written for uncompressed bags")
    name = _mcap_storage(writer).path.name
    duration = max(0, writer.max_timestamp - writer.min_timestamp)
    start = writer.min_timestamp
    count = sum(writer.counts.values())
    dump_qos = dump_qos_v9 if writer.version >= 9 else dump_qos_v8
    return {"rosbag2_bagfile_information": {
        "version": writer.version,
        "storage_identifier": writer.storage_plugin.name.lower(),
        "relative_file_paths": [name],
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": c.topic, "type": c.msgtype,
                                "serialization_format": c.ext.serialization_format,
                                "offered_qos_profiles": dump_qos(c.ext.offered_qos_profiles),
                                "type_description_hash": c.digest},
             "message_count": writer.counts[c.id]}
            for c in writer.connections if isinstance(c.ext, ConnectionExtRosbag2)],
        "compression_format": "",
        "compression_mode": "",
        "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": dict(writer.custom_data) or None,
        "ros_distro": "rosbags",
    }}


def write_interim_metadata(writer: Writer) -> Path:
    """Rewrite ``<bag>/metadata.yaml`` atomically from :func:`bag_metadata`; returns its path.

    Call it right after :func:`checkpoint`, so that the counts it states are all in the file.
    A failed write (a full disk) leaves the previous file whole and raises ``OSError``.

    Dumped with PyYAML's libyaml emitter, not ruamel (which rosbags uses at close): the same
    data, but ~10 ms instead of ~120 ms for 30 topics on a loaded machine — this runs every
    second in the recorder's only thread.
    """
    import yaml

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    text = yaml.dump(bag_metadata(writer), Dumper=dumper, default_flow_style=False)
    path = Path(writer.metapath)
    tmp = path.with_suffix(".yaml.tmp")
    try:
        tmp.write_text(text, "utf8")
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise
    return path


def lock_recording(writer: Writer) -> IO[bytes]:
    """Hold an exclusive ``flock`` on the bag's MCAP file until the returned file is closed.

    :func:`~bvr_nodes.bags.repair.repair_bag` takes a shared lock first, so it refuses (rather than truncates the
    view of) a bag that a live recorder is still appending to.
    """
    fh = open(_mcap_storage(writer).path, "rb")  # noqa: SIM115 (held open: it is the lock)
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise
    return fh
