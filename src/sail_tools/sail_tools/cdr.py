"""What a tool reads of a serialized (CDR) message without deserializing it."""

from __future__ import annotations

import struct

NS = 1_000_000_000


def cdr_stamp_ns(data: bytes, after: int = 0) -> "int | None":
    """The Time ``after`` bytes into a CDR message (after its 4-byte encapsulation), in
    ns: at 0 the ``header.stamp`` of a message whose first field is a std_msgs/Header,
    the ``clock`` of a rosgraph_msgs/Clock; at :data:`FIRST_ELEMENT` that of the first
    element of a message that is one sequence of such (visualization_msgs/MarkerArray).
    None if ``data`` is too short (an empty sequence)."""
    if len(data) < 12 + after:
        return None
    endian = "<" if data[1] & 1 else ">"
    sec, nanosec = struct.unpack_from(endian + "iI", data, 4 + after)
    return sec * NS + nanosec


FIRST_ELEMENT = 4
"""Bytes of a sequence's length (uint32) before its first element."""
