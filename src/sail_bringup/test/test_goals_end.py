"""Every goal ends (issue 15): the controller's goal supervisor driving the plant's own
models in one process, no ROS (the graph carries the same calls as messages: lockstep,
one command per state). Each test is a goal that never ended, or ended wrong, before.

Time: simulated time advances one control period per state; wall time is made equal to
it, so no wall-clock timeout can end a goal here: only the goal's own logic does."""

import math

import numpy as np
import pytest

from sail_controller.core.goals import MIN_SECTOR_ANGLE_RAD, Goal
from sail_controller.core.reorient_action import ErrorCode, Strategy, Target
from sail_controller.supervision.goal_io import SupervisorSettings
from sail_controller.supervision.goal_supervisor import GoalSupervisor
from sail_core import attitude, optics
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant

NS = 1_000_000_000
PARAMS = SailParameters()
ARRIVE_TOL_RAD = 2e-3            # the controller node's defaults
RATE_TOL_RAD_S = 2e-5


def drive(model, with_flywheel, goals, period_s=1.0, max_periods=20000, stuck=False,
          **settings):
    """Serve ``goals`` one after the other on one plant run; returns, per goal, its
    result (None: not ended within ``max_periods``) and the plant's observation at its
    end. ``stuck``: the plant never moves (a film that does not switch). The books are
    the power monitor's: eq (21) on each step's switched area, reported at its end."""
    plant = make_plant(model, PARAMS, with_flywheel)
    state = plant.initial_state()
    uniform = ReflectivityPattern.uniform(PARAMS.reflectivity_high)
    _, film = plant.film_shape(state, uniform)
    sup = GoalSupervisor(PARAMS, SupervisorSettings(
        control_period_s=period_s, arrive_tol_rad=ARRIVE_TOL_RAD,
        rate_tol_rad_s=RATE_TOL_RAD_S, energy_wait_s=0.0, **settings))
    sup.on_books_session("")             # the power monitor's announced books session
    period_ns = round(period_s * NS)
    k, pattern, out, energy_j = 0, uniform, [], 0.0
    for key, goal in enumerate(goals):
        sup.start_goal(key, goal, k * period_ns)
        result = None
        for _ in range(max_periods):
            obs = plant.observe(state, k * period_s, film)
            actions = sup.on_state(k * period_ns, obs, k * period_ns)
            for command in actions.commands:
                pattern = command.pattern
            if actions.results:
                result = actions.results[0][1]
                break
            area_m2 = 0.0
            if not stuck:
                state, area_m2 = plant.step(state, pattern, period_s)
            power_w = optics.switching_power_w(PARAMS.switching_power_w_m2, area_m2)
            energy_j += power_w * period_s
            k += 1
            actions = sup.on_energy(k * period_ns, energy_j, power_w, k * period_ns)
            if actions.results:
                result = actions.results[0][1]
                break
        out.append((result, plant.observe(state, k * period_s, film)))
    return out


def test_a_second_closed_loop_goal_in_the_same_plant_run_arrives():
    # Two 0.3 rad turns about OM on the paper's model without flywheel. The second never
    # ended: its target was turned about eq (9)'s axis recomputed from the turned
    # attitude, 8.7e-3 rad off the paper model's fixed OM, so it lay 2.6e-3 rad off the
    # only circle the model reaches (tolerance 2e-3). Reference: the law's own
    # "arrived" and the paper model's turn angle theta1, which must add up to 0.6 rad.
    turn = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    (first, _), (second, end) = drive("paper", False, [turn, turn])
    assert first is not None and first.error_code == ErrorCode.NONE
    assert second is not None, "the second goal never ended"
    assert second.error_code == ErrorCode.NONE, second.error_msg
    assert second.final_error_rad <= ARRIVE_TOL_RAD
    assert end.turned_angle_rad == pytest.approx(0.6, abs=2 * ARRIVE_TOL_RAD)


@pytest.mark.parametrize("sector_rad", [1e-300, 0.5 * MIN_SECTOR_ANGLE_RAD, -1e-300])
def test_a_sector_too_narrow_to_turn_is_refused_before_anything_moves(sector_rad):
    # 1e-300 rad was planned and held for ever: its torque is 1e-300 of the pi sector's.
    goal = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=sector_rad)
    (result, end), = drive("paper", False, [goal], max_periods=10)
    assert result is not None and result.error_code == ErrorCode.INVALID_GOAL
    assert "sector_angle_rad" in result.error_msg and result.turn_time_s == 0.0
    assert end.turned_angle_rad == 0.0


UNREACHABLE = [
    # Beyond pi/2 from the sun line (here 2.03 rad): eq (1)'s torque vanishes at pi/2.
    ("multibody", True, (1.0, 0.0, -0.5), "from the sun line"),
    # The sun line itself, for the paper's model without flywheel: it turns about OM only,
    # and the sun line is 0.0198 rad off the circle its spin axis sweeps.
    ("paper", False, (0.0, 0.0, 1.0), "off the circle"),
    ("paper", False, (0.0, 1.0, 1.0), "off the circle"),
    # The paper's with-flywheel model sweeps the circle about -y_N (eqs 36-37), the sun
    # line 0.098 rad off it; and only forwards: its start axis turned by -0.3 rad about
    # -y_N is behind it.
    ("paper", True, (0.0, 0.0, 1.0), "off the circle"),
    ("paper", True, (0.28962948, -0.03695701, 0.95642509), "behind it"),
]


@pytest.mark.parametrize("model, flywheel, axis, words", UNREACHABLE)
@pytest.mark.parametrize("strategy", [Strategy.CLOSED_LOOP, Strategy.MINIMUM_TIME])
def test_an_unreachable_spin_axis_is_infeasible_before_anything_moves(model, flywheel, axis,
                                                                     words, strategy):
    goal = Goal(Target.SPIN_AXIS, strategy, target_spin_axis=axis,
                sector_angle_rad=math.pi)
    (result, end), = drive(model, flywheel, [goal], max_periods=10)
    assert result is not None, "the goal did not end at its first state"
    assert result.error_code == ErrorCode.INFEASIBLE and words in result.error_msg
    assert result.turn_time_s == 0.0
    assert np.linalg.norm(end.omega_inertial_rad_s) == 0.0      # nothing moved


def test_a_goal_whose_turn_outlasts_the_duration_limit_is_infeasible():
    # The paper's pi sector turns 0.3 rad in 513 s (the first test's first goal).
    goal = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    (result, _), = drive("paper", False, [goal], max_periods=10, max_goal_duration_s=100.0)
    assert result.error_code == ErrorCode.INFEASIBLE
    assert "max_goal_duration_s = 100.0 s" in result.error_msg


def test_a_goal_that_outruns_its_plan_ends_at_the_duration_limit():
    # A film that does not switch (a failed actuator): the sail never moves, and the
    # goal, planned at 514.5 s (the test above), has no time allowance to end it.
    goal = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    (result, _), = drive("paper", False, [goal], max_goal_duration_s=600.0, stuck=True)
    assert result is not None and result.error_code == ErrorCode.TIMEOUT
    assert result.error_msg.startswith("max_goal_duration_s of 600.0 s ran out 0.3 rad")
    assert result.turn_time_s == 600.0


@pytest.mark.parametrize("strategy", [Strategy.CLOSED_LOOP, Strategy.MINIMUM_TIME])
def test_a_feedback_goal_on_the_papers_flywheel_model_flies_and_arrives(strategy):
    # The paper's with-flywheel model (eqs 22-40) turns the sail at omega_sail(theta1),
    # eq (25), a function of the hub's tilt, and its torque acts on the tilt's second
    # derivative (eq 7). Before tilt_law the feedback laws, which steer momentum at
    # I_sail, flew it the wrong way (flown 40 000 s, a 0.3 rad turn had a 1.31 rad error
    # and 0.41 rad/s) and the goal was refused as INVALID_GOAL. The hub-tilt law lands
    # the tilt at rest at 0 when the sail is on the target: the 0.3 rad turn about -y_N
    # (where the sail turns with the hub at rest, eqs 36-37).
    goal = Goal(Target.TURN_ANGLE, strategy, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    (result, end), = drive("paper", True, [goal], max_periods=1000)
    assert result is not None and result.error_code == ErrorCode.NONE, result.error_msg
    plant = make_plant("paper", PARAMS, True)
    state = plant.initial_state()
    start = plant.observe(state, 0.0, plant.film_shape(state, ReflectivityPattern.uniform(
        PARAMS.reflectivity_high))[1])
    axis = -start.rotation[:, 1]
    target = np.array(attitude.rotate_vector(axis, 0.3, start.spin_axis))
    assert attitude.angle_between(end.spin_axis, target) <= ARRIVE_TOL_RAD
    assert result.final_error_rad <= ARRIVE_TOL_RAD
    assert np.linalg.norm(end.omega_inertial_rad_s) <= RATE_TOL_RAD_S
    # The minimum-time reference's stop (optimal_flywheel, 0.3 rad): 197 s; the law
    # ends at its own arrival, within the node's looser tolerances.
    assert 150.0 < result.turn_time_s < 200.0


def test_a_minimum_energy_goal_on_the_papers_flywheel_model_is_refused_before_anything_moves():
    # Only MINIMUM_TIME is built on that model: its least energy within an allowance
    # coasts the tilt's rate as well as the tilt, and has no reference yet.
    goal = Goal(Target.TURN_ANGLE, Strategy.MINIMUM_ENERGY, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi, time_allowance_s=5000.0)
    (result, end), = drive("paper", True, [goal], max_periods=10)
    assert result is not None, "the goal did not end at its first state"
    assert result.error_code == ErrorCode.INVALID_GOAL
    assert "MINIMUM_ENERGY is not built" in result.error_msg
    assert result.turn_time_s == 0.0
    assert np.linalg.norm(end.omega_inertial_rad_s) == 0.0      # nothing moved


def test_the_papers_open_loop_profile_still_flies_the_papers_flywheel_model():
    # The refusal above is for the feedback laws only: Table 2's profile (eqs 22-40)
    # is the one law this model has; it turns by the commanded angle (the law's own
    # "done": the attitude has turned by 0.3 rad, within the arrival tolerance).
    goal = Goal(Target.TURN_ANGLE, Strategy.PAPER_OPEN_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    (result, end), = drive("paper", True, [goal])
    assert result is not None and result.error_code == ErrorCode.NONE, result.error_msg
    assert end.turned_angle_rad == pytest.approx(0.3, abs=0.01)
