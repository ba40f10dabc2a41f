"""Property tests of the controller core (hypothesis, 1000 generated inputs each):
the Reorient goal validator and the energy books.

- A goal is either refused with INVALID_GOAL or INFEASIBLE and a message, or planned
  into a law whose target is a finite unit vector and whose sector angle lies in
  (0, 2 pi]; nothing else escapes.
- The books, fed any sequence of periods (in order, replayed, overlapping, with gaps,
  with bad numbers): the total never decreases, equals the oracle's sum of eq (21)
  over the periods booked (compensated summation: to 1e-12 relative), never books a
  period twice, and refuses bad numbers with ValueError.
Examples are derandomised, so CI is reproducible.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sail_controller.core.energy import EnergyLedger
from sail_controller.core.goals import Goal, plan
from sail_controller.core.reorient_action import ErrorCode, GoalError
from sail_core.observation import SailObservation
from sail_core.params import SailParameters

EXAMPLES = 1000
PROPERTY = settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
PARAMS = SailParameters()
START = SailObservation(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))
HOSTILE = [math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, -1e308, 5e-324]


def number(lo, hi):
    return st.one_of(*[st.floats(lo, hi)] * 8, st.sampled_from(HOSTILE),
                     st.floats(allow_nan=True, allow_infinity=True))


def test_goal_validator():
    outcomes = []

    @PROPERTY
    @given(target_type=st.integers(-1, 4), strategy=st.integers(-1, 3),
           sun=number(-1, 2), axis=st.tuples(number(-2, 2), number(-2, 2), number(-2, 2)),
           turn=number(-1, 4), sector=number(-1, 7),
           allowance=st.one_of(st.just(0.0), number(-10, 5000)))
    def goal_property(target_type, strategy, sun, axis, turn, sector, allowance):
        goal = Goal(target_type, strategy, sun, axis, turn, sector, allowance)
        try:
            law, sector_rad = plan(goal, START, PARAMS, 1.0)
        except GoalError as exc:
            assert exc.code in (ErrorCode.INVALID_GOAL, ErrorCode.INFEASIBLE)
            assert str(exc)
            outcomes.append(False)
            return
        outcomes.append(True)
        target = np.asarray(law.target_axis_inertial, float)
        assert np.all(np.isfinite(target)) and abs(np.linalg.norm(target) - 1.0) < 1e-9
        assert 0.0 < sector_rad <= 2.0 * math.pi
        assert math.isfinite(allowance) and allowance >= 0.0

    goal_property()
    assert len(outcomes) >= EXAMPLES and 0 < sum(outcomes) < len(outcomes)


def test_energy_books():
    sequences = []

    @PROPERTY
    @given(steps=st.lists(st.tuples(st.integers(-3, 3),                  # time offset, periods
                                    st.sampled_from([0.1, 0.1, 0.1, 0.05, 0.2]),
                                    number(0, 1000)), min_size=1, max_size=40))
    def books_property(steps):
        sequences.append(1)
        ledger = EnergyLedger(7.0)
        booked = {}                      # the oracle: start ns -> energy booked
        t_ns = 0
        last_total = 0.0
        for offset, period_s, area in steps:
            start = max(0, t_ns + offset * 100_000_000)
            before = ledger.integrated_to_ns
            try:
                outcome = ledger.add_period(start, period_s, area)
            except ValueError as exc:
                assert str(exc)
                bad_number = not (math.isfinite(area) and area >= 0.0)
                overflow = not math.isfinite(ledger.energy_j + 7.0 * area * period_s)
                assert bad_number or overflow or start < before
                continue
            end = start + round(period_s * 1e9)
            if outcome in ("duplicate", "conflict"):
                assert end <= before
                # A conflict: a booked period's start, reported again otherwise.
                assert (outcome == "conflict") == (
                    start in booked and booked[start] != 7.0 * area * period_s)
            else:
                assert start >= before and start not in booked
                booked[start] = 7.0 * area * period_s
                t_ns = end
            assert ledger.energy_j >= last_total       # never decreases
            last_total = ledger.energy_j
        assert math.isfinite(ledger.energy_j)
        oracle = math.fsum(booked.values())
        assert abs(ledger.energy_j - oracle) <= 1e-12 * max(oracle, 1.0)

    books_property()
    assert len(sequences) >= EXAMPLES


def test_reported_energy_folds_what_it_forgets_exactly():
    """A reader's reports (ReportedEnergy) kept at most ``recent`` deep, fed reports of
    a goal's window nearly in stamp order (swapped neighbours, lost ones, replays; no
    report later than ``recent`` newer ones: see the next test), answer as the oracle
    that keeps all of them: the window's energy (the end's total less the start's, eq
    21's constant power in the first period) and its lost periods."""
    from sail_controller.core.energy import ReportedEnergy

    period_ns = 100_000_000
    report = st.tuples(st.booleans(), st.booleans(), st.booleans())   # lost, swap, replay

    @PROPERTY
    @given(st.integers(1, 8), st.integers(0, 5), st.lists(report, min_size=1, max_size=60),
           st.integers(0, 20))
    def check(recent, start_k, flags, after):
        stamps = []
        for k, (lost, swap, replay) in enumerate(flags, start=1):
            if lost:
                continue
            stamps.append(k)
            if swap and len(stamps) > 1:
                stamps[-1], stamps[-2] = stamps[-2], stamps[-1]
            if replay:
                stamps.append(stamps[-1])
        end_k = len(flags)
        late = max((sum(1 for t in set(stamps[:i]) if t > k) for i, k in enumerate(stamps)),
                   default=0)
        recent = max(recent, late + 1)
        total = {k: 3.0 * k + 0.5 * k * k for k in range(end_k + after + 1)}   # J
        reports = ReportedEnergy(period_ns, recent=recent)
        start_ns, end_ns = start_k * period_ns, end_k * period_ns
        reports.watch({start_ns: None})
        for k in stamps + list(range(end_k + 1, end_k + after + 1)):
            if k == end_k + 1:
                reports.watch({start_ns: end_ns})                  # the goal ended
            power_w = (total[k] - total[k - 1]) / (period_ns / 1e9)
            assert reports.add(k * period_ns, total[k], power_w)
        if after == 0:
            reports.watch({start_ns: end_ns})
        booked = set(stamps)
        want_missing = sum(1 for k in range(start_k + 1, end_k + 1) if k not in booked)
        assert reports.missing_periods(start_ns, end_ns) == want_missing
        got = reports.between_j(start_ns, end_ns)
        if end_k <= start_k:
            assert got == 0.0
        elif start_k + 1 in booked and end_k in booked:
            assert got == pytest.approx(total[end_k] - total[start_k], rel=1e-12)
        else:
            assert got is None

    check()


def test_a_report_older_than_the_reports_kept_is_not_counted_again():
    """A replay of a report a reader no longer keeps (folded into a goal's window)
    would count its period twice and hide a lost one; the reader keeps no report
    stamped at or before one it has forgotten, so a period told that late stays lost."""
    from sail_controller.core.energy import ReportedEnergy

    S = 1_000_000_000
    reports = ReportedEnergy(S, recent=2)
    reports.watch({0: None})
    for k in (1, 2, 3, 5, 6, 7, 1, 4):   # 4 lost, then told after 5 is forgotten
        assert reports.add(k * S, float(k), 1.0)
    reports.watch({0: 7 * S})
    # Reference: periods 1, 2, 3, 5, 6 and 7 of (0, 7] booked once each (1 J a period);
    # 4 never in time.
    assert (reports.missing_periods(0, 7 * S), reports.between_j(0, 7 * S)) == (1, 7.0)
