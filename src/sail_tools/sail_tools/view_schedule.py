"""When the markers node sends ``/tf`` and draws, ROS-free: its schedule over the plant's
states and patterns, and the few recent states it keeps, each decoded only when used.

- ``/tf`` goes out at the first state at or after each multiple of ``tf_period_ns`` of
  simulated time (0: at every state), at the stamp of every array drawn (also off that
  grid: a viewer needs the array's frames at its stamp), and again for an instant the
  plant publishes again (a waiting lockstep plant does, for nodes that joined late).
- An array is drawn on the first pattern at or after each multiple of
  ``markers_period_ns`` whose state is still kept.
- Both grids are multiples of their periods, not counted from the last message: the
  plant's ``sail_state`` writer keeps 10 states, so a node that lags under load loses
  some, and a lost state on the grid then moved every later /tf and array off it (two
  CPU burners: /tf at 6.5 s, 7.5 s, ... of a 1 s grid).
- A state that goes back in time starts a new simulation: both schedules restart.
"""

from __future__ import annotations

KEPT_STATES = 8
"""States kept for the patterns still to come (a pattern of t_k comes after the state of
t_k, and a node that lags takes several of each)."""


class ViewSchedule:
    """``decode(data)``: the state a kept payload stands for, called at most once per
    state, and only for the states transformed or drawn."""

    def __init__(self, tf_period_ns: int, markers_period_ns: int, decode,
                 kept: int = KEPT_STATES):
        self.tf_period_ns, self.markers_period_ns = int(tf_period_ns), int(markers_period_ns)
        self._decode, self._kept = decode, kept
        self._states: dict = {}        # stamp ns -> payload, or its decoded state
        self._decoded: set = set()
        self._transformed: set = set()
        self._newest_ns = -1
        self._next_tf_ns = self._next_markers_ns = 0

    def on_state(self, stamp_ns: int, data) -> bool:
        """Keep the state of ``stamp_ns`` (payload ``data``); True if its /tf is due."""
        if stamp_ns < self._newest_ns:           # one writer's states come in order
            self._states.clear()
            self._decoded.clear()
            self._transformed.clear()
            self._next_tf_ns = self._next_markers_ns = 0
        again = stamp_ns == self._newest_ns
        self._newest_ns = stamp_ns
        self._states.setdefault(stamp_ns, data)
        while len(self._states) > self._kept:
            oldest = min(self._states)
            del self._states[oldest]
            self._decoded.discard(oldest)
            self._transformed.discard(oldest)
        if stamp_ns >= self._next_tf_ns:
            self._next_tf_ns = _next_multiple(stamp_ns, self.tf_period_ns)
            return True
        return again

    def on_pattern(self, stamp_ns: int) -> bool:
        """True if the pattern held from ``stamp_ns`` on is drawn now (on its state)."""
        if stamp_ns not in self._states or stamp_ns < self._next_markers_ns:
            return False
        self._next_markers_ns = _next_multiple(stamp_ns, self.markers_period_ns)
        return True

    def transformed(self, stamp_ns: int) -> bool:
        """Whether the kept state of ``stamp_ns`` went out on /tf."""
        return stamp_ns in self._transformed

    def transform(self, stamp_ns: int):
        """The state of ``stamp_ns``, now sent on /tf."""
        self._transformed.add(stamp_ns)
        return self.state(stamp_ns)

    def state(self, stamp_ns: int):
        """The kept state of ``stamp_ns``, decoded once."""
        if stamp_ns not in self._decoded:
            self._states[stamp_ns] = self._decode(self._states[stamp_ns])
            self._decoded.add(stamp_ns)
        return self._states[stamp_ns]


def _next_multiple(stamp_ns: int, period_ns: int) -> int:
    """The first multiple of ``period_ns`` after ``stamp_ns`` (``stamp_ns`` itself for a
    period of 0: every state)."""
    return stamp_ns if period_ns <= 0 else (stamp_ns // period_ns + 1) * period_ns
