"""The common plant interface (core tier, no ROS): the paper model with the flywheel.

Reference: eq (24) of the paper, L_sail from the momentum triangle.
"""

import math

import numpy as np
from numpy.testing import assert_allclose

from sail_core.params import SailParameters
from sail_dynamics.core import paper_model as pm
from sail_dynamics.core.plants import make_plant

PAPER = SailParameters()


def test_paper_plant_with_flywheel_steps_and_observes():
    plant = make_plant("paper", PAPER, True)
    assert plant.name == "paper" and plant.has_flywheel
    state, pattern = plant.initial_state(), pm.paper_pattern(PAPER)
    for _ in range(40):
        state = plant.step(state, pattern, 1.0)
    obs = plant.observe(state, state.time_s, plant.film_shape(state, pattern)[1])
    assert_allclose(np.linalg.norm(obs.q_despun_to_inertial), 1.0, rtol=1e-14)
    # Eq (24): the total momentum is L_sail of the triangle at the hub tilt.
    tri = pm.momentum_triangle(state.theta1_rad, PAPER)
    assert tri.sail_momentum > 10.0
    assert_allclose(np.linalg.norm(obs.momentum_total_n_m_s), tri.sail_momentum, rtol=1e-9)
    assert_allclose(obs.momentum_hub_film_n_m_s + obs.momentum_flywheel_n_m_s,
                    obs.momentum_total_n_m_s, rtol=1e-12)
    # Flywheel relative to B: -ratio I_z omega_s / I_wheel - omega_s = -11 rad/s.
    assert_allclose(obs.flywheel_rate_rad_s, -11.0, rtol=1e-14)
    assert 0.0 < obs.turned_angle_rad < 1.0 and 0.0 < obs.sun_angle_rad < math.pi / 2
    assert obs.film_edge_angle_rad > 0.0
    assert plant.switched_area_m2(state, pattern, 1.0) > 0.0
    # The non-spinning frame's z axis is the film normal: cos(theta) = z_I . z_N.
    x, y, _, _ = obs.q_despun_to_inertial
    assert_allclose(1 - 2 * (x * x + y * y), math.cos(obs.sun_angle_rad), atol=1e-13)
