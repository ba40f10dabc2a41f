"""How strongly the sector really turns the sail, against the controller's model: the
ratio that the closed loop (:class:`.laws.ClosedLoopTurn`) brakes on. Plain numpy, no
ROS; one class for one goal or for the N cases of a Monte Carlo campaign (arrays with a
leading case axis, the same operations either way).

Why
---
The law's braking curve is the energy integral of ``g cos^n(theta)`` with g the model's
torque over its inertia. A sail whose g is lower (more inertia, less reflectivity
contrast: down to ~0.78 of the model under the campaign's dispersions) cannot follow
it: it passes the target still turning, brakes on into the unlit hemisphere where the
torque vanishes, and drifts round the sphere before it comes back (the demo's turn on
a sail of contrast 0.6 against 0.7, 0.86 of the model: past the target at a third of
the peak rate, 62 064 s in all against 3268 s). A braking margin that covers the
worst sail would slow every turn (the demo by 9 %).

What it estimates
-----------------
The law steers its own reading of the momentum, ``H = h z + I_t omega_t`` (model
inertia, sensed rates). Over a period in which the full sector was held along the
unit vector d, the model says ``dH . d = M cos^n(theta) dt`` (M the model's torque at
normal incidence); the sail says ``rho`` times that. ``rho`` is the least-squares
ratio of the observed to the model's impulses, with the model (``rho = 1``) as a
prior worth ``prior_periods`` periods at normal incidence:

    rho = (w0 + sum x_k y_k) / (w0 + sum x_k^2),
    x_k = cos^n(theta) dt / T   (the model's impulse in units of M T; cos^n the mean of
                                 the interval's two ends),
    y_k = (H_k - H_{k-1}) . d / (M T)   (the observed one),

kept within ``RATIO_BOUNDS``. For a free body (the flywheel, or eq (7)) rho is the
sail's torque-over-inertia against the model's; for the spinning body without flywheel
the torque against the model's. A gyro's constant bias cancels in the differences; its
white noise telescopes in the sums (1e-7 rad/s against the demo's ~7e-7 rad/s gained
a period: rho within 1 % after 1000 periods, src/sail_controller/test/test_laws.py).

Which periods count
-------------------
Only rate changes over an interval within ``1 +- PERIOD_SLACK`` of the control period
whose ``hold_periods`` previous commands were all the full sector along (within
``ALIGNMENT_COS``) one direction: a command that reaches the film up to
``hold_periods - 1`` periods late (latency the law does not know) was then the same
one. Coasting, the switch from accelerating to braking, and the first periods of a
goal give no sample.

A command held for a schedule of m periods (:meth:`TorqueRatioEstimate.held`, the graph's
``next_command_at``) is one interval of m periods: it counts when its observation comes
m periods after the last, and weighs as m samples of its mean (x and y are both m times
a period's, so x y / m and x^2 / m); m = 1 is the every-period sum, to the bit. Its x
is the sum of the m periods' trapezoids along the motion the law predicted
(:mod:`.horizon`): the trapezoid of the interval's two ends alone is off by the
curvature of cos^n over m periods, and that bias moved the paper model's 1 rad turn by
4 s and 0.18 % of its energy (with the predicted sum: the every-period turn's time and energy,
to the bit, src/sail_tools/test/test_closed_loop_horizon.py). An interval whose command is not
the direction of the hold - 1 before it gives no sample, as its first periods would
not.
"""

from __future__ import annotations

import math

import numpy as np

RATIO_BOUNDS = (0.5, 2.0)
"""The estimate stays within these multiples of the model: a sail outside them is not
the one the controller was configured for, and the ratio must not run away on bad
rates."""
HOLD_PERIODS = 4
"""Commands that must have been the same sector before a rate change counts: covers a
command latency of up to 3 control periods (the campaign's)."""
PRIOR_PERIODS = 5.0
"""The model's weight, in periods of full sector at normal incidence."""
ALIGNMENT_COS = math.cos(0.1)
"""Held commands count as one direction when within 0.1 rad of the newest."""
PERIOD_SLACK = 0.5
"""Intervals between observations outside (1 +- this) control periods give no sample
(a late state in realtime mode, a restart)."""


class TorqueRatioEstimate:
    """The recursive least-squares ratio rho of the sector's real effect on the law's
    momentum to the model's, for ``cases`` cases at once (1 for one goal).

    Parameters
    ----------
    cases : the number of cases N; every array argument has it as its first axis.
    torque_n_m : the model's torque of the full sector at normal incidence, M, N*m.
    control_period_s : the control period T, s.
    hold_periods, prior_periods : see :data:`HOLD_PERIODS`, :data:`PRIOR_PERIODS`.
    """

    def __init__(self, cases: int, torque_n_m: float, control_period_s: float,
                 hold_periods: int = HOLD_PERIODS, prior_periods: float = PRIOR_PERIODS):
        _check(torque_n_m, control_period_s, hold_periods, prior_periods)
        self.cases = int(cases)
        self.impulse_n_m_s = torque_n_m * control_period_s       # M T
        self.control_period_s = control_period_s
        self.prior_periods = float(prior_periods)
        self._sum_xy = np.full(self.cases, float(prior_periods))
        self._sum_xx = np.full(self.cases, float(prior_periods))
        self._last_time_s = np.full(self.cases, math.nan)
        self._last_momentum_n_m_s = np.zeros((self.cases, 3))
        self._last_cos_n = np.zeros(self.cases)
        # The torque directions commanded, a period each, newest last, (hold, N, 3);
        # 0 = uniform film.
        self._held = np.zeros((hold_periods, self.cases, 3))
        # Whether the newest command and the hold - 1 before it were one direction, and
        # for how many periods the newest is held (the interval the next observation ends)
        # with its predicted x (None: one period, x the trapezoid of its ends).
        self._steady = np.zeros(self.cases, bool)
        self._periods = 1.0
        self._interval_x = None

    @property
    def ratio(self) -> np.ndarray:
        """rho, (N,): the model's torque-over-inertia times this is the sail's."""
        return np.clip(self._sum_xy / self._sum_xx, *RATIO_BOUNDS)

    @property
    def samples(self) -> np.ndarray:
        """The model's impulses counted so far, sum x_k^2, (N,) (0 before any)."""
        return self._sum_xx - self.prior_periods

    def observe(self, time_s, momentum_n_m_s, cos_n) -> np.ndarray:
        """Take the interval that ends at this observation; returns :attr:`ratio`.

        ``time_s`` scalar or (N,), s; ``momentum_n_m_s`` (N, 3) the law's H in I,
        N*m*s; ``cos_n`` (N,) cos^n of the sun angle now."""
        time_s = np.broadcast_to(np.asarray(time_s, float), (self.cases,))
        momentum_n_m_s = np.asarray(momentum_n_m_s, float)
        cos_n = np.asarray(cos_n, float)
        dt_s = time_s - self._last_time_s
        newest = self._held[-1]
        regular = np.abs(dt_s - self._periods * self.control_period_s) \
            <= PERIOD_SLACK * self.control_period_s
        counts = self._steady & regular                             # NaN dt: False
        y = np.sum((momentum_n_m_s - self._last_momentum_n_m_s) * newest, axis=-1) \
            / self.impulse_n_m_s
        if self._interval_x is None:
            x = 0.5 * (self._last_cos_n + cos_n) * np.where(counts, dt_s, 0.0) \
                / self.control_period_s
            xy, xx = x * y, x * x
        else:
            x = self._interval_x
            xy, xx = x * y / self._periods, x * x / self._periods
        self._sum_xy = self._sum_xy + np.where(counts, xy, 0.0)
        self._sum_xx = self._sum_xx + np.where(counts, xx, 0.0)
        advanced = ~(dt_s <= 0.0)                                   # NaN (first): True
        self._last_time_s = np.where(advanced, time_s, self._last_time_s)
        self._last_momentum_n_m_s = np.where(advanced[:, None], momentum_n_m_s,
                                             self._last_momentum_n_m_s)
        self._last_cos_n = np.where(advanced, cos_n, self._last_cos_n)
        return self.ratio

    def commanded(self, torque_direction) -> None:
        """Record this period's command: ``torque_direction`` (N, 3) the unit vector in
        I the full sector was asked to push along, 0 where the film is left uniform; for
        one period (:meth:`held` makes it more)."""
        self._held = np.concatenate([self._held[1:],
                                     np.asarray(torque_direction, float)[None]], axis=0)
        newest = self._held[-1]
        self._steady = np.all(np.sum(self._held * newest, axis=-1) >= ALIGNMENT_COS, axis=0)
        self._periods = 1.0
        self._interval_x = None

    def held(self, periods: int, model_impulse) -> None:
        """The newest command is held for ``periods`` >= 2 periods in all (a schedule):
        the next observation ends an interval of that many periods, whose model impulse
        x (units of M T; scalar or (N,)) the law predicted."""
        extra = min(int(periods) - 1, self._held.shape[0])
        self._held = np.concatenate([self._held[extra:],
                                     np.repeat(self._held[-1:], extra, axis=0)], axis=0)
        self._periods = float(periods)
        self._interval_x = np.broadcast_to(np.asarray(model_impulse, float),
                                           (self.cases,)).copy()


class OneRatioEstimate:
    """:class:`TorqueRatioEstimate` of one case (one goal) on Python floats: the same
    operations, in the same order, on each value (numpy's sum of three is left to right,
    as here), so its ratio equals that of a :class:`TorqueRatioEstimate` fed the same
    case to the bit (src/sail_controller/test/test_closed_loop_robustness.py), without
    the ~30 us of array handling a period that the closed loop's rollout paid at every
    period it predicts (:mod:`.horizon`). Its state is immutable values, so
    ``copy.copy`` is a full copy. ``ratio`` and ``samples`` are arrays of one, as the
    batch's."""

    cases = 1

    def __init__(self, torque_n_m: float, control_period_s: float,
                 hold_periods: int = HOLD_PERIODS, prior_periods: float = PRIOR_PERIODS):
        _check(torque_n_m, control_period_s, hold_periods, prior_periods)
        self.impulse_n_m_s = torque_n_m * control_period_s       # M T
        self.control_period_s = control_period_s
        self.prior_periods = float(prior_periods)
        self._sum_xy = self._sum_xx = float(prior_periods)
        self._last_time_s = math.nan
        self._last_momentum_n_m_s = (0.0, 0.0, 0.0)
        self._last_cos_n = 0.0
        self._held = ((0.0, 0.0, 0.0),) * int(hold_periods)    # oldest first
        self._steady = False
        self._periods = 1.0
        self._interval_x = None

    @property
    def ratio_one(self) -> float:
        """rho (see :attr:`TorqueRatioEstimate.ratio`)."""
        return min(max(self._sum_xy / self._sum_xx, RATIO_BOUNDS[0]), RATIO_BOUNDS[1])

    @property
    def ratio(self) -> np.ndarray:
        return np.array([self.ratio_one])

    @property
    def samples(self) -> np.ndarray:
        return np.array([self._sum_xx - self.prior_periods])

    def observe_one(self, time_s: float, momentum_n_m_s, cos_n: float) -> float:
        """:meth:`TorqueRatioEstimate.observe` of the one case: ``momentum_n_m_s`` three
        floats; returns :attr:`ratio_one`."""
        period_s = self.control_period_s
        dt_s = time_s - self._last_time_s
        n0, n1, n2 = self._held[-1]
        m0, m1, m2 = momentum_n_m_s
        l0, l1, l2 = self._last_momentum_n_m_s
        counts = self._steady and abs(dt_s - self._periods * period_s) \
            <= PERIOD_SLACK * period_s                                  # NaN dt: False
        y = ((m0 - l0) * n0 + (m1 - l1) * n1 + (m2 - l2) * n2) / self.impulse_n_m_s
        if self._interval_x is None:
            x = 0.5 * (self._last_cos_n + cos_n) * (dt_s if counts else 0.0) / period_s
            xy, xx = x * y, x * x
        else:
            x = self._interval_x
            xy, xx = x * y / self._periods, x * x / self._periods
        self._sum_xy = self._sum_xy + (xy if counts else 0.0)
        self._sum_xx = self._sum_xx + (xx if counts else 0.0)
        if not dt_s <= 0.0:                                             # NaN (first): True
            self._last_time_s = time_s
            self._last_momentum_n_m_s = (m0, m1, m2)
            self._last_cos_n = cos_n
        return self.ratio_one

    def commanded_one(self, torque_direction=None) -> None:
        """:meth:`TorqueRatioEstimate.commanded` of the one case: three floats, or None
        for the uniform film."""
        newest = (0.0, 0.0, 0.0) if torque_direction is None else tuple(torque_direction)
        self._held = held = self._held[1:] + (newest,)
        n0, n1, n2 = newest
        self._steady = all(h0 * n0 + h1 * n1 + h2 * n2 >= ALIGNMENT_COS
                           for h0, h1, h2 in held)
        self._periods = 1.0
        self._interval_x = None

    def held(self, periods: int, model_impulse) -> None:
        """:meth:`TorqueRatioEstimate.held` of the one case (``model_impulse`` a float)."""
        extra = min(int(periods) - 1, len(self._held))
        self._held = self._held[extra:] + self._held[-1:] * extra
        self._periods = float(periods)
        self._interval_x = float(model_impulse)


def _check(torque_n_m, control_period_s, hold_periods, prior_periods) -> None:
    """Raises ValueError for an estimate's argument out of its range."""
    if hold_periods < 1:
        raise ValueError(f"hold_periods = {hold_periods!r}: must be >= 1")
    if not prior_periods > 0.0:
        raise ValueError(f"prior_periods = {prior_periods!r}: must be > 0")
    if not (torque_n_m > 0.0 and control_period_s > 0.0):
        raise ValueError(f"torque_n_m = {torque_n_m!r}, control_period_s = "
                         f"{control_period_s!r}: both must be > 0")
