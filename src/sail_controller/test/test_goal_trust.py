"""The goal supervisor's single-writer rule and its results (issue 15), without ROS: a
goal never ends NONE while a topic with one owner has a second writer, nor without its
energy. The harness is test_goal_supervisor.py's (a fixed observation, one second of
simulated and wall time per period)."""

from goal_harness import AT_SUN, TO_SUN, UNIFORM, S, run_states, supervisor
from sail_controller.core.reorient_action import ErrorCode
from sail_controller.supervision.goal_io import Command
from sail_controller.supervision.goal_supervisor import CONTESTED
from sail_core.status import Level

ONE = {"/sail_state": ["/plant"], "/energy": ["/power_monitor"],
       "/reflectivity_cmd": ["/controller"]}
FORGED = {**ONE, "/sail_state": ["/forger", "/plant"]}
WORDS = "2 writers on /sail_state: /forger, /plant"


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
    sup = supervisor()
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
    sup = supervisor()
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)                # arrived; the last report awaited
    assert sup.awaiting_energy
    sup.on_writers({**ONE, "/energy": ["/forger", "/power_monitor"]}, 7 * S)
    (_, result), = sup.on_energy(7 * S, 2.0, 1.0, 7 * S).results + \
        sup.on_energy(6 * S, 1.0, 1.0, 7 * S).results
    assert result.error_code == ErrorCode.CONTESTED
    assert "2 writers on /energy" in result.error_msg
