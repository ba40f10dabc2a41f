"""The paper's with-flywheel model (eqs 7, 22-40): its minimum-time reference
(sail_dynamics.core.optimal_flywheel, shot on the plant) against independent solves,
and the closed loop (sail_controller.core.tilt_law) against the reference.

Sources of the reference numbers:
- the Table 2 script (sail_dynamics.core.turns.turn_with_flywheel: its own integrator
  with event location, its own shooting) for the rise onto the cap;
- the profile's switch instants flown again by a separate integration
  (integrate.integrate_to_event at a tenth of the plant's step, the stops located as
  events) for the rest on the target;
- the closed form of a triple integrator (d3 vartheta/dt3 = j u, |u| <= 1, the rate
  capped at w_max) at the largest and the smallest gain j the turn sees, for its time.
"""

import math

import numpy as np
import pytest

from sail_controller.core import goals
from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_dynamics.core import optimal_flywheel, turns
from sail_dynamics.core.integrate import integrate_to_event
from sail_dynamics.core.models import make_plant
from sail_dynamics.core.momentum_triangle import (
    cos_sun_angle_j,
    derivative_with_flywheel,
    momentum_triangle,
)
from sail_dynamics.core.paper_equations import TorqueInput, paper_pattern
from sail_tools.closed_loop import fly_goal

PARAMS = SailParameters()
TOLERANCES = (1e-3, 1e-5)
"""The issue's arrive (rad) and stop (rad/s) tolerances."""
RISE_VS_SCRIPT_REL = 1e-6
"""The rise onto the cap against Table 2's script: both locate the same event; measured
1e-9."""
REFLOWN_STEP_S = 0.1
REFLOWN_ANGLE_RAD, REFLOWN_TIME_REL = 1e-6, 1e-4
"""The switches flown again at 0.1 s steps: the sail angle at rest and the rest's
instant agree to these (the rest is where dtheta1/dt comes back to 0, which the tilt
approaches flat: measured 2.3e-5 of the time)."""
LAW_VS_REFERENCE_REL = 0.03
"""The issue's bound: time and energy within 3 % of the reference's arrival."""
CAP_FILM_BAND = 1e-3
"""The law's coasts may pass the cap by this fraction (tilt_law.CAP_BAND)."""


@pytest.fixture(scope="module")
def plant():
    return make_plant("paper", PARAMS, True)


@pytest.fixture(scope="module")
def references(plant):
    return {turn: optimal_flywheel.minimum_time_tilt_turn(plant, turn, math.pi,
                                                          tolerances=TOLERANCES)
            for turn in (0.1, 0.5)}


def _reflown(switches, capped: bool):
    """The profile of ``switches`` flown again by integrate_to_event on the model's
    right-hand side: (rest instant s, state at rest [theta1, dtheta1/dt, vartheta])."""
    plus = TorqueInput.from_pattern(paper_pattern(PARAMS, 1.0), PARAMS)
    minus = TorqueInput.from_pattern(paper_pattern(PARAMS, -1.0), PARAMS)
    zero = TorqueInput(0.0, 0.0)

    def rhs(u):
        return lambda t, x: derivative_with_flywheel(t, x, u, PARAMS)

    def until(u, t, x, end):
        ts, xs = integrate_to_event(rhs(u), t, x, lambda tt, xx: tt - end, REFLOWN_STEP_S)
        return ts[-1], xs[-1]

    t, x = until(plus, 0.0, np.zeros(3), switches[0])
    if capped:
        ts, xs = integrate_to_event(rhs(minus), t, x, lambda tt, xx: -xx[1], REFLOWN_STEP_S)
        t, x = until(zero, ts[-1], xs[-1], switches[2])
    t, x = until(minus, t, x, switches[-1])
    ts, xs = integrate_to_event(rhs(plus), t, x, lambda tt, xx: xx[1], REFLOWN_STEP_S)
    return ts[-1], xs[-1]


@pytest.mark.parametrize("turn_rad, capped", [(0.1, False), (0.5, True)])
def test_the_tilt_reference_rests_on_its_target_when_flown_again_independently(
        references, turn_rad, capped):
    ref = references[turn_rad]
    assert len(ref.switches_s) == (4 if capped else 2)
    assert ref.final_error_rad < 1e-9                     # the shooting's residual
    rest_s, x = _reflown(ref.switches_s, capped)
    assert rest_s == pytest.approx(ref.time_s, rel=REFLOWN_TIME_REL)
    assert x[2] == pytest.approx(turn_rad, abs=REFLOWN_ANGLE_RAD)
    assert abs(x[0]) < 1e-6                              # the hub back at theta1 = 0
    assert abs(x[1]) < 1e-9


def test_the_tilt_references_rise_is_table_2s_control_phase(references):
    # Table 2's script (eqs 22-40, its own integrator and shooting) tilts the hub onto
    # the cap theta1* (omega_sail = max_sail_rate_rad_s) at rest with +OM then -OM: the
    # capped reference's rise is the same motion.
    script = turns.turn_with_flywheel(PARAMS)
    ref = references[0.5]
    assert ref.accelerate_s == pytest.approx(script.control_time_s, rel=RISE_VS_SCRIPT_REL)
    assert ref.switches_s[0] == pytest.approx(script.switch_time_s, rel=RISE_VS_SCRIPT_REL)


def _triple_integrator_time_s(turn_rad: float, jerk: float, cap: float) -> float:
    """Rest-to-rest minimum time of d3x/dt3 = jerk u, |u| <= 1, dx/dt <= cap: (32 x /
    jerk)^(1/3) while its peak rate jerk (T/4)^2 stays below the cap; else 2 tau + x /
    cap with tau = sqrt(cap / jerk) (+, - onto the cap, cruise, -, +)."""
    t = (32.0 * turn_rad / jerk) ** (1.0 / 3.0)
    if jerk * (t / 4.0) ** 2 <= cap:
        return t
    return 2.0 * math.sqrt(cap / jerk) + turn_rad / cap


@pytest.mark.parametrize("turn_rad", [0.1, 0.5])
def test_the_tilt_references_time_lies_between_its_closed_forms(plant, references, turn_rad):
    # d omega_sail / d theta1 at 0 (eq 25 with the triangle, 0.2654 1/s), times eq (7)'s
    # M cos^3 / I_x: the sail's jerk per unit torque. cos^3 falls from the start to the
    # target (the axis turns away from the sun), so the turn is no faster than with the
    # start's gain, and no slower than with the target's.
    slope = momentum_triangle(1e-6, PARAMS).sail_rate_rad_s / 1e-6
    accel = TorqueInput.from_pattern(paper_pattern(PARAMS, 1.0), PARAMS).normal_torque_n_m \
        / PARAMS.inertia_transverse_kg_m2
    target = optimal_flywheel.target_axis_inertial(plant, turn_rad)
    cos_start = math.cos(PARAMS.initial_sun_angle_rad)
    cos_end = float(target[2])
    assert cos_end < cos_start
    cap = PARAMS.max_sail_rate_rad_s
    fastest = _triple_integrator_time_s(turn_rad, slope * accel * cos_start ** 3, cap)
    slowest = _triple_integrator_time_s(turn_rad, slope * accel * cos_end ** 3, cap)
    assert fastest < references[turn_rad].time_s < slowest
    # The sun angle of J (39) at rest on the target is the target's.
    tri = momentum_triangle(0.0, PARAMS)
    assert cos_sun_angle_j(tri, turn_rad, PARAMS) == pytest.approx(cos_end, abs=1e-12)


@pytest.mark.parametrize("turn_rad", [0.1, 0.5, 1.0, 1.2])
def test_the_flywheel_papers_closed_loop_is_within_3_percent_of_its_reference(plant,
                                                                              turn_rad):
    ref = optimal_flywheel.minimum_time_tilt_turn(plant, turn_rad, math.pi,
                                                  tolerances=TOLERANCES)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=turn_rad,
                      sector_angle_rad=math.pi)
    law = fly_goal(plant, goal, 1.0, *TOLERANCES)
    assert law.done
    assert law.final_error_rad <= TOLERANCES[0] and law.final_rate_rad_s <= TOLERANCES[1]
    assert law.time_s == pytest.approx(ref.arrival_s, rel=LAW_VS_REFERENCE_REL)
    assert law.energy_j == pytest.approx(ref.arrival_energy_j, rel=LAW_VS_REFERENCE_REL)
