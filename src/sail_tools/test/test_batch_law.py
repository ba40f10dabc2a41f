"""The closed-loop law over N cases at once (``ClosedLoopTurn.decide_batch``, for the
Monte Carlo campaigns of issue 14) against the flight law itself (``decide``), on the
observations of turns the flight law flies. Reference: the single-case law; its
decisions must come out the same, and the numbers to round-off (row sums against BLAS
dots)."""

import math

import numpy as np
import pytest

from sail_controller.core.goals import Goal, plan
from sail_controller.core.reorient_action import Strategy, Target
from sail_controller.core.sectors import spin_momentum_n_m_s
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant

ROUND_OFF = 1e-12     # rad: a few ulps of the angles, after ~100 operations


def flown_turn(model, with_flywheel, turn_rad, periods):
    """The observations of a minimum-time turn flown by the single-case law (1 s
    periods), with its decisions."""
    params = SailParameters()
    plant = make_plant(model, params, with_flywheel)
    state = plant.initial_state()
    safe = ReflectivityPattern.uniform(params.reflectivity_high)
    observations, decisions, law = [], [], None
    for k in range(periods):
        obs = plant.observe(state, float(k), plant.film_shape(state, safe)[1])
        if law is None:
            law = plan(Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME,
                            target_turn_angle_rad=turn_rad, sector_angle_rad=math.pi),
                       obs, params, 1.0, 1e-3, 1e-5).law
        decision = law.decide(obs)
        observations.append(obs)
        decisions.append(decision)
        if decision.done:
            break
        state = plant.step(state, decision.pattern, 1.0).state
    return law, observations, decisions


@pytest.mark.parametrize("model, with_flywheel, turn_rad, periods", [
    ("multibody", True, 1.0, 3300),     # the demo's turn, to its arrival (3268 s)
    ("paper", False, 0.3, 600),         # eq (7): h = 0, cos^3
])
def test_the_batch_law_decides_as_the_flight_law(model, with_flywheel, turn_rad, periods):
    law, observations, decisions = flown_turn(model, with_flywheel, turn_rad, periods)
    phases = {d.phase for d in decisions}
    assert len(phases) >= 3, f"the turn should accelerate, coast or brake, and hold: {phases}"
    batch = law.decide_batch(
        np.array([o.rotation for o in observations]),
        np.array([o.omega_despun_rad_s for o in observations]),
        np.array([spin_momentum_n_m_s(o) for o in observations]),
        observations[0].sun_direction_inertial)
    for i, d in enumerate(decisions):
        assert bool(batch.done[i]) == d.done, i
        assert int(batch.phase[i]) == int(d.phase), i
        assert bool(batch.uniform[i]) == d.pattern.is_uniform, i
        assert batch.remaining_error_rad[i] == pytest.approx(d.remaining_error_rad,
                                                              abs=ROUND_OFF)
        if not d.pattern.is_uniform:
            assert abs(math.remainder(batch.center_azimuth_rad[i]
                                      - d.pattern.center_azimuth_rad, 2 * math.pi)) < ROUND_OFF
