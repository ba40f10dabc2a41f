"""Integration for the paper's models: fixed-step RK4, the Illinois root finder, event
location, and the held-input RK4 of the stepping models. ROS-free, numpy.

The 3-D model has its own integrator (:mod:`.multibody_integrator`); this module serves
the reduced models of :mod:`.paper_equations` and :mod:`.momentum_triangle`.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

TURN_STEP_S = 1.0
"""Step of the fixed-step RK4 integrator of the paper model, s. The turns last
10^2-10^3 s and the right-hand side is smooth, so the truncation error is far below
the 1e-9 relative level (checked in test_turns); events are located exactly."""

MAX_TURN_TIME_S = 1.0e7
"""A turn that has not reached its target after this long is reported as an error, s
(the default of :func:`integrate_to_event`'s ``max_time_s``)."""


class TurnNotReached(ValueError):
    """The integration did not reach its event within its ``max_time_s``: the inputs give
    a turn too slow to compute (a vanishing torque) or one that never arrives."""

ROOT_MAX_ITER = 200
"""Iterations of :func:`find_root` before it gives up (it converges in far fewer)."""

EVENT_XTOL_S = 1e-12
"""Tolerance on an event time inside one step, s."""

ANGLE_XTOL_RAD = 1e-14
"""Tolerance on the angles solved for (film lag delta, hub tilt theta1*, sail angle
vartheta), rad."""

SWITCH_XTOL_S = 1e-7
"""Tolerance on the switch time of the control phase of the flywheel turn, s (it gives
the hub tilt theta1* to ~1e-15 rad)."""


def rk4_step(f: Callable, t: float, x: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step of ``dx/dt = f(t, x)`` from ``(t, x)`` over ``h`` s."""
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def find_root(g: Callable[[float], float], lo: float, hi: float,
              g_lo: float, g_hi: float, xtol: float) -> float:
    """Root of ``g`` in ``[lo, hi]`` with ``g_lo <= 0 <= g_hi`` (Illinois regula falsi),
    to within ``xtol`` (successive estimates closer than ``xtol``)."""
    side, x_prev = 0, math.inf
    for _ in range(ROOT_MAX_ITER):
        if g_hi == g_lo:
            return hi
        x = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        if abs(x - x_prev) <= xtol:
            return x
        x_prev, gx = x, g(x)
        if gx == 0.0:
            return x
        if gx < 0.0:
            lo, g_lo = x, gx
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = x, gx
            if side == 1:
                g_lo *= 0.5
            side = 1
    raise RuntimeError("root finding did not converge")  # pragma: no cover


def integrate_to_event(f: Callable, t0: float, x0: np.ndarray,
                       event: Callable[[float, np.ndarray], float],
                       step_s: float = TURN_STEP_S, max_time_s: float = MAX_TURN_TIME_S):
    """Integrate ``dx/dt = f(t, x)`` from ``(t0, x0)`` until ``event(t, x)`` rises to 0.

    ``event(t0, x0)`` must be negative. The last RK4 step is shortened so that the
    event function of the RK4 solution is zero to root-finding precision. Raises
    :class:`TurnNotReached` once more than ``max_time_s`` has been integrated.

    Returns
    -------
    times : ndarray, shape (n,)
    states : ndarray, shape (n, len(x0))
    """
    t, x = t0, np.asarray(x0, dtype=float)
    times, states = [t], [x]
    g = event(t, x)
    while True:
        x_new = rk4_step(f, t, x, step_s)
        g_new = event(t + step_s, x_new)
        if g_new >= 0.0:
            t_k, x_k = t, x
            tau = find_root(lambda h: event(t_k + h, rk4_step(f, t_k, x_k, h)),
                            0.0, step_s, g, g_new, EVENT_XTOL_S)
            times.append(t_k + tau)
            states.append(rk4_step(f, t_k, x_k, tau))
            return np.array(times), np.array(states)
        t, x, g = t + step_s, x_new, g_new
        times.append(t)
        states.append(x)
        if t - t0 > max_time_s:
            raise TurnNotReached(f"the turn did not reach its target within {max_time_s} s")


def rk4_held_input(f: Callable, t_s: float, x: np.ndarray, dt_s: float) -> np.ndarray:
    """Integrate ``dx/dt = f(t, x)`` over ``dt_s`` (s, > 0) by equal RK4 sub-steps of at
    most :data:`TURN_STEP_S`, the input held: the step of both paper models."""
    if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
            or not math.isfinite(dt_s) or dt_s <= 0.0:
        raise ValueError(f"dt_s = {dt_s!r}: must be a finite number > 0 s")
    n = max(1, math.ceil(dt_s / TURN_STEP_S))
    h = dt_s / n
    for i in range(n):
        x = rk4_step(f, t_s + i * h, x, h)
    return x
