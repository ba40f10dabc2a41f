"""A node's status on ``/diagnostics``: one diagnostic_msgs/DiagnosticStatus with its
level, message and key-values (counts of refused inputs, watchdog state, ...).

Periodic reports always go out; event reports (a refusal) go out at once when the
level changes, and otherwise at most every ``min_interval_s`` of wall time (the last
one held back goes out when that time is up), so a flood of hostile messages cannot
become a flood of diagnostics, and the last word is always published.

A node made from :class:`~sail_ros_common.guarded_node.GuardedNode` has its health (its
callback faults, its refused ``/clock`` messages) laid over every status it publishes,
and its last status is published again, at ERROR, as soon as a callback fails.
"""

from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from sail_core.status import Level


def status_name(namespace: str, task: str) -> str:
    """The status name of ``task`` ("plant", "controller", ...) of the vehicle in ROS
    namespace ``namespace``: ``sail/TASK`` in the root namespace, ``NS/TASK`` in a
    namespace (``/fleet/sail_a`` -> ``fleet/sail_a/plant``), so that the statuses of
    several sails on one ``/diagnostics`` tell the vehicles apart."""
    return f"{namespace.strip('/') or 'sail'}/{task}"


class Diagnostics:
    """Publishes one node's status on ``/diagnostics`` (``node.create_publisher``), named
    by :func:`status_name` from ``namespace`` (default: the node's own)."""

    def __init__(self, node, task: str, hardware_id: str, min_interval_s: float = 0.2,
                 namespace: "str | None" = None):
        self.pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.name = status_name(node.get_namespace() if namespace is None else namespace, task)
        self.hardware_id = hardware_id
        self.min_interval_s = min_interval_s
        self.level = None
        self._last_wall = -float("inf")
        self._held = None
        self._last = None                 # the last (stamp, level, message, values) given
        self._health_node = node if hasattr(node, "health") else None
        if self._health_node is not None:
            node.fault_listeners.append(self._republish)
        node.create_timer(min_interval_s, self._flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self, stamp, level: Level, message: str, values, periodic: bool) -> None:
        """``level``: :class:`sail_core.status.Level`; ``values``: ``[(key, value), ...]``;
        ``stamp``: builtin_interfaces/Time."""
        level, values = Level(level), list(values)
        self._last = (stamp, level, message, values)
        now = time.monotonic()
        array = self._array(stamp, level, message, values)
        if not periodic and level == self.level and now - self._last_wall < self.min_interval_s:
            self._held = array
            return
        self.level, self._last_wall, self._held = level, now, None
        self.pub.publish(array)

    def _flush(self) -> None:
        if self._held is not None:
            self.pub.publish(self._held)
            self._held, self._last_wall = None, time.monotonic()

    def _republish(self) -> None:
        """The last status again, now, with the node's health over it."""
        if self._last is not None:
            self.pub.publish(self._array(*self._last))
            self._held, self._last_wall = None, time.monotonic()

    def _array(self, stamp, level, message, values) -> DiagnosticArray:
        if self._health_node is not None:
            node = self._health_node
            level, message, values = node.health.overlay(level, message, values,
                                                          node.wall_ns())
        status = DiagnosticStatus(level=bytes([level]), name=self.name,
                                  hardware_id=self.hardware_id, message=message)
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values]
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [status]
        return array
