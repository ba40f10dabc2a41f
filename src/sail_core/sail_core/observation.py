"""The sail as it is observed: the numbers of one ``sail_msgs/SailState``.

The plant's models produce a :class:`SailObservation` every control period and the
plant node publishes it; the controller turns every state it receives back into one
(replacing the attitude by an external estimate when it closes the loop on one) and
its laws decide on it. Frames: :mod:`sail_core.frames`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import attitude
from .params import SailParameters

SUN_DIRECTION_INERTIAL = (0.0, 0.0, 1.0)
"""The default sun line: +z of the inertial frame, from the sail to the sun."""


@dataclass(frozen=True)
class SailObservation:
    """A snapshot of the sail. Arrays are float64; vectors are in I unless named.

    Attributes
    ----------
    time_s : simulated time, s.
    q_despun_to_inertial : (4,) unit quaternion [x, y, z, w] of N in I.
    omega_despun_rad_s : (3,) angular velocity of N relative to I, in N, rad/s (z is 0).
    momentum_total_n_m_s : (3,) total angular momentum about the centre of mass, in I,
        N*m*s.
    spin_rate_rad_s : rate of B relative to N about z_B, rad/s (paper: omega_s).
    spin_phase_rad : angle of x_B from x_N about z_N, rad, in [0, 2 pi).
    flywheel_rate_rad_s : flywheel rate relative to B, rad/s; 0 without one.
    momentum_hub_film_n_m_s, momentum_flywheel_n_m_s : (3,) the two parts of the
        total, in I, N*m*s.
    sun_angle_rad : angle between the sun line and z_B, rad (paper: theta).
    turned_angle_rad : angle z_B has turned from its initial direction, rad.
    film_edge_angle_rad : film deflection angle at the edge, rad (eqs 6 / 29).
    film_edge_deflection_m : out-of-plane deflection of the film edge, m.
    model : "paper" or "multibody": the dynamics the plant runs.
    has_flywheel : whether the flywheel is on board.
    sun_direction_inertial : (3,) unit vector from the sail to the sun, in I.
    """

    time_s: float
    q_despun_to_inertial: np.ndarray
    omega_despun_rad_s: np.ndarray
    momentum_total_n_m_s: np.ndarray
    spin_rate_rad_s: float = 0.0
    spin_phase_rad: float = 0.0
    flywheel_rate_rad_s: float = 0.0
    momentum_hub_film_n_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    momentum_flywheel_n_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sun_angle_rad: float = 0.0
    turned_angle_rad: float = 0.0
    film_edge_angle_rad: float = 0.0
    film_edge_deflection_m: float = 0.0
    model: str = "multibody"
    has_flywheel: bool = False
    sun_direction_inertial: np.ndarray = field(
        default_factory=lambda: np.array(SUN_DIRECTION_INERTIAL))

    @cached_property
    def rotation(self) -> np.ndarray:
        """N -> I rotation matrix, (3, 3)."""
        return attitude.to_matrix(self.q_despun_to_inertial)

    @property
    def spin_axis(self) -> np.ndarray:
        """z_B (the film normal, sunlit side) in I, (3,)."""
        return self.rotation[:, 2]

    @property
    def omega_inertial_rad_s(self) -> np.ndarray:
        """Angular velocity of N in I, (3,), rad/s: the rate of the spin axis."""
        return self.rotation @ np.asarray(self.omega_despun_rad_s, dtype=float)

    @property
    def cos_sun_angle(self) -> float:
        """cos of the angle between the sun line and z_B, from the attitude."""
        return float(np.dot(self.spin_axis, self.sun_direction_inertial))

    def q_body_to_inertial(self) -> np.ndarray:
        """Attitude of the spinning body B in I, (4,)."""
        return attitude.q_body_to_inertial(self.q_despun_to_inertial, self.spin_phase_rad)

    def omega_body_rad_s(self) -> np.ndarray:
        """Angular velocity of B relative to I, in B, rad/s, (3,): N's rate turned into
        B plus the spin about z_B (what a body-mounted gyro measures)."""
        wx, wy = attitude.despun_to_body_xy(float(self.omega_despun_rad_s[0]),
                                            float(self.omega_despun_rad_s[1]),
                                            self.spin_phase_rad)
        return np.array([wx, wy, self.spin_rate_rad_s])


def initial_observation(params: SailParameters, model: str = "multibody",
                        has_flywheel: bool = False) -> SailObservation:
    """The sail before any turn: spinning at ``spin_rate_rad_s``, its normal tilted
    from the sun line by ``initial_sun_angle_rad`` about x_I (paper eq. (8), F1),
    the flywheel (if any) not counted, and a flat film."""
    half = 0.5 * params.initial_sun_angle_rad
    q = np.array([math.sin(half), 0.0, 0.0, math.cos(half)])
    spin_axis_inertial = np.array([0.0, -math.sin(params.initial_sun_angle_rad),
                                   math.cos(params.initial_sun_angle_rad)])
    momentum = params.inertia_spin_kg_m2 * params.spin_rate_rad_s * spin_axis_inertial
    return SailObservation(
        time_s=0.0,
        q_despun_to_inertial=q,
        omega_despun_rad_s=np.zeros(3),
        momentum_total_n_m_s=momentum.copy(),
        spin_rate_rad_s=params.spin_rate_rad_s,
        momentum_hub_film_n_m_s=momentum,
        sun_angle_rad=params.initial_sun_angle_rad,
        model=model, has_flywheel=has_flywheel)
