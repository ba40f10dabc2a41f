"""The base class of every node of the graph: no callback can kill it, and ``/clock`` is
validated before it moves the node's simulated time.

- Every subscription, timer and service callback made through :class:`GuardedNode`
  (``create_subscription``, ``create_timer``, ``create_service``), and any other callback
  passed through :meth:`GuardedNode.guard` (an action server's), runs guarded: an
  exception is logged with its traceback, counted (:class:`sail_core.health.NodeHealth`),
  shown at ERROR on the node's ``/diagnostics`` status, and the node goes on. An action
  server's goal and cancel callbacks answer REJECT when they raise, so every request
  gets an answer.
- rclpy's own :class:`~rclpy.time_source.TimeSource` subscribes to ``/clock`` when
  ``use_sim_time`` is set, and its callback raised on a negative time (``Time`` refuses
  negative seconds), killing the plant, the controller, the monitor and the recorder
  with one message; a ``/clock`` that went back was believed. The node's time source is
  replaced by one that asks :class:`sail_core.health.ClockGuard` first: a refused
  ``/clock`` is counted and logged, and the node's clock does not move.
- ``/clock`` has one owner: :meth:`GuardedNode.clock_writers` names the nodes writing it
  while there are more than one (the guard's count; the controller ends its goal
  CONTESTED on it, the plant says ERROR).
"""

from __future__ import annotations

import functools
import inspect
import traceback

from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.time_source import TimeSource

from sail_core.health import ClockGuard, NodeHealth, TimerSlots
from sail_core.refusals import Refused

from .writers import contesting_writers


class ValidatedTimeSource(TimeSource):
    """rclpy's TimeSource, believing only what ``node``'s :class:`ClockGuard` accepts."""

    def __init__(self, node: "GuardedNode"):
        self._guarded = node
        super().__init__(node=node)

    def clock_callback(self, msg) -> None:
        node = self._guarded
        try:
            node.clock_guard.check(msg.clock.sec, msg.clock.nanosec, node.wall_ns(),
                                   self._writer_count)
        except Refused as exc:
            node.get_logger().warn(node.health.clock_refused(exc, node.wall_ns()),
                                   throttle_duration_sec=1.0)
            return
        super().clock_callback(msg)

    def _writer_count(self) -> int:
        """/clock's writers as the guard counts them: every endpoint discovery lists,
        named or not (a rogue's first samples can come before discovery names its new
        endpoint); a restarted plant's dead predecessor too, until the guard's handover
        silence. 1 while this reader has matched at most one (~1 us):
        a sample comes only from a matched writer."""
        node = self._guarded
        if self._clock_sub is not None and self._clock_sub.get_publisher_count() <= 1:
            return 1
        return len(node.get_publishers_info_by_topic("/clock"))


class GuardedNode(Node):
    """An rclpy Node whose callbacks cannot kill it and whose ``/clock`` is validated.

    ``health`` (:class:`NodeHealth`) holds the counts; a
    :class:`sail_ros_common.diagnostics.Diagnostics` made for this node lays them over
    the node's status and republishes it when a callback fails.
    """

    def __init__(self, node_name: str, **kwargs):
        self.health = NodeHealth()
        self.clock_guard = ClockGuard()
        self.fault_listeners = []         # called with no argument after a callback fault
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)   # wall timers, silences
        super().__init__(node_name, **kwargs)
        # Take /clock from rclpy's time source (made, and subscribed if use_sim_time is
        # set, by Node.__init__): detach it and attach ours to the node's clock.
        stock = self._time_source
        self.remove_on_set_parameters_callback(stock._on_parameter_event)
        stock.detach_node()
        self._time_source = ValidatedTimeSource(self)
        self._time_source.attach_clock(self.get_clock())

    @property
    def clock_started(self) -> bool:
        """Time has begun for this node: it reads the system clock (no ``use_sim_time``),
        or it has believed a first ``/clock``. Before that its simulated time reads 0
        and a stamp cannot be judged by it."""
        return self._time_source._clock_sub is None or self.clock_guard.time_ns is not None

    def clock_writers(self) -> list:
        """The nodes writing ``/clock`` (names, sorted, each once: a restarted plant and
        its dead predecessor's lingering endpoint are one) while more than one does, else
        ``[]`` (:func:`sail_ros_common.writers.contesting_writers`). Always ``[]``
        without ``use_sim_time``: the node does not read /clock."""
        subscription = self._time_source._clock_sub
        return [] if subscription is None else contesting_writers(self, subscription)

    def wall_ns(self) -> int:
        """Steady wall time, ns (for the health's "recent" windows)."""
        return self.steady.now().nanoseconds

    # -- the guard ------------------------------------------------------------------
    def guard(self, callback, where: str, fallback=None):
        """``callback`` wrapped so that an exception is counted and logged, not raised;
        the wrapper then returns ``fallback()`` (None if no fallback). Its signature is
        the callback's (rclpy inspects it: a subscription callback may take the message
        info)."""
        if inspect.iscoroutinefunction(callback):
            @functools.wraps(callback)
            async def guarded_async(*args):
                try:
                    return await callback(*args)
                except ExternalShutdownException:
                    raise
                except Exception as exc:  # noqa: BLE001 - the point: nothing kills the node
                    self._on_fault(where, exc)
                    return fallback() if fallback is not None else None
            return guarded_async

        @functools.wraps(callback)
        def guarded(*args):
            try:
                return callback(*args)
            except ExternalShutdownException:
                raise
            except Exception as exc:  # noqa: BLE001 - the point: nothing kills the node
                self._on_fault(where, exc)
                return fallback() if fallback is not None else None
        return guarded

    def _on_fault(self, where: str, exc: Exception) -> None:
        self.get_logger().error(f"{self.health.fault(where, exc, self.wall_ns())}\n"
                                f"{traceback.format_exc()}", throttle_duration_sec=1.0)
        for listener in self.fault_listeners:
            try:
                listener()
            except Exception as again:  # noqa: BLE001 - a failing status must not kill either
                self.get_logger().error(f"could not publish the fault's status: {again}",
                                        throttle_duration_sec=1.0)

    # -- every callback goes through the guard ---------------------------------------
    def create_subscription(self, msg_type, topic, callback, qos_profile, **kwargs):
        return super().create_subscription(
            msg_type, topic, self.guard(callback, f"subscription {topic}"), qos_profile,
            **kwargs)

    def subscribe_again(self, subscription):
        """A new subscription in place of ``subscription`` (its type, topic as given, guarded
        callback, QoS and group): a latched topic's samples come anew. Not from that
        subscription's own callback."""
        again = (subscription.msg_type, subscription.topic, subscription.callback,
                 subscription.qos_profile)
        group = subscription.callback_group
        self.destroy_subscription(subscription)
        return super().create_subscription(*again, callback_group=group)

    def create_timer(self, timer_period_sec, callback, *args, not_early=False, **kwargs):
        """A guarded timer; ``not_early``: a call that would make more calls than
        periods of steady time have passed since the timer was made (before the first
        period ends, or in a burst) is skipped and counted in :attr:`early_timer_calls`
        (``timer_calls_early`` on /diagnostics): :class:`sail_core.health.TimerSlots`.
        For a callback that counts its calls as time, or steps the simulation on them
        (rclpy's EventsExecutor released queued timer events in bursts on a loaded
        machine: docs/performance.md). Such a timer is never reset: its periods would
        move."""
        guarded = self.guard(callback, f"timer {_name(callback)}")
        clock = kwargs.get("clock")
        if not_early and (clock is None or clock.clock_type != ClockType.STEADY_TIME):
            raise ValueError("a not_early timer runs on the steady clock (clock=node.steady): "
                             "its periods are wall time")
        if not_early:
            guarded = self._not_early(guarded, round(timer_period_sec * 1e9))
        return super().create_timer(timer_period_sec, guarded, *args, **kwargs)

    @property
    def early_timer_calls(self) -> int:
        """Calls of ``not_early`` timers skipped for coming before their time."""
        return self.health.early_timer_calls

    def _not_early(self, callback, period_ns: int):
        slots = TimerSlots(period_ns, self.wall_ns())

        @functools.wraps(callback)
        def not_early():
            if not slots.take(self.wall_ns()):
                self.health.early_timer_calls += 1
                return None
            return callback()
        return not_early

    def create_service(self, srv_type, srv_name, callback, **kwargs):
        # A service callback that raised still answers: with the default response.
        guarded = self.guard(callback, f"service {srv_name}")

        @functools.wraps(callback)
        def answered(request, response):
            result = guarded(request, response)
            return response if result is None else result
        return super().create_service(srv_type, srv_name, answered, **kwargs)


def _name(callback) -> str:
    return getattr(callback, "__qualname__", None) or repr(callback)
