"""How long a closed-loop decision stands: the law flown ahead on its own model, so that
the graph can command it as a schedule (issue 13; :mod:`.schedule`; the controller's
``closed_loop_schedules``, off by default). Plain numpy, no ROS.

The closed loop (:class:`.laws.ClosedLoopTurn`) decides on the state it sees, so no
bound says how long its decision stands, as the open-loop profiles' does. But it knows
what it believes of the sail: the torque of the full sector at normal incidence M, the
cos^n fall-off with the sun angle, the transverse inertia I_t it turns, and the ratio
rho its estimate has learnt. For a free body (the paper's eq (7); the 3-D sail whose
flywheel cancels the spin's momentum) that is all the motion there is:

    I_t d(omega_t)/dt = rho M cos^n(theta) d,    dz/dt = omega_t x z,

d the in-plane direction the held sector pushes along (turned with the frame N, which
follows z). :func:`rollout_periods` steps a copy of the law period by period on that
model, holding the decision, and counts the periods in which the copy would decide the
same: the same phase, not done, and a sector whose centre lies within
:data:`CENTER_TOL_RAD` of the held one. The law decides again, on the real state, at
the schedule's end; nothing in between is believed but the law's own model, and where
the real sail departs from it (the 3-D film's torque ripples with its panels, a sail
lighter or weaker than the model) the next decision corrects it, as every period's
does.

Measured on the plant cores at 1 s periods (src/sail_tools/test/
test_closed_loop_horizon.py): the paper model's 1 rad turn is commanded in 109
schedules instead of 1661 periods, the same turn time and energy to the bit (the final
error 8.780e-5 rad against 8.772e-5); the demo (3-D, flywheel, 1 rad) in 641 instead of
3269, one period sooner (3268 s), the same energy to the bit. Not for the 3-D sail
without flywheel, whose axis precesses about the spin's momentum: it decides every
period.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.pattern import ReflectivityPattern

from .profile import COS_FLOOR

CENTER_TOL_RAD = 1e-2
"""A held sector stands while the law would centre it within this of the held centre,
rad: the torque then points within 0.01 rad of the law's wish (1 % of it across, 5e-5
lost along). The demo's sector follows the frame N by ~2e-5 rad a period while it
accelerates; braking on the curve, the law's direction swings by more (its error is a
few impulses there), and those periods decide again."""
HORIZON_MAX_PERIODS = 100
"""The longest a rollout looks ahead, periods: a decision costs the controller at most
this many of the law's decisions (~0.1 ms each) of CPU."""


def free_body(obs: SailObservation) -> bool:
    """Whether the sail of ``obs`` turns as a free body under the torque (the rollout's
    model): the paper's model (eq 7), or a flywheel on board."""
    return obs.model == "paper" or obs.has_flywheel


class Predicted:
    """A state the rollout predicts: what the closed loop reads of a
    :class:`~sail_core.observation.SailObservation` (the attitude as N's matrix in I, the
    axis' rate in I, the momentum, the sun), without its quaternion round trips."""

    __slots__ = ("time_s", "rotation", "spin_axis", "omega_inertial_rad_s",
                 "momentum_total_n_m_s", "sun_direction_inertial", "cos_sun_angle", "model",
                 "has_flywheel")

    def __init__(self, time_s, rotation, omega_inertial_rad_s, momentum_total_n_m_s,
                 like):
        self.time_s, self.rotation = time_s, rotation
        self.spin_axis = rotation[:, 2]
        self.omega_inertial_rad_s = omega_inertial_rad_s
        self.momentum_total_n_m_s = momentum_total_n_m_s
        self.sun_direction_inertial = like.sun_direction_inertial
        self.cos_sun_angle = float(np.dot(self.spin_axis, self.sun_direction_inertial))
        self.model, self.has_flywheel = like.model, like.has_flywheel


def predicted(obs, pattern: ReflectivityPattern, torque_n_m: float, inertia_kg_m2: float,
              period_s: float) -> Predicted:
    """``obs`` (a SailObservation or a :class:`Predicted`) one period of ``period_s``
    later on the free-body model, the sector of ``pattern`` held (``torque_n_m`` = rho M
    cos^n(theta), the torque the law believes the sector gives at ``obs``;
    ``inertia_kg_m2`` = I_t)."""
    rotation = obs.rotation
    omega = obs.omega_inertial_rad_s
    torque = np.zeros(3)
    if not pattern.is_uniform:
        azimuth = pattern.center_azimuth_rad - 0.5 * math.pi
        torque = torque_n_m * (rotation @ np.array([math.cos(azimuth), math.sin(azimuth),
                                                    0.0]))
    omega_next = omega + torque / inertia_kg_m2 * period_s
    mean = 0.5 * (omega + omega_next)
    norm = attitude.norm3(mean)
    angle = norm * period_s
    if angle > 0.0:
        rotation = attitude.axis_angle_matrix(mean / norm, angle) @ rotation
    z = rotation[:, 2]
    omega_next = omega_next - np.dot(omega_next, z) * z        # N does not spin about z
    return Predicted(obs.time_s + period_s, rotation, omega_next,
                     obs.momentum_total_n_m_s + torque * period_s, obs)


def rollout_periods(law, obs: SailObservation, decision, max_periods: int,
                    center_tol_rad: float = CENTER_TOL_RAD) -> "tuple[int, list]":
    """The periods, 1 to ``max_periods``, for which ``decision`` (the law's at ``obs``,
    just decided) stands on the law's model: a copy of ``law`` decides at each later
    period on :func:`predicted` states; the first that differs (phase, done, or centre
    past ``center_tol_rad``) ends the count. The law itself is not touched.

    Also returns the model impulses of the predicted periods, summed: element k - 1 is
    the sum over the first k of the trapezoids of cos^n at their two ends (units of
    the model's M T at normal incidence: :mod:`.torque_estimate`'s x)."""
    if decision.done or max_periods <= 1 or not free_body(obs):
        return 1, []
    ahead = copy.copy(law)                      # the law's state: its estimate and band
    ahead.estimate = copy.copy(law.estimate)    # immutable values: a full copy
    state = obs
    pattern = decision.pattern
    cos_n = max(obs.cos_sun_angle, COS_FLOOR) ** law.exponent
    impulses, total = [], 0.0
    for periods in range(1, max_periods + 1):
        state = predicted(state, pattern,
                          ahead.estimate.ratio_one * ahead.torque_n_m * cos_n,
                          ahead.inertia_kg_m2, ahead.control_period_s)
        cos_next = max(state.cos_sun_angle, COS_FLOOR) ** law.exponent
        total += 0.5 * (cos_n + cos_next)
        impulses.append(total)
        cos_n = cos_next
        if periods == max_periods:
            break
        later = ahead.decide(state)
        if later.done or later.phase != decision.phase \
                or later.pattern.is_uniform != pattern.is_uniform:
            break
        if not pattern.is_uniform and abs(math.remainder(
                later.pattern.center_azimuth_rad - pattern.center_azimuth_rad,
                2.0 * math.pi)) > center_tol_rad:
            break
    return periods, impulses
