"""Teacher tables: the key a tactic teacher decides by, and the ``teacher.json`` that holds one.

A teacher table maps a *teacher key* to the maneuver the teacher flies there where it differs
from the expert rules (:mod:`~bvr_nodes.core.tactics.expert`). The key is the network's ten
hard states **plus one thing the network does not see**: whether the track is inside the
no-escape range R_ne of the launch-zone table
(:func:`~bvr_nodes.core.tactics.doctrines.shot_ranges_m`):

| key | layout | example |
| --- | --- | --- |
| teacher key | ``S_A|S_H|S_V|S_D|W|S|G|F|L|C|E`` (empty = unknown; E = 1 inside R_ne) | ``Z|Z|Z|S|N|Y|N|Y|Y|Y|0`` |
| parent key | the ten hard states alone: what the network sees | ``Z|Z|Z|S|N|Y|N|Y|Y|Y`` |

``bvr-train-tactics --teacher teacher.json`` relabels a dataset's rows with such a table
before the fit. The research teachers that wrote the tables of ``results/teachers`` live in
``experiments/teachers/`` (not installed); they read and write them through this module.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

from bvr_nodes.core.common.config import ConfigError
from bvr_nodes.core.sensing import fuzzy
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics import doctrines, expert
from bvr_nodes.core.tactics.maneuvers import MANEUVERS


def inside_no_escape(situation: Situation) -> bool:
    """Track inside own R_ne now (the launch-zone table, own altitude and speed, its aspect)."""
    _r_max, r_ne = doctrines.shot_ranges_m(situation)
    return bool(math.isfinite(r_ne) and situation.delta_d_m <= r_ne)


def teacher_key(states: Mapping[str, str | None], inside_r_ne: bool) -> str:
    """``S_A|S_H|S_V|S_D|W|S|G|F|L|C|E``: the ten hard states (empty = unknown) and E = 1
    inside R_ne."""
    return "|".join([*(states.get(v) or "" for v in fuzzy.VARIABLES), "1" if inside_r_ne else "0"])


def parent_key(key: str) -> str:
    """The ten hard states of a teacher key, without the R_ne flag: what the network sees,
    so a teacher table keyed this way is one the network can represent exactly."""
    return key.rsplit("|", 1)[0]


def expand_key(key: str, flagged: bool = True) -> list[str]:
    """``key`` in the current layout: as it is, or, for a key of the paper's nine states
    (written before the contact parent C existed), the two keys it
    stands for, C = Y and C = N (the teacher that wrote it did not see C). ``flagged``: the
    key ends in the R_ne flag (a teacher key) rather than being a parent key."""
    parts = key.split("|")
    if len(parts) != len(fuzzy.PAPER_VARIABLES) + int(flagged):
        return [key]
    head, tail = parts[:len(fuzzy.PAPER_VARIABLES)], parts[len(fuzzy.PAPER_VARIABLES):]
    return ["|".join([*head, c, *tail]) for c in fuzzy.BINARY_STATES]


def key_states(key: str) -> dict[str, str | None]:
    """The ten hard states of a teacher key (``None`` = unknown)."""
    parts = key.split("|")
    return {v: (parts[i] or None) for i, v in enumerate(fuzzy.VARIABLES)}


def expert_label(key: str) -> str:
    """T₀: the expert's maneuver for a key (it ignores the R_ne flag)."""
    return expert.maneuver_from_states(key_states(key)).value


def teacher_label(teacher: Mapping[str, str], key: str) -> str:
    """T(key): the learned override, else the expert."""
    return teacher.get(key, expert_label(key))


def parent_overrides(teacher: Mapping[str, str]) -> dict[str, str] | None:
    """The overrides by parent key (the ten states the network sees), or ``None`` where a
    key's maneuver depends on the R_ne flag (both flag values must be overridden alike)."""
    out: dict[str, str] = {}
    for key in teacher:
        parent = parent_key(key)
        both = {teacher_label(teacher, f"{parent}|{e}") for e in "01"}
        if len(both) != 1:
            return None
        out[parent] = both.pop()
    return out


#: The ``format`` field of a ``teacher.json``.
TEACHER_FORMAT = "bvr_nodes.tactic_teacher"


def load_teacher(path: str | os.PathLike) -> dict[str, str]:
    """The overrides of a ``teacher.json`` (key → maneuver where it differs from the expert).

    Raises :class:`ConfigError` naming the file and the entry for anything that is not a
    teacher table: another format, a key without the ten ``|``-separated fields, a state that
    is not one of its variable's, a maneuver that is not one of the six.
    """
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ConfigError(f"teacher {path}: cannot read: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != TEACHER_FORMAT:
        raise ConfigError(f"teacher {path}: not a {TEACHER_FORMAT} file (format "
                          f"{doc.get('format') if isinstance(doc, dict) else None!r})")
    overrides = doc.get("overrides")
    if not isinstance(overrides, dict):
        raise ConfigError(f"teacher {path}: 'overrides' must be a mapping key → maneuver")
    names = {m.value for m in MANEUVERS}
    expanded: dict[str, str] = {}
    for key, m in overrides.items():
        expanded.update(dict.fromkeys(expand_key(str(key)), m))
    for key, m in expanded.items():
        parts = str(key).split("|")
        if len(parts) != len(fuzzy.VARIABLES) + 1 or parts[-1] not in ("0", "1"):
            raise ConfigError(f"teacher {path}: key {key!r} is not S_A|S_H|S_V|S_D|W|S|G|F|L|C|E "
                              "(E = 0 or 1; a key without C stands for both of its values)")
        for v, state in zip(fuzzy.VARIABLES, parts):
            if state and state not in fuzzy.STATES[v]:
                raise ConfigError(f"teacher {path}: key {key!r}: {v} = {state!r} is not one of "
                                  f"{fuzzy.STATES[v]}")
        if m not in names:
            raise ConfigError(f"teacher {path}: key {key!r}: {m!r} is not a maneuver "
                              f"({sorted(names)})")
    return {str(k): str(v) for k, v in expanded.items()}


def save_teacher(path: str | os.PathLike, teacher: Mapping[str, str]) -> None:
    """Write ``teacher`` (key → maneuver where it differs from the expert) as a
    ``teacher.json`` that :func:`load_teacher` reads."""
    Path(path).write_text(json.dumps(
        {"format": TEACHER_FORMAT, "key": [*fuzzy.VARIABLES, "E (inside R_ne)"],
         "overrides": dict(sorted(teacher.items()))}, indent=1) + "\n", encoding="utf-8")


def row_key(row: Mapping[str, str]) -> str:
    """The teacher key of a dataset row that has the ``inside_r_ne`` column (a teacher's
    dataset; ``bvr-make-dataset``'s rows do not have it)."""
    return teacher_key({v: (row.get(v) or None) for v in fuzzy.VARIABLES},
                       row["inside_r_ne"] == "1")

