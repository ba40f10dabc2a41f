"""The Plant interface (core tier, no ROS): every model implements it directly, and
make_plant builds them by name.

References: eq (24) of the paper (L_sail from the momentum triangle) and eq (21)'s
sector area lambda/2 (R_f^2 - R_h^2).
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import MODELS, make_plant
from sail_dynamics.core.momentum_triangle import momentum_triangle
from sail_dynamics.core.multibody import MultibodyModel
from sail_dynamics.core.paper_equations import paper_pattern
from sail_dynamics.core.paper_models import PaperFlywheelModel, PaperModel
from sail_dynamics.core.plant import Plant, Step

PAPER = SailParameters()
SECTOR_AREA_M2 = math.pi / 2 * (25.0 ** 2 - 5.0 ** 2)   # eq (21): lambda = pi


@pytest.mark.parametrize("model, with_flywheel, cls", [
    ("paper", False, PaperModel), ("paper", True, PaperFlywheelModel),
    ("multibody", False, MultibodyModel), ("multibody", True, MultibodyModel)])
def test_make_plant_returns_the_model_itself_implementing_the_protocol(model, with_flywheel,
                                                                       cls):
    plant = make_plant(model, PAPER, with_flywheel)
    assert type(plant) is cls and isinstance(plant, Plant)
    assert plant.name == model and plant.has_flywheel is with_flywheel
    assert model in MODELS
    pattern = paper_pattern(PAPER)
    step = plant.step(plant.initial_state(), pattern, 1.0)
    assert isinstance(step, Step)
    # The paper's sector is 36 of the 72 panels: both models book the sector's area.
    assert_allclose(step.switched_area_m2, SECTOR_AREA_M2, rtol=1e-12)
    obs = plant.observe(step.state, 1.0, plant.film_shape(step.state, pattern)[1])
    assert isinstance(obs, SailObservation) and obs.model == model
    assert plant.step(step.state, ReflectivityPattern.uniform(0.8), 1.0).switched_area_m2 == 0.0


def test_make_plant_refuses_an_unknown_model():
    with pytest.raises(ValueError, match="model = 'rigid'"):
        make_plant("rigid", PAPER)


def test_paper_plant_with_flywheel_steps_and_observes():
    plant = make_plant("paper", PAPER, True)
    state, pattern = plant.initial_state(), paper_pattern(PAPER)
    for _ in range(40):
        state = plant.step(state, pattern, 1.0).state
    obs = plant.observe(state, state.time_s, plant.film_shape(state, pattern)[1])
    assert_allclose(np.linalg.norm(obs.q_despun_to_inertial), 1.0, rtol=1e-14)
    # Eq (24): the total momentum is L_sail of the triangle at the hub tilt.
    tri = momentum_triangle(state.hub_tilt_rad, PAPER)
    assert tri.sail_momentum > 10.0
    assert_allclose(np.linalg.norm(obs.momentum_total_n_m_s), tri.sail_momentum, rtol=1e-9)
    assert_allclose(obs.momentum_hub_film_n_m_s + obs.momentum_flywheel_n_m_s,
                    obs.momentum_total_n_m_s, rtol=1e-12)
    # Flywheel relative to B: -ratio I_z omega_s / I_wheel - omega_s = -11 rad/s.
    assert_allclose(obs.flywheel_rate_rad_s, -11.0, rtol=1e-14)
    assert 0.0 < obs.turned_angle_rad < 1.0 and 0.0 < obs.sun_angle_rad < math.pi / 2
    assert obs.film_edge_angle_rad > 0.0
    # The despun frame's z axis is the film normal: cos(theta) = z_I . z_N.
    x, y, _, _ = obs.q_despun_to_inertial
    assert_allclose(1 - 2 * (x * x + y * y), math.cos(obs.sun_angle_rad), atol=1e-13)
