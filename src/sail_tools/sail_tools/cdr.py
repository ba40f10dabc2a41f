"""What a tool reads of a serialized (CDR) message without deserializing it."""

from __future__ import annotations

import struct

NS = 1_000_000_000


def cdr_stamp_ns(data: bytes) -> "int | None":
    """The Time at the start of a CDR message (after the 4-byte encapsulation), in ns:
    the ``header.stamp`` of a message whose first field is a std_msgs/Header, the
    ``clock`` of a rosgraph_msgs/Clock; None if ``data`` is too short."""
    if len(data) < 12:
        return None
    endian = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(endian + "iI", data, 4)
    return sec * NS + nanosec
