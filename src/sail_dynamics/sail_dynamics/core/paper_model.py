"""The paper's attitude model of the reflectivity-controlled sail, ROS-free.

Two configurations, as in the paper (equation numbers are the paper's):

- :func:`turn_without_flywheel`, eqs (7)-(21), Table 1: the hub + film is turned about
  the fixed axis OM by the normal solar-pressure torque of a switched sector, eq (7),
  with the incidence theta of eq (12); the tangential torque changes the spin rate,
  eqs (17)-(20); holding the sector switched costs the power of eq (21).
- :func:`turn_with_flywheel`, eqs (22)-(40), Table 2: the torque tilts hub + film away
  from a flywheel of opposite momentum; the resulting total momentum, eq (24), turns
  the whole sail at omega_sail = L_sail / I_sail, eq (25). The paper does not give the
  procedure in full (it cites an eq (41) that does not exist); the one reconstructed
  here is described in that function's docstring and in docs/paper-reproduction.md.

:class:`PaperPlant` is the stepping form of the no-flywheel model for the plant node:
``step(state, pattern, dt_s)``. It and :func:`turn_without_flywheel` share
:func:`derivative` (eqs (7), (12), (17)-(20)); eq (7) itself is
:func:`turn_acceleration_rad_s2`, which the flywheel model calls as well.
:class:`PaperFlywheelPlant` is the stepping form of the with-flywheel model; it and
:func:`turn_with_flywheel` share :func:`flywheel_derivative` (eqs (7), (25), (38)-(39)).

Frames (see :mod:`sail_dynamics.core.command`): inertial I with +z towards the sun
(paper: OZ1); the initial body frame is I rotated by theta0 about x, eq (8); the turn
axis OM lies at angle alpha from x in that frame, eq (9). The non-spinning frame N has
z_N = sail normal and x_N = OM, so OM is at azimuth 0 in N. Matrices map body
coordinates to inertial coordinates: ``v_I = F @ v_B`` (the paper's F of eq (11)).

Paper symbol -> our name: theta1 -> turn angle, theta -> sun angle, beta (17),
chi -> effective sector (18), omega_s -> spin rate, vartheta -> sail angle,
omega_sail -> sail rate, delta -> film lag, xi, gamma -> system tilt, zeta, phi_ (33).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from sail_core import attitude, optics
from sail_core.params import ParameterError, SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth

from .film import turning_edge_angle_rad

TURN_STEP_S = 1.0
"""Step of the fixed-step RK4 integrator of the paper model, s. The turns last
10^2-10^3 s and the right-hand side is smooth, so the truncation error is far below
the 1e-9 relative level (checked in test_paper_model); events are located exactly."""

MAX_TURN_TIME_S = 1.0e7
"""A turn that has not reached its target after this long is reported as an error, s."""

_ROOT_MAX_ITER = 200
_EVENT_XTOL_S = 1e-12      # event time inside one step, s
_ANGLE_XTOL_RAD = 1e-14    # angles solved for (delta, theta1*, vartheta), rad
_SWITCH_XTOL_S = 1e-7      # switch time of the control phase, s (theta1* to ~1e-15 rad)


# --- Eqs (1), (17)-(21): torques, effective sector, power --------------------------

@dataclass(frozen=True)
class TorqueInput:
    """What a reflectivity pattern feeds into eqs (7) and (20); constant over a step.

    Attributes
    ----------
    normal_torque_n_m : float
        Eq (1) without its ``cos^3(theta)``, N*m: the component along OM of the
        normal solar-pressure torque; positive increases theta1.
    tangential_torque_n_m : float
        Eq (19) without its ``beta cos^2(theta) sin(theta)``, N*m/rad:
        ``S (N1 - N2)(R_f^3 - R_h^3) / (3c) * lambda / pi`` (chi = beta lambda/pi, (18)).
    """

    normal_torque_n_m: float
    tangential_torque_n_m: float

    @classmethod
    def from_pattern(cls, pattern: ReflectivityPattern, params: SailParameters
                     ) -> "TorqueInput":
        """Eqs (1) and (19) for ``pattern`` (sector width = lambda).

        The torque scales with ``reflectivity_outside - reflectivity_inside`` (the
        paper's N1 - N2 for a low sector). By the convention of
        :mod:`~sail_dynamics.core.command`, a low sector centred at azimuth psi_c in N
        pushes along azimuth ``psi_c - pi/2``; the 1-DOF model keeps only the component
        along OM (azimuth 0): factor ``sin(psi_c)``.
        """
        if pattern.is_uniform:
            return cls(0.0, 0.0)
        moment = optics.normal_torque_n_m(
            params, pattern.width_rad, pattern.reflectivity_outside - pattern.reflectivity_inside)
        return cls(moment * math.sin(pattern.center_azimuth_rad), moment / math.pi)


def paper_pattern(params: SailParameters, direction: float = 1.0) -> ReflectivityPattern:
    """The paper's command: a sector of angle lambda at reflectivity N2 in film at N1,
    placed so that its torque points along ``+OM`` (``direction = 1``) or ``-OM`` (-1)."""
    if direction not in (1.0, -1.0):
        raise ValueError(f"direction = {direction!r}: must be 1.0 or -1.0")
    center = sector_center_for_torque_azimuth(0.0 if direction > 0 else math.pi)
    return ReflectivityPattern(center, params.sector_angle_rad,
                               params.reflectivity_low, params.reflectivity_high)


def cos_sun_angle(theta1_rad, params: SailParameters):
    """Eq (12): cos(theta) = -sin(theta0) cos(alpha) sin(theta1) + cos(theta0) cos(theta1).

    theta1 (turn angle about OM, rad) may be an array; returns the same shape.
    """
    t0, a = params.initial_sun_angle_rad, params.turn_axis_angle_rad
    return -math.sin(t0) * math.cos(a) * np.sin(theta1_rad) + math.cos(t0) * np.cos(theta1_rad)


def tangential_axis_angle_rad(theta1_rad: float, params: SailParameters) -> float:
    """Eq (17): beta = -atan(cot(alpha) cos(theta1) + tan(theta0) sin(theta1)/sin(alpha)), rad.

    Written as ``-atan(x / sin(alpha))`` with ``x = cos(alpha) cos(theta1) +
    tan(theta0) sin(theta1)``, which also holds at alpha = 0 (beta = -+pi/2).
    """
    a = params.turn_axis_angle_rad
    x = math.cos(a) * math.cos(theta1_rad) + math.tan(params.initial_sun_angle_rad) \
        * math.sin(theta1_rad)
    s = math.sin(a)
    return -math.atan2(x * math.copysign(1.0, s), abs(s))


def _lit(cos_theta: float) -> float:
    # Our choice: the paper's model is for the sunlit side; with the sun behind the
    # film (cos(theta) <= 0) the front sectors are dark and give no torque.
    return max(cos_theta, 0.0)


def turn_acceleration_rad_s2(cos_theta: float, u: TorqueInput, params: SailParameters) -> float:
    """Eq (7): d^2 theta1/dt^2 = Delta M_n / I_x = M cos^3(theta) / I_x, rad/s^2."""
    return u.normal_torque_n_m * _lit(cos_theta) ** 3 / params.inertia_transverse_kg_m2


def spin_acceleration_rad_s2(theta1_rad: float, cos_theta: float, u: TorqueInput,
                             params: SailParameters) -> float:
    """Eqs (18)-(20): d omega_s/dt = Delta M_t / I_z, with
    ``Delta M_t = S (N1-N2)(R_f^3-R_h^3)/(3c) * chi * cos^2(theta) sin(theta)``, rad/s^2."""
    c = _lit(cos_theta)
    sin_theta = math.sqrt(max(1.0 - c * c, 0.0))
    return (u.tangential_torque_n_m * tangential_axis_angle_rad(theta1_rad, params)
            * c * c * sin_theta / params.inertia_spin_kg_m2)


def derivative(t_s: float, x: np.ndarray, u: TorqueInput, params: SailParameters
               ) -> np.ndarray:
    """Right-hand side of the no-flywheel model, eqs (7), (12), (20).

    Parameters
    ----------
    t_s : float
        Time, s (the model is autonomous; kept for the integrator's signature).
    x : ndarray, shape (4,)
        ``[theta1 (rad), dtheta1/dt (rad/s), omega_s (rad/s), spin phase (rad)]``.
    u : TorqueInput
        The pattern's torques, held constant.

    Returns
    -------
    ndarray, shape (4,)
        dx/dt.
    """
    theta1, rate, spin = x[0], x[1], x[2]
    c = float(cos_sun_angle(theta1, params))
    return np.array([rate, turn_acceleration_rad_s2(c, u, params),
                     spin_acceleration_rad_s2(theta1, c, u, params), spin])


# --- Integration: fixed-step RK4 with exact event location -------------------------

def _rk4_step(f: Callable, t: float, x: np.ndarray, h: float) -> np.ndarray:
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _find_root(g: Callable[[float], float], lo: float, hi: float,
               g_lo: float, g_hi: float, xtol: float) -> float:
    """Root of ``g`` in ``[lo, hi]`` with ``g_lo <= 0 <= g_hi`` (Illinois regula falsi),
    to within ``xtol`` (successive estimates closer than ``xtol``)."""
    side, x_prev = 0, math.inf
    for _ in range(_ROOT_MAX_ITER):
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


def _integrate_to_event(f: Callable, t0: float, x0: np.ndarray,
                        event: Callable[[float, np.ndarray], float],
                        step_s: float = TURN_STEP_S):
    """Integrate ``dx/dt = f(t, x)`` from ``(t0, x0)`` until ``event(t, x)`` rises to 0.

    ``event(t0, x0)`` must be negative. The last RK4 step is shortened so that the
    event function of the RK4 solution is zero to root-finding precision.

    Returns
    -------
    times : ndarray, shape (n,)
    states : ndarray, shape (n, len(x0))
    """
    t, x = t0, np.asarray(x0, dtype=float)
    times, states = [t], [x]
    g = event(t, x)
    while True:
        x_new = _rk4_step(f, t, x, step_s)
        g_new = event(t + step_s, x_new)
        if g_new >= 0.0:
            t_k, x_k = t, x
            tau = _find_root(lambda h: event(t_k + h, _rk4_step(f, t_k, x_k, h)),
                             0.0, step_s, g, g_new, _EVENT_XTOL_S)
            times.append(t_k + tau)
            states.append(_rk4_step(f, t_k, x_k, tau))
            return np.array(times), np.array(states)
        t, x, g = t + step_s, x_new, g_new
        times.append(t)
        states.append(x)
        if t - t0 > MAX_TURN_TIME_S:
            raise RuntimeError(f"the turn did not reach its target within {MAX_TURN_TIME_S} s")


# --- Turn without flywheel: eqs (7)-(21), Table 1 ----------------------------------

@dataclass(frozen=True)
class TurnResult:
    """A turn without flywheel, eqs (7)-(21). Histories have shape (n,), sampled at the
    integrator's steps; the last sample is the arrival at the target angle.

    Attributes
    ----------
    turn_time_s : float
        Time to turn by ``turn_angle_rad`` from rest, s (Table 1, column 2).
    power_w : float
        Switching power, eq (21), W (constant: the sector stays switched).
    energy_j : float
        power_w * turn_time_s, J (Table 1, column 4).
    spin_rate_change_rad_s : float
        omega_s(end) - omega_s(0) from eq (20), rad/s (Table 1, column 3).
    time_s, turn_angle_rad, turn_rate_rad_s, sun_angle_rad, spin_rate_rad_s,
    tangential_axis_angle_rad, effective_sector_rad, tangential_torque_n_m,
    cumulative_energy_j : ndarray
        t; theta1; dtheta1/dt; theta (12); omega_s (20); beta (17); chi (18);
        Delta M_t (19); W(t) (21).
    """

    turn_time_s: float
    power_w: float
    energy_j: float
    spin_rate_change_rad_s: float
    time_s: np.ndarray
    turn_angle_rad: np.ndarray
    turn_rate_rad_s: np.ndarray
    sun_angle_rad: np.ndarray
    spin_rate_rad_s: np.ndarray
    tangential_axis_angle_rad: np.ndarray
    effective_sector_rad: np.ndarray
    tangential_torque_n_m: np.ndarray
    cumulative_energy_j: np.ndarray


def turn_without_flywheel(params: SailParameters, step_s: float = TURN_STEP_S) -> TurnResult:
    """Turn the sail by ``params.turn_angle_rad`` about OM from rest, eqs (7)-(21).

    The paper's sector (lambda = ``sector_angle_rad``, N2 in N1) is switched for the
    whole turn; eq (7) with cos^3(theta) of eq (12) is integrated by RK4 and stopped
    exactly at theta1 = turn_angle_rad; eq (20) is integrated alongside.
    """
    u = TorqueInput.from_pattern(paper_pattern(params), params)
    target = params.turn_angle_rad
    times, states = _integrate_to_event(
        lambda t, x: derivative(t, x, u, params), 0.0,
        np.array([0.0, 0.0, params.spin_rate_rad_s, 0.0]),
        lambda t, x: x[0] - target, step_s)
    theta1 = states[:, 0]
    cos_theta = np.clip(cos_sun_angle(theta1, params), -1.0, 1.0)
    beta = np.array([tangential_axis_angle_rad(v, params) for v in theta1])
    moment = params.inertia_spin_kg_m2 * np.array(
        [spin_acceleration_rad_s2(v, c, u, params) for v, c in zip(theta1, cos_theta)])
    power = optics.sector_switching_power_w(params, params.sector_angle_rad)
    return TurnResult(
        turn_time_s=float(times[-1]), power_w=power, energy_j=power * float(times[-1]),
        spin_rate_change_rad_s=float(states[-1, 2] - states[0, 2]),
        time_s=times, turn_angle_rad=theta1, turn_rate_rad_s=states[:, 1],
        sun_angle_rad=np.arccos(cos_theta), spin_rate_rad_s=states[:, 2],
        tangential_axis_angle_rad=beta,
        effective_sector_rad=beta * params.sector_angle_rad / math.pi,
        tangential_torque_n_m=moment,
        cumulative_energy_j=power * times)


# --- Turn with the compensating flywheel: eqs (22)-(40), Table 2 -------------------

def film_inertia_kg_m2(params: SailParameters) -> float:
    """Spin-axis inertia of the film annulus, ``sigma pi (R_f^4 - R_h^4) / 2``, kg*m^2.

    Our choice (the paper gives L_film no value): a uniform membrane of areal density
    sigma; the hub gets the rest of I_z.
    """
    return (params.film_areal_density_kg_m2 * math.pi
            * (params.film_radius_m ** 4 - params.hub_radius_m ** 4) / 2.0)


@dataclass(frozen=True)
class MomentumTriangle:
    """The momenta at hub tilt theta1, eqs (23)-(25), (29), (31)-(34). Angles in rad,
    momenta in N*m*s, rate in rad/s."""

    turn_angle_rad: float        # theta1: tilt of the hub from its start (eq 7)
    film_lag_rad: float          # delta: film momentum vs hub momentum, eq (29)
    hub_to_system_rad: float     # xi, eq (32)
    system_tilt_rad: float       # gamma = theta1 - xi, eq (34)
    system_momentum: float       # L_c, eq (23)
    sail_momentum: float         # L_sail, eq (24)
    sail_rate_rad_s: float       # omega_sail = L_sail / I_sail, eq (25)
    system_to_sail_rad: float    # zeta, eq (31)
    spin_to_sail_rad: float      # phi_ = zeta + xi, eq (33)


def momentum_triangle(theta1_rad: float, params: SailParameters) -> MomentumTriangle:
    """Solve eqs (23)-(25), (29), (31)-(34) at hub tilt theta1 (rad).

    The film lag delta of eq (29) depends on omega_sail and phi_, which depend on
    delta through (23)-(25), (31)-(33); delta is the root of that fixed point
    (quasi-static film: (29) is used at the current rate, our choice).
    Momenta: L_hub = (I_z - I_film) omega_s, L_film = I_film omega_s
    (:func:`film_inertia_kg_m2`), L_wheel = flywheel_momentum_ratio * I_z omega_s.

    A negative tilt (the hub tilted along -OM) is the mirror image: the angles
    (delta, xi, gamma, zeta, phi_) change sign, the momenta and omega_sail do not
    (our choice; the paper only tilts along +OM).
    """
    if theta1_rad < 0.0:
        m = momentum_triangle(-theta1_rad, params)
        return MomentumTriangle(theta1_rad, -m.film_lag_rad, -m.hub_to_system_rad,
                                -m.system_tilt_rad, m.system_momentum, m.sail_momentum,
                                m.sail_rate_rad_s, -m.system_to_sail_rad, -m.spin_to_sail_rad)
    l_spin = params.inertia_spin_kg_m2 * params.spin_rate_rad_s
    l_film = film_inertia_kg_m2(params) * params.spin_rate_rad_s
    if l_film >= l_spin:
        raise ParameterError("inertia_spin_kg_m2", params.inertia_spin_kg_m2,
                             "more than the film's own spin inertia sigma*pi*(R_f^4-R_h^4)/2"
                             f" = {film_inertia_kg_m2(params)!r} kg*m^2")
    l_hub = l_spin - l_film
    l_wheel = params.flywheel_momentum_ratio * l_spin

    def sides(delta: float) -> tuple:
        """(L_c, xi, gamma, L_sail, zeta) at film lag delta: (23), (32), (34), (24), (31)."""
        l_c = math.sqrt(l_hub ** 2 + l_film ** 2 + 2.0 * l_hub * l_film * math.cos(delta))
        xi = math.asin(l_film * math.sin(delta) / l_c)
        gamma = theta1_rad - xi
        l_sail = math.sqrt(max(l_c ** 2 + l_wheel ** 2 - 2.0 * l_c * l_wheel * math.cos(gamma),
                               0.0))
        # (31): zeta, the angle between L_c and L_sail = -(L_c + L_wheel) of (22). Its
        # sine is the printed law of sines; atan2 takes the branch from the law of
        # cosines. The printed pi - asin(...) is the obtuse branch, wrong whenever
        # L_c < L_wheel cos(gamma), as at the paper's rate limit (the film lag shortens L_c).
        zeta = math.atan2(l_wheel * math.sin(gamma), l_wheel * math.cos(gamma) - l_c) \
            if l_sail > 0.0 else 0.5 * math.pi
        return l_c, xi, gamma, l_sail, zeta

    def residual(delta: float) -> float:
        _, xi, _, l_sail, zeta = sides(delta)
        return delta - turning_edge_angle_rad(params, l_sail / params.sail_inertia_kg_m2,
                                              math.sin(zeta + xi))

    g0 = residual(0.0)
    if g0 >= 0.0:
        delta = 0.0
    else:
        hi = turning_edge_angle_rad(params, sides(0.0)[3] / params.sail_inertia_kg_m2, 1.0)
        g_hi = residual(hi)
        while g_hi < 0.0:
            hi *= 2.0
            g_hi = residual(hi)
        delta = _find_root(residual, 0.0, hi, g0, g_hi, _ANGLE_XTOL_RAD)
    l_c, xi, gamma, l_sail, zeta = sides(delta)
    return MomentumTriangle(theta1_rad, delta, xi, gamma, l_c, l_sail,
                            l_sail / params.sail_inertia_kg_m2, zeta, zeta + xi)


def _initial_attitude(params: SailParameters) -> np.ndarray:
    """F1, eq (8): rotation by theta0 about x."""
    return attitude.axis_angle_matrix((1.0, 0.0, 0.0), params.initial_sun_angle_rad)


def _turn_axis(params: SailParameters) -> tuple:
    """OM, eq (9), in the initial body frame."""
    a = params.turn_axis_angle_rad
    return (math.cos(a), math.sin(a), 0.0)


def _sail_total_axis(tri: MomentumTriangle, params: SailParameters) -> tuple:
    """ON, eq (36), in the frame after F4: the total-momentum axis at zeta from the film
    normal in the plane normal to OM (for alpha = 0 exactly the paper's
    [0, sin zeta, cos zeta])."""
    a, sz, cz = params.turn_axis_angle_rad, math.sin(tri.system_to_sail_rad), \
        math.cos(tri.system_to_sail_rad)
    return (-sz * math.sin(a), sz * math.cos(a), cz)


def _flywheel_attitude(tri: MomentumTriangle, sail_angle_rad: float,
                       params: SailParameters) -> np.ndarray:
    """J = F1 F4 F5, eq (38): body -> inertial attitude of the film during the turn.

    F4, eq (35): rotation by kappa = theta1 - delta about OM. F5, eq (37): rotation
    about ON (:func:`_sail_total_axis`). The sail turns by -vartheta about ON, i.e.
    +vartheta about the total momentum L_c + L_wheel (angular velocity along the
    momentum, I_sail isotropic by (40)): our choice of sense, the paper's (36) calls ON
    "opposite to the sum", which with +vartheta would turn the sail against its momentum.
    """
    return (_initial_attitude(params)
            @ attitude.axis_angle_matrix(_turn_axis(params), tri.turn_angle_rad - tri.film_lag_rad)
            @ attitude.axis_angle_matrix(_sail_total_axis(tri, params), -sail_angle_rad))


def _flywheel_cos_sun_angle(tri: MomentumTriangle, sail_angle_rad: float,
                            params: SailParameters) -> float:
    """Eq (39): cos(theta) = J[2, 2] = (F4^T F1^T z_I) . (F5 z), without forming J."""
    t0 = params.initial_sun_angle_rad
    sun_f4 = attitude.rotate_vector(_turn_axis(params), tri.film_lag_rad - tri.turn_angle_rad,
                     (0.0, math.sin(t0), math.cos(t0)))
    normal = attitude.rotate_vector(_sail_total_axis(tri, params), -sail_angle_rad, (0.0, 0.0, 1.0))
    return sun_f4[0] * normal[0] + sun_f4[1] * normal[1] + sun_f4[2] * normal[2]


@dataclass(frozen=True)
class FlywheelTurnResult:
    """A turn with the compensating flywheel (reconstructed procedure, see
    :func:`turn_with_flywheel`). Histories have shape (n,).

    Attributes
    ----------
    control_time_s : float
        Time the reflectivity is switched, s (Table 2, column 2).
    switch_time_s : float
        When the sector is moved from +OM to -OM (accelerate, then brake the tilt), s.
    turn_time_s : float
        Total time until the sail has turned by turn_angle_rad, s (Table 2, column 3).
    power_w, energy_j : float
        Eq (21) power, W, and power * control_time_s, J (Table 2, column 4).
    final_triangle : MomentumTriangle
        The momenta held during the free turn (omega_sail at its limit).
    time_s, turn_angle_rad, turn_rate_rad_s, sail_angle_rad, sail_rate_rad_s,
    film_lag_rad, system_tilt_rad, sun_angle_rad, rotation_angle_rad,
    cumulative_energy_j : ndarray
        t; theta1; dtheta1/dt; vartheta; omega_sail (25); delta (29); gamma (34);
        theta from J (38)-(39); total rotation angle of J relative to F1; W(t).
    """

    control_time_s: float
    switch_time_s: float
    turn_time_s: float
    power_w: float
    energy_j: float
    final_triangle: MomentumTriangle
    time_s: np.ndarray
    turn_angle_rad: np.ndarray
    turn_rate_rad_s: np.ndarray
    sail_angle_rad: np.ndarray
    sail_rate_rad_s: np.ndarray
    film_lag_rad: np.ndarray
    system_tilt_rad: np.ndarray
    sun_angle_rad: np.ndarray
    rotation_angle_rad: np.ndarray
    cumulative_energy_j: np.ndarray


def flywheel_derivative(t_s: float, x: np.ndarray, u: TorqueInput, params: SailParameters
                        ) -> np.ndarray:
    """Right-hand side of the with-flywheel model: eq (7) with theta from J (38)-(39),
    and eq (25) with omega_sail from the momentum triangle at theta1.

    Shared by :func:`turn_with_flywheel` and :class:`PaperFlywheelPlant`. Choice: the
    cos^3(theta) of eq (7) uses the sun angle of the turning sail (38)-(39), not (12),
    since the sail already turns about its total momentum during control. omega_s is
    constant: eq (20) is not among the formulas of Table 2, and the triangle uses
    ``params.spin_rate_rad_s``.

    Parameters
    ----------
    t_s : float
        Time, s (the model is autonomous; kept for the integrator's signature).
    x : ndarray, shape (3,)
        ``[theta1 (rad), dtheta1/dt (rad/s), vartheta (rad)]``.
    u : TorqueInput
        The pattern's torques, held constant.

    Returns
    -------
    ndarray, shape (3,)
        dx/dt.
    """
    tri = momentum_triangle(x[0], params)
    cos_theta = _flywheel_cos_sun_angle(tri, x[2], params)
    return np.array([x[1], turn_acceleration_rad_s2(cos_theta, u, params),
                     tri.sail_rate_rad_s])


def turn_with_flywheel(params: SailParameters, step_s: float = TURN_STEP_S
                       ) -> FlywheelTurnResult:
    """Turn the sail with the compensating flywheel, eqs (7), (21), (22)-(40).

    Reconstructed procedure (the paper's eq (41) is missing; each choice is marked
    "choice" in the code and listed in docs/paper-reproduction.md):

    1. Target tilt. The sail rate omega_sail(theta1) of eqs (23)-(25), (29), (31)-(34)
       grows with the hub tilt theta1; the control phase must end at the tilt
       theta1* where omega_sail = max_sail_rate_rad_s, and end *at rest* (d theta1/dt
       = 0), otherwise eq (7) would keep tilting the hub and omega_sail would exceed
       its limit.
    2. Control phase. The paper's sector drives theta1 by eq (7) along +OM until a
       switch time, then the sector is moved to -OM and brakes the tilt; the switch
       time is found by shooting so that theta1 comes to rest exactly at theta1*.
       Meanwhile the sail turns about its total momentum by vartheta at the rate (25).
    3. Free phase. Reflectivity uniform (no power); the triangle is frozen and the sail
       turns at the limit rate until the total rotation of the attitude J, eq (38),
       reaches turn_angle_rad.

    Energy is eq (21) times the control time (the sector is switched throughout).
    """
    # Choice: the control phase ends where omega_sail reaches its limit (the paper's
    # text after (29)), with the triangle solved quasi-statically at each tilt.
    theta_end = tilt_for_sail_rate_rad(params.max_sail_rate_rad_s, params)
    # Choice: accelerate with the paper's sector along +OM, then brake with the same
    # sector moved to -OM, so that the tilt stops at theta_end (bang-bang). Eq (7) keeps
    # I_x of hub + film (the paper's I_c.x) as the inertia of the tilt.
    drive = TorqueInput.from_pattern(paper_pattern(params, 1.0), params)
    brake = TorqueInput.from_pattern(paper_pattern(params, -1.0), params)

    def control_phase(t_switch: float):
        t1, x1 = _integrate_to_event(lambda t, x: flywheel_derivative(t, x, drive, params),
                                     0.0, np.zeros(3), lambda t, x: t - t_switch, step_s)
        t2, x2 = _integrate_to_event(lambda t, x: flywheel_derivative(t, x, brake, params),
                                     t1[-1], x1[-1], lambda t, x: -x[1], step_s)
        return np.concatenate((t1, t2[1:])), np.concatenate((x1, x2[1:]))

    def overshoot(t_switch: float) -> float:
        return control_phase(t_switch)[1][-1, 0] - theta_end

    # Bracket the switch time around the constant-torque estimate theta* = a t_s^2
    # (accelerate for t_s, brake for t_s); the cos^3 factor only slows the tilt.
    a = drive.normal_torque_n_m / params.inertia_transverse_kg_m2
    lo, hi = 0.5 * math.sqrt(theta_end / a), 2.0 * math.sqrt(theta_end / a)
    g_lo, g_hi = overshoot(lo), overshoot(hi)
    while g_hi < 0.0:
        lo, g_lo, hi = hi, g_hi, 2.0 * hi
        g_hi = overshoot(hi)
    t_switch = _find_root(overshoot, lo, hi, g_lo, g_hi, _SWITCH_XTOL_S)
    times, states = control_phase(t_switch)
    control_time = float(times[-1])

    # Choice: in the free phase the reflectivity is uniform, the triangle stays as it
    # was at theta_end (no torque: nothing changes the momenta) and the sail turns at
    # the limit rate; the turn is done when the rotation angle of J (38) relative to
    # the initial attitude F1 reaches turn_angle_rad.
    final = momentum_triangle(theta_end, params)
    sail_angle_c = float(states[-1, 2])
    target = params.turn_angle_rad

    def rotation_left(sail_angle: float) -> float:
        return attitude.rotation_angle_rad(_initial_attitude(params).T
                                   @ _flywheel_attitude(final, sail_angle, params)) - target

    g_c, g_pi = rotation_left(sail_angle_c), rotation_left(math.pi)
    if g_c >= 0.0:
        sail_angle_end = sail_angle_c
    elif g_pi < 0.0:
        raise ParameterError("turn_angle_rad", target,
                             f"at most {g_pi + target!r} rad, the largest rotation a turn "
                             "about the total momentum reaches with these parameters")
    else:
        sail_angle_end = _find_root(rotation_left, sail_angle_c, math.pi, g_c, g_pi,
                                    _ANGLE_XTOL_RAD)
    turn_time = control_time + (sail_angle_end - sail_angle_c) / final.sail_rate_rad_s

    # Histories: the integrator's samples in the control phase, then the free turn.
    free_t = np.linspace(control_time, turn_time, 64)[1:]
    free_sail = sail_angle_c + (free_t - control_time) * final.sail_rate_rad_s
    tris = [momentum_triangle(v, params) for v in states[:, 0]] + [final] * free_t.size
    sail = np.concatenate((states[:, 2], free_sail))
    attitudes = [_flywheel_attitude(tr, s, params) for tr, s in zip(tris, sail)]
    power = optics.sector_switching_power_w(params, params.sector_angle_rad)
    time_s = np.concatenate((times, free_t))
    return FlywheelTurnResult(
        control_time_s=control_time, switch_time_s=float(t_switch), turn_time_s=turn_time,
        power_w=power, energy_j=power * control_time, final_triangle=final,
        time_s=time_s,
        turn_angle_rad=np.array([tr.turn_angle_rad for tr in tris]),
        turn_rate_rad_s=np.concatenate((states[:, 1], np.zeros(free_t.size))),
        sail_angle_rad=sail,
        sail_rate_rad_s=np.array([tr.sail_rate_rad_s for tr in tris]),
        film_lag_rad=np.array([tr.film_lag_rad for tr in tris]),
        system_tilt_rad=np.array([tr.system_tilt_rad for tr in tris]),
        sun_angle_rad=np.arccos(np.clip([_flywheel_cos_sun_angle(tr, v, params)
                                         for tr, v in zip(tris, sail)], -1.0, 1.0)),
        rotation_angle_rad=np.array([attitude.rotation_angle_rad(_initial_attitude(params).T @ m)
                                     for m in attitudes]),
        cumulative_energy_j=power * np.minimum(time_s, control_time))


def tilt_for_sail_rate_rad(sail_rate_rad_s: float, params: SailParameters) -> float:
    """The hub tilt theta1* (rad) at which eq (25) gives ``sail_rate_rad_s`` (rad/s), with
    the triangle of :func:`momentum_triangle`: the end of the control phase of
    :func:`turn_with_flywheel`."""
    def excess(theta1: float) -> float:
        return momentum_triangle(theta1, params).sail_rate_rad_s - sail_rate_rad_s

    hi = sail_rate_rad_s * params.sail_inertia_kg_m2 / (
        params.inertia_spin_kg_m2 * params.spin_rate_rad_s)
    g_hi = excess(hi)
    while g_hi < 0.0:
        hi *= 2.0
        if hi > math.pi:
            raise ParameterError("max_sail_rate_rad_s", sail_rate_rad_s,
                                 "a rate the momentum triangle (24)-(25) reaches with a "
                                 "hub tilt below pi rad")
        g_hi = excess(hi)
    return _find_root(excess, 0.0, hi, excess(0.0), g_hi, _ANGLE_XTOL_RAD)


# --- Stepping form for the plant node ----------------------------------------------

def _rk4_hold(f: Callable, t_s: float, x: np.ndarray, dt_s: float) -> np.ndarray:
    """Integrate ``dx/dt = f(t, x)`` over ``dt_s`` (s, > 0) by RK4 sub-steps of at most
    :data:`TURN_STEP_S`, the input held: the step of both plants."""
    if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
            or not math.isfinite(dt_s) or dt_s <= 0.0:
        raise ValueError(f"dt_s = {dt_s!r}: must be a finite number > 0 s")
    n = max(1, math.ceil(dt_s / TURN_STEP_S))
    h = dt_s / n
    for i in range(n):
        x = _rk4_step(f, t_s + i * h, x, h)
    return x


@dataclass(frozen=True)
class PaperState:
    """State of :class:`PaperPlant` (the no-flywheel model, eqs (7)-(20)).

    Attributes
    ----------
    time_s : float
        Simulation time, s.
    theta1_rad : float
        Turn angle about OM from the initial attitude, rad (paper: theta1).
    theta1_rate_rad_s : float
        d theta1/dt, rad/s.
    spin_rate_rad_s : float
        Spin rate of hub + film about z_B, rad/s (paper: omega_s).
    spin_phase_rad : float
        Angle of B about z_N from N, rad (ours; the paper has no spin phase).
    """

    time_s: float
    theta1_rad: float
    theta1_rate_rad_s: float
    spin_rate_rad_s: float
    spin_phase_rad: float

    def vector(self) -> np.ndarray:
        """``[theta1, dtheta1/dt, omega_s, spin phase]`` as used by :func:`derivative`."""
        return np.array([self.theta1_rad, self.theta1_rate_rad_s, self.spin_rate_rad_s,
                         self.spin_phase_rad])


class PaperPlant:
    """The paper's no-flywheel model as a step function: ``step(state, pattern, dt_s)``.

    Supports what eqs (7)-(20) describe: a turn about the fixed axis OM (only the
    torque component along OM acts) and the spin-rate change of (20). The flywheel
    configuration is :class:`PaperFlywheelPlant`.
    """

    def __init__(self, params: SailParameters):
        if not isinstance(params, SailParameters):
            raise ValueError(f"params = {params!r}: must be a SailParameters")
        self.params = params

    def initial_state(self) -> PaperState:
        """At rest in the initial attitude (sun angle theta0), spinning at omega_s."""
        return PaperState(0.0, 0.0, 0.0, self.params.spin_rate_rad_s, 0.0)

    def step(self, state: PaperState, pattern: ReflectivityPattern, dt_s: float
             ) -> PaperState:
        """Advance by ``dt_s`` (s, > 0) with ``pattern`` held; RK4 sub-steps of at most
        :data:`TURN_STEP_S`."""
        u = TorqueInput.from_pattern(pattern, self.params)
        x = _rk4_hold(lambda t, xx: derivative(t, xx, u, self.params), state.time_s,
                      state.vector(), dt_s)
        return PaperState(state.time_s + dt_s, float(x[0]), float(x[1]), float(x[2]),
                          math.remainder(float(x[3]), 2.0 * math.pi))

    def sun_angle_rad(self, state: PaperState) -> float:
        """theta, eq (12): angle between the sun line and the sail normal, rad."""
        return math.acos(min(1.0, max(-1.0, float(cos_sun_angle(state.theta1_rad,
                                                                 self.params)))))

    def nonspinning_to_inertial(self, state: PaperState) -> np.ndarray:
        """Rotation matrix N -> I, shape (3, 3): ``F1 F2 Rz(alpha)``, eqs (8)-(11)
        (Rz(alpha) puts x_N on OM)."""
        return (_initial_attitude(self.params)
                @ attitude.axis_angle_matrix(_turn_axis(self.params), state.theta1_rad)
                @ attitude.axis_angle_matrix((0.0, 0.0, 1.0), self.params.turn_axis_angle_rad))

    def q_body_to_inertial(self, state: PaperState) -> np.ndarray:
        """Attitude of B in I as a unit quaternion ``[x, y, z, w]`` (scalar last, as
        geometry_msgs/Quaternion), shape (4,): ``F1 F2 Rz(alpha) Rz(spin phase)``."""
        return attitude.from_matrix(
            self.nonspinning_to_inertial(state)
            @ attitude.axis_angle_matrix((0.0, 0.0, 1.0), state.spin_phase_rad))


@dataclass(frozen=True)
class PaperFlywheelState:
    """State of :class:`PaperFlywheelPlant` (the with-flywheel model, eqs (7), (22)-(40)).

    Attributes
    ----------
    time_s : float
        Simulation time, s.
    theta1_rad : float
        Tilt of the hub about OM from the initial attitude, rad (paper: theta1, eq 7).
    theta1_rate_rad_s : float
        d theta1/dt, rad/s.
    sail_angle_rad : float
        Angle the sail has turned about its total momentum, rad (paper: vartheta, eq 25).
    spin_rate_rad_s : float
        Spin rate of hub + film about z_B, rad/s (paper: omega_s; constant in this
        model, see :func:`flywheel_derivative`).
    spin_phase_rad : float
        Angle of B about z_N from N, rad (ours; the paper has no spin phase).
    """

    time_s: float
    theta1_rad: float
    theta1_rate_rad_s: float
    sail_angle_rad: float
    spin_rate_rad_s: float
    spin_phase_rad: float

    def vector(self) -> np.ndarray:
        """``[theta1, dtheta1/dt, vartheta]`` as used by :func:`flywheel_derivative`."""
        return np.array([self.theta1_rad, self.theta1_rate_rad_s, self.sail_angle_rad])


_RATE_STEP_S = 1e-2
"""Time step of the central difference that gives the angular velocity of N, s: the
attitude then moves by ~1e-5 rad, truncation and round-off both below 1e-11 rad/s."""


class PaperFlywheelPlant:
    """The paper's with-flywheel model as a step function: ``step(state, pattern, dt_s)``.

    The right-hand side is :func:`flywheel_derivative`, the one
    :func:`turn_with_flywheel` integrates: eq (7) tilts the hub about OM (only the
    torque component along OM acts), and the sail turns about its total momentum at
    omega_sail(theta1) of the momentum triangle, eq (25). Under the pattern sequence of
    the reconstructed script (+OM sector, -OM sector, uniform) it reproduces that
    script; under any other command it follows the same equations. The reduced
    model's attitude J (38) is a function of (theta1, vartheta), so tilting the hub
    after the sail has turned also moves the axis of the turn already made (the paper's
    model, not rigid-body mechanics; the 3-D model has none of this).

    Frames: N is J (38) times ``Rz(alpha)``: z_N is the film normal, and the fixed twist
    Rz(alpha) puts x_N on the image of OM under J, i.e. exactly on OM before the sail
    turns (vartheta = 0; F4 is a rotation about OM) and carried along by the turn
    about the total momentum after. The torque is mapped along x_N (azimuth 0 in N) as
    in :class:`PaperPlant`. B is N turned by the spin phase about z_N.
    """

    def __init__(self, params: SailParameters):
        if not isinstance(params, SailParameters):
            raise ValueError(f"params = {params!r}: must be a SailParameters")
        self.params = params

    def initial_state(self) -> PaperFlywheelState:
        """At rest in the initial attitude (sun angle theta0), spinning at omega_s, the
        flywheel cancelling the spin momentum (L_sail = 0)."""
        return PaperFlywheelState(0.0, 0.0, 0.0, 0.0, self.params.spin_rate_rad_s, 0.0)

    def step(self, state: PaperFlywheelState, pattern: ReflectivityPattern, dt_s: float
             ) -> PaperFlywheelState:
        """Advance by ``dt_s`` (s, > 0) with ``pattern`` held: RK4 sub-steps of at most
        :data:`TURN_STEP_S` of :func:`flywheel_derivative`; the spin phase advances at
        the constant omega_s."""
        u = TorqueInput.from_pattern(pattern, self.params)
        x = _rk4_hold(lambda t, xx: flywheel_derivative(t, xx, u, self.params),
                      state.time_s, state.vector(), dt_s)
        return PaperFlywheelState(
            state.time_s + dt_s, float(x[0]), float(x[1]), float(x[2]),
            state.spin_rate_rad_s,
            math.remainder(state.spin_phase_rad + state.spin_rate_rad_s * dt_s, 2.0 * math.pi))

    def momentum_triangle(self, state: PaperFlywheelState) -> MomentumTriangle:
        """Eqs (23)-(25), (29), (31)-(34) at the state's hub tilt."""
        return momentum_triangle(state.theta1_rad, self.params)

    def sail_rate_rad_s(self, state: PaperFlywheelState) -> float:
        """omega_sail = L_sail / I_sail, eq (25), rad/s (>= 0, about the total momentum)."""
        return self.momentum_triangle(state).sail_rate_rad_s

    def sun_angle_rad(self, state: PaperFlywheelState) -> float:
        """theta, eq (39): angle between the sun line and the film normal, rad."""
        c = _flywheel_cos_sun_angle(self.momentum_triangle(state), state.sail_angle_rad,
                                    self.params)
        return math.acos(min(1.0, max(-1.0, c)))

    def _attitude(self, theta1_rad: float, sail_angle_rad: float) -> np.ndarray:
        return (_flywheel_attitude(momentum_triangle(theta1_rad, self.params),
                                   sail_angle_rad, self.params)
                @ attitude.axis_angle_matrix((0.0, 0.0, 1.0), self.params.turn_axis_angle_rad))

    def nonspinning_to_inertial(self, state: PaperFlywheelState) -> np.ndarray:
        """Rotation matrix N -> I, shape (3, 3): ``J Rz(alpha) = F1 F4 F5 Rz(alpha)``,
        eq (38) (z_N = film normal; x_N = OM while vartheta = 0)."""
        return self._attitude(state.theta1_rad, state.sail_angle_rad)

    def turn_angle_rad(self, state: PaperFlywheelState) -> float:
        """Rotation angle of J (38) relative to the initial attitude F1, rad: the turn
        angle :func:`turn_with_flywheel` stops at."""
        tri = self.momentum_triangle(state)
        return attitude.rotation_angle_rad(_initial_attitude(self.params).T
                                   @ _flywheel_attitude(tri, state.sail_angle_rad, self.params))

    def omega_nonspinning_rad_s(self, state: PaperFlywheelState) -> np.ndarray:
        """Angular velocity of N relative to I, in N, rad/s, shape (3,).

        ``omega = vee(N^T dN/dt)`` with ``dN/dt = dN/dtheta1 * dtheta1/dt + dN/dvartheta
        * omega_sail`` (central difference, :data:`_RATE_STEP_S`): the rate of the
        published attitude itself. It is ``(dtheta1/dt)(1 - d delta/d theta1)`` about OM
        (F4 turns by kappa = theta1 - delta, eq 35) plus omega_sail about the total
        momentum (F5, eq 37) plus the drift of ON with zeta(theta1). With the hub at rest
        (dtheta1/dt = 0, the free turn) it is exactly omega_sail along the total
        momentum. During control d delta/d theta1 is about 2.2, so the hub rate alone
        would give the wrong sign about OM. One-sided where the difference would cross
        theta1 = 0 (ON flips there).
        """
        rate, w = state.theta1_rate_rad_s, self.sail_rate_rad_s(state)
        th, sail = state.theta1_rad, state.sail_angle_rad
        lo, hi = -_RATE_STEP_S, _RATE_STEP_S
        if th == 0.0 or (th + lo * rate) * th <= 0.0:
            lo = 0.0
        if th != 0.0 and (th + hi * rate) * th <= 0.0:
            hi = 0.0
        if lo == hi:
            return np.zeros(3)  # pragma: no cover - only for |rate| beyond all reason
        n = self._attitude(th, sail)
        dn = (self._attitude(th + hi * rate, sail + hi * w)
              - self._attitude(th + lo * rate, sail + lo * w)) / (hi - lo)
        skew = n.T @ dn
        return 0.5 * np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0],
                               skew[1, 0] - skew[0, 1]])

    def momenta_inertial(self, state: PaperFlywheelState
                         ) -> "tuple[np.ndarray, np.ndarray, np.ndarray]":
        """Angular momenta (hub + film L_c, flywheel L_wheel, total) in I, N*m*s, each
        shape (3,), from the triangle, eqs (22)-(24), (31).

        Placed as the paper's frames place them (our choice): L_c (23) along the film
        normal, the total L_c + L_wheel = -L_sail ON (22), (24) along the axis of the
        turn (36) (ON at zeta (31) from the film normal), and L_wheel the difference,
        whose magnitude is then ``flywheel_momentum_ratio * I_z omega_s`` (law of
        cosines). All three move with J (38); the total is fixed in I while the hub is at
        rest (F5 turns about ON).
        """
        tri = self.momentum_triangle(state)
        attitude = _flywheel_attitude(tri, state.sail_angle_rad, self.params)
        on = np.array(_sail_total_axis(tri, self.params))
        hub_film = attitude @ np.array([0.0, 0.0, tri.system_momentum])
        total = attitude @ (-tri.sail_momentum * on)
        return hub_film, total - hub_film, total

    def flywheel_rate_rad_s(self, state: PaperFlywheelState) -> float:
        """Flywheel rate about z_B relative to B, rad/s: the flywheel spins at
        ``-flywheel_momentum_ratio I_z omega_s / I_wheel`` in I (as
        :meth:`MultibodyPlant.initial_state <sail_dynamics.core.multibody.MultibodyPlant>`),
        the body at omega_s."""
        p = self.params
        return (-p.flywheel_momentum_ratio * p.inertia_spin_kg_m2 * p.spin_rate_rad_s
                / p.flywheel_inertia_spin_kg_m2 - state.spin_rate_rad_s)
