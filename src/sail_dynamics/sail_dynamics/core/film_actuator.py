"""What the film holds of the pattern decided for a control period: a sail that is not its
controller's model. ROS-free.

Two departures of a real film from the command, each off by default:

- **Latency** (``latency_periods`` = L >= 0): the pattern decided for period k reaches
  the film at period k + L (the switching delay of the film's cells, or a command bus
  that is L periods slow); the first L periods hold the safe pattern. The books are of
  what the film held, so the power booked for period k is that of the pattern decided
  for k - L.
- **Two-state levels** (``levels = "two_state"``): a cell is switched or not, and what
  it reflects then is the film's own level, not the number the command carries. A
  commanded level below the midpoint of the film's two levels holds the film's
  ``reflectivity_low``, one at or above it the film's ``reflectivity_high``. So a
  controller whose model of the film is 0.9/0.1 flies a film of 0.87/0.13 as it would
  be flown (the Monte Carlo campaigns' reflectivity dispersions,
  :mod:`sail_tools.campaign`). ``levels = "commanded"``: the film reflects the
  commanded numbers.
"""

from __future__ import annotations

import dataclasses
from collections import deque

from sail_core.pattern import ReflectivityPattern

LEVELS = ("commanded", "two_state")


def two_state(pattern: ReflectivityPattern, high: float, low: float) -> ReflectivityPattern:
    """``pattern`` on a two-state film whose levels are ``high`` (unpowered) and ``low``
    (switched): each commanded level below their midpoint is ``low``, the others ``high``."""
    middle = 0.5 * (high + low)
    return dataclasses.replace(
        pattern,
        reflectivity_inside=low if pattern.reflectivity_inside < middle else high,
        reflectivity_outside=low if pattern.reflectivity_outside < middle else high)


class FilmActuator:
    """The film between the decided pattern and the held one (see the module docstring).

    Parameters
    ----------
    safe : ReflectivityPattern
        The uniform unpowered film, held before the first decided pattern arrives.
    high, low : float
        The film's own unpowered and switched reflectivities, dimensionless.
    latency_periods : int
        Control periods between a decision and the film holding it, >= 0.
    levels : "commanded" or "two_state"
    """

    def __init__(self, safe: ReflectivityPattern, high: float, low: float,
                 latency_periods: int = 0, levels: str = "commanded"):
        if isinstance(latency_periods, bool) or not isinstance(latency_periods, int) \
                or latency_periods < 0:
            raise ValueError(f"latency_periods = {latency_periods!r}: must be an integer "
                             "number of periods >= 0")
        if levels not in LEVELS:
            raise ValueError(f"levels = {levels!r}: must be one of {', '.join(LEVELS)}")
        if levels == "two_state" and not low < high:
            raise ValueError(f"reflectivity_low = {low!r} must lie below reflectivity_high "
                             f"= {high!r} for a two-state film")
        self.latency_periods, self.levels = latency_periods, levels
        self.high, self.low = high, low
        self._on_the_way = deque([(safe, "")] * latency_periods)

    def hold(self, pattern: ReflectivityPattern, source: str) -> "tuple[ReflectivityPattern, str]":
        """The period's decided ``pattern`` (from command ``source``) goes in; what the
        film holds over the period, and the source it came from, comes out."""
        self._on_the_way.append((pattern, source))
        held, source = self._on_the_way.popleft()
        if self.levels == "two_state":
            held = two_state(held, self.high, self.low)
        return held, source
