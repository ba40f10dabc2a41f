"""Core tier: which /clock times a node believes, and how its own faults colour its
status, and which timer calls come on time (sail_core.health). No ROS."""

import pytest

from sail_core.health import (
    CLOCK_HANDOVER_NS,
    CONTESTED_JUMP_STEPS,
    RECENT_NS,
    ClockGuard,
    NodeHealth,
    TimerSlots,
)
from sail_core.refusals import Refused
from sail_core.status import Level

NS = 1_000_000_000


def never_asked():
    raise AssertionError("the writer count is asked only for a step back or a step longer "
                         "than any before")


def test_a_negative_or_malformed_clock_is_refused_and_moves_nothing():
    guard = ClockGuard()
    assert guard.check(5, 0, wall_ns=0, clock_writers=never_asked) == 5 * NS
    for sec, nanosec in ((-1, 0), (-2**31, 999_999_999), (6, NS), (6, 2**32 - 1)):
        with pytest.raises(Refused) as info:
            guard.check(sec, nanosec, wall_ns=1, clock_writers=never_asked)
        assert info.value.reason == "out_of_range"
    assert guard.time_ns == 5 * NS


def test_a_step_back_is_refused_while_another_writer_is_alive():
    guard = ClockGuard()
    guard.check(10, 0, wall_ns=0, clock_writers=never_asked)
    with pytest.raises(Refused) as info:
        guard.check(4, 0, wall_ns=NS, clock_writers=lambda: 2)
    assert info.value.reason == "stamp_past" and "2 nodes publish /clock" in str(info.value)
    # The same instant again (a lockstep plant waiting) and forward are believed: the
    # first step ahead asks (none was seen before), the next as long does not.
    assert guard.check(10, 0, wall_ns=2 * NS, clock_writers=never_asked) == 10 * NS
    assert guard.check(10, 100, wall_ns=2 * NS, clock_writers=lambda: 2) == 10 * NS + 100
    assert guard.check(10, 200, wall_ns=2 * NS, clock_writers=lambda: 1) == 10 * NS + 200
    assert guard.step_ns == 100
    assert guard.check(10, 300, wall_ns=2 * NS, clock_writers=never_asked) == 10 * NS + 300


def test_a_jump_ahead_is_believed_from_the_sole_writer_and_refused_while_contested():
    # The authority's step (0.5 s) learned while it alone publishes /clock.
    guard = ClockGuard()
    period = NS // 2
    for k in range(3):
        guard.check(k * period // NS, k * period % NS, wall_ns=k, clock_writers=lambda: 1)
    assert guard.step_ns == period
    # A forger joins and leaps 1000 s ahead: refused, and the authority's next step (one
    # period after the time believed) is believed without asking.
    with pytest.raises(Refused) as info:
        guard.check(1001, 0, wall_ns=3, clock_writers=lambda: 2)
    assert info.value.reason == "stamp_future" and "2 nodes publish /clock" in str(info.value)
    assert guard.time_ns == 2 * period
    assert guard.check(1, 500_000_000, wall_ns=4, clock_writers=never_asked) == 3 * period
    # Up to CONTESTED_JUMP_STEPS of its steps (a reader that fell behind) is believed.
    t = 3 * period + CONTESTED_JUMP_STEPS * period
    assert guard.check(t // NS, t % NS, wall_ns=5, clock_writers=lambda: 2) == t
    # The sole writer's jump ahead is the authority's: believed.
    assert guard.check(5000, 0, wall_ns=6, clock_writers=lambda: 1) == 5000 * NS
    # After the handover silence a jump is believed although two publish (this node was
    # stalled, or the authority restarted far on).
    assert guard.check(90000, 0, wall_ns=6 + CLOCK_HANDOVER_NS, clock_writers=lambda: 2) \
        == 90000 * NS


def test_a_step_back_of_the_sole_writer_or_after_the_handover_silence_is_believed():
    # A restarted plant: alone on /clock, its time starts again at once.
    guard = ClockGuard()
    guard.check(10, 0, wall_ns=0, clock_writers=never_asked)
    assert guard.check(0, 0, wall_ns=NS, clock_writers=lambda: 1) == 0
    # Its dead predecessor's endpoint still listed (the DDS lease): believed once the
    # clock has been silent for the handover time, not a nanosecond before.
    guard = ClockGuard()
    guard.check(10, 0, wall_ns=0, clock_writers=never_asked)
    with pytest.raises(Refused):
        guard.check(0, 0, wall_ns=CLOCK_HANDOVER_NS - 1, clock_writers=lambda: 2)
    assert guard.check(0, 0, wall_ns=CLOCK_HANDOVER_NS, clock_writers=lambda: 2) == 0


def test_refused_clocks_keep_the_silence_running():
    # A rogue that keeps sending old times does not count as the clock being heard.
    guard = ClockGuard()
    guard.check(10, 0, wall_ns=0, clock_writers=never_asked)
    for k in range(1, 10):
        with pytest.raises(Refused):
            guard.check(1, 0, wall_ns=k * CLOCK_HANDOVER_NS // 10, clock_writers=lambda: 2)
    guard.check(10, 0, wall_ns=CLOCK_HANDOVER_NS - 1, clock_writers=never_asked)
    with pytest.raises(Refused):
        guard.check(1, 0, wall_ns=CLOCK_HANDOVER_NS + 1, clock_writers=lambda: 2)


def test_a_callback_fault_is_an_error_for_a_while_and_counted_for_ever():
    health = NodeHealth()
    level, message, values = health.overlay(Level.OK, "ok", [("x", "1")], wall_ns=0)
    assert (level, message) == (Level.OK, "ok")
    assert dict(values)["callback_faults"] == "0" and dict(values)["x"] == "1"
    line = health.fault("subscription /energy", ZeroDivisionError("division by zero"), 5)
    assert "subscription /energy raised ZeroDivisionError: division by zero" in line
    level, message, values = health.overlay(Level.WARN, "refused", [], wall_ns=5 + RECENT_NS - 1)
    assert level == Level.ERROR and "subscription /energy" in message
    assert dict(values)["callback_faults"] == "1"
    level, message, values = health.overlay(Level.OK, "ok", [], wall_ns=5 + RECENT_NS)
    assert (level, message) == (Level.OK, "ok") and dict(values)["callback_faults"] == "1"


def test_a_refused_clock_is_a_warning_that_does_not_hide_an_error():
    health = NodeHealth()
    health.clock_refused(Refused("out_of_range", "clock.sec = -1: never negative"), 0)
    level, message, values = health.overlay(Level.OK, "ok", [], wall_ns=1)
    assert level == Level.WARN and "refused /clock: clock.sec = -1" in message
    assert dict(values)["clock_refused"] == "1"
    level, message, _ = health.overlay(Level.ERROR, "power over budget", [], wall_ns=1)
    assert (level, message) == (Level.ERROR, "power over budget")


def test_timer_slots_never_take_more_calls_than_periods_have_passed():
    """A periodic timer's n-th call is due n periods after its arming (TIMER_SLACK of a
    period early allowed): a call before that is early, whether it comes in a burst or
    before the first period ends; after a stall, a burst is taken up to the wall."""
    slots = TimerSlots(100, armed_ns=1000)
    assert not slots.take(1000) and not slots.take(1094)       # before the first period
    assert slots.take(1095)                                     # 5 % early still counts
    assert not slots.take(1150) and not slots.take(1194)       # a burst in period 1
    assert slots.take(1200)
    assert slots.take(1750)                                     # a late call (period 7)
    assert [slots.take(1751) for _ in range(6)] == [True] * 4 + [False] * 2   # up to 7
    assert not slots.take(1794) and slots.take(1795)
    slots.arm(5000)                                             # reset: periods move
    assert not slots.take(5050) and slots.take(5100)
    with pytest.raises(ValueError, match="period_ns"):
        TimerSlots(0, armed_ns=0)
