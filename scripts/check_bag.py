"""Read a bvr-engage bag with the independent reader ``rosbags`` and decode every message.

Prints the topics, the message count and how many messages failed to deserialize (the figure
the docs quote for each graph round), and, with ``--changes TOPIC FIELD``, every sim time at
which one field of a JointState topic changes (e.g. the contact C on ``/red/situation``).

    .venv/bin/python scripts/check_bag.py out/fig15/bag --changes /red/situation c_contact
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("bag", type=Path)
    p.add_argument("--changes", nargs=2, metavar=("TOPIC", "FIELD"), default=None)
    a = p.parse_args()
    store = get_typestore(Stores.ROS2_JAZZY)
    counts: Counter[str] = Counter()
    failed: Counter[str] = Counter()
    changes: list[tuple[float, float]] = []
    with Reader(a.bag) as reader:
        for conn, _t, raw in reader.messages():
            try:
                msg = store.deserialize_cdr(raw, conn.msgtype)
            except Exception:  # noqa: BLE001 - any decoding failure is what we count
                failed[conn.topic] += 1
                continue
            counts[conn.topic] += 1
            if a.changes and conn.topic == a.changes[0]:
                values = dict(zip(msg.name, msg.position))
                if a.changes[1] not in values:
                    print(f"{a.changes[0]}: no field {a.changes[1]!r}", file=sys.stderr)
                    return 2
                v = float(values[a.changes[1]])
                if not changes or changes[-1][1] != v:
                    changes.append((float(values.get("time_s", msg.header.stamp.sec)), v))
    print(f"{len(counts)} topics, {sum(counts.values())} messages, "
          f"{sum(failed.values())} failed to deserialize")
    for topic in sorted(set(counts) | set(failed)):
        print(f"  {topic}: {counts[topic]}" + (f" ({failed[topic]} failed)" if failed[topic] else ""))
    if a.changes:
        print(f"{a.changes[0]} {a.changes[1]}: " + ", ".join(f"{v:g} from {t:.1f} s"
                                                          for t, v in changes))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
