"""The power monitor's logic without ROS (runs under test/no_ros.py): the books of the
applied periods, plant runs, turn books from the action status, checkpoint and resume,
and the status level, with exact outputs. The DDS fault tests' branches
(test/test_faults.py) are marked "fault:".

This file is long because each rule of the books (supervision/power_monitor.py) has its
finding here, with the numbers that found it."""

import json
import math

import pytest

from sail_controller.supervision.announcement import READING_TICKS
from sail_controller.supervision.power_monitor import (
    HELD_PERIODS,
    RESYNC_PERIODS,
    Booking,
    PowerMonitor,
)
from sail_core.refusals import Refused
from sail_core.status import Level

S = 1_000_000_000                    # ns per s

MS_100 = 100_000_000                 # one 0.1 s period, ns
W_S = 7.0                            # the paper's switching power, W/m^2
AREA = math.pi / 2 * (25.0 ** 2 - 5.0 ** 2)      # a pi sector of the paper's film, m^2


FILM_M2 = math.pi * (25.0 ** 2 - 5.0 ** 2)          # the paper's whole film, m^2


def announced(monitor, *runs):
    """``monitor`` after the plant announced ``runs`` (a 0.1 s period, the paper's film)."""
    for run in runs or ("run-a",):
        assert monitor.on_description(run, 0.1, FILM_M2) == []
    return monitor


def resumed(monitor):
    """A new monitor process resumed from ``monitor``'s checkpoint, its run announced."""
    again = PowerMonitor(monitor.ledger.w_s, monitor.power_budget_w)
    again.resume(json.loads(json.dumps(monitor.checkpoint_payload())), "books.json")
    again.warn_ns = monitor.warn_ns
    for session in monitor.sessions.values():
        again.on_description(session.run_id, session.period_ns / S, session.film_area_m2)
    return again


def book_held(monitor, held):
    """Book a released held entry as the node does (its last field: came while contested)."""
    *period, came_contested = held
    return monitor.on_applied(*period, came_contested=came_contested)


def book(monitor, first, last, run="run-a", area=AREA):
    """Periods first .. last (0.1 s each) of plant run ``run``; their outcomes."""
    if run not in monitor.sessions:
        announced(monitor, run)
    return [monitor.on_applied(k * MS_100, 0.1, area, run).outcome
            for k in range(first, last + 1)]


def test_periods_are_booked_once_and_a_gap_is_booked_around_and_reported():
    monitor = PowerMonitor(W_S, 10000.0)
    assert book(monitor, 0, 9) == ["booked"] * 10
    # Reference: eq (21) over 1 s: 7 W/m^2 * 1885 m^2 * 1 s.
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 1.0, rel=1e-15)
    assert monitor.on_applied(5 * MS_100, 0.1, AREA, "run-a") == Booking("duplicate")
    # Within one process a period of the run must start where the last one ended ...
    skipped = monitor.on_applied(15 * MS_100, 0.1, AREA, "run-a")
    assert skipped == Booking("refused", warning=(
        "refused applied-command report: header.stamp = 1.500000000 s: the plant run's "
        "last period ended at 1.000000000 s"))
    assert monitor.refusals.by_reason["not_contiguous"] == 1
    # ... the first after a restart (history lost while the monitor was down) may not.
    monitor = resumed(monitor)
    got = monitor.on_applied(15 * MS_100, 0.1, AREA, "run-a")
    assert got == Booking("gap", errors=[
        "the books have a gap: no applied-command report before 1.500 s; 0.500 s of "
        "simulated time unreported in all"])
    assert got.report_due and monitor.status() == (Level.ERROR, "books have a gap of 0.500 s")


def test_a_period_that_straddles_the_books_is_refused_and_counted():
    monitor = PowerMonitor(W_S, 10000.0)
    book(monitor, 0, 2)
    monitor.dirty = False
    got = monitor.on_applied(2 * MS_100 + 50_000_000, 0.1, AREA, "run-a")
    message = ("refused applied-command report: period [250000000, 350000000) ns straddles "
               "the end of the books at 300000000 ns")
    assert got == Booking("refused", warning=message) and not got.report_due
    assert monitor.refusals.by_reason["out_of_range"] == 1 and not monitor.dirty
    assert monitor.status() == (Level.WARN, message)


def test_fault_a_restarted_plant_starts_a_new_time_line_and_the_totals_go_on():
    monitor = PowerMonitor(W_S, 10000.0)
    book(monitor, 0, 9, "run-a")
    before = monitor.ledger.energy_j
    announced(monitor, "run-b")
    first = monitor.on_applied(0, 0.1, AREA, "run-b")
    assert first == Booking("booked", errors=[
        f"a new plant simulation (run-b): the plant restarted; the books go on from "
        f"{before:.9g} J"])
    book(monitor, 1, 9, "run-b")
    # Reference: two runs of 1 s each at the same power, one after the other.
    assert monitor.ledger.energy_j == pytest.approx(2.0 * W_S * AREA, rel=1e-15)
    assert (monitor.ledger.plant_runs, monitor.ledger.gap_s) == (2, 0.0)


def test_the_action_status_opens_and_closes_the_turn_books():
    monitor = PowerMonitor(W_S, 10000.0)
    book(monitor, 0, 7)
    # The status of the goal stamped at period 5 heard late, after period 7 was booked
    # (a loaded machine): its turn's books open at its stamp all the same.
    monitor.on_status([(1 * MS_100, b"old"), (5 * MS_100, b"new")])   # the newest goal's
    assert monitor.turn_goal == b"new" and monitor.ledger.turn_start_ns == 5 * MS_100
    book(monitor, 8, 9)
    monitor.on_status([(5 * MS_100, b"new")])               # the same goal: the turn goes on
    book(monitor, 10, 14)
    monitor.on_status([])                                   # no goal left: the turn closes
    book(monitor, 15, 19)
    # Reference: the turn's books hold periods 5 .. 14 only: 1 s at 7 W/m^2 * AREA.
    assert monitor.ledger.turn_energy_j == pytest.approx(W_S * AREA * 1.0, rel=1e-15)
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 2.0, rel=1e-15)
    assert not monitor.ledger.turn_active


def test_fault_a_killed_monitor_resumes_from_its_checkpoint_and_loses_nothing():
    clean = PowerMonitor(W_S, 10000.0)
    clean.on_status([(1, b"goal")])
    book(clean, 0, 199)
    crashed = PowerMonitor(W_S, 10000.0)
    crashed.on_status([(1, b"goal")])
    book(crashed, 0, 139)
    saved = json.loads(json.dumps(crashed.checkpoint_payload()))     # the last checkpoint
    book(crashed, 140, 150)                  # booked, then kill -9 before the next one
    restarted = PowerMonitor(W_S, 10000.0)
    restarted.resume(saved, "/tmp/books.json")
    assert restarted.resumed_from == (f"resumed from checkpoint /tmp/books.json: "
                                      f"{saved_energy(saved):.9g} J booked up to 14.000 s")
    # The plant's transient-local history: the last 100 periods, then the run goes on.
    outcomes = book(restarted, 100, 199)
    assert outcomes == ["duplicate"] * 40 + ["booked"] * 60
    # Conservation: the same periods in the same order, so the same bits as the clean books.
    assert restarted.ledger.energy_j == clean.ledger.energy_j
    assert restarted.ledger.turn_energy_j == clean.ledger.turn_energy_j
    assert (restarted.ledger.gap_s, restarted.ledger.duplicates) == (0.0, 40)
    assert restarted.turn_goal == b"goal" and restarted.status() == (Level.OK, "ok")


def saved_energy(payload):
    total, carry = payload["ledger"]["total"]
    return total + carry


def test_a_checkpoint_that_does_not_fit_is_refused_naming_the_file():
    monitor = PowerMonitor(W_S, 10000.0)
    book(monitor, 0, 3)
    payload = monitor.checkpoint_payload()
    with pytest.raises(ValueError, match="booked at switching_power_w_m2 = 7.0 W/m\\^2, not "
                                         "the 8.0 W/m\\^2 configured"):
        PowerMonitor(8.0, 10000.0).resume(payload, "books.json")
    with pytest.raises(ValueError, match="turn_goal = 'xyz'"):
        PowerMonitor(W_S, 10000.0).resume(payload | {"turn_goal": "xyz"}, "books.json")
    with pytest.raises(ValueError, match="energy checkpoint is invalid"):
        PowerMonitor(W_S, 10000.0).resume({"ledger": {}}, "books.json")


def test_status_levels_and_when_diagnostics_are_due():
    monitor = PowerMonitor(W_S, power_budget_w=1000.0, diagnostics_every=10)
    assert monitor.status() == (Level.OK, "ok")
    monitor.refuse(Refused("frame", "header.frame_id = 'body': must be one of 'despun'"))
    assert monitor.status()[0] == Level.WARN
    book(monitor, 0, 0, area=1000.0)                  # 7 kW over a 1 kW budget
    assert monitor.status() == (Level.ERROR, "power over budget")
    # An event (a refusal) always; a periodic report when the level changed or every
    # diagnostics_every booked periods.
    assert monitor.diagnostics_due(Level.ERROR, Level.ERROR, periodic=False)
    assert monitor.diagnostics_due(Level.ERROR, Level.OK, periodic=True)
    assert not monitor.diagnostics_due(Level.ERROR, Level.ERROR, periodic=True)
    book(monitor, 1, 9, area=1000.0)
    assert monitor.diagnostics_due(Level.ERROR, Level.ERROR, periodic=True)
    values = dict(monitor.key_values())
    assert (values["periods_booked"], values["refused_total"], values["resumed"]) == \
        (10, "1", "no")


def test_the_books_are_dirty_until_checkpointed():
    monitor = PowerMonitor(W_S, 10000.0)
    assert not monitor.dirty
    book(monitor, 0, 0)
    assert monitor.dirty
    monitor.dirty = False
    book(monitor, 0, 0)                               # a duplicate changes nothing
    assert not monitor.dirty
    monitor.on_status([(1, b"g")])
    assert monitor.dirty


def test_a_gap_is_an_error_while_its_turn_runs_or_while_recent_then_ok():
    monitor = PowerMonitor(7.0, 10000.0)
    monitor.warn_ns = 10 * S
    monitor.on_description("run", 0.5, FILM_M2)
    monitor.on_status([(0, b"goal")])                       # a turn opens
    monitor.on_applied(0, 0.5, 1.0, "run", wall_ns=0)
    monitor = resumed(monitor)                              # down over [0.5, 1) s
    monitor.on_applied(1 * S, 0.5, 1.0, "run", wall_ns=0)
    assert monitor.status(wall_ns=100 * S) == (Level.ERROR,
                                               "the turn's books have a gap of 0.500 s")
    monitor.on_status([])                                   # the turn ends
    assert monitor.status(wall_ns=5 * S)[0] == Level.ERROR  # a recent gap
    # Later: OK, the counters keep the history.
    assert monitor.status(wall_ns=10 * S) == (Level.OK, "ok")
    assert dict(monitor.key_values())["gap_s"] == "0.5"


def test_fault_a_checkpoint_that_cannot_be_written_is_an_error_until_written_again():
    monitor = PowerMonitor(W_S, 10000.0)
    book(monitor, 0, 9)
    line = monitor.checkpoint_failed("/ro/books.json: Read-only file system")
    assert line == ("cannot write the checkpoint /ro/books.json: Read-only file system; the "
                    f"books go on in memory ({W_S * AREA:.9g} J) and the write is retried")
    assert monitor.status() == (Level.ERROR, "cannot write the checkpoint /ro/books.json: "
                                "Read-only file system")
    # The books go on in memory, still dirty (the write is retried).
    assert book(monitor, 10, 19) == ["booked"] * 10 and monitor.dirty
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 2.0, rel=1e-15)
    assert dict(monitor.key_values())["checkpoint_failures"] == 1
    monitor.checkpoint_written()
    assert monitor.status() == (Level.OK, "ok") and not monitor.dirty


# -- intervals of a schedule (issue 13) --------------------------------------------------
def test_an_interval_of_periods_books_what_its_periods_would_to_rounding():
    """A schedule's periods of one pattern, reported as one interval of 40 periods (the
    mean area), book eq (21) as the 40 periods one by one do (reference: the periods'
    own sum, to 1e-15)."""
    areas = [AREA * (1.0 + 1e-3 * math.sin(k)) for k in range(40)]
    one_by_one = announced(PowerMonitor(W_S, 1e9))
    for k, area in enumerate(areas):
        assert one_by_one.on_applied(k * MS_100, 0.1, area, "run-a").outcome == "booked"
    interval = announced(PowerMonitor(W_S, 1e9))
    assert interval.on_applied(0, 4.0, sum(areas) / 40, "run-a").outcome == "booked"
    assert interval.ledger.integrated_to_ns == one_by_one.ledger.integrated_to_ns == 40 * MS_100
    assert interval.ledger.energy_j == pytest.approx(one_by_one.ledger.energy_j, rel=1e-15)
    # The next period follows the interval; one that overlaps it is no second booking.
    assert interval.on_applied(40 * MS_100, 0.1, AREA, "run-a").outcome == "booked"
    assert interval.on_applied(10 * MS_100, 0.1, AREA, "run-a").outcome == "duplicate"


@pytest.mark.parametrize("period_s", [0.15, 100.1])
def test_an_interval_off_the_period_grid_or_longer_than_1000_periods_is_refused(period_s):
    monitor = announced(PowerMonitor(W_S, 1e9))
    got = monitor.on_applied(0, period_s, AREA, "run-a")
    assert got.outcome == "refused" and "not 1 to 1000 of the plant's control periods" \
        in got.warning
    assert monitor.ledger.energy_j == 0.0 and monitor.ledger.integrated_to_ns == 0


# -- the books believe only the plant (issue 15) ---------------------------------------
def test_a_period_longer_than_the_control_period_or_past_the_film_is_refused():
    """Finding 1 (7 TJ from one report of 1000 s x 1e9 m^2), without ROS."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 0)
    before = monitor.ledger.energy_j
    for period_s, area_m2, why in (
            (1000.0, AREA, "period_s = 1000.0 s: not 1 to 1000 of the plant's control "
                           "periods of 0.1 s"),
            (0.1, 1e9, f"switched_area_m2 = 1000000000.0 m^2: the film's area is "
                       f"{FILM_M2!r} m^2")):
        got = monitor.on_applied(MS_100, period_s, area_m2, "run-a")
        assert got == Booking("refused", warning=f"refused applied-command report: {why}")
    assert monitor.refusals.by_reason["implausible"] == 2
    assert monitor.ledger.energy_j == before
    # The whole film switched is the plant's to report (eq (21) at A = pi (R_f^2 - R_h^2)).
    assert monitor.on_applied(MS_100, 0.1, FILM_M2, "run-a").outcome == "booked"
    assert monitor.ledger.energy_j == pytest.approx(before + W_S * FILM_M2 * 0.1, rel=1e-15)


def test_a_period_stamped_ahead_erases_nothing():
    """Finding 2, without ROS: an area-0 period stamped ahead of the plant is refused,
    so the plant's own reports of those periods are booked, not 'duplicates'."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 4)
    forged = [monitor.on_applied(k * MS_100, 0.1, 0.0, "run-a").outcome for k in (8, 9)]
    assert forged == ["refused", "refused"]
    assert book(monitor, 5, 9) == ["booked"] * 5
    # Reference: eq (21) over the plant's ten periods of 0.1 s.
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 1.0, rel=1e-15)
    assert (monitor.ledger.gap_s, monitor.refusals.by_reason["not_contiguous"]) == (0.0, 2)


def test_a_forged_report_of_the_next_period_is_a_conflict_said_loudly():
    """Finding 2's race (the project's CI on 50b03ba: 42 % of a turn's energy gone): a
    forger that lags three periods sends its area-0 'ahead' reports for exactly the
    periods the monitor books next. Booked first, they made the plant's own reports of
    those periods silent duplicates. The books cannot tell which report is the plant's,
    but a second report of a booked period that says otherwise is now refused as
    ``conflicting``: counted, and an ERROR on /diagnostics."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 4)
    assert monitor.on_applied(5 * MS_100, 0.1, 0.0, "run-a", wall_ns=S).outcome == "booked"
    plant = monitor.on_applied(5 * MS_100, 0.1, AREA, "run-a", wall_ns=S)
    assert plant.outcome == "refused" and "booked already" in plant.warning
    assert monitor.refusals.by_reason["conflicting"] == 1
    assert monitor.ledger.conflicts == 1
    level, line = monitor.status(wall_ns=S)
    assert level == Level.ERROR and "0.500000000 s differ" in line
    # No later report is marked for it: the next may be another goal's.
    assert not monitor.on_applied(6 * MS_100, 0.1, AREA, "run-a", wall_ns=S).contested
    # Reference: eq (21) over the plant's periods 0-4 and 6 (period 5 is the forger's 0).
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 0.6, rel=1e-15)
    # A replay that says the same is a duplicate, never a conflict (the kill -9 contract).
    assert book(monitor, 0, 4) == ["duplicate"] * 5
    assert monitor.ledger.conflicts == 1
    # Conflicts are in the checkpoint.
    assert resumed(monitor).ledger.conflicts == 1


def test_only_the_period_that_continues_the_books_passes_a_lagging_clock():
    """The plant kill -9 test in the project's CI: the restarted plant's old /clock
    endpoint lingered, the monitor's clock lagged its reports, and the one report that
    continued the books was refused as from the future: every later one was then not
    contiguous, and the goal NO_ENERGY. The node skips the stamp window for exactly the
    period where the books end (of the run it books), nothing else."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    assert not monitor.continues_books(0, "run-a")        # before the first booking
    book(monitor, 0, 4)
    assert monitor.continues_books(5 * MS_100, "run-a")
    assert not monitor.continues_books(6 * MS_100, "run-a")      # a gap: the window holds
    assert not monitor.continues_books(4 * MS_100, "run-a")      # a replay
    assert not monitor.continues_books(5 * MS_100, "run-b")      # another run


def test_periods_of_an_unannounced_run_are_held_until_it_is_announced():
    monitor = PowerMonitor(W_S, 10000.0)
    assert [monitor.on_applied(k * MS_100, 0.1, AREA, "run-a").outcome
            for k in range(3)] == ["held"] * 3
    level, message = monitor.status()
    assert level == Level.WARN and message.startswith("holding 3 applied periods of plant "
                                                      "run run-a: not announced")
    assert monitor.ledger.periods == 0 and dict(monitor.key_values())["periods_held"] == 3
    released = monitor.on_description("run-a", 0.1, FILM_M2)
    assert released == [(k * MS_100, 0.1, AREA, "run-a", False) for k in range(3)]
    assert [book_held(monitor, r).outcome for r in released] == ["booked"] * 3
    assert monitor.status() == (Level.OK, "ok") and not monitor.held


def test_a_run_never_announced_is_held_to_a_bound_then_refused():
    monitor = PowerMonitor(W_S, 10000.0)
    monitor.held = [(k, 0.1, 0.0, "forged", False) for k in range(HELD_PERIODS)]
    got = monitor.on_applied(0, 0.1, AREA, "forged-2")
    assert got.outcome == "refused" and monitor.refusals.by_reason["unannounced"] == 1
    assert len(monitor.held) == HELD_PERIODS


def test_a_new_plant_run_is_booked_only_once_announced_and_the_old_one_is_then_refused():
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 9, "run-a")
    assert monitor.on_applied(0, 0.1, AREA, "run-b").outcome == "held"
    assert monitor.ledger.plant_run_id == "run-a"          # a forger cannot restart the books
    released = monitor.on_description("run-b", 0.1, FILM_M2)
    assert [book_held(monitor, r).outcome for r in released] == ["booked"]
    late = monitor.on_applied(10 * MS_100, 0.1, AREA, "run-a")
    assert late.outcome == "refused" and "not the plant's present run" in late.warning
    assert (monitor.ledger.plant_runs, monitor.ledger.plant_run_id) == (2, "run-b")


def test_a_resumed_monitor_replays_the_plant_history_exactly():
    """The kill -9 contract (test/test_faults.py): the restarted monitor skips what its
    checkpoint holds and books the rest, contiguous, with no gap."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 4)
    again = resumed(monitor)
    assert book(again, 0, 9) == ["duplicate"] * 5 + ["booked"] * 5
    assert again.ledger.energy_j == pytest.approx(W_S * AREA * 1.0, rel=1e-15)
    assert again.ledger.gap_s == 0.0 and again.books_session == monitor.books_session


def test_a_second_writer_contests_the_books_until_it_leaves():
    monitor = announced(PowerMonitor(W_S, 10000.0))
    topic = "/reflectivity_applied"
    assert monitor.on_writers({topic: ["/plant"], "/sail_description": ["/plant"]}) is None
    line = monitor.on_writers({topic: ["/plant", "/forger"], "/sail_description": ["/plant"]})
    assert line == ("books contested: 2 writers on /reflectivity_applied: /forger, /plant "
                    "(one owner: the plant)")
    assert monitor.status() == (Level.ERROR, line)
    assert book(monitor, 0, 0) == ["booked"]
    assert monitor.on_applied(MS_100, 0.1, AREA, "run-a").contested
    # A restarted plant's old endpoint has its name: one owner.
    assert monitor.on_writers({topic: ["/plant", "/plant"]}) is None
    assert monitor.status() == (Level.OK, "ok")
    # A contest in which no report came (the plant idle between goals) leaves the books
    # as they were: the next report is not contested (a goal after it is not CONTESTED).
    monitor.on_writers({topic: ["/plant", "/forger"]})
    monitor.on_writers({topic: ["/plant"]})
    assert not monitor.on_applied(2 * MS_100, 0.1, AREA, "run-a").contested
    # A refused report changed nothing, nor does one held while contested until its run
    # is announced: then its booking is contested.
    monitor.on_writers({topic: ["/plant", "/forger"]})
    assert monitor.on_applied(9 * MS_100, 0.1, AREA, "run-a").outcome == "refused"
    assert monitor.on_applied(0, 0.1, AREA, "run-b").outcome == "held"
    monitor.on_writers({topic: ["/plant"]})
    assert not monitor.on_applied(3 * MS_100, 0.1, AREA, "run-a").contested
    released = monitor.on_description("run-b", 0.1, 1e4)
    assert [book_held(monitor, h).contested for h in released] == [True]


def test_a_new_run_announced_while_the_books_are_contested_is_not_believed():
    # The raw-CDR fuzz (test/test_fuzz_cdr.py) mutated the plant's description into one
    # of another run: believed, it made the plant's own periods those of an older run,
    # refused, and the books stopped (the goal after the fuzz ended NO_ENERGY).
    monitor = announced(PowerMonitor(W_S, 10000.0))
    monitor.on_writers({"/sail_description": ["/fuzzer", "/plant"]})
    with pytest.raises(Refused) as refused:
        monitor.on_description("run-forged", 0.1, 1e4)
    assert refused.value.reason == "unannounced" and "contested" in str(refused.value)
    monitor.on_description("run-a", 0.1, 1e4)         # the plant's own again: no change
    monitor.on_writers({"/sail_description": ["/plant"]})
    assert book(monitor, 0, 0) == ["booked"]


def test_a_plant_announced_during_a_contest_is_read_again_once_it_is_over():
    """test_hostile_bounds under load: the probe's writer on sail_description was
    discovered before the plant's first description came, which was refused as
    'announced while contested' and never heard again (latched, once): the plant's run
    was locked out of the books, every period held, the goal NO_ENERGY. Once one writer
    is left the node reads the latched topic again."""
    monitor = PowerMonitor(W_S, 10000.0)
    monitor.on_writers({"/sail_description": ["/fault_probe", "/plant"]})
    with pytest.raises(Refused):
        monitor.on_description("run-a", 0.1, FILM_M2)
    assert monitor.on_applied(0, 0.1, AREA, "run-a").outcome == "held"
    assert not monitor.reread_due                     # contested still
    monitor.on_writers({"/sail_description": ["/plant"]})
    assert monitor.reread_due
    monitor.announcement.reread()
    assert not monitor.reread_due
    # The latched description, read again, is believed and the held period is booked.
    released = monitor.on_description("run-a", 0.1, FILM_M2)
    assert [book_held(monitor, h).outcome for h in released] == ["booked"]
    assert dict(monitor.key_values())["plant_announced"] == "run-a"


def test_an_announcement_alone_does_not_stop_the_plants_books():
    # A mutated description of another run, believed before discovery named its writer
    # (the raw-CDR fuzz), made the plant's own periods "an older run's" and stopped the
    # books (the goal after the fuzz ended NO_ENERGY). The books follow a newer run only
    # once its periods come (a real restart sends them from t = 0).
    monitor = announced(PowerMonitor(W_S, 10000.0))
    assert book(monitor, 0, 1) == ["booked", "booked"]
    monitor.on_description("run-forged", 0.1, 1e4)
    assert book(monitor, 2, 3) == ["booked", "booked"]             # run-a goes on
    assert monitor.on_applied(0, 0.1, AREA, "run-forged").outcome in ("booked", "gap")
    assert monitor.on_applied(4 * MS_100, 0.1, AREA, "run-a").outcome == "refused"


def test_an_announcement_beside_a_writer_not_yet_named_is_read_again_once_it_is_named():
    """Discovery shows a writer's endpoint before its node's name: the books' contest
    does not count it (a restarted plant is not a second owner for that moment), and a
    forged run announced from it was believed. The announcement is refused while an
    unnamed writer is beside the plant's, and read again a second later."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    writers = ["/sail/plant", "_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_"]
    monitor.on_writers({"/sail_description": ["/sail/plant"]})   # named: one writer
    with pytest.raises(Refused) as refused:
        monitor.on_description("run-b", 0.1, FILM_M2, writers)
    assert refused.value.reason == "unannounced"
    assert dict(monitor.key_values())["plant_announced"] == "run-a"
    assert monitor.reread_due
    monitor.announcement.reread()
    assert monitor.on_description("run-b", 0.1, FILM_M2, []) == []
    assert dict(monitor.key_values())["plant_announced"] == "run-b"


def test_a_forged_announcement_read_again_beside_the_plants_is_not_believed():
    """A fresh-clone CI under load (test_hostile_bounds' forged description): the forged
    run 'f00dfeed' was refused while its writer was on the topic, the topic was read again
    once discovery showed one writer, and the new subscription, still matched to the
    forger's departing endpoint, delivered the plant's sample and then the forger's. With
    one writer counted, the forged run was believed, and the plant's next goal ended
    NO_ENERGY. An announcement that differs from one already read in that reading is
    refused too, and the topic read again: then the plant's alone is believed; a later
    one (a restarted plant's, a reading over) is judged alone, as before any contest."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    writers = ["/forger", "/sail/plant"]
    with pytest.raises(Refused):
        monitor.on_description("f00dfeed", 0.1, FILM_M2, writers)
    assert monitor.reread_due                              # the forger left discovery
    monitor.announcement.reread()
    assert monitor.on_description("run-a", 0.1, FILM_M2, []) == []
    with pytest.raises(Refused) as refused:
        monitor.on_description("f00dfeed", 0.1, FILM_M2, [])
    assert refused.value.reason == "unannounced" and "one reading" in str(refused.value)
    assert dict(monitor.key_values())["plant_announced"] == "run-a"
    assert monitor.reread_due
    monitor.announcement.reread()
    assert monitor.on_description("run-a", 0.1, FILM_M2, []) == []
    assert [monitor.reread_due for _ in range(READING_TICKS)] == [False] * READING_TICKS
    assert monitor.on_description("run-b", 0.1, FILM_M2, []) == []       # the reading is over
    assert dict(monitor.key_values())["plant_announced"] == "run-b"


@pytest.mark.parametrize("seen", ["in_a_sample", "by_discovery_alone"])
def test_a_forged_announcement_queued_before_its_writer_left_is_not_believed(seen):
    """A fresh-clone CI (ci50, test_fuzz_cdr.py's first test): the power monitor took the
    fuzzer's mutated description of run 'f00dfeed' after the fuzzer's writer had left
    (the sample still in the subscription's queue, one writer counted), released the
    fuzzer's held reports of that run (7.4e-314 J) and then refused the plant's own as
    "not the plant's present run": the next goal ended NO_ENERGY. A subscription that saw
    a contest (in a sample's check, or by the node's periodic look at discovery alone)
    believes no changed announcement until the topic is read again; the plant's
    periods go on being booked throughout."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    assert book(monitor, 0, 1) == ["booked", "booked"]
    both = ["/fuzzer", "/sail/plant"]
    monitor.on_writers({"/reflectivity_applied": both, "/sail_description": both},
                       announced_on="/sail_description")
    assert monitor.on_applied(0, 0.1, AREA, "f00dfeed").outcome == "held"
    if seen == "in_a_sample":
        with pytest.raises(Refused):
            monitor.on_description("f00dfeed", 0.1, FILM_M2, both)
    monitor.on_writers({"/reflectivity_applied": ["/sail/plant"],
                        "/sail_description": ["/sail/plant"]},
                       announced_on="/sail_description")        # the fuzzer left
    with pytest.raises(Refused) as refused:                     # its sample, still queued
        monitor.on_description("f00dfeed", 0.1, FILM_M2, [])
    assert refused.value.reason == "unannounced" and "read again" in str(refused.value)
    assert dict(monitor.key_values())["plant_announced"] == "run-a"
    assert book(monitor, 2, 3) == ["booked", "booked"]          # the plant's books go on
    assert monitor.reread_due
    monitor.announcement.reread()
    assert monitor.on_description("run-a", 0.1, FILM_M2, []) == []
    assert book(monitor, 4, 4) == ["booked"]
    assert dict(monitor.key_values())["periods_held"] == 1      # the forged run's, unbooked


def test_an_older_runs_announcement_during_a_contest_is_not_believed():
    """A plant restarted (run-a, then run-b), and a neighbour replays run-a's description
    while it writes the topic: the monitor believed it (a run it knew was no "change"),
    and its present run went back to run-a. Any run but the present one is a change,
    refused while the topic is contested."""
    monitor = announced(PowerMonitor(W_S, 10000.0), "run-a", "run-b")
    with pytest.raises(Refused) as refused:
        monitor.on_description("run-a", 0.1, FILM_M2, ["/replayer", "/sail/plant"])
    assert refused.value.reason == "unannounced"
    assert dict(monitor.key_values())["plant_announced"] == "run-b"


def test_after_a_lost_period_the_books_go_on_once_enough_contiguous_periods_follow():
    """A real period lost (a monitor stalled past the plant's 5000 kept periods): on
    main every later period was refused not_contiguous until the monitor restarted, and
    every goal after ended NO_ENERGY. Once RESYNC_PERIODS contiguous periods of the run
    follow, the books go on from the first of them: the time between is a gap (ERROR)."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    assert book(monitor, 0, 4) == ["booked"] * 5
    k = RESYNC_PERIODS
    # Periods 5 and 6 lost; 7 .. 7 + k - 2 are refused, the k-th books them all.
    assert book(monitor, 7, 7 + k - 2) == ["refused"] * (k - 1)
    got = monitor.on_applied((7 + k - 1) * MS_100, 0.1, AREA, "run-a")
    assert got.outcome == "gap" and got.report_due
    assert got.errors[0].startswith(f"{k} contiguous periods of plant run 'run-a' from "
                                    "0.700 s, 0.200 s past the end of the books")
    assert book(monitor, 7 + k, 7 + k) == ["booked"]
    # Reference: eq (21) over every period the plant reported, 5 + k + 1 of 0.1 s.
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 0.1 * (5 + k + 1),
                                                    rel=1e-14)
    assert monitor.ledger.gap_s == pytest.approx(0.2, abs=1e-12)
    assert monitor.status()[0] == Level.ERROR


def test_periods_ahead_that_the_plants_next_one_follows_are_not_a_loss():
    """Fewer than RESYNC_PERIODS contiguous periods ahead, then the plant's next: the
    books go on from their own end, the ones ahead stay refused (a forger's, or the
    plant's own history arriving out of order)."""
    monitor = announced(PowerMonitor(W_S, 10000.0))
    book(monitor, 0, 4)
    ahead = RESYNC_PERIODS - 1
    assert book(monitor, 8, 8 + ahead - 1) == ["refused"] * ahead
    assert book(monitor, 5, 5) == ["booked"]
    # The chain was dropped: one more ahead does not book it.
    assert book(monitor, 8 + ahead, 8 + ahead) == ["refused"]
    assert monitor.ledger.gap_s == 0.0
    assert monitor.ledger.energy_j == pytest.approx(W_S * AREA * 0.6, rel=1e-14)
