"""Atomic checkpoint files: a node's state survives ``kill -9`` whole or not at all.

:func:`write` puts JSON in a temporary file beside the target, flushes and fsyncs it,
then renames it over the target (``os.replace``, atomic on POSIX) and fsyncs the
directory. A reader therefore sees the previous checkpoint or the new one, never a torn
one. A write that fails raises its ``OSError`` and leaves the previous checkpoint and
no temporary file. :func:`read` returns None when there is none, and raises ValueError naming the
file when it is not a checkpoint of the expected kind.
"""

from __future__ import annotations

import json
import os
from pathlib import Path


def write(path: "str | Path", kind: str, payload: dict) -> None:
    """Write ``payload`` (JSON-serialisable) as a checkpoint of ``kind`` to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    data = json.dumps({"kind": kind, "version": 1, "payload": payload}, allow_nan=False)
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        # A write that failed (a full disk, a read-only directory) leaves no temporary
        # file behind; after the rename there is none to remove.
        tmp.unlink(missing_ok=True)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def read(path: "str | Path", kind: str) -> "dict | None":
    """The payload of the checkpoint of ``kind`` at ``path``; None if there is no file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"checkpoint {path} is not valid JSON: {exc}") from None
    if not isinstance(data, dict) or data.get("kind") != kind or data.get("version") != 1:
        raise ValueError(f"checkpoint {path} is not a version-1 '{kind}' checkpoint")
    if not isinstance(data.get("payload"), dict):
        raise ValueError(f"checkpoint {path} has no payload")
    return data["payload"]
