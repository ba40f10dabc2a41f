"""What a plant reports about its state, the same for every model.

The plant node turns a :class:`PlantObservation` into a ``sail_msgs/SailState``; both
the paper model and the 3-D model produce one. Frames are those of
:mod:`sail_dynamics.core.command` (inertial I, body B, non-spinning N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import SailParameters


@dataclass(frozen=True)
class PlantObservation:
    """A snapshot of the sail. Arrays are float64; vectors are in I unless named.

    Attributes
    ----------
    time_s : simulated time, s.
    q_despun_to_inertial : (4,) unit quaternion [x, y, z, w] of N in I.
    omega_despun_rad_s : (3,) angular velocity of N relative to I, in N, rad/s.
    spin_rate_rad_s : rate of B relative to N about z_B, rad/s (paper: omega_s).
    spin_phase_rad : angle of x_B from x_N about z_N, rad, in [0, 2 pi).
    flywheel_rate_rad_s : flywheel rate relative to B, rad/s; 0 without one.
    momentum_hub_film_n_m_s, momentum_flywheel_n_m_s, momentum_total_n_m_s :
        (3,) angular momenta about the centre of mass, in I, N*m*s.
    sun_angle_rad : angle between the sun line and z_B, rad (paper: theta).
    turn_angle_rad : angle z_B has turned from its initial direction, rad.
    film_edge_angle_rad : film deflection angle at the edge, rad (eqs 6 / 29).
    film_edge_deflection_m : out-of-plane deflection of the film edge, m.
    """

    time_s: float
    q_despun_to_inertial: np.ndarray
    omega_despun_rad_s: np.ndarray
    spin_rate_rad_s: float
    spin_phase_rad: float
    flywheel_rate_rad_s: float
    momentum_hub_film_n_m_s: np.ndarray
    momentum_flywheel_n_m_s: np.ndarray
    momentum_total_n_m_s: np.ndarray
    sun_angle_rad: float
    turn_angle_rad: float
    film_edge_angle_rad: float
    film_edge_deflection_m: float


def initial_observation(params: SailParameters) -> PlantObservation:
    """The sail before any turn: spinning at ``spin_rate_rad_s``, its normal tilted
    from the sun line by ``initial_sun_angle_rad`` about x_I (paper eq. (8), F1),
    without a flywheel and with a flat film."""
    half = 0.5 * params.initial_sun_angle_rad
    q = np.array([math.sin(half), 0.0, 0.0, math.cos(half)])
    spin_axis_inertial = np.array([0.0, -math.sin(params.initial_sun_angle_rad),
                                   math.cos(params.initial_sun_angle_rad)])
    momentum = params.inertia_spin_kg_m2 * params.spin_rate_rad_s * spin_axis_inertial
    return PlantObservation(
        time_s=0.0,
        q_despun_to_inertial=q,
        omega_despun_rad_s=np.zeros(3),
        spin_rate_rad_s=params.spin_rate_rad_s,
        spin_phase_rad=0.0,
        flywheel_rate_rad_s=0.0,
        momentum_hub_film_n_m_s=momentum,
        momentum_flywheel_n_m_s=np.zeros(3),
        momentum_total_n_m_s=momentum.copy(),
        sun_angle_rad=params.initial_sun_angle_rad,
        turn_angle_rad=0.0,
        film_edge_angle_rad=0.0,
        film_edge_deflection_m=0.0,
    )
