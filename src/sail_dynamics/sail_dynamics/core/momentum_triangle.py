"""The momentum triangle of the sail with the compensating flywheel, eqs (22)-(40),
ROS-free (equation numbers are the paper's).

The reflectivity torque tilts hub + film (momentum L_c, eq (23)) by theta1 away from a
flywheel of opposite momentum; the sum, L_sail of eq (24), turns the whole sail at
omega_sail = L_sail / I_sail, eq (25). Here:

- :func:`momentum_triangle`: the triangle at a hub tilt, with the film lag of eq (29);
- :func:`tilt_for_sail_rate_rad`: the hub tilt at which eq (25) gives a sail rate;
- :func:`attitude_j` and :func:`cos_sun_angle_j`: the attitude J of eq (38) and its sun
  angle, eq (39);
- :func:`derivative_with_flywheel`: the right-hand side of the with-flywheel model.

Paper symbol -> our name: theta1 -> hub tilt, vartheta -> sail angle, omega_sail ->
sail rate, delta -> film lag, xi, gamma -> system tilt, zeta, phi_ (33).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude
from sail_core.params import ParameterError, SailParameters

from .film import turning_edge_angle_rad
from .integrate import ANGLE_XTOL_RAD, find_root
from .paper_equations import TorqueInput, initial_attitude, turn_acceleration_rad_s2, turn_axis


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

    hub_tilt_rad: float          # theta1: tilt of the hub about OM from its start (eq 7)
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
        delta = find_root(residual, 0.0, hi, g0, g_hi, ANGLE_XTOL_RAD)
    l_c, xi, gamma, l_sail, zeta = sides(delta)
    return MomentumTriangle(theta1_rad, delta, xi, gamma, l_c, l_sail,
                            l_sail / params.sail_inertia_kg_m2, zeta, zeta + xi)


def tilt_for_sail_rate_rad(sail_rate_rad_s: float, params: SailParameters) -> float:
    """The hub tilt theta1* (rad) at which eq (25) gives ``sail_rate_rad_s`` (rad/s), with
    the triangle of :func:`momentum_triangle`: the end of the control phase of
    :func:`.turns.turn_with_flywheel`."""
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
    return find_root(excess, 0.0, hi, excess(0.0), g_hi, ANGLE_XTOL_RAD)


def total_momentum_axis(tri: MomentumTriangle, params: SailParameters) -> tuple:
    """ON, eq (36), in the frame after F4: the total-momentum axis at zeta from the film
    normal in the plane normal to OM (for alpha = 0 exactly the paper's
    [0, sin zeta, cos zeta])."""
    a, sz, cz = params.turn_axis_angle_rad, math.sin(tri.system_to_sail_rad), \
        math.cos(tri.system_to_sail_rad)
    return (-sz * math.sin(a), sz * math.cos(a), cz)


def attitude_j(tri: MomentumTriangle, sail_angle_rad: float,
               params: SailParameters) -> np.ndarray:
    """J = F1 F4 F5, eq (38): body -> inertial attitude of the film during the turn,
    shape (3, 3).

    F4, eq (35): rotation by kappa = theta1 - delta about OM. F5, eq (37): rotation
    about ON (:func:`total_momentum_axis`). The sail turns by -vartheta about ON, i.e.
    +vartheta about the total momentum L_c + L_wheel (angular velocity along the
    momentum, I_sail isotropic by (40)): our choice of sense, the paper's (36) calls ON
    "opposite to the sum", which with +vartheta would turn the sail against its momentum.
    """
    return (initial_attitude(params)
            @ attitude.axis_angle_matrix(turn_axis(params), tri.hub_tilt_rad - tri.film_lag_rad)
            @ attitude.axis_angle_matrix(total_momentum_axis(tri, params), -sail_angle_rad))


def cos_sun_angle_j(tri: MomentumTriangle, sail_angle_rad: float,
                    params: SailParameters) -> float:
    """Eq (39): cos(theta) = J[2, 2] = (F4^T F1^T z_I) . (F5 z), without forming J."""
    t0 = params.initial_sun_angle_rad
    sun_f4 = attitude.rotate_vector(turn_axis(params), tri.film_lag_rad - tri.hub_tilt_rad,
                                    (0.0, math.sin(t0), math.cos(t0)))
    normal = attitude.rotate_vector(total_momentum_axis(tri, params), -sail_angle_rad,
                                    (0.0, 0.0, 1.0))
    return sun_f4[0] * normal[0] + sun_f4[1] * normal[1] + sun_f4[2] * normal[2]


def derivative_with_flywheel(t_s: float, x: np.ndarray, u: TorqueInput,
                             params: SailParameters) -> np.ndarray:
    """Right-hand side of the with-flywheel model: eq (7) with theta from J (38)-(39),
    and eq (25) with omega_sail from the momentum triangle at theta1.

    Shared by :func:`.turns.turn_with_flywheel` and
    :class:`.paper_models.PaperFlywheelModel`. Choice: the cos^3(theta) of eq (7) uses
    the sun angle of the turning sail (38)-(39), not (12), since the sail already turns
    about its total momentum during control. omega_s is constant: eq (20) is not among
    the formulas of Table 2, and the triangle uses ``params.spin_rate_rad_s``.

    Parameters
    ----------
    t_s : float
        Time, s (the model is autonomous; kept for the integrator's signature).
    x : ndarray, shape (3,)
        ``[theta1 (hub tilt, rad), dtheta1/dt (rad/s), vartheta (sail angle, rad)]``.
    u : TorqueInput
        The pattern's torques, held constant.

    Returns
    -------
    ndarray, shape (3,)
        dx/dt.
    """
    tri = momentum_triangle(x[0], params)
    cos_theta = cos_sun_angle_j(tri, x[2], params)
    return np.array([x[1], turn_acceleration_rad_s2(cos_theta, u, params),
                     tri.sail_rate_rad_s])
