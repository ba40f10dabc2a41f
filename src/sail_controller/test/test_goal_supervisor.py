"""The goal supervisor without ROS (runs under test/no_ros.py): every branch of the
controller node's goal handling, with exact outputs.

The plant is a fixed observation (the paper's initial attitude, 0.1 rad from the sun
line), so the law asks for the same sector every period; the references for the
commanded patterns are the law itself (planned here on the same observation): these
tests check the supervisor, test_laws.py the laws. Simulated and wall time both
advance one second per control period unless a test stalls one of them. The branches
of the DDS fault tests (test/test_faults.py) are marked "fault:".
"""

import dataclasses
import math

import numpy as np
import pytest

from goal_harness import (
    AT_SUN,
    NAN,
    PARAMS,
    SETTINGS,
    TILTED,
    TO_SUN,
    UNIFORM,
    S,
    decision_of,
    run_states,
    same,
    supervisor,
)
from sail_controller.core.estimate import AttitudeEstimate, observation_with_estimate
from sail_controller.core.goals import Goal
from sail_controller.core.reorient_action import ErrorCode, Phase, Strategy, Target
from sail_controller.supervision.goal_io import Actions, Command, Feedback, GoalResult
from sail_controller.supervision.goal_supervisor import NO_ENERGY_REPORT
from sail_core import attitude, frames
from sail_core.refusals import Refused
from sail_core.status import Level


def test_a_goal_is_planned_on_its_first_state_and_commands_every_period():
    sup = supervisor()
    assert sup.on_state(0, TILTED, 0) == Actions() and sup.goal_status == "none"
    assert sup.start_goal("g", TO_SUN, 0) == Actions()
    ref = decision_of(TO_SUN)
    assert ref.phase == Phase.ACCELERATE
    first, second = run_states(sup, 5, 6)
    assert first == Actions(commands=[Command(ref.pattern, 5 * S)])
    # feedback_every = 2: the second period brings feedback, no energy reported yet.
    assert second == Actions(commands=[Command(ref.pattern, 6 * S)], feedback=[
        ("g", Feedback(ref.remaining_error_rad, 1 * S, 0.0, 0.0, Phase.ACCELERATE))])
    assert (sup.goal_status, sup.processed_ns) == ("active", 6 * S)


def test_done_waits_for_the_last_periods_energy_and_feedback_gives_the_mean_power():
    sup = supervisor(teleports=True)
    sup.start_goal("g", TO_SUN, 0)
    # The monitor's books: reports stamped at the end of each period booked, with the
    # total since its start (100 J before the goal) and the period's power 2, 4, 6, 8 W.
    sup.on_energy(5 * S, 100.0, 0.0, 5 * S)              # before the goal: not its energy
    sup.on_state(5 * S, TILTED, 5 * S)
    sup.on_energy(6 * S, 102.0, 2.0, 6 * S)
    first_feedback = sup.on_state(6 * S, TILTED, 6 * S).feedback
    sup.on_energy(7 * S, 106.0, 4.0, 7 * S)
    sup.on_energy(8 * S, 112.0, 6.0, 8 * S)
    sup.on_state(7 * S, TILTED, 7 * S)
    second_feedback = sup.on_state(8 * S, TILTED, 8 * S).feedback
    # Reference: energy since the goal's start = total - (first report - its period's
    # energy) = 102 - 2 = 100 J at the start; the mean power since the previous
    # feedback = (12 - 2) J / (8 - 6) s = 5 W, which sampling (6 W) would miss.
    phase = decision_of(TO_SUN).phase
    assert [f for _, f in first_feedback] == [
        Feedback(decision_of(TO_SUN).remaining_error_rad, 1 * S, 2.0, 2.0, phase)]
    assert [(f.energy_j, f.power_w, f.elapsed_ns) for _, f in second_feedback] == [
        (12.0, 5.0, 3 * S)]
    end = sup.on_state(9 * S, AT_SUN, 9 * S)
    # The uniform film with no time limit: the goal is over, a lockstep plant may wait.
    assert end == Actions(commands=[Command(UNIFORM, 9 * S, hold=True)])
    assert sup.awaiting_energy and sup.goal_status == "ended"
    assert sup.tick(9 * S + 4 * S) == Actions()            # within energy_wait_s
    got = sup.on_energy(9 * S, 120.0, 8.0, 9 * S + 4 * S)
    # Reference: 120 - 100 = 20 J over [5, 9) s; arrived exactly (final error 0).
    assert got == Actions(results=[("g", GoalResult(ErrorCode.NONE, "", 4.0, 20.0, 0.0, 0.0,
                                                   math.pi))])
    assert not sup.awaiting_energy
    assert sup.on_state(10 * S, AT_SUN, 10 * S) == Actions()      # nothing after the end


def test_a_result_whose_energy_never_comes_goes_out_with_nan_and_a_message():
    sup = supervisor(teleports=True)
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)
    assert sup.tick(7 * S + 5 * S - 1) == Actions()
    (key, result), = sup.tick(7 * S + 5 * S).results
    # Arrived, but its books are unknown: never NONE without its energy.
    assert key == "g" and same(result, GoalResult(ErrorCode.NO_ENERGY, NO_ENERGY_REPORT, 2.0,
                                                  NAN, 0.0, 0.0, math.pi))


def test_cancel_ends_the_goal_at_the_next_state_with_the_uniform_film():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    sup.on_state(5 * S, TILTED, 5 * S)
    sup.request_cancel("another goal", 5 * S)
    sup.request_cancel("g", 5 * S)
    sup.on_energy(6 * S, 7.0, 7.0, 6 * S)
    got = sup.on_state(6 * S, TILTED, 6 * S)
    # Reference: the angle from the start axis to the sun line is the initial sun angle
    # 0.1 rad (final error); one period at 7 W = 7 J.
    assert got.commands == [Command(UNIFORM, 6 * S, hold=True)]
    (key, result), = got.results
    assert key == "g" and result == GoalResult(
        ErrorCode.CANCELLED, "cancelled by the client", 1.0, 7.0,
        pytest.approx(0.1, abs=1e-15), 0.0, math.pi)


def test_the_time_allowance_ends_the_goal_with_timeout():
    sup = supervisor()
    sup.start_goal("g", dataclasses.replace(TO_SUN, time_allowance_s=3.0), 0)
    assert all(a.results == [] for a in run_states(sup, 5, 7))
    got = sup.on_state(8 * S, TILTED, 8 * S)
    error = decision_of(TO_SUN).remaining_error_rad
    assert got.commands == [Command(UNIFORM, 8 * S, hold=True)] and sup.awaiting_energy
    (_, result), = sup.on_energy(8 * S, 10.0, 1.0, 8 * S).results + \
        sup.on_energy(6 * S, 3.0, 3.0, 8 * S).results
    assert result.error_code == ErrorCode.TIMEOUT and result.turn_time_s == 3.0
    assert result.error_msg == f"time allowance of 3.0 s ran out {error:.4g} rad from the target"
    assert result.energy_j == 10.0 - (3.0 - 3.0)


@pytest.mark.parametrize("goal, code, words", [
    (Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=4.0),
     ErrorCode.INVALID_GOAL, "target_turn_angle_rad = 4.0"),
    (Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=1.0,
          time_allowance_s=60.0), ErrorCode.INFEASIBLE, "allowance of 60.0 s")])
def test_a_goal_the_planner_refuses_ends_at_once(goal, code, words):
    sup = supervisor()
    sup.start_goal("g", goal, 0)
    got = sup.on_state(5 * S, TILTED, 5 * S)
    assert got.commands == [Command(UNIFORM, 5 * S, hold=True)]
    (key, result), = got.results
    assert key == "g" and result.error_code == code and words in result.error_msg
    # Nothing was spent; with no target there is no error to give.
    assert same(result, GoalResult(code, result.error_msg, 0.0, 0.0, NAN, NAN, 0.0))
    assert sup.processed_ns == -1 and sup.goal_status == "ended"


def test_fault_a_stalled_plant_clock_ends_the_goal_no_state_and_a_new_goal_is_served():
    sup = supervisor()
    assert sup.tick(100 * S) == Actions()                 # no goal
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_energy(6 * S, 2.0, 2.0, 6 * S)
    assert sup.tick(6 * S + 10 * S) == Actions()          # silent 10 s: not more than that
    got = sup.tick(6 * S + 10 * S + 1)
    message = ("no sail state for 10.0 s of wall time (state_timeout_s = 10.0 s): the plant "
               "or its clock stalled at 6.000 s")
    # The film uniform from the instant after the last one answered.
    assert got.commands == [Command(UNIFORM, 7 * S, hold=True)] and got.errors == [message]
    (key, result), = got.results
    # Reference: what it spent: one period answered ([5, 6) s at 2 W, booked), and the
    # error of the last state used: the initial sun angle, 0.1 rad from the sun line.
    assert key == "g" and result == GoalResult(ErrorCode.NO_STATE, message, 1.0, 2.0,
                                               pytest.approx(0.1, abs=1e-15), 0.0, math.pi)
    sup.start_goal("g2", TO_SUN, 20 * S)
    assert sup.on_state(7 * S, TILTED, 21 * S).commands == [
        Command(decision_of(TO_SUN).pattern, 7 * S)]


def test_a_goal_with_no_plant_at_all_ends_no_state():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    assert sup.tick(10 * S) == Actions()
    (key, result), = sup.tick(10 * S + 1).results
    # Never planned: nothing spent, nothing commanded, nothing known.
    assert key == "g" and same(result, GoalResult(
        ErrorCode.NO_STATE, "no sail state for 10.0 s of wall time (state_timeout_s = 10.0 s)"
        ": the plant or its clock stalled at 0.000 s", NAN, NAN, NAN, NAN, 0.0))


def test_fault_a_plant_restart_aborts_the_goal_and_the_next_is_served_on_its_time_line():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 7)
    got = sup.on_state(0, TILTED, 8 * S)
    message = ("the plant's simulated time went back from 7.000 s to 0.000 s: the plant was "
               "restarted")
    # The new plant waits for its first command: the uniform film.
    assert got.commands == [Command(UNIFORM, 0, hold=True)] and got.errors == [message]
    (key, result), = got.results
    # No energy report has come: unknown, not zero; the error of the last state used.
    assert key == "g" and same(result, GoalResult(ErrorCode.ABORTED, message, 2.0, NAN,
                                                  result.final_error_rad, 0.0, math.pi))
    assert result.final_error_rad == pytest.approx(0.1, abs=1e-15)
    assert sup.processed_ns == -1
    sup.start_goal("g2", TO_SUN, 9 * S)
    assert sup.on_state(0, TILTED, 9 * S).commands == [Command(decision_of(TO_SUN).pattern, 0)]


def test_fault_a_restarted_controller_serves_a_goal_from_the_plant_running_on():
    sup = supervisor(teleports=True)      # started while the plant is at 50 s
    assert run_states(sup, 50, 51) == [Actions(), Actions()]
    sup.start_goal("g", TO_SUN, 52 * S)
    run_states(sup, 52, 53)
    sup.on_energy(53 * S, 1000.0, 5.0, 53 * S)
    sup.on_energy(54 * S, 1005.0, 5.0, 54 * S)
    (_, result), = sup.on_state(54 * S, AT_SUN, 54 * S).results
    # Reference: two periods at 5 W from 52 s; the books' earlier 995 J are not the goal's.
    assert (result.error_code, result.turn_time_s, result.energy_j) == (ErrorCode.NONE, 2.0,
                                                                         10.0)


def test_fault_a_restarted_power_monitor_replays_its_reports_and_the_window_is_exact():
    sup = supervisor(teleports=True)
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 9)
    sup.on_energy(6 * S, 4.0, 4.0, 9 * S)              # then the monitor dies: 7, 8 never come
    sup.on_energy(6 * S, 4.0, 4.0, 9 * S)              # its history, replayed after the restart
    sup.on_energy(9 * S, 16.0, 4.0, 9 * S)
    (_, result), = sup.on_state(10 * S, AT_SUN, 10 * S).results + \
        sup.on_energy(10 * S, 20.0, 4.0, 10 * S).results
    # Reference: 5 periods at 4 W; the window needs only its first and last reports.
    assert (result.turn_time_s, result.energy_j) == (5.0, 20.0)


def test_fault_a_state_already_answered_gets_the_last_command_again():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    (sent,) = sup.on_state(5 * S, TILTED, 5 * S).commands
    # A lockstep plant that did not get the command re-publishes the same instant.
    assert sup.on_state(5 * S, TILTED, 6 * S) == Actions(commands=[sent])
    # The re-send is no new period: the feedback still comes on the second period.
    assert len(sup.on_state(6 * S, TILTED, 7 * S).feedback) == 1


def test_a_newer_goal_supersedes_the_one_in_hand_which_reports_what_it_spent():
    sup = supervisor()
    sup.start_goal("never planned", TO_SUN, 0)
    (key, result), = sup.start_goal("under way", TO_SUN, 0).results
    assert key == "never planned" and same(result, GoalResult(
        ErrorCode.ABORTED, "superseded by a newer goal", NAN, NAN, NAN, NAN, 0.0))
    run_states(sup, 5, 6)
    sup.on_energy(6 * S, 3.0, 3.0, 6 * S)
    # Superseded at 7 s: no command (the new goal answers the next state itself).
    superseded = sup.start_goal("next", TO_SUN, 7 * S)
    assert superseded == Actions()
    # Its result waits for the report of the period its last command started, [6, 7) s.
    (key, result), = sup.on_energy(7 * S, 7.0, 4.0, 7 * S).results
    # Reference: two periods answered at 3 W and 4 W: 7 J; the last state's error 0.1 rad.
    assert key == "under way" and result == GoalResult(
        ErrorCode.ABORTED, "superseded by a newer goal", 1.0, 7.0,
        pytest.approx(0.1, abs=1e-15), 0.0, math.pi)
    assert sup.on_state(7 * S, TILTED, 7 * S).commands == [
        Command(decision_of(TO_SUN).pattern, 7 * S)]


def test_an_ended_goal_still_awaiting_its_energy_is_not_superseded():
    sup = supervisor(teleports=True)
    sup.start_goal("ended", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)
    assert sup.start_goal("next", TO_SUN, 7 * S) == Actions()
    sup.on_energy(6 * S, 2.0, 2.0, 7 * S)
    (key, result), = sup.on_energy(7 * S, 4.0, 2.0, 7 * S).results
    assert key == "ended" and (result.error_code, result.energy_j) == (ErrorCode.NONE, 4.0)


def test_energy_reported_before_the_goal_was_accepted_counts_for_its_first_period():
    """realtime: the plant runs on; the goal is planned on the last state seen, whose
    period's report can come before the goal itself (the books were emptied then, and
    the goal's energy came back NaN after energy_wait_s)."""
    sup = supervisor()
    sup.on_state(5 * S, TILTED, 5 * S)
    sup.on_energy(6 * S, 10.0, 2.0, 6 * S)              # booked before the goal arrives
    sup.start_goal("g", TO_SUN, 6 * S)
    sup.on_state(5 * S, TILTED, 6 * S)                   # the node re-feeds its last state
    fb = sup.on_state(6 * S, TILTED, 6 * S).feedback     # feedback_every = 2
    # Reference: [5, 6) s at 2 W = 2 J, from the report that came before the goal.
    assert [f.energy_j for _, f in fb] == [2.0]


def test_a_state_waits_for_the_estimate_of_its_stamp_and_the_law_sees_the_estimate():
    sup = supervisor(dataclasses.replace(SETTINGS, use_estimate=True))
    sup.start_goal("g", TO_SUN, 0)
    # A body-frame estimate 0.3 rad off the truth about z_B: the sector must follow it.
    # The state of t: 1.2 rad of spin phase (the film spins at 1 rad/s). The 3-D model:
    # the paper's turns about its x_N only, which the estimate's error would move.
    def spun(t):
        return dataclasses.replace(TILTED, time_s=float(t), spin_phase_rad=1.2 + (t - 5),
                                   model="multibody")
    q_body = attitude.multiply(spun(5).q_body_to_inertial(),
                               attitude.from_axis_angle([0.0, 0.0, 1.0], 0.3))

    def estimate(t, lead_s=0.0):
        """The body attitude of t + lead (its spin phase turned on by the lead)."""
        q = attitude.multiply(q_body, attitude.from_axis_angle([0.0, 0.0, 1.0],
                                                               (t - 5) + lead_s))
        return AttitudeEstimate(round((t + lead_s) * S), frames.BODY, q, np.zeros(3))
    assert sup.on_state(5 * S, spun(5), 5 * S) == Actions()         # no estimate yet
    # 1 s off: no state's to come; dropped as late, not refused (not a bad input).
    assert sup.on_estimate(estimate(4), 5 * S) == Actions()
    assert sup.estimates_late == 1 and sup.refusals.total == 0
    got = sup.on_estimate(estimate(5), 5 * S)
    seen = observation_with_estimate(spun(5), estimate(5), PARAMS)
    ref = decision_of(TO_SUN, seen).pattern
    assert got == Actions(commands=[Command(ref, 5 * S)])
    assert ref != decision_of(TO_SUN, spun(5)).pattern
    # An estimate that comes first is used when its state comes; one stamped 30 ms after
    # its state (within the 50 ms tolerance) is paired too, its spin phase taken back.
    assert sup.on_estimate(estimate(6), 6 * S) == Actions()
    assert sup.on_state(6 * S, spun(6), 6 * S).commands == [Command(ref, 6 * S)]
    assert sup.on_estimate(estimate(7, lead_s=0.03), 7 * S) == Actions()
    (command,) = sup.on_state(7 * S, spun(7), 7 * S).commands
    # Reference: the same attitude, so the same sector, to the propagation's round-off.
    assert command.stamp_ns == 7 * S
    assert math.remainder(command.pattern.center_azimuth_rad - ref.center_azimuth_rad,
                          2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_status_warns_while_a_refusal_is_recent_and_says_ok_after():
    sup = supervisor(dataclasses.replace(SETTINGS, refusal_warn_s=10.0))
    assert sup.status(0) == (Level.OK, "ok")
    sup.refuse(Refused("not_finite", "energy_j = nan: must be a finite number"),
               "energy report", 5 * S)
    warn = (Level.WARN, "refused energy report: energy_j = nan: must be a finite number")
    assert sup.status(5 * S) == warn and sup.status(15 * S - 1) == warn
    # The condition has passed; the counts keep the history.
    assert sup.status(15 * S) == (Level.OK, "ok") and sup.refusals.total == 1
    sup.conditions["model"] = "the plant's sail is not the controller's model"
    assert sup.status(15 * S) == (Level.ERROR, "the plant's sail is not the controller's model")


def test_while_a_goal_is_active_the_stamp_window_reaches_back_to_the_last_instant_decided():
    """Inside a schedule the plant's /clock runs ahead of the telemetry states still
    queued for the controller (a fresh-clone CI: a state stamped 620 s refused at 622.5 s
    with a 2 s skew, a WARN in a clean turn). The window behind now is the skew, and while
    a goal is active back to the instant last decided; no further (a state before it is
    the supervisor's to refuse: stamp_past)."""
    skew = 2 * S
    sup = supervisor()
    assert sup.behind_window_ns(0, skew) == skew                 # no goal
    sup.start_goal("g", TO_SUN, 0)
    assert sup.behind_window_ns(3 * S, skew) == skew             # nothing decided yet
    run_states(sup, 620, 620)
    assert sup.behind_window_ns(622 * S + S // 2, skew) == 2 * S + S // 2
    assert sup.behind_window_ns(621 * S, skew) == skew           # never narrower
