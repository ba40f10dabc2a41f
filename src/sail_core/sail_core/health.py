"""A node's own health, beside what its inputs and books say: callbacks that raised,
``/clock`` messages refused, and timer calls that came before their time. ROS-free, so
the rules are tested without a graph.

- :class:`NodeHealth` counts both and lays them over a node's ``/diagnostics`` status
  (:meth:`NodeHealth.overlay`): ERROR for ``recent_ns`` of wall time after a callback
  raised, WARN after a refused ``/clock``; the counts keep the history.
- :class:`TimerSlots` decides which calls of a periodic timer are on time: never more
  than the periods that have passed (rclpy's EventsExecutor released queued timer
  events in bursts on a loaded machine: docs/performance.md).
- :class:`ClockGuard` decides which ``/clock`` messages move a node's simulated time:
  never a negative or malformed time, and a step back, or a jump ahead of many of the
  authority's steps, only from the time authority (see :meth:`ClockGuard.check`).
"""

from __future__ import annotations

from typing import Callable, Optional

from .refusals import RefusalCounts, Refused
from .status import Level
from .units import NS_PER_S

RECENT_NS = 10 * NS_PER_S
"""Wall ns a callback fault (ERROR) or a refused /clock (WARN) colours the status."""

CLOCK_HANDOVER_NS = 3 * NS_PER_S
"""Wall ns the clock must have been silent before a step back is believed while
several nodes publish ``/clock``: a live time authority publishes at least every
``lockstep_timeout_s`` (2 s by default) even when idle, so a step back heard while it
lives is another writer's; a restarted plant's first instants come after the dead
one's silence (its endpoint outlives it by the 20 s DDS lease)."""

CONTESTED_JUMP_STEPS = 10
"""While several nodes publish ``/clock``, a jump ahead by more than this many of the
authority's steps (the largest step believed while one node published it) is refused:
the plant publishes ``/clock`` once a period, each one period on (lockstep and realtime),
and a reliable reader loses none; 10 leaves room for a reader that fell a few behind."""


class NodeHealth:
    """Counts of a node's callback faults and refused ``/clock`` messages."""

    def __init__(self, recent_ns: int = RECENT_NS):
        self.recent_ns = recent_ns
        self.callback_faults = 0
        self.last_fault = ""
        self.early_timer_calls = 0       # timer calls skipped by TimerSlots, all timers
        self.clock_refusals = RefusalCounts()
        self._fault_wall_ns: Optional[int] = None
        self._clock_wall_ns: Optional[int] = None

    def fault(self, where: str, exc: BaseException, wall_ns: int) -> str:
        """Count an exception raised in the callback ``where``; return the line to log."""
        self.callback_faults += 1
        self._fault_wall_ns = wall_ns
        self.last_fault = f"{where} raised {type(exc).__name__}: {exc}"[:500]
        return f"callback fault #{self.callback_faults}: {self.last_fault}; the node goes on"

    def clock_refused(self, exc: Refused, wall_ns: int) -> str:
        """Count a refused ``/clock`` message; return the line to log."""
        self._clock_wall_ns = wall_ns
        return self.clock_refusals.count(exc, "/clock")

    def overlay(self, level, message: str, values, wall_ns: int) -> tuple:
        """The node's status ``(level, message, values)`` with this health laid over it."""
        values = list(values) + [
            ("callback_faults", str(self.callback_faults)),
            ("callback_fault_last", self.last_fault),
            ("clock_refused", str(self.clock_refusals.total)),
            ("clock_refused_last", self.clock_refusals.last),
            ("timer_calls_early", str(self.early_timer_calls))]
        level = Level(level)
        if self._recent(self._fault_wall_ns, wall_ns):
            return Level.ERROR, f"a callback failed: {self.last_fault}", values
        if level < Level.WARN and self._recent(self._clock_wall_ns, wall_ns):
            return Level.WARN, self.clock_refusals.last, values
        return level, message, values

    def _recent(self, event_wall_ns: "int | None", wall_ns: int) -> bool:
        return event_wall_ns is not None and wall_ns - event_wall_ns < self.recent_ns


TIMER_SLACK = 0.05
"""Fraction of a period a timer call may come before its instant and still be on time
(the clocks' granularity: an on-time call read a few microseconds short)."""


class TimerSlots:
    """The calls of a timer of period ``period_ns`` (wall ns) armed at ``armed_ns``: the
    n-th call taken comes no sooner than n periods after the arming
    (:data:`TIMER_SLACK` early allowed), the others are early. So a callback that
    counts its calls as time never counts more than has passed, and a realtime plant
    that steps on them never steps ahead of the wall; after a stall, calls that come
    in a burst (the events executor's queued ones) are taken up to the wall, so it
    catches up, never past it. :meth:`arm` again when the timer is reset."""

    def __init__(self, period_ns: int, armed_ns: int):
        if period_ns <= 0:
            raise ValueError(f"period_ns must be > 0, not {period_ns}")
        self.period_ns = period_ns
        self.slack_ns = round(period_ns * TIMER_SLACK)
        self.arm(armed_ns)

    def arm(self, armed_ns: int) -> None:
        """The timer was armed (made, or reset) at ``armed_ns``."""
        self.armed_ns = armed_ns
        self.taken = 0

    def take(self, now_ns: int) -> bool:
        """Whether a call at ``now_ns`` is on time; if so, it is counted as taken."""
        if now_ns < self.armed_ns + (self.taken + 1) * self.period_ns - self.slack_ns:
            return False
        self.taken += 1
        return True


class ClockGuard:
    """Which ``/clock`` times a node believes.

    Parameters
    ----------
    handover_ns : wall ns of silence after which a step back is believed although
        several nodes publish ``/clock`` (:data:`CLOCK_HANDOVER_NS`).
    """

    def __init__(self, handover_ns: int = CLOCK_HANDOVER_NS):
        self.handover_ns = handover_ns
        self.time_ns: Optional[int] = None      # the newest time believed
        self.step_ns: Optional[int] = None      # the authority's step (see check)
        self._wall_ns: Optional[int] = None     # when it was last heard

    def check(self, sec: int, nanosec: int, wall_ns: int,
              clock_writers: Callable[[], int]) -> int:
        """The time of a ``/clock`` message in ns, or :class:`Refused`.

        Refused: a negative ``sec`` or a ``nanosec`` past 999999999 (``out_of_range``),
        a time before the newest believed (``stamp_past``), and one more than
        :data:`CONTESTED_JUMP_STEPS` of the authority's steps after it
        (``stamp_future``), unless it comes from the time authority:
        ``clock_writers()`` (the number of nodes publishing ``/clock``, asked only for a
        step back or a step longer than any before) is at most 1, or the clock has been
        silent for ``handover_ns`` (the authority restarted: its new run's time starts
        again; or this node fell far behind).

        A jump ahead from the only writer is the authority's and believed. While two
        publish, a sample cannot be tied to its writer; the authority's own steps are
        believed (they are the steps it made alone), and a forger's leap ahead is
        refused: believed, it would make every later time of the authority a step back,
        refused in turn, and the node would run on the forger's time.
        """
        if sec < 0:
            raise Refused("out_of_range", f"clock.sec = {sec}: simulated time is never "
                          "negative")
        if not 0 <= nanosec < NS_PER_S:
            raise Refused("out_of_range", f"clock.nanosec = {nanosec}: must lie in "
                          "[0, 999999999]")
        t_ns = sec * NS_PER_S + nanosec
        if self.time_ns is None:
            self.time_ns, self._wall_ns = t_ns, wall_ns
            return t_ns
        step_ns = t_ns - self.time_ns
        alive = wall_ns - self._wall_ns < self.handover_ns
        if step_ns < 0 and alive:
            writers = clock_writers()
            if writers > 1:
                raise Refused("stamp_past", f"/clock went back from {self.time_ns * 1e-9:.9f} s "
                              f"to {t_ns * 1e-9:.9f} s while {writers} nodes publish /clock "
                              "and the time authority is alive")
        elif step_ns > (self.step_ns or 0):
            writers = clock_writers()
            if writers <= 1:
                self.step_ns = step_ns        # the authority's
            elif alive and self.step_ns is not None \
                    and step_ns > CONTESTED_JUMP_STEPS * self.step_ns:
                raise Refused("stamp_future", (
                    f"/clock jumped {step_ns * 1e-9:.9g} s ahead of {self.time_ns * 1e-9:.9f} s "
                    f"while {writers} nodes publish /clock: more than "
                    f"{CONTESTED_JUMP_STEPS} of the time authority's steps "
                    f"({self.step_ns * 1e-9:.9g} s)"))
        self.time_ns, self._wall_ns = t_ns, wall_ns
        return t_ns
