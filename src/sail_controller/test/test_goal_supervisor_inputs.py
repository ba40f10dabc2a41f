"""The goal supervisor without ROS (runs under test/no_ros.py): the inputs a goal
depends on stop (estimate, energy, states after a cancel), and goals that are no goals.
Each ends, never hangs, and reports what it spent. Same harness as
test_goal_supervisor.py (one second of simulated and wall time per control period)."""

import dataclasses
import math

import numpy as np

from goal_harness import SETTINGS, TILTED, TO_SUN, UNIFORM, S, run_states, supervisor
from sail_controller.core.estimate import AttitudeEstimate
from sail_controller.core.goals import Goal
from sail_controller.core.reorient_action import ErrorCode
from sail_controller.supervision.goal_io import Actions, Command
from sail_core import frames


def test_a_state_that_waits_too_long_for_its_estimate_ends_the_goal_no_state():
    sup = supervisor(dataclasses.replace(SETTINGS, use_estimate=True, estimate_timeout_s=3.0))
    sup.start_goal("g", TO_SUN, 0)
    est = AttitudeEstimate(5 * S, frames.DESPUN, TILTED.q_despun_to_inertial, np.zeros(3))
    sup.on_estimate(est, 5 * S)
    sup.on_state(5 * S, dataclasses.replace(TILTED, time_s=5.0), 5 * S)
    assert sup.on_state(6 * S, dataclasses.replace(TILTED, time_s=6.0), 6 * S) == Actions()
    sup.on_energy(6 * S, 1.0, 1.0, 6 * S)
    assert sup.tick(9 * S) == Actions()                  # waited 3 s: not more than that
    got = sup.tick(9 * S + 1)
    message = ("no attitude estimate within 0.05 s of the state at 6.000 s for 3.0 s of wall "
               "time (estimate_timeout_s = 3.0 s)")
    assert got.errors == [message] and got.commands == [Command(UNIFORM, 6 * S, hold=True)]
    (_, result), = got.results
    assert (result.error_code, result.turn_time_s, result.energy_j) == (ErrorCode.NO_STATE,
                                                                         0.0, 1.0)


def test_energy_reports_that_stop_end_the_goal_no_energy():
    sup = supervisor(dataclasses.replace(SETTINGS, energy_timeout_s=4.0))
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_energy(6 * S, 2.0, 2.0, 6 * S)
    run_states(sup, 7, 10)                               # the monitor is gone from here
    assert sup.tick(10 * S) == Actions()                 # 4 s without a report
    got = sup.tick(10 * S + 1)
    (_, result), = got.results
    # What it spent is unknown (NaN); the message says what the books held.
    assert result.error_code == ErrorCode.NO_ENERGY and math.isnan(result.energy_j)
    assert result.error_msg == (
        "no energy report from the power monitor for 4.0 s of wall time (energy_timeout_s = "
        "4.0 s): the goal's books are unknown (booked 2 J up to 6.000 s)")
    assert got.commands == [Command(UNIFORM, 11 * S, hold=True)]
    assert result.turn_time_s == 5.0


def test_a_cancel_ends_the_goal_even_when_no_state_comes():
    sup = supervisor(dataclasses.replace(SETTINGS, cancel_wait_s=1.0))
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.request_cancel("g", 6 * S)
    assert sup.tick(7 * S) == Actions()
    (_, result), = sup.tick(7 * S + 1).results
    assert result.error_code == ErrorCode.CANCELLED and result.turn_time_s == 1.0
    assert "no sail state came within cancel_wait_s = 1.0 s" in result.error_msg


def test_a_zero_filled_goal_is_refused_and_nothing_moves():
    """A goal left zero-filled (every field 0) is no goal: INVALID_GOAL, nothing commanded
    but the uniform film."""
    sup = supervisor()
    sup.start_goal("g", Goal(0, 0), 0)
    got = sup.on_state(5 * S, TILTED, 5 * S)
    (_, result), = got.results
    assert result.error_code == ErrorCode.INVALID_GOAL
    assert "target_type = 0" in result.error_msg
    assert got.commands == [Command(UNIFORM, 5 * S, hold=True)]


def test_the_estimate_wait_is_timed_from_the_first_unpaired_state():
    """A lockstep plant's hold policy brings a new state every lockstep_timeout_s: the
    wait for an estimate must not start again with each (it never ended, before)."""
    sup = supervisor(dataclasses.replace(SETTINGS, use_estimate=True, estimate_timeout_s=3.0))
    sup.start_goal("g", TO_SUN, 0)
    for t in range(5, 9):                                # states at 5..8 s, no estimate
        sup.on_state(t * S, dataclasses.replace(TILTED, time_s=float(t)), t * S)
    (_, result), = sup.tick(8 * S + 1).results
    assert result.error_code == ErrorCode.NO_STATE
    assert "the state at 8.000 s for 3.0 s" in result.error_msg


def test_the_state_silence_is_timed_from_the_end_of_planning():
    """A goal planned on its first state: the node hands the state over at wall 0 s and
    is done with it (the plan made) at 19 s, as the deadline scenario's sector search
    took on a loaded CI machine. The plant is not silent until 10 s (state_timeout_s)
    after that. Before: NO_STATE at 19.1 s, "no sail state for 19.1 s ... stalled at
    0.000 s" (test_deadline_turn_meets_its_allowance_with_a_smaller_sector)."""
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    first = sup.on_state(0, TILTED, 0)
    sup.state_handled(19 * S)
    assert first.commands and not first.results            # the first command went out
    assert sup.tick(19 * S + S // 10) == Actions()         # nothing heard for 0.1 s
    assert sup.tick(29 * S) == Actions()                   # 10 s: not more than that
    (_, result), = sup.tick(29 * S + 1).results            # the plant is silent now
    assert result.error_code == ErrorCode.NO_STATE
    assert result.error_msg.startswith("no sail state for 10.0 s of wall time")
