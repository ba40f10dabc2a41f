"""Reading a recording back: the MCAP file checked, and its messages decoded with
mcap-ros2-support from the schemas embedded in the file (no sail_msgs import), so any
recording of the ``ros2`` profile reads. Used by :mod:`.replay` and :mod:`.plots`.
"""

from __future__ import annotations

import re
from pathlib import Path

MCAP_MAGIC = b"\x89MCAP0\r\n"


class RecordingError(ValueError):
    """The file is missing, unreadable or not an MCAP recording; the message names it."""


def check_recording(path: "str | Path") -> Path:
    """``path`` as a Path if it is a readable MCAP file; else RecordingError naming it."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such file")
    if not path.is_file():
        raise RecordingError(f"{path}: not a file")
    try:
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None
    if head != MCAP_MAGIC:
        raise RecordingError(f"{path}: not an MCAP file (it does not start with the MCAP "
                             "magic bytes)")
    return path


def _without_underscores(name: str) -> str:
    head, _, last = name.rpartition("/")
    return (head + "/" if head else "") + last.replace("_", "")


def _tolerant_text(text: str) -> str:
    """The schema text with ``_`` taken out of type names (``Reorient_Feedback``):
    mcap-ros2-support's parser refuses them, though rosidl makes them for actions."""
    out = []
    for line in text.splitlines():
        m = re.match(r"^MSG:\s+(\S+)\s*$", line)
        if m:
            out.append(f"MSG: {_without_underscores(m.group(1))}")
            continue
        m = re.match(r"^(\s*)([A-Za-z][\w/]*)(.*)$", line)
        if m and m.group(2).rpartition("/")[2][:1].isupper():   # a complex field type
            line = m.group(1) + _without_underscores(m.group(2)) + m.group(3)
        out.append(line)
    return "\n".join(out)


def decoder_factory():
    """mcap-ros2-support's DecoderFactory, with one fallback: a schema its parser refuses
    for an ``_`` in a type name (action feedback) is retried with the ``_`` removed."""
    from mcap_ros2._dynamic import generate_dynamic
    from mcap_ros2.decoder import DecoderFactory

    class Tolerant(DecoderFactory):
        def decoder_for(self, message_encoding, schema):
            try:
                return super().decoder_for(message_encoding, schema)
            except Exception:
                if schema is None or "_" not in schema.name:
                    raise
                name = _without_underscores(schema.name)
                decoders = generate_dynamic(name, _tolerant_text(schema.data.decode()))
                self._decoders[schema.id] = decoders[name]
                return decoders[name]

    return Tolerant()


def read_messages(path: "str | Path", topics=None):
    """Yield ``(topic, log_time_ns, decoded message)`` in log-time order."""
    from mcap.reader import make_reader

    path = check_recording(path)
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[decoder_factory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages(
                topics, log_time_order=True):
            yield channel.topic, message.log_time, decoded


def stamp_s(t) -> float:
    return t.sec + t.nanosec * 1e-9
