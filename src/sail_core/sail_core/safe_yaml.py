"""Reading the YAML files users write (scenarios, parameter files, launch files) safely.

:func:`load_yaml_file` reads a file with limits on its size, its nesting depth and its
size after alias expansion, refuses what is not UTF-8 text, and turns every problem
into one :class:`YamlFileError` line naming the file, the place and the problem. The
limits are checked on PyYAML's event stream, which is read without recursion, before
any object is built: PyYAML's composer recurses once per nesting level (10 000 levels
raise ``RecursionError``), and an alias bomb ("billion laughs") is small on disk but
gigabytes once expanded by whoever copies or prints it.

:func:`brief` bounds a value's ``repr`` for error messages, so that a message about a
huge or multi-line value stays one short line.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

MAX_FILE_BYTES = 1_000_000
"""Largest YAML file read, bytes. The project's scenario, parameter and launch files are
under 4 kB; a megabyte is far past any hand-written one and still read in a second."""

MAX_DEPTH = 50
"""Deepest nesting of mappings and sequences. A scenario's deepest value is four levels
down (``sails.NS.goal.spin_axis``); PyYAML's recursive composer is safe well past 50."""

MAX_NODES = 100_000
"""Most YAML nodes (scalars, mappings, sequences) a file may hold once its aliases are
expanded. Hand-written files hold a few hundred; nine levels of nine aliases hold 9^9."""

BRIEF_CHARS = 60
"""Longest ``repr`` of a value quoted in an error message, characters."""

_BOMS = {b"\xff\xfe\x00\x00": "UTF-32", b"\x00\x00\xfe\xff": "UTF-32",
         b"\xff\xfe": "UTF-16", b"\xfe\xff": "UTF-16"}


class YamlFileError(ValueError):
    """A YAML file that cannot be read; the message names the file and the problem."""


def brief(value) -> str:
    """``repr(value)``, cut to :data:`BRIEF_CHARS` characters (always one line)."""
    text = repr(value)
    return text if len(text) <= BRIEF_CHARS else text[:BRIEF_CHARS - 3] + "..."


def read_text_file(path: "str | Path", max_bytes: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of the regular file ``path`` (a UTF-8 byte order mark is dropped).

    Raises
    ------
    YamlFileError
        If it cannot be read, is not a regular file, is larger than ``max_bytes``, holds
        a NUL byte (binary) or is not UTF-8 (UTF-16 and UTF-32 are named as such).
    """
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise YamlFileError(f"{path}: not a regular file")
        if info.st_size > max_bytes:
            raise YamlFileError(f"{path}: {info.st_size} bytes, more than the "
                                f"{max_bytes} a file may have")
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except YamlFileError:
        raise
    except OSError as exc:
        raise YamlFileError(f"{path}: cannot read: {exc.strerror}") from None
    except ValueError as exc:            # a path with a NUL character
        raise YamlFileError(f"{brief(str(path))}: not a usable path: {exc}") from None
    if len(data) > max_bytes:
        raise YamlFileError(f"{path}: more than the {max_bytes} bytes a file may have")
    for bom, name in _BOMS.items():
        if data.startswith(bom):
            raise YamlFileError(f"{path}: the file is {name} text; save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise YamlFileError(f"{path}: a binary file (a NUL byte at offset {nul}), "
                            "not YAML text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise YamlFileError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                            f"offset {exc.start})") from None


def load_yaml_file(path: "str | Path") -> object:
    """The object a YAML file holds (``yaml.safe_load``), within the module's limits.

    Duplicate keys in a mapping are refused too: YAML would keep the last silently, and
    a key written twice is a mistake in a hand-written file.
    """
    import yaml

    text = read_text_file(path)
    try:
        _check_events(yaml.parse(text, Loader=yaml.SafeLoader), path)
        return yaml.safe_load(text)
    except YamlFileError:
        raise
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise YamlFileError(f"{path}: not valid YAML{where}: "
                            f"{exc.problem or exc.context}") from None
    except yaml.YAMLError as exc:
        raise YamlFileError(f"{path}: not valid YAML: {' '.join(str(exc).split())}") from None
    except ValueError as exc:            # e.g. an integer of more than 4300 digits
        raise YamlFileError(f"{path}: a value YAML cannot convert: "
                            f"{' '.join(str(exc).split())[:120]}") from None


def _check_events(events, path) -> None:
    """Depth, expanded size and duplicate keys, from the event stream (no recursion)."""
    import yaml

    stack = []          # open collections: [expanded size, anchor, keys seen or None
    sizes = {}          #   for a sequence, the next node is a key]; anchor -> size
    total = 0

    def at(event) -> str:
        return f"line {event.start_mark.line + 1}"

    def count(event, size: int) -> None:
        """One node of expanded ``size`` starts at ``event``: bound the total, check a
        mapping's key, and alternate its keys and values."""
        nonlocal total
        total += size
        if total > MAX_NODES:
            raise YamlFileError(f"{path}: more than {MAX_NODES} values once its aliases "
                                f"are expanded ({at(event)}): an alias bomb?")
        if stack and stack[-1][2] is not None:
            parent = stack[-1]
            if parent[3] and isinstance(event, yaml.ScalarEvent):
                if event.value in parent[2]:
                    raise YamlFileError(f"{path}: key {brief(event.value)} given twice in "
                                        f"one mapping ({at(event)})")
                parent[2].add(event.value)
            parent[3] = not parent[3]

    for event in events:
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            if len(stack) >= MAX_DEPTH:
                raise YamlFileError(f"{path}: nested more than {MAX_DEPTH} levels deep "
                                    f"({at(event)})")
            count(event, 1)
            keys = set() if isinstance(event, yaml.MappingStartEvent) else None
            stack.append([1, event.anchor, keys, True])
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            size, anchor, _keys, _key_next = stack.pop()
            if stack:
                stack[-1][0] += size
            if anchor is not None:
                sizes[anchor] = size
        elif isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent)):
            alias = isinstance(event, yaml.AliasEvent)
            if alias and event.anchor not in sizes:
                if any(frame[1] == event.anchor for frame in stack):
                    raise YamlFileError(f"{path}: alias *{event.anchor} refers to a node "
                                        f"that holds it ({at(event)})")
                continue                    # undefined: safe_load names it
            size = sizes[event.anchor] if alias else 1
            count(event, size)
            if stack:
                stack[-1][0] += size
            if not alias and event.anchor is not None:
                sizes[event.anchor] = 1
