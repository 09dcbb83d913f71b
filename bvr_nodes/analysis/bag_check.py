"""``bvr-report --check BAG``: decode every message of a bag with the independent ``rosbags`` reader.

Prints the topics, the message count and how many messages failed to deserialize (the figure
the docs quote for each graph round), and, with ``--changes TOPIC FIELD``, every sim time at
which one field of a JointState topic changes (e.g. the contact C on ``/red/situation``)::

    .venv/bin/bvr-report --check out/fig15/bag --changes /red/situation c_contact

The decoder is rosbags' strict one (``deserialize_cdr`` with the Jazzy typestore; types the
store lacks are registered from the bag's own message definitions): a message one byte off its
exact CDR size counts as failed. The bag is never repaired or written (an unterminated bag is
reported as unreadable; plain ``bvr-report`` repairs it).

Exit status: 0 every message deserializes; 1 some fail; 2 the bag is missing or unreadable, or
the ``--changes`` field is not on its topic.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from bvr_nodes.analysis.bag_reader import BagError, open_bag


@dataclass
class BagCheck:
    """What :func:`check_bag` found: decoded and failed messages per topic, and the changes of
    the ``--changes`` field as (sim time s, value)."""

    counts: Counter[str] = field(default_factory=Counter)
    failed: Counter[str] = field(default_factory=Counter)
    changes: list[tuple[float, float]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    def lines(self, changes: tuple[str, str] | None = None) -> list[str]:
        """The printed summary (module docstring)."""
        out = [f"{len(set(self.counts) | set(self.failed))} topics, "
               f"{sum(self.counts.values())} messages, "
               f"{sum(self.failed.values())} failed to deserialize"]
        for topic in sorted(set(self.counts) | set(self.failed)):
            out.append(f"  {topic}: {self.counts[topic]}"
                       + (f" ({self.failed[topic]} failed)" if self.failed[topic] else ""))
        if changes:
            out.append(f"{changes[0]} {changes[1]}: " + ", ".join(
                f"{v:g} from {t:.1f} s" for t, v in self.changes))
        return out


def check_bag(bag: str | Path, changes: tuple[str, str] | None = None) -> BagCheck:
    """Decode every message of ``bag``; raises :class:`~bvr_nodes.analysis.bag_reader.BagError`
    naming the bag when it cannot be read, or when ``changes`` names a field its topic lacks."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    bag = Path(bag)
    store = get_typestore(Stores.ROS2_JAZZY)
    out = BagCheck()
    reader = open_bag(bag, repair=False)
    try:
        for c in reader.connections:
            if c.msgtype not in store.fielddefs and c.msgdef.data:
                try:
                    store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
                except Exception:  # noqa: BLE001 - its messages then count as failed
                    pass
        for conn, _t, raw in reader.messages():
            try:
                msg = store.deserialize_cdr(raw, conn.msgtype)
            except Exception:  # noqa: BLE001 - any decoding failure is what we count
                out.failed[conn.topic] += 1
                continue
            out.counts[conn.topic] += 1
            if changes and conn.topic == changes[0]:
                values = dict(zip(msg.name, msg.position))
                if changes[1] not in values:
                    raise BagError(f"{bag}: {changes[0]} has no field {changes[1]!r}")
                v = float(values[changes[1]])
                if not out.changes or out.changes[-1][1] != v:
                    out.changes.append((float(values.get("time_s", msg.header.stamp.sec)), v))
    except BagError:
        raise
    except Exception as exc:  # rosbags' own errors for a file damaged past its header
        raise BagError(f"{bag}: reading it failed after {sum(out.counts.values())} messages "
                       f"({exc})") from exc
    finally:
        reader.close()
    return out
