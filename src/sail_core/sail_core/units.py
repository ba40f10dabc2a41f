"""Units and physical constants, written once for the whole project (SI throughout)."""

from __future__ import annotations

import math

NS_PER_S = 1_000_000_000
"""Nanoseconds per second: simulated time travels as integer ns (builtin_interfaces/Time)."""

SPEED_OF_LIGHT_M_S = 299_792_458.0
"""c in eqs (1)-(7) and (19)-(20), m/s (exact, SI definition)."""

TWO_PI = 2.0 * math.pi


def seconds_to_ns(time_s: float) -> int:
    """Simulated seconds -> integer nanoseconds, rounded to the nearest ns."""
    return round(time_s * 1e9)


def wall_to_sim_ns(wall_s: float, speed_factor: float) -> int:
    """Simulated ns that pass in ``wall_s`` wall seconds at ``speed_factor`` (simulated
    seconds per wall second; 0 for a lockstep plant, whose time waits): how far a
    message's stamp may lag or lead a clock by a wall-time latency."""
    return round(wall_s * speed_factor * 1e9)


def ns_to_seconds(time_ns: int) -> float:
    """Integer nanoseconds -> seconds."""
    return time_ns / NS_PER_S
