"""The turn profile the closed-loop law plans and flies: a rest-to-rest turn along the
great circle from the spin axis to its target, accelerating, coasting and braking at
the full torque of the sector. Plain numpy, no ROS; every function takes scalars or
arrays of one shape (one goal, or the cases of a Monte Carlo campaign).

The model
---------
Along the great circle the spin axis at arc length s sees the sun at
``cos(theta(s)) = A cos(s) + B sin(s)`` (A = cos of the sun angle at the end the arc
starts from, B = the sun's component along the arc's tangent there). A sector of the
sail turns it with the angular acceleration

    a(s) = g * max(cos(theta(s)), 0)^n,

with g the torque at normal incidence over the inertia that it turns and n = 3 for the
paper's eq (7) (eq (1) carries cos^3), n = 2 for a flat film (the 3-D model).
The energy integral of the motion, d(v^2 / 2)/ds = +-a(s), gives every phase in closed
form: the *capacity* ``C(x) = integral_0^x a(s) ds`` is the kinetic energy per unit
inertia that a phase over an arc x can give or take away, so a turn may coast at v
until it is ``C^-1(v^2 / 2)`` from the target, and then brake to rest there (the
braking curve). The time of a phase is ``integral ds / v(s)`` (Gauss-Legendre after
s = x u^2, which removes the 1/sqrt singularity at rest).

The energy of a turn is the switching power of eq (21) times the time the sector is
held: the acceleration and the braking; coasting is free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)
_NODES = 0.5 * (_NODES + 1.0)            # on [0, 1]
_WEIGHTS = 0.5 * _WEIGHTS
INVERSE_ITERATIONS = 60
"""Bisection steps of :func:`arc_for_capacity` (and of the planners): 2^-60 of the arc."""
COS_FLOOR = 1e-9
"""cos(theta) below this counts as unlit: no torque."""


@dataclass(frozen=True)
class Arc:
    """The sun along an arc seen from one end: ``cos(theta(s)) = a cos s + b sin s``
    (arrays of one shape), and the exponent n of the torque's fall-off (2 or 3)."""

    a: np.ndarray
    b: np.ndarray
    exponent: int

    # What capacity() needs of the arc alone, once an arc (the planners' bisections
    # ask for it ~10^5 times a plan): r^n and phi of a cos s + b sin s = r cos(s - phi),
    # F(-phi), and the lit part pi/2 + phi (at least 0).
    @cached_property
    def phase_rad(self):
        return np.arctan2(self.b, self.a)

    @cached_property
    def scale(self):
        return np.hypot(self.a, self.b) ** self.exponent

    @cached_property
    def antiderivative_at_0(self):
        return _antiderivative(-self.phase_rad, self.exponent)

    @cached_property
    def lit_rad(self):
        return np.maximum(0.5 * math.pi + self.phase_rad, 0.0)

    @classmethod
    def from_end(cls, end_axis, toward_axis, sun, exponent: int) -> "Arc":
        """The arc that starts at the unit vector ``end_axis`` and goes towards
        ``toward_axis``, both (..., 3) in I; ``sun`` (3,) or (..., 3) unit vector."""
        end_axis, toward_axis = np.asarray(end_axis, float), np.asarray(toward_axis, float)
        if end_axis.shape == toward_axis.shape == np.shape(sun) == (3,):
            return cls(*_ends_one(end_axis.tolist(), toward_axis.tolist(),
                                  np.asarray(sun, float).tolist()), exponent)
        tangent = toward_axis - np.sum(toward_axis * end_axis, axis=-1)[..., None] * end_axis
        norm = np.linalg.norm(tangent, axis=-1)[..., None]
        tangent = np.where(norm > 0.0, tangent / np.where(norm > 0.0, norm, 1.0), 0.0)
        sun = np.asarray(sun, float)
        return cls(np.sum(end_axis * sun, axis=-1), np.sum(tangent * sun, axis=-1), exponent)


def _ends_one(end, toward, sun) -> "tuple[float, float]":
    """:meth:`Arc.from_end`'s a and b of one arc, on floats: the same products and
    sums, in numpy's order (left to right), so the same values to the bit, without the
    ~15 us of array handling of three-element arrays (the closed loop's every
    decision)."""
    e0, e1, e2 = end
    t0, t1, t2 = toward
    s0, s1, s2 = sun
    along = t0 * e0 + t1 * e1 + t2 * e2
    t0, t1, t2 = t0 - along * e0, t1 - along * e1, t2 - along * e2
    norm = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if norm > 0.0:
        t0, t1, t2 = t0 / norm, t1 / norm, t2 / norm
    else:
        t0 = t1 = t2 = 0.0
    return e0 * s0 + e1 * s1 + e2 * s2, t0 * s0 + t1 * s1 + t2 * s2


def _antiderivative(u, exponent: int):
    """F with F' = cos^n: n = 2 gives u/2 + sin(2u)/4, n = 3 gives sin u - sin^3 u / 3."""
    if exponent == 2:
        return 0.5 * u + 0.25 * np.sin(2.0 * u)
    if exponent == 3:
        s = np.sin(u)
        return s - s * s * s / 3.0
    raise ValueError(f"exponent = {exponent!r}: must be 2 or 3")


def capacity(arc: Arc, gain_rad_s2, x_rad):
    """``C(x) = integral_0^x g max(cos theta(s), 0)^n ds``, rad^2/s^2, for 0 <= x <= the
    arc's lit part (``a cos s + b sin s > 0``; an arc from a lit end stays lit for
    less than pi - its first zero, which :func:`lit_arc_rad` gives)."""
    x = np.minimum(np.maximum(x_rad, 0.0), arc.lit_rad)
    return gain_rad_s2 * arc.scale * (_antiderivative(x - arc.phase_rad, arc.exponent)
                                      - arc.antiderivative_at_0)


def lit_arc_rad(arc: Arc):
    """How far the arc stays lit from its end, rad (pi/2 + the phase of the sun's
    component): beyond it the film faces away from the sun and gives no torque."""
    return arc.lit_rad


def braking_speed_rad_s(arc: Arc, gain_rad_s2, x_rad):
    """The speed from which full braking stops exactly at the arc's end, x away, rad/s:
    ``sqrt(2 C(x))`` (the braking curve)."""
    return np.sqrt(2.0 * np.maximum(capacity(arc, gain_rad_s2, x_rad), 0.0))


def arc_for_capacity(arc: Arc, gain_rad_s2, energy, limit_rad):
    """The arc x in [0, limit_rad] with ``C(x) = energy`` (rad^2/s^2), by bisection;
    ``limit_rad`` where the capacity up to it is below ``energy``."""
    lo = np.zeros(np.broadcast(energy, limit_rad, arc.a).shape)
    hi = np.minimum(np.broadcast_to(limit_rad, lo.shape), lit_arc_rad(arc))
    for _ in range(INVERSE_ITERATIONS):
        mid = 0.5 * (lo + hi)
        below = capacity(arc, gain_rad_s2, mid) < energy
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def phase_time_s(arc: Arc, gain_rad_s2, x_rad):
    """Time to go from rest over the arc x at full torque (or, the same, to brake to rest
    over it), s: ``integral_0^x ds / sqrt(2 C(s))``."""
    x = np.asarray(x_rad, float)[..., None]
    s = x * _NODES ** 2
    arc_n = Arc(np.asarray(arc.a)[..., None], np.asarray(arc.b)[..., None], arc.exponent)
    c = np.maximum(capacity(arc_n, np.asarray(gain_rad_s2)[..., None], s), 0.0)
    # ds = 2 x u du; near u = 0, C ~ a0 x u^2 and the integrand tends to 2 x / sqrt(2 a0 x).
    integrand = np.where(c > 0.0, 2.0 * x * _NODES / np.sqrt(2.0 * np.where(c > 0.0, c, 1.0)),
                         0.0)
    return np.sum(integrand * _WEIGHTS, axis=-1)


@dataclass(frozen=True)
class TurnPlan:
    """A planned rest-to-rest turn (arrays of one shape).

    Attributes
    ----------
    cruise_rate_rad_s : the rate it coasts at (the peak rate for a minimum-time turn).
    accelerate_s, coast_s, brake_s : the durations of the three phases, s.
    time_s : their sum, s.
    torque_time_s : the time the sector is held, s (accelerate + brake).
    """

    cruise_rate_rad_s: np.ndarray
    accelerate_s: np.ndarray
    coast_s: np.ndarray
    brake_s: np.ndarray

    @property
    def time_s(self):
        return self.accelerate_s + self.coast_s + self.brake_s

    @property
    def torque_time_s(self):
        return self.accelerate_s + self.brake_s


@dataclass(frozen=True)
class TurnModel:
    """The turn from rest over ``angle_rad`` along a great circle: the arc seen from its
    start (``start``) and from its target (``end``), the torque gain g at normal
    incidence, rad/s^2, and the rate limit, rad/s (arrays of one shape)."""

    start: Arc
    end: Arc
    angle_rad: np.ndarray
    gain_rad_s2: np.ndarray
    max_rate_rad_s: np.ndarray

    @classmethod
    def between(cls, start_axis, target_axis, sun, gain_rad_s2, exponent: int,
                max_rate_rad_s=np.inf) -> "TurnModel":
        """The turn from the unit vector ``start_axis`` to ``target_axis`` ((..., 3), I)."""
        start_axis = np.asarray(start_axis, float)
        target_axis = np.asarray(target_axis, float)
        angle = np.arccos(np.clip(np.sum(start_axis * target_axis, axis=-1), -1.0, 1.0))
        return cls(Arc.from_end(start_axis, target_axis, sun, exponent),
                   Arc.from_end(target_axis, start_axis, sun, exponent), angle,
                   np.asarray(gain_rad_s2, float), np.asarray(max_rate_rad_s, float))

    def peak_rate_rad_s(self):
        """The rate where the acceleration curve from the start meets the braking curve
        to the target (the minimum-time turn's switch), capped at the rate limit, rad/s."""
        lo = np.zeros(np.shape(self.angle_rad))
        hi = np.array(self.angle_rad, float)
        for _ in range(INVERSE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            short = capacity(self.start, self.gain_rad_s2, mid) \
                < capacity(self.end, self.gain_rad_s2, self.angle_rad - mid)
            lo, hi = np.where(short, mid, lo), np.where(short, hi, mid)
        # Clamped as the braking curve is: at a turn of 1e-8 rad the capacity's two
        # antiderivatives cancel to -1e-24, and its square root was NaN.
        peak = np.sqrt(2.0 * np.maximum(capacity(self.start, self.gain_rad_s2,
                                                 0.5 * (lo + hi)), 0.0))
        return np.minimum(peak, self.max_rate_rad_s)

    def plan(self, cruise_rate_rad_s, peak_rate_rad_s=None) -> TurnPlan:
        """The turn that accelerates to ``cruise_rate_rad_s`` (at most the peak rate,
        :meth:`peak_rate_rad_s`, or ``peak_rate_rad_s`` when the caller has it),
        coasts, and brakes onto the target."""
        peak = self.peak_rate_rad_s() if peak_rate_rad_s is None else peak_rate_rad_s
        v = np.minimum(np.asarray(cruise_rate_rad_s, float), peak)
        energy = 0.5 * v * v
        x_a = arc_for_capacity(self.start, self.gain_rad_s2, energy, self.angle_rad)
        x_b = arc_for_capacity(self.end, self.gain_rad_s2, energy, self.angle_rad)
        coast_rad = np.maximum(self.angle_rad - x_a - x_b, 0.0)
        coast_s = np.where(v > 0.0, coast_rad / np.where(v > 0.0, v, 1.0), np.inf)
        return TurnPlan(v, phase_time_s(self.start, self.gain_rad_s2, x_a), coast_s,
                        phase_time_s(self.end, self.gain_rad_s2, x_b))

    def minimum_time(self) -> TurnPlan:
        """The fastest turn: accelerate to the peak rate, brake at once (bang-bang; a
        coast only if the rate limit caps the peak)."""
        peak = self.peak_rate_rad_s()
        return self.plan(peak, peak)

    def _cruise_rate(self, feasible, slowest: bool) -> np.ndarray:
        """The slowest (``slowest``) or fastest cruise rate in (0, peak] whose plan is
        ``feasible`` (feasibility monotone in the rate), by bisection; the peak where
        no rate is."""
        peak = self.peak_rate_rad_s()
        lo, hi = np.zeros(np.shape(peak)), np.array(peak, float)
        for _ in range(INVERSE_ITERATIONS):
            mid = 0.5 * (lo + hi)
            ok = feasible(self.plan(mid, peak))
            if slowest:
                lo, hi = np.where(ok, lo, mid), np.where(ok, mid, hi)
            else:
                lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
        return hi if slowest else np.where(feasible(self.plan(peak, peak)), peak, lo)

    def within_time(self, allowance_s) -> TurnPlan:
        """The least-energy turn that takes at most ``allowance_s`` (bang-coast-bang with
        the slowest cruise that meets it; the minimum-time turn where none does)."""
        return self.plan(self._cruise_rate(lambda p: p.time_s <= allowance_s, True))

    def within_torque_time(self, torque_time_s) -> TurnPlan:
        """The fastest turn that holds the sector for at most ``torque_time_s`` (the
        energy budget over the switching power)."""
        return self.plan(self._cruise_rate(lambda p: p.torque_time_s <= torque_time_s,
                                           False))


def precession_time_s(arc: Arc, speed_rad_s, x_rad):
    """Time for a spinning sail to precess over the arc x at ``speed * cos^n(theta)``
    (the axis follows the torque at M / h, no acceleration phase), s."""
    x = np.asarray(x_rad, float)[..., None]
    s = x * _NODES
    cos_theta = np.asarray(arc.a)[..., None] * np.cos(s) + np.asarray(arc.b)[..., None] * np.sin(s)
    rate = np.asarray(speed_rad_s)[..., None] * np.maximum(cos_theta, COS_FLOOR) ** arc.exponent
    return np.sum(x * _WEIGHTS / rate, axis=-1)
