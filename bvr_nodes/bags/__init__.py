"""Rosbag2 MCAP bags: kept recoverable while recorded, recovered after a crash.

Why: ``rosbags``' MCAP writer keeps the current chunk (schemas, channels and up to 1 MiB of
messages) in memory, and only its ``close()`` writes the MCAP summary, the footer and
``metadata.yaml``. A recorder that is killed (``kill -9``, OOM killer, power) or that dies on a
full disk leaves a directory that no reader opens: no ``metadata.yaml``, no footer, and the
last megabyte never reached the file. Two halves fix that:

While recording (``recorder_node`` calls these about once a second):

- :func:`checkpoint` closes the pending chunk into the file and flushes it, so a killed
  recorder loses at most what arrived since the last call;
- :func:`write_interim_metadata` rewrites ``metadata.yaml`` atomically (same content as the
  final one, with the counts flushed so far), so the bag's topics, type hashes and custom data
  survive too;
- :func:`lock_recording` holds an exclusive ``flock`` on the MCAP file: the repair refuses a
  bag whose recorder is still alive (the kernel drops the lock when the process dies, however
  it dies).

After the crash, :func:`repair_bag` reads the unterminated MCAP file record by record (MCAP
records are ``opcode u8 + length u64 LE + body`` after the magic ``\\x89MCAP0\\r\\n``; schemas
``0x03``, channels ``0x04``, messages ``0x05``, chunks ``0x06`` — uncompressed, lz4 or zstd),
stops at the first truncated or malformed record, and writes the messages before it into a
new, closed bag with ``rosbags``' :class:`~rosbags.rosbag2.Writer` (same topics, types,
definitions, offered QoS, type hashes, log times and bytes). In place (the default) the
rebuilt file takes the source's name and the source is kept beside it as
``<name>.mcap.unterminated`` (``<name>.mcap.orig`` if it was complete); with ``out`` the source
is left untouched. ``bvr-report`` runs it by itself on such a bag
(:func:`bvr_nodes.analysis.report.read_bag`).

Command line: ``bvr-repair-bag BAG [-o OUT] [--force]``; exit status
0 repaired (or nothing to repair), 2 the bag cannot be repaired.

| module | what |
| --- | --- |
| :mod:`~bvr_nodes.bags.recording` | the recorder's half: :func:`checkpoint`, :func:`write_interim_metadata`, :func:`lock_recording` |
| :mod:`~bvr_nodes.bags.mcap` | reading MCAP records from a file that may end mid-record |
| :mod:`~bvr_nodes.bags.repair` | :func:`repair_bag`, :func:`needs_repair` and ``bvr-repair-bag`` |
"""

from bvr_nodes.bags.recording import (
    bag_metadata,
    check_flushable,
    checkpoint,
    lock_recording,
    write_interim_metadata,
)
from bvr_nodes.bags.repair import (
    REPAIRED_KEY,
    RepairError,
    RepairReport,
    main,
    needs_repair,
    repair_bag,
)

__all__ = ["REPAIRED_KEY", "RepairError", "RepairReport", "bag_metadata", "check_flushable",
           "checkpoint", "lock_recording", "main", "needs_repair", "repair_bag",
           "write_interim_metadata"]
