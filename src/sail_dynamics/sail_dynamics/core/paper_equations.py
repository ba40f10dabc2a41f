"""The paper's equations of the turn about a fixed axis, ROS-free (equation numbers are
the paper's).

- Torques: eq (1) (through :func:`sail_core.optics.normal_torque_n_m`, the one place
  it is written) and eq (19) of a switched sector, :class:`TorqueInput`;
- the frames of the turn: F1 of eq (8) and the turn axis OM of eq (9);
- eq (7) (turn acceleration), eq (12) (the sun angle theta), eqs (17)-(20) (the spin
  rate change) and the right-hand side of the no-flywheel model built from them,
  :func:`derivative_without_flywheel`.

Frames (see :mod:`sail_core.frames`): inertial I with +z towards the sun (paper: OZ1);
the initial body frame is I rotated by theta0 about x, eq (8); the turn axis OM lies at
angle alpha from x in that frame, eq (9). The despun frame N has z_N = sail normal and
x_N = OM, so OM is at azimuth 0 in N. Matrices map body coordinates to inertial
coordinates: ``v_I = F @ v_B`` (the paper's F of eq (11)).

Paper symbol -> our name: theta1 -> turned angle (about OM) or hub tilt (with the
flywheel), theta -> sun angle, beta (17), chi -> effective sector (18),
omega_s -> spin rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, optics
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth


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
        :mod:`sail_core.pattern`, a low sector centred at azimuth psi_c in N pushes
        along azimuth ``psi_c - pi/2``; the 1-DOF model keeps only the component along
        OM (azimuth 0): factor ``sin(psi_c)``.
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


def initial_attitude(params: SailParameters) -> np.ndarray:
    """F1, eq (8): the initial body -> inertial attitude, a rotation by theta0 about x,
    shape (3, 3)."""
    return attitude.axis_angle_matrix((1.0, 0.0, 0.0), params.initial_sun_angle_rad)


def turn_axis(params: SailParameters) -> tuple:
    """OM, eq (9), in the initial body frame: a unit vector at alpha from x_B."""
    a = params.turn_axis_angle_rad
    return (math.cos(a), math.sin(a), 0.0)


def cos_sun_angle(theta1_rad, params: SailParameters):
    """Eq (12): cos(theta) = -sin(theta0) cos(alpha) sin(theta1) + cos(theta0) cos(theta1).

    theta1 (turned angle about OM, rad) may be an array; returns the same shape.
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


def derivative_without_flywheel(t_s: float, x: np.ndarray, u: TorqueInput,
                                params: SailParameters) -> np.ndarray:
    """Right-hand side of the no-flywheel model, eqs (7), (12), (20).

    Shared by :func:`.turns.turn_without_flywheel` and
    :class:`.paper_models.PaperModel`.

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
