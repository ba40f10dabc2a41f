"""A node's status on ``/diagnostics``: one diagnostic_msgs/DiagnosticStatus with its
level, message and key-values (counts of refused inputs, watchdog state, ...).

Periodic reports always go out; event reports (a refusal) go out at once when the
level changes, and otherwise at most every ``min_interval_s`` of wall time, so a
flood of hostile messages cannot become a flood of diagnostics.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Diagnostics:
    """Publishes one node's status on ``/diagnostics`` (``node.create_publisher``)."""

    def __init__(self, node, name: str, hardware_id: str, min_interval_s: float = 0.2):
        self.pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.name, self.hardware_id = name, hardware_id
        self.min_interval_s = min_interval_s
        self.level = None
        self._last_wall = -float("inf")

    def publish(self, stamp, level: bytes, message: str, values, periodic: bool) -> None:
        """``values``: ``[(key, value), ...]``; ``stamp``: builtin_interfaces/Time."""
        now = time.monotonic()
        if not periodic and level == self.level and now - self._last_wall < self.min_interval_s:
            return
        self.level, self._last_wall = level, now
        status = DiagnosticStatus(level=level, name=self.name, hardware_id=self.hardware_id,
                                  message=message)
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values]
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [status]
        self.pub.publish(array)
