"""The goal supervisor's single-writer rule and its results (issue 15), without ROS: a
goal never ends NONE while a topic with one owner has a second writer, nor without its
energy; a state stamped behind is a plant restart only when the plant announced one.
The harness is test_goal_supervisor.py's (a fixed observation, one second of simulated
and wall time per period)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from goal_harness import AT_SUN, SETTINGS, TILTED, TO_SUN, UNIFORM, S, run_states, supervisor
from sail_controller.core.estimate import AttitudeEstimate
from sail_controller.core.goals import Goal
from sail_controller.core.reorient_action import ErrorCode, Strategy, Target
from sail_controller.supervision.goal_io import Command
from sail_controller.supervision.goal_supervisor import CONTESTED
from sail_core import attitude, frames
from sail_core.refusals import Refused
from sail_core.status import Level

ONE = {"/sail_state": ["/plant"], "/energy": ["/power_monitor"],
       "/reflectivity_cmd": ["/controller"]}
FORGED = {**ONE, "/sail_state": ["/forger", "/plant"]}
WORDS = "2 writers on /sail_state: /forger, /plant"
TURN = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3)


def test_a_second_sail_state_writer_ends_the_goal_contested_with_the_film_uniform():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 7)
    assert sup.on_writers(ONE, 7 * S).results == [] and sup.goal_status == "active"
    got = sup.on_writers(FORGED, 7 * S)
    # The uniform film for the instant after the last one answered; the result at once,
    # with what the books held (none: no report came), for they may be the forger's.
    assert got.commands == [Command(UNIFORM, 8 * S, hold=True)]
    assert got.errors and WORDS in got.errors[0]
    (_, result), = got.results
    assert result.error_code == ErrorCode.CONTESTED and WORDS in result.error_msg
    assert result.turn_time_s == 2.0
    level, message = sup.status(8 * S)
    assert level == Level.ERROR and WORDS in message


def test_forged_arrived_states_while_contested_never_end_a_goal_none():
    # The forger's "arrived" state comes after discovery has named it: the goal in hand
    # has already ended, and a new goal ends CONTESTED at its first state.
    sup = supervisor(teleports=True)
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_writers(FORGED, 6 * S)
    sup.start_goal("h", TO_SUN, 6 * S)
    got = sup.on_state(8 * S, AT_SUN, 8 * S)
    (key, result), = got.results
    assert key == "h" and result.error_code == ErrorCode.CONTESTED
    # The writer gone, the next goal is served again.
    sup.on_writers(ONE, 9 * S)
    assert CONTESTED not in sup.conditions and sup.status(9 * S)[0] != Level.ERROR
    sup.start_goal("i", TO_SUN, 9 * S)
    (key, result), = sup.on_state(9 * S, AT_SUN, 9 * S).results    # at its target
    assert key == "i" and result.error_code == ErrorCode.NONE


def test_a_restarted_owner_whose_old_endpoint_lingers_is_one_writer():
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    got = sup.on_writers({**ONE, "/energy": ["/power_monitor", "/power_monitor"]}, 6 * S)
    assert got.results == [] and sup.goal_status == "active"
    assert CONTESTED not in sup.conditions


def test_an_arrived_goal_awaiting_its_energy_ends_contested_if_a_writer_joins():
    sup = supervisor(teleports=True)
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)                # arrived; the last report awaited
    assert sup.awaiting_energy
    sup.on_writers({**ONE, "/energy": ["/forger", "/power_monitor"]}, 7 * S)
    (_, result), = sup.on_energy(7 * S, 2.0, 1.0, 7 * S).results + \
        sup.on_energy(6 * S, 1.0, 1.0, 7 * S).results
    assert result.error_code == ErrorCode.CONTESTED
    assert "2 writers on /energy" in result.error_msg


def test_a_state_stamped_behind_in_the_same_plant_session_is_refused_not_a_restart():
    # Before: one state stamped 1 s behind aborted any goal as a "plant restart".
    sup = supervisor()
    sup.on_plant_session("run-a")
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 7)
    with pytest.raises(Refused, match="no new session") as refused:
        sup.on_state(6 * S, TILTED, 7 * S)
    sup.refuse(refused.value, "sail state", 7 * S)
    assert sup.refusals.by_reason["stamp_past"] == 1 and sup.goal_status == "active"
    assert sup.on_state(8 * S, TILTED, 8 * S).commands[0].stamp_ns == 8 * S
    # A new session announced: time going back is the restart it says it is.
    sup.on_plant_session("run-b")
    got = sup.on_state(0, TILTED, 9 * S)
    (_, result), = got.results or sup.tick(9 * S + 5 * S).results
    assert result.error_code == ErrorCode.ABORTED and "restarted" in result.error_msg


# -- a fuzz of well-formed hostile inputs ---------------------------------------------
unit = st.floats(-1.0, 1.0, allow_nan=False)
rate = st.floats(-1e3, 1e3, allow_nan=False)
state_event = st.tuples(st.just("state"), st.integers(-3, 3),
                        st.tuples(unit, unit, unit, unit), st.tuples(rate, rate))
energy_event = st.tuples(st.just("energy"), st.integers(-3, 3),
                         st.floats(0.0, 1e15, allow_nan=False), st.floats(0.0, 1e9))
writers_event = st.tuples(st.just("writers"), st.integers(1, 3))
goal_event = st.tuples(st.just("goal"), st.sampled_from([TO_SUN, TURN]))


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(st.lists(st.one_of(state_event, energy_event, writers_event, goal_event),
                max_size=60))
def test_hostile_sequences_never_crash_and_never_end_none_untrusted(events):
    """Any order of well-formed states (any attitude, rates, stamps up to 3 s off),
    energy reports, goals and writer counts: only Refused is raised, and no goal ends NONE
    with NaN energy or while a second writer is on a topic."""
    sup = supervisor()
    t, contested, results = 10, False, []

    def took(actions):
        results.extend((r, contested) for _, r in actions.results)

    for k, event in enumerate(events):
        t += 1
        kind = event[0]
        if kind == "goal":
            took(sup.start_goal(k, event[1], t * S))
        elif kind == "writers":
            contested = event[1] > 1
            names = [f"/w{i}" for i in range(event[1])]
            took(sup.on_writers({**ONE, "/sail_state": names}, t * S))
        elif kind == "energy":
            took(sup.on_energy((t + event[1]) * S, event[2], event[3], t * S))
        elif np.linalg.norm(event[2]) > 1e-3:
            q = np.array(event[2], float)
            obs = dataclasses.replace(TILTED, q_despun_to_inertial=q / np.linalg.norm(q),
                                      omega_despun_rad_s=np.array([*event[3], 0.0]))
            try:
                took(sup.on_state((t + event[1]) * S, obs, t * S))
            except Refused:
                pass
        took(sup.tick(t * S))
    for result, was_contested in results:
        if result.error_code == ErrorCode.NONE:
            assert math.isfinite(result.energy_j) and not was_contested, result


# -- plausibility: states continuous with the dynamics -----------------------------------
def _arrived_at(start, turn_rad):
    """The attitude at the end of a turn by ``turn_rad`` about x_N (the paper model's OM)
    from ``start``, with no rate: what a forger says when it says "arrived"."""
    q = attitude.multiply(start.q_despun_to_inertial,
                          attitude.from_axis_angle([1.0, 0.0, 0.0], turn_rad))
    return dataclasses.replace(start, q_despun_to_inertial=q, omega_despun_rad_s=np.zeros(3))


def test_ten_forged_arrived_states_from_an_uncounted_writer_are_refused_as_implausible():
    # The finding: ten forged "arrived" states made a goal end NONE with the sail 0.004
    # rad into a 0.3 rad turn. Here the writer check cannot help (discovery did not name
    # or count the forger: on_writers is never told), so continuity alone must catch it.
    turn = Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.3,
                sector_angle_rad=math.pi)
    arrived = _arrived_at(TILTED, 0.3)
    # Without the continuity rule, the first forged state ends the goal NONE.
    control = supervisor(teleports=True)
    control.start_goal("g", turn, 0)
    run_states(control, 5, 7)
    control.on_state(8 * S, arrived, 8 * S)
    assert control.goal_status == "ended" and control._ending[0].result.error_code \
        == ErrorCode.NONE
    sup = supervisor()
    sup.start_goal("g", turn, 0)
    run_states(sup, 5, 7)
    for k in range(8, 18):              # each at the instant the controller awaits next
        with pytest.raises(Refused, match="more than the rates allow") as refused:
            sup.on_state(k * S, arrived, k * S)
        sup.refuse(refused.value, "sail state", k * S)
    assert sup.refusals.by_reason["implausible"] == 10
    assert sup.goal_status == "active" and sup.status(17 * S)[0] == Level.WARN
    # The plant's next state is believed, and the turn goes on from it.
    got = sup.on_state(18 * S, TILTED, 18 * S)
    assert got.results == [] and got.commands[0].stamp_ns == 18 * S


def test_the_plants_announcement_is_believed_as_the_power_monitor_believes_it():
    """A forged sail_description (the raw-CDR fuzz's run 'f00dfeed') was believed by the
    controller, whose plant_session then decided what a restart is and, with
    model_source: plant, the model it planned with. One that would change what is
    believed is refused while the topic has a second writer (an unnamed one counts: it
    may be anyone's), and read again once one writer is left."""
    sup = supervisor()
    gate = sup.announcement
    gate.check("plant run 'run-a'", True, "")            # one writer: believed
    gate.check("plant run 'run-a'", False, "2 writers on /sail_description: /f, /plant")
    with pytest.raises(Refused) as refused:                # the same again: nothing changes
        gate.check("plant run 'f00dfeed'", True, "2 writers on /sail_description: /f, /plant")
    assert refused.value.reason == "unannounced"
    assert "plant run 'f00dfeed' announced while 2 writers on /sail_description" \
        in str(refused.value)
    assert not gate.reread_due("2 writers on /sail_description: /f, /plant")
    assert gate.reread_due("")                             # the forger left: read again
    gate.reread()
    assert not gate.reread_due("")



def test_a_controller_that_saw_its_announcements_topic_contested_reads_it_again():
    """The controller believes the plant's announcement as the power monitor does
    (test_power_monitor.py::test_a_forged_announcement_queued_before_its_writer_left_is_not_believed):
    once discovery showed a second writer on sail_description, a changed announcement
    taken after it left (still queued) is refused until the topic is read again."""
    sup = supervisor()
    gate = sup.announcement
    gate.check("plant run 'run-a'", True, "")
    both = ["/fuzzer", "/plant"]
    sup.on_writers({"/sail_description": both}, 0, announced_on="/sail_description")
    sup.on_writers({"/sail_description": ["/plant"]}, S, announced_on="/sail_description")
    with pytest.raises(Refused) as refused:
        gate.check("plant run 'f00dfeed'", True, "")
    assert "taken after 2 writers on /sail_description: /fuzzer, /plant" in str(refused.value)
    gate.check("plant run 'run-a'", False, "")            # the present one: believed
    assert gate.reread_due("")
    gate.reread()
    gate.check("plant run 'run-b'", True, "")             # read again: judged alone
    sup.on_writers({"/clock": both}, 2 * S, announced_on="/sail_description")
    gate.check("plant run 'run-c'", True, "")             # another topic's contest: not this one's


def test_a_plant_whose_period_or_sail_differs_is_an_error_while_it_does():
    sup = supervisor()
    own = sup.params
    other = dataclasses.replace(own, film_radius_m=20.0)
    lines = sup.on_plant_description("run-a", 2.0, other, own, ["film_radius_m"], True)
    assert lines == [
        "the plant's control period is 2.0 s, the controller's control_period_s 1.0 s",
        "the controller's model of the sail differs from the plant's: film_radius_m = "
        f"{own.film_radius_m!r} here, 20.0 at the plant (the plant's is used)"]
    assert sup.params == other and sup.status(0)[0] == Level.ERROR
    assert sup.on_plant_description("run-a", 1.0, other, other, ["film_radius_m"], True) == []
    assert sup.status(0)[0] == Level.OK


def test_estimates_heard_beside_a_second_writer_never_steer_a_goal():
    """The raw-CDR fuzz of ``attitude_estimate`` (test/test_fuzz_cdr.py), between goals:
    the plant's body IMU at 0 s, then the fuzzer's mutated copies, many of them valid
    estimates (a flipped bit: here the sign of orientation.x, the tilt the other way; in
    the graph's fuzz also the spin rate's exponent, 1.5e-5 rad/s for 1), then a goal.
    Before, the goal's first state paired with the newest estimate, the fuzzer's, and
    planned on it (the graph's 0.5 rad turn ran 14 000 s instead of 718 s). Heard while
    the topic has a second writer, or up to ESTIMATE_HANDOVER_S after, an estimate is
    refused (``second_source``) and those kept are dropped: the goal waits for the
    plant's next estimate and is planned as if the fuzz had not been."""
    use = dataclasses.replace(SETTINGS, use_estimate=True)
    plants = AttitudeEstimate(0, frames.BODY, TILTED.q_body_to_inertial(),
                              TILTED.omega_body_rad_s())
    q = TILTED.q_body_to_inertial()
    fuzzed = dataclasses.replace(plants, q_frame_to_inertial=q * [-1.0, 1.0, 1.0, 1.0])

    def later(estimate, t_s):
        return dataclasses.replace(estimate, stamp_ns=t_s * S)

    def second_command(estimate):
        """What a goal to the sun commands at 1 s steered on ``estimate`` (and its copy at
        1 s): the first period's sector points the torque."""
        sup = supervisor(use)
        sup.on_estimate(estimate, 0)
        sup.start_goal("g", TO_SUN, 0)
        sup.on_state(0, TILTED, 0)
        sup.on_estimate(later(estimate, 1), S)
        return sup.on_state(S, dataclasses.replace(TILTED, time_s=1.0), S).commands

    assert second_command(fuzzed) != second_command(plants)     # the mutation steers
    sup = supervisor(use)
    sup.on_estimate(plants, 0)
    with pytest.raises(Refused) as contested:
        sup.on_estimate(fuzzed, S, ["/fuzzer", "/plant"])
    assert contested.value.reason == "second_source"
    assert "2 writers on the attitude estimate's topic: /fuzzer, /plant" in str(contested.value)
    # A sample of the fuzzer's taken after discovery counts it gone (it was queued).
    with pytest.raises(Refused) as queued:
        sup.on_estimate(fuzzed, S + S // 2, [])
    assert queued.value.reason == "second_source"
    assert "had a second writer 0.500 s ago" in str(queued.value)
    sup.start_goal("g", TO_SUN, 3 * S)
    assert sup.on_state(0, TILTED, 3 * S).commands == []        # nothing kept: it waits
    assert len(sup.on_estimate(plants, 3 * S).commands) == 1    # the plant's, heard again
    sup.on_estimate(later(plants, 1), 4 * S)
    assert sup.on_state(S, dataclasses.replace(TILTED, time_s=1.0), 4 * S).commands \
        == second_command(plants)
