"""The geometry the laws share: the paper's turn axis, and the sector that gives a torque.

Frames are those of :mod:`sail_core.frames`: inertial I, despun N (z_N = z_B, the spin
axis and film normal). Rotations are :mod:`sail_core.attitude`'s.
"""

from __future__ import annotations

import math

import numpy as np

from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth

X_REFERENCE_MIN_NORM = 1e-9
"""Below this, the film-plane part of x_I is taken as zero (x_I along the spin axis)."""


def pattern_for_torque(torque_inertial, obs: SailObservation, sector_angle_rad: float,
                       params: SailParameters) -> ReflectivityPattern:
    """A low sector of ``sector_angle_rad`` whose torque points along the film-plane part
    of ``torque_inertial`` (a direction in I, (3,)); the uniform film if that part is zero.

    The sign convention is :mod:`sail_core.pattern`'s: a low sector centred at azimuth
    psi in N pushes along the in-plane direction at psi - pi/2.
    """
    torque_despun = obs.rotation.T @ np.asarray(torque_inertial, dtype=float)
    if math.hypot(torque_despun[0], torque_despun[1]) == 0.0:
        return ReflectivityPattern.uniform(params.reflectivity_high)
    torque_azimuth_rad = math.atan2(torque_despun[1], torque_despun[0])
    return ReflectivityPattern(sector_center_for_torque_azimuth(torque_azimuth_rad),
                               sector_angle_rad, params.reflectivity_low,
                               params.reflectivity_high)


def paper_turn_axis(obs: SailObservation, params: SailParameters) -> np.ndarray:
    """The paper's turn axis OM (eq 9) in I, (3,), unit.

    The paper's model without flywheel turns only about its OM, which is fixed in I, and
    keeps x_N on it (eqs 8-11): its OM is x_N, at any attitude. For the other models: in
    the film plane at the angle alpha = ``turn_axis_angle_rad`` from the film-plane
    direction of x_I (the paper's X1 for the attitude of eq 8); from y_I if x_I lies along
    the spin axis. The two agree at the paper's initial attitude, and the second moves
    off the paper model's axis as the sail turns (8.7e-3 rad after 0.3 rad): a target
    turned about it would lie off the only circle that model reaches."""
    if obs.model == "paper" and not obs.has_flywheel:
        return obs.rotation[:, 0].copy()
    z = obs.spin_axis
    x_ref = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x_ref) < X_REFERENCE_MIN_NORM:
        x_ref = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x_ref /= np.linalg.norm(x_ref)
    y_ref = np.cross(z, x_ref)
    alpha = params.turn_axis_angle_rad
    return math.cos(alpha) * x_ref + math.sin(alpha) * y_ref


def flywheel_paper_turn_axis(obs: SailObservation) -> np.ndarray:
    """The axis the sail of the paper's with-flywheel model turns about once its hub is
    back at rest at theta1 = 0, in I, (3,), unit: -y_N. ON (eq 36) at zeta = pi/2, the
    limit of eq (31) as the tilt vanishes, is +y_N, and the sail turns by -vartheta about
    it (eq 37), so +vartheta about -y_N; the spin axis sweeps the circle normal to it.
    Exact at theta1 = 0 (the start of a turn on that model), within the hub's tilt off it."""
    return -obs.rotation[:, 1].copy()
