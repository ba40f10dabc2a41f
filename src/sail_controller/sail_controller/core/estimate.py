"""Closing the loop on an external attitude estimate instead of the plant's truth.

An estimator (or the plant's body IMU) gives the attitude and the angular velocity of
either the despun frame N or the spinning body B (:mod:`sail_core.frames`). The
controller replaces the attitude, the rate and the momentum of the observation of the
same instant with the estimate's; the rest (spin rate and phase, the model) stays.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, frames
from sail_core.observation import SailObservation
from sail_core.params import SailParameters

from .model import transverse_inertia_kg_m2

Z_AXIS = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class AttitudeEstimate:
    """One estimate (the numbers of a sensor_msgs/Imu).

    Attributes
    ----------
    stamp_ns : simulated time of the estimate, ns.
    frame : :data:`sail_core.frames.DESPUN` or :data:`sail_core.frames.BODY`: the frame
        whose attitude and rate these are.
    q_frame_to_inertial : (4,) unit quaternion [x, y, z, w] of that frame in I.
    omega_frame_rad_s : (3,) angular velocity of that frame relative to I, in it, rad/s.
    """

    stamp_ns: int
    frame: str
    q_frame_to_inertial: np.ndarray
    omega_frame_rad_s: np.ndarray


def observation_with_estimate(obs: SailObservation, estimate: AttitudeEstimate,
                              params: SailParameters) -> SailObservation:
    """``obs`` with its attitude, rate and total momentum taken from ``estimate``.

    A body-frame estimate is turned into N by taking out the spin phase of ``obs``
    (q_despun_to_inertial = q_body_to_inertial * Rz(-phase)); its z rate is then the
    spin rate. The momentum is rebuilt from the controller's model: the spin's
    I_z omega_s (1 - flywheel ratio) along z_B plus the transverse I_t omega_t.
    """
    q = np.asarray(estimate.q_frame_to_inertial, dtype=float)
    w = np.asarray(estimate.omega_frame_rad_s, dtype=float)
    if estimate.frame == frames.DESPUN:
        spin_rate_rad_s = obs.spin_rate_rad_s
    else:
        phase_rad = obs.spin_phase_rad
        q = attitude.multiply(q, attitude.from_axis_angle(Z_AXIS, -phase_rad))
        spin_rate_rad_s = w[2]
        w = np.array([*attitude.body_to_despun_xy(w[0], w[1], phase_rad), 0.0])
    rotation = attitude.to_matrix(q)
    omega_despun_rad_s = np.array([w[0], w[1], 0.0])
    wheel_ratio = params.flywheel_momentum_ratio if obs.has_flywheel else 0.0
    momentum_n_m_s = (params.inertia_spin_kg_m2 * spin_rate_rad_s * (1.0 - wheel_ratio)
                      * rotation[:, 2]
                      + transverse_inertia_kg_m2(params, obs.has_flywheel)
                      * (rotation @ omega_despun_rad_s))
    return dataclasses.replace(obs, q_despun_to_inertial=q,
                               omega_despun_rad_s=omega_despun_rad_s,
                               momentum_total_n_m_s=momentum_n_m_s)
