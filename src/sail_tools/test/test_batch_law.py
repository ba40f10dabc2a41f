"""The closed-loop law over N cases at once (``ClosedLoopTurn.decide_batch``, for the
Monte Carlo campaigns of issue 14) against the flight law itself (``decide``), on the
observations of turns the flight law flies, period by period (each case keeps its own
torque estimate). Reference: the single-case law; its decisions must come out the same,
and the numbers to round-off (row sums against BLAS dots)."""

import math

import numpy as np
import pytest

from sail_controller.core.goals import Goal, plan
from sail_controller.core.reorient_action import Strategy, Target
from sail_controller.core.sectors import spin_momentum_n_m_s
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant
from sail_tools.campaign import _DispersedPlant

ROUND_OFF = 1e-12     # rad: a few ulps of the angles, after ~100 operations
WEAK_SAIL = {**{key: 1.1 * getattr(SailParameters(), key) for key in (
    "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2")},
    "reflectivity_low": 0.2}
"""A sail 22 % weaker than the controller's model (contrast 0.6 against 0.7, 10 % more
inertia), so that its torque estimate parts from the nominal sail's."""


def _goal(turn_rad, allowance_s=0.0):
    """Minimum time, or with ``allowance_s`` > 0 minimum energy within it (a coast)."""
    return Goal(Target.TURN_ANGLE, Strategy.MINIMUM_ENERGY if allowance_s > 0.0
                else Strategy.MINIMUM_TIME, target_turn_angle_rad=turn_rad,
                sector_angle_rad=math.pi, time_allowance_s=allowance_s)


def flown_turn(model, with_flywheel, turn_rad, periods, sail=None, allowance_s=0.0):
    """The observations of a turn (:func:`_goal`) flown by the single-case law (1 s
    periods) on the nominal sail or on ``sail`` (parameters of the plant; the
    controller keeps the nominal model), with its decisions."""
    params = SailParameters()
    plant = make_plant(model, params if sail is None else
                       SailParameters.from_mapping(sail, base=params), with_flywheel)
    if sail is not None:
        plant = _DispersedPlant(plant, params)
    state = plant.initial_state()
    safe = ReflectivityPattern.uniform(params.reflectivity_high)
    observations, decisions, law = [], [], None
    for k in range(periods):
        obs = plant.observe(state, float(k), plant.film_shape(state, safe)[1])
        if law is None:
            law = plan(_goal(turn_rad, allowance_s), obs, params, 1.0, 1e-3, 1e-5).law
        decision = law.decide(obs)
        observations.append(obs)
        decisions.append(decision)
        if decision.done:
            break
        state = plant.step(state, decision.pattern, 1.0).state
    return law, observations, decisions


@pytest.mark.parametrize("model, with_flywheel, turn_rad, periods, allowance_s", [
    ("multibody", True, 1.0, 4000, 0.0),    # the demo's turn, to its arrival (3269 s; 3692 s)
    ("multibody", True, 0.5, 4000, 3000.0),  # the deadline's: a coast, with its band
    ("paper", False, 0.3, 900, 0.0),         # eq (7): h = 0, cos^3
])
def test_the_batch_law_decides_as_the_flight_law(model, with_flywheel, turn_rad, periods,
                                                 allowance_s):
    """Two cases in one batch, the nominal sail and a weaker one, period by period: each
    row decides as its own single-case law, with its own torque estimate and coast."""
    flights = [flown_turn(model, with_flywheel, turn_rad, periods, sail, allowance_s)
               for sail in (None, WEAK_SAIL)]
    for _, _, decisions in flights:
        assert decisions[-1].done, "the turn should arrive and stop"
        phases = {d.phase for d in decisions}
        assert len(phases) >= 3, f"the turn should accelerate, coast or brake, and hold: {phases}"
    ratios = [float(law.estimate.ratio[0]) for law, _, _ in flights]
    assert ratios[1] < 0.9 < ratios[0], f"the estimates should part: {ratios}"
    first = flights[0][1][0]
    batch_law = plan(_goal(turn_rad, allowance_s), first, SailParameters(), 1.0, 1e-3,
                     1e-5).law
    length = max(len(obs) for _, obs, _ in flights)
    for k in range(length):
        rows = [obs[min(k, len(obs) - 1)] for _, obs, _ in flights]
        batch = batch_law.decide_batch(
            np.array([o.rotation for o in rows]),
            np.array([o.omega_despun_rad_s for o in rows]),
            np.array([spin_momentum_n_m_s(o) for o in rows]),
            first.sun_direction_inertial, np.array([o.time_s for o in rows]))
        for i, (_, _, decisions) in enumerate(flights):
            if k >= len(decisions):
                continue
            d = decisions[k]
            assert bool(batch.done[i]) == d.done, (i, k)
            assert int(batch.phase[i]) == int(d.phase), (i, k)
            assert bool(batch.uniform[i]) == d.pattern.is_uniform, (i, k)
            assert batch.remaining_error_rad[i] == pytest.approx(d.remaining_error_rad,
                                                                  abs=ROUND_OFF)
            if not d.pattern.is_uniform:
                assert abs(math.remainder(batch.center_azimuth_rad[i]
                                          - d.pattern.center_azimuth_rad, 2 * math.pi)) \
                    < ROUND_OFF, (i, k)
    for i, (law, _, _) in enumerate(flights):
        # A row past its arrival sees its last observation again: no new interval.
        assert batch_law._batch_estimate.ratio[i] == pytest.approx(law.estimate.ratio[0],
                                                                   rel=1e-9)
    with pytest.raises(ValueError, match="3 cases"):
        batch_law.decide_batch(np.array([first.rotation] * 3),
                               np.zeros((3, 3)), np.zeros(3),
                               first.sun_direction_inertial, float(length))
