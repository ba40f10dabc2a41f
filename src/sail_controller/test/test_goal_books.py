"""The goal supervisor's belief in energy, without ROS (runs under test/no_ros.py):
only the power monitor's announced books session counts, contested books and two
different reports of one period end a goal CONTESTED, a gap in its books NO_ENERGY.

Finding 3 of issue 15 (forged energy reports gave a goal result of -997 MJ) in the
graph is test/test_forged_books.py; here the same arithmetic with exact numbers. The
reports follow test_goal_supervisor.py's: a total booked up to each period's end.
"""

import dataclasses
import math

import pytest

from goal_harness import AT_SUN, PARAMS, SETTINGS, TILTED, TO_SUN, S, run_states, supervisor
from sail_controller.core.reorient_action import ErrorCode
from sail_controller.supervision.goal_supervisor import BOOKS_CONTESTED, GoalSupervisor
from sail_core.plausibility import AttitudeContinuity
from sail_core.refusals import Refused
from sail_core.status import Level

BOOKS = "a1b2"                       # the monitor's announced books session


def announced():
    """A supervisor that heard the monitor announce BOOKS; the goal below jumps to the
    sun in one period (the harness's teleporting states)."""
    sup = supervisor(teleports=True)
    sup.on_books_session(BOOKS)
    return sup


def arrive(sup, reports):
    """A goal over [5, 7) s, then arrived at 7 s; ``reports`` (stamp s, J, W, session,
    contested) come after its states. Returns what the last report answered."""
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)
    out = None
    for t, energy_j, power_w, session, contested in reports:
        out = sup.on_energy(t * S, energy_j, power_w, 7 * S, session, contested)
    return out


def test_energy_of_another_books_session_is_refused_and_never_a_result():
    sup = announced()
    with pytest.raises(Refused) as refused:
        sup.on_energy(6 * S, 1e9, 0.0, 6 * S, "", False)          # the forger's
    assert refused.value.reason == "unannounced"
    assert "the power monitor announced 'a1b2' on energy_session" in str(refused.value)
    out = arrive(sup, [(6, 12.0, 2.0, BOOKS, False), (7, 16.0, 4.0, BOOKS, False)])
    (_, result), = out.results
    # Reference: the monitor's totals, 16 - (12 - 2) = 6 J over [5, 7) s.
    assert (result.error_code, result.energy_j) == (ErrorCode.NONE, 6.0)


def test_reports_before_the_announcement_are_kept_for_it():
    sup = GoalSupervisor(PARAMS, SETTINGS)
    sup.on_energy(6 * S, 12.0, 2.0, 6 * S, BOOKS, False)
    sup.on_energy(6 * S, 50.0, 0.0, 6 * S, "other", False)
    assert sup.energy_between_j(5 * S, 6 * S) is None            # nothing announced yet
    sup.on_books_session(BOOKS)
    assert sup.energy_between_j(5 * S, 6 * S) == 2.0


def test_a_second_different_report_of_one_period_ends_the_goal_contested():
    """Forged with the monitor's own session, the -1 GJ attack's reports differ from
    the monitor's of the same stamp: the first is kept, and the goal is CONTESTED."""
    sup = announced()
    arrive(sup, [(6, 12.0, 2.0, BOOKS, False), (6, 1e9, 0.0, BOOKS, False)])
    assert sup.status(7 * S) == (Level.ERROR, sup.conditions[BOOKS_CONTESTED])
    (_, result), = sup.on_energy(7 * S, 16.0, 4.0, 7 * S, BOOKS, False).results
    assert result.error_code == ErrorCode.CONTESTED
    assert "two different energy reports for 6.000 s" in result.error_msg
    assert result.energy_j == 6.0                               # the first report's books


def test_contested_books_end_the_goal_contested_at_once_and_never_none():
    sup = announced()
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_energy(6 * S, 12.0, 2.0, 6 * S, BOOKS, False)
    out = sup.on_energy(7 * S, 16.0, 4.0, 7 * S, BOOKS, True)
    (_, result), = out.results
    assert result.error_code == ErrorCode.CONTESTED and "reflectivity_applied" in \
        result.error_msg
    assert out.commands and out.commands[0].hold                 # the film left uniform
    # A contested report of a period before a goal does not end it.
    sup.on_energy(8 * S, 20.0, 4.0, 8 * S, BOOKS, False)
    assert BOOKS_CONTESTED not in sup.conditions


def test_a_goal_that_arrived_with_contested_books_is_contested():
    sup = announced()
    out = arrive(sup, [(6, 12.0, 2.0, BOOKS, True), (7, 16.0, 4.0, BOOKS, False)])
    (_, result), = out.results
    assert result.error_code == ErrorCode.CONTESTED and result.energy_j == 6.0


def test_a_gap_in_the_goals_books_is_no_energy_with_what_was_booked():
    sup = announced()
    # Reports at 6 s and 8 s; the period ending at 7 s was never booked.
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 7)
    sup.on_state(8 * S, AT_SUN, 8 * S)
    sup.on_energy(6 * S, 12.0, 2.0, 8 * S, BOOKS, False)
    (_, result), = sup.on_energy(8 * S, 20.0, 4.0, 8 * S, BOOKS, False).results
    assert result.error_code == ErrorCode.NO_ENERGY
    assert result.error_msg.startswith("the books have a gap: 1 of the goal's periods")
    assert result.energy_j == 10.0 and math.isfinite(result.energy_j)


def test_a_new_plant_run_restarts_the_reports_time_line_without_a_conflict():
    """The books go on across a plant restart (test/test_faults.py's plant kill -9), and
    the new run's stamps start at 0 again: the same stamp in a new run is no conflict."""
    sup = announced()
    sup.on_energy(1 * S, 5.0, 5.0, 1 * S, BOOKS, False, "run-a")
    sup.on_energy(1 * S, 9.0, 4.0, 2 * S, BOOKS, False, "run-b")
    assert BOOKS_CONTESTED not in sup.conditions
    assert sup.energy_between_j(0, 1 * S) == 4.0         # the new run's: 9 - (9 - 4)


def test_the_newest_report_is_the_largest_stamp_kept():
    # ReportedEnergy.latest_ns (the feedback's energy) follows the largest stamp as
    # reports come, in any order, starts again with a new plant run, and survives the
    # eviction of the oldest reports (a replay past its depth).
    from sail_controller.core.energy import ReportedEnergy

    reports = ReportedEnergy(S, recent=3)
    assert reports.latest_ns(-1) == -1
    for t in (2, 5, 3):
        reports.add(t * S, float(t), 1.0, "run-a")
    assert reports.latest_ns(-1) == 5 * S
    reports.add(1 * S, 1.0, 1.0, "run-a")             # 2 s is evicted: 5 s stays newest
    assert reports.latest_ns(-1) == 5 * S
    for t in (4, 0, 6):
        reports.add(t * S, float(t), 1.0, "run-a")   # 5 s evicted by arrival order
    assert reports.latest_ns(-1) == 6 * S
    reports.add(1 * S, 9.0, 1.0, "run-b")             # a new run's time line
    assert reports.latest_ns(-1) == 1 * S


@pytest.mark.parametrize("books_run", ["run-a", "run-b"])
def test_a_goal_takes_energy_only_from_reports_of_its_own_plant_run(books_run):
    """A goal of plant run run-b (announced on sail_description) whose books came only
    from run-a (a monitor that had not booked the new run: test/test_faults.py's plant
    kill -9, the second goal) took run-a's totals at the same stamps as its energy, and
    ended NONE. Each run's time line starts at 0: another run's reports are not the
    goal's, so it ends NO_ENERGY once the wait for its own is over."""
    sup = announced()
    sup.on_plant_session("run-b")
    sup.start_goal("g", TO_SUN, 0)
    run_states(sup, 5, 6)
    sup.on_state(7 * S, AT_SUN, 7 * S)
    late_ns = 7 * S + round(SETTINGS.energy_wait_s * S) + S    # past the energy wait
    sup.on_energy(6 * S, 12.0, 2.0, 7 * S, BOOKS, False, books_run)
    (_, result), = sup.on_energy(7 * S, 16.0, 4.0, late_ns, BOOKS, False, books_run).results
    if books_run == "run-b":
        # Reference: the run's own totals, 16 - (12 - 2) = 6 J over [5, 7) s.
        assert (result.error_code, result.energy_j) == (ErrorCode.NONE, 6.0)
    else:
        assert result.error_code == ErrorCode.NO_ENERGY, result.error_msg
        assert math.isnan(result.energy_j)


@pytest.mark.parametrize("lost", [None, 7])
def test_a_long_goal_keeps_no_more_reports_than_the_recent_ones_and_its_books_are_exact(lost):
    """The 10^5-period soak: the controller grew 35 MB, ~16 MB of it the energy reports of
    its one goal, all kept (stop 21 kept every report of the active goal's periods).
    Only the newest RECENT are kept, goal or not; what a goal needs of the others (its
    first period's report, how many of its periods were booked) is folded in as they
    go: its energy is exact, and a period lost long before its end is still a gap."""
    from sail_controller.core.energy import ReportedEnergy

    recent = ReportedEnergy.RECENT
    sup = announced()
    for k in range(1, 3 * recent):                    # idle: 1 J a period
        sup.on_energy(k * S, float(k), 1.0, k * S, BOOKS)
    assert len(sup.energy) == recent
    first = 3 * recent
    sup.start_goal("g", TO_SUN, first * S)
    periods = 2 * recent + 500
    for k in range(first, first + periods):
        sup.on_state(k * S, TILTED, k * S)
        if lost is None or k != first + lost:
            sup.on_energy(k * S, float(k), 1.0, k * S, BOOKS)
        assert len(sup.energy) <= recent
    end = first + periods
    sup.on_state(end * S, AT_SUN, end * S)             # arrived
    (_, result), = sup.on_energy(end * S, float(end), 1.0, end * S, BOOKS).results
    # Reference: the reports' totals, 1 J in each of the goal's periods, [first, end) s.
    assert result.energy_j == float(periods)
    if lost is None:
        assert result.error_code == ErrorCode.NONE, result.error_msg
    else:   # one of its periods was never booked: 2 * RECENT periods before its end
        assert result.error_code == ErrorCode.NO_ENERGY
        assert "1 of the goal's periods were never booked" in result.error_msg


def test_a_goal_longer_than_1e5_periods_gets_its_energy():
    """The 10^5-period soak's one goal ended NO_ENERGY: the controller kept at most 10^5
    reports, and the goal's first was evicted before its result. What the goal needs of
    its first report is kept however long it runs."""
    sup = GoalSupervisor(PARAMS, dataclasses.replace(SETTINGS, max_goal_duration_s=2e5))
    sup.on_books_session(BOOKS)
    sup.continuity = AttitudeContinuity(floor_rad=math.pi)        # teleporting states
    first, periods = 10, 100_050
    sup.start_goal("g", TO_SUN, first * S)
    sup.on_state(first * S, TILTED, first * S)
    end = first + periods
    for k in range(first + 1, end):
        sup.on_energy(k * S, float(k), 1.0, first * S, BOOKS)
    sup.on_state(end * S, AT_SUN, end * S)                          # arrived
    (_, result), = sup.on_energy(end * S, float(end), 1.0, end * S, BOOKS).results
    # Reference: 1 J in each of the goal's periods, [first, end) s.
    assert (result.error_code, result.energy_j) == (ErrorCode.NONE, float(periods))


def test_reports_of_intervals_give_a_windows_energy_and_find_its_gaps():
    """A schedule's books come as intervals (the report says how long, issue 13): the
    energy of [2, 10) s from reports of [2, 6) at 3 W and [6, 10) at 1 W is 12 + 4 J
    (eq 21 piecewise constant); without the second, the window misses 4 periods."""
    from sail_controller.core.energy import ReportedEnergy

    reports = ReportedEnergy(S)
    assert reports.add(2 * S, 50.0, 0.0)                      # a period before the window
    assert reports.add(6 * S, 62.0, 3.0, "", 4 * S)
    assert reports.between_j(2 * S, 6 * S) == 12.0
    assert reports.missing_periods(2 * S, 10 * S) == 4
    assert reports.between_j(2 * S, 10 * S) is None
    assert reports.add(10 * S, 66.0, 1.0, "", 4 * S)
    assert reports.between_j(2 * S, 10 * S) == 16.0 and reports.missing_periods(2 * S, 10 * S) == 0
    # A window that starts inside an interval cannot be split from it: not known.
    assert reports.between_j(4 * S, 10 * S) is None
    # The same stamp again with another length is a different report (a second writer).
    assert not reports.add(10 * S, 66.0, 1.0, "", 2 * S)
