"""Closing the loop on an external attitude estimate instead of the plant's truth.

An estimator (a user's node, or the plant's body IMU) gives the attitude and the angular
velocity of either the despun frame N or the spinning body B (:mod:`sail_core.frames`;
REP 105's ``base_link`` is B). The controller pairs each state with an estimate
(:class:`EstimateBuffer`: the newest estimate stamped within a tolerance of the state)
and replaces the attitude, the rate and the momentum of that observation with the
estimate's; the rest (spin rate and phase, the model) stays.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, frames
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.units import NS_PER_S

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

    A body-frame estimate is turned into N by taking out the spin phase
    (q_despun_to_inertial = q_body_to_inertial * Rz(-phase)) at the estimate's own time:
    the state's phase advanced at the state's spin rate over the stamps' difference (the
    film turns about 1 rad/s, so an estimate 10 ms off its state would otherwise misplace
    the sector by 10 mrad); its z rate is then the spin rate. The momentum is rebuilt
    from the controller's model: the spin's I_z omega_s (1 - flywheel ratio) along z_B
    plus the transverse I_t omega_t.
    """
    q = np.asarray(estimate.q_frame_to_inertial, dtype=float)
    w = np.asarray(estimate.omega_frame_rad_s, dtype=float)
    if estimate.frame == frames.DESPUN:
        spin_rate_rad_s = obs.spin_rate_rad_s
    else:
        lead_s = estimate.stamp_ns / NS_PER_S - obs.time_s
        phase_rad = obs.spin_phase_rad if lead_s == 0.0 else \
            obs.spin_phase_rad + obs.spin_rate_rad_s * lead_s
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


class EstimateBuffer:
    """The recent estimates, and which one a state is paired with.

    Rule: a state stamped t takes the newest estimate (by arrival) stamped within
    ``tolerance_ns`` of t; if none has come, the state waits for one. An estimate stamped
    more than the tolerance before the newest state seen can pair with no state still to
    come: it is stale, dropped and counted as late (``estimates_late``).

    Parameters
    ----------
    tolerance_ns : the largest |estimate stamp - state stamp| paired, ns (>= 0).
    depth : how many recent estimates are kept.
    """

    def __init__(self, tolerance_ns: int, depth: int = 64):
        if tolerance_ns < 0:
            raise ValueError(f"tolerance_ns = {tolerance_ns!r}: must be >= 0")
        self.tolerance_ns = int(tolerance_ns)
        self._recent: deque = deque(maxlen=depth)
        self._newest_state_ns: "int | None" = None

    def add(self, estimate: AttitudeEstimate) -> "bool | None":
        """Keep ``estimate``: True; False (not kept) if it is stale; None if it is kept
        already (the same estimate heard on two subscriptions)."""
        if any(e.stamp_ns == estimate.stamp_ns and _same(e, estimate) for e in self._recent):
            return None
        if self._newest_state_ns is not None \
                and estimate.stamp_ns < self._newest_state_ns - self.tolerance_ns:
            return False
        self._recent.append(estimate)
        return True

    def clear(self) -> None:
        """Forget every estimate kept (the newest state's stamp stays)."""
        self._recent.clear()

    def pair(self, state_ns: int) -> "AttitudeEstimate | None":
        """The estimate for the state stamped ``state_ns``, or None (it must wait)."""
        if self._newest_state_ns is None or state_ns > self._newest_state_ns:
            self._newest_state_ns = state_ns
        for estimate in reversed(self._recent):
            if abs(estimate.stamp_ns - state_ns) <= self.tolerance_ns:
                return estimate
        return None


def _same(a: AttitudeEstimate, b: AttitudeEstimate) -> bool:
    return (a.stamp_ns == b.stamp_ns and a.frame == b.frame
            and np.array_equal(a.q_frame_to_inertial, b.q_frame_to_inertial)
            and np.array_equal(a.omega_frame_rad_s, b.omega_frame_rad_s))
