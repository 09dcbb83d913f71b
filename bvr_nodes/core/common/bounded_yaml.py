"""The bounded YAML loader every configuration file is read through, and its one error type.

Files are read through :func:`load_yaml`, which bounds the work a hostile or mistaken file can
cause: at most :data:`MAX_CONFIG_BYTES`, UTF-8 only, no YAML aliases (an "alias bomb" of a few
hundred bytes expands to gigabytes), and every failure is one :class:`ConfigError` line naming
the file (and the line where known). Values quoted in messages are cut to
:data:`MAX_SHOWN_CHARS` (:func:`shown`, :func:`cut`), so a message never formats a huge value.
"""

from __future__ import annotations

import os
import reprlib
from typing import Any

import yaml

#: Largest scenario / config file read (bytes). Real scenarios are a few KiB; the cap keeps
#: the pure-Python YAML parser well under a second instead of ~40 s on a 50 MB file.
MAX_CONFIG_BYTES = 1 << 20
#: Most YAML nodes (scalars, lists, mappings) in one config file. The default scenario has
#: ~150; parsing costs ~25 us a node, so 1 MiB of one-character list items (~250 000 nodes)
#: would take ~6 s without this cap and takes ~0.3 s with it.
MAX_CONFIG_NODES = 10_000
#: Deepest nesting of lists / mappings in one config file (scenarios nest 3 deep).
MAX_CONFIG_DEPTH = 32
#: Longest rendering of a value inside an error message (characters).
MAX_SHOWN_CHARS = 80


class ConfigError(ValueError):
    """A configuration value is missing, unknown, mistyped or out of range."""


_SHOW = reprlib.Repr()
_SHOW.maxstring = _SHOW.maxother = _SHOW.maxlong = MAX_SHOWN_CHARS
_SHOW.maxlist = _SHOW.maxtuple = _SHOW.maxdict = _SHOW.maxset = 6
_SHOW.maxlevel = 3


def shown(value: Any, limit: int = MAX_SHOWN_CHARS) -> str:
    """``repr(value)`` cut to ``limit`` characters, for error messages.

    A config value can be as large as the file (1 MiB of string, a 10^6-digit hex integer);
    formatting it whole would make a one-line error megabytes long, or fail (Python refuses to
    print integers of more than 4300 digits). :mod:`reprlib` bounds the work on nested values.
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        return f"<an integer of {value.bit_length()} bits>"
    try:
        text = _SHOW.repr(value)
    except ValueError:  # an integer nested in a list; must not replace the error
        text = f"<a {type(value).__name__}>"
    return cut(text, limit)


def cut(text: str, limit: int = MAX_SHOWN_CHARS) -> str:
    """``text`` on one line (whitespace runs collapsed), cut to ``limit`` characters with
    ``...``: error text quoted from a parser or a value must keep the message one short line."""
    text = " ".join(text[:4 * limit].split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


class _Refused(yaml.composer.ComposerError):
    """Valid YAML that :class:`_BoundedLoader` refuses (an alias, too many or too deep nodes)."""


class _BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses aliases (``*name``) and bounds the document.

    Config files do not need anchors or aliases, and an alias is the only way a small YAML file
    can expand to a huge document (nested aliases grow it exponentially: 3.4 GB and a minute
    of parsing before a ``MemoryError``). The composer pulls events from the parser lazily, so
    refusing at the first alias, at node :data:`MAX_CONFIG_NODES` + 1 or at depth
    :data:`MAX_CONFIG_DEPTH` + 1 stops the parse there, and the mark names the line.
    Constructor failures that PyYAML lets through as plain ``ValueError`` (an integer of more
    than 4300 digits, 31 February) become marked errors too.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._nodes = 0
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise _Refused(None, None, f"alias *{cut(str(event.anchor), 40)}: YAML aliases are "
                           "not allowed in a config file", event.start_mark)
        self._nodes += 1
        if self._nodes > MAX_CONFIG_NODES:
            raise _Refused(None, None, f"more than {MAX_CONFIG_NODES} values; not a config "
                           "file?", event.start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_CONFIG_DEPTH:
                raise _Refused(None, None, f"nested deeper than {MAX_CONFIG_DEPTH} levels",
                               event.start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> Any:
        # PyYAML keeps the last of two equal keys silently: a second ``seed:`` would win.
        if isinstance(node, yaml.MappingNode):
            first: dict[Any, int] = {}
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    continue
                key = self.construct_object(key_node)
                if key in first:
                    raise _Refused(None, None, f"duplicate key {shown(key, 40)} (first on line "
                                   f"{first[key] + 1}); each key may appear once",
                                   key_node.start_mark)
                first[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep)

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, OverflowError) as exc:
            what = cut(node.value, 40) if isinstance(node.value, str) else node.tag
            reason = cut(str(exc).split(";")[0], 80)
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot convert {what}: {reason}", node.start_mark) from None


def _yaml_problem(exc: yaml.YAMLError, text: str) -> str:
    """One line for a YAML error: ``line L, column C: problem`` (PyYAML's text spans lines and
    quotes the source)."""
    if isinstance(exc, yaml.reader.ReaderError):  # a control character: marks a position only
        line = text.count("\n", 0, exc.position) + 1
        return f"line {line}: character #x{exc.character:04x} ({cut(str(exc.reason), 60)})"
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        problem = " ".join(p for p in (exc.context, exc.problem) if p)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        return f"{where}{cut(problem, 160)}" if problem else where.rstrip(": ")
    return cut(str(exc), 160)


def load_yaml(path: str | os.PathLike, what: str = "config file") -> Any:
    """Read and parse one YAML config file safely; the document (``None`` when empty).

    Bounded (see module docstring): larger than :data:`MAX_CONFIG_BYTES`, not UTF-8, not valid
    YAML, or using aliases raises :class:`ConfigError` ``"<what> <path>: <reason>"`` on one line.
    ``what`` names the kind of file for the message (``"scenario file"``).
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)  # bounded: /dev/zero or 50 GB read no further
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {path}: {exc.strerror or exc}") from exc
    if len(raw) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{what} {path} is larger than {MAX_CONFIG_BYTES / 2**20:g} MiB, the "
                          "most a config file may hold; not a config file?")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ConfigError(f"{what} {path} is not UTF-8 text (byte 0x{raw[exc.start]:02x} on "
                          f"line {line}); not a config file?") from None
    try:
        return yaml.load(text, Loader=_BoundedLoader)  # a SafeLoader: no object tags
    except _Refused as exc:
        raise ConfigError(f"{what} {path}: {_yaml_problem(exc, text)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} {path} is not valid YAML: {_yaml_problem(exc, text)}"
                          ) from None
