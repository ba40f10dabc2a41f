"""The plant's command arbiter without ROS (test/no_ros.py runs this file where rclpy and
the message packages cannot be imported).

Each test mirrors a DDS fault test of test/test_faults.py (hostile commands, a second
publisher, the watchdog's hold and resume, a lossy link under each hold policy) or a
branch of the plant's rules, and asserts the exact periods and patterns. The reference
is the rule as the plant node documents it; times are in simulated ns.
"""

import math

import pytest

from sail_core.pattern import ReflectivityPattern
from sail_core.refusals import REASONS, Refused
from sail_core.status import Level
from sail_dynamics.supervision.command_arbiter import CommandArbiter

S = 10**9                                   # ns per s
PERIOD = S // 2                             # the fault tests' 0.5 s periods
SAFE = ReflectivityPattern.uniform(0.8)
TURN = ReflectivityPattern(0.0, math.pi, 0.0, 0.9)     # the fault probe's command
PROBE, ROGUE = "/fault_probe", "/rogue"
TOPIC = "/reflectivity_cmd"


class Plant:
    """The node's loop around an arbiter: simulated time and the applied periods."""

    def __init__(self, **kw):
        args = dict(mode="lockstep", control_period_ns=PERIOD, safe_pattern=SAFE,
                    command_timeout_ns=S)
        args.update(kw)
        self.arbiter = CommandArbiter(**args)
        self.now = 0
        self.applied = []                   # (start_ns, pattern, source)
        self.log = []
        self.publishers = [PROBE]

    def advance(self):
        # The node asks discovery for the command topic's writers before each period.
        self.log += [n.text for n in self.arbiter.writers(TOPIC, self.publishers)]
        period = self.arbiter.period(self.now)
        self.log += [n.text for n in period.notices]
        self.applied.append((self.now, period.pattern, period.source))
        self.now += PERIOD

    def command(self, pattern=TURN, stamp=None, until=0, source=PROBE, next_ns=0):
        """Offer a command; True when accepted. A lockstep plant then steps its period
        and every one its schedule covers."""
        try:
            accepted = self.arbiter.command(pattern, self.now if stamp is None else stamp,
                                            until, source, lambda: self.publishers, next_ns)
        except Refused as exc:
            self.log.append(self.arbiter.refuse(exc))
            return False
        self.log += [n.text for n in accepted.notices]
        if accepted.advance:
            self.advance()
            while self.arbiter.covers(self.now):
                self.advance()
        return True

    def late(self):
        if self.arbiter.late():
            self.advance()
            return True
        return False

    def level(self):
        return self.arbiter.diagnostic(self.publishers).level

    def value(self, key):
        return dict(self.arbiter.diagnostic(self.publishers).values)[key]


def test_stamp_windows_of_the_two_modes():
    # lockstep: only the current period's stamp; realtime: a period ahead, max age behind.
    assert Plant().arbiter.stamp_window_ns() == (0, 0)
    rt = Plant(mode="realtime", command_max_age_ns=S)
    assert rt.arbiter.stamp_window_ns() == (PERIOD, S)


def test_before_the_first_command_the_plant_waits_and_counts_no_hold():
    plant = Plant()
    assert [plant.late() for _ in range(3)] == [False] * 3
    assert plant.applied == [] and plant.value("periods_by_hold_policy") == 0
    assert plant.level() == Level.OK and plant.value("command_source") == "(none)"


def test_hostile_commands_are_counted_by_reason_and_never_applied():
    # test_faults: six hostile commands refused (as validation raises them), then a valid
    # one applied with its pattern and source.
    plant = Plant()
    hostile = ["not_finite", "not_finite", "out_of_range", "out_of_range", "frame",
               "stamp_future"]
    for reason in hostile:
        plant.log.append(plant.arbiter.refuse(Refused(reason, f"bad {reason}")))
    assert plant.applied == []
    assert plant.value("refused_total") == "6"
    for reason in REASONS:
        assert plant.value(f"refused_{reason}") == str(hostile.count(reason))
    assert plant.level() == Level.WARN
    assert plant.arbiter.diagnostic([PROBE]).message == \
        "refused reflectivity command: bad stamp_future"
    assert plant.command(until=0)
    assert plant.applied == [(0, TURN, PROBE)]


def test_a_second_writer_holds_the_safe_pattern_until_it_leaves_and_its_source_is_refused():
    # test_faults: the probe runs 12 periods; at period 4 a rogue node joins and commands
    # the same instant, at period 9 it has left. Its command is refused once; while it is
    # on the topic no command is known to be the owner's: the safe pattern is held (source
    # "") and the status is ERROR naming the topic and both writers; the probe's commands
    # are held again once it has left. (Before issue 15, the probe's were applied all along.)
    plant = Plant()
    for k in range(12):
        plant.publishers = [PROBE, ROGUE] if 4 <= k < 9 else [PROBE]
        if k == 4:
            assert not plant.command(ReflectivityPattern(1.0, 1.0, 0.1, 0.8), source=ROGUE)
            d = plant.arbiter.diagnostic(plant.publishers)
            assert d.level == Level.ERROR and PROBE in d.message and ROGUE in d.message
            assert dict(d.values)["command_publishers"] == f"{PROBE}, {ROGUE}"
        assert plant.command()
        if k == 4:
            d = plant.arbiter.diagnostic(plant.publishers)
            assert d.level == Level.ERROR and d.message == \
                f"2 writers on {TOPIC}: {PROBE}, {ROGUE}; holding the safe pattern"
            assert dict(d.values)["contested"] == "safe pattern"
    assert [t for t, _, _ in plant.applied] == [k * PERIOD for k in range(12)]
    assert plant.applied[:4] == [(k * PERIOD, TURN, PROBE) for k in range(4)]
    assert plant.applied[4:9] == [(k * PERIOD, SAFE, "") for k in range(4, 9)]
    assert plant.applied[9:] == [(k * PERIOD, TURN, PROBE) for k in range(9, 12)]
    assert plant.value("refused_second_source") == "1"
    assert plant.level() == Level.WARN and plant.value("contested") == "no"   # the refusal
    assert f"2 writers on {TOPIC}: {PROBE}, {ROGUE}: holding the safe pattern until one is " \
        "left" in plant.log
    assert f"{TOPIC} has one writer again (was {PROBE}, {ROGUE}): resuming the commands" \
        in plant.log


def test_a_restarted_controller_whose_old_endpoint_lingers_is_one_writer():
    # A controller killed and restarted: discovery keeps the dead one's endpoint (same
    # name) until its lease runs out; that is one owner, and its commands are applied.
    plant = Plant()
    plant.publishers = [PROBE, PROBE]
    assert plant.command() and plant.command()
    assert plant.applied == [(0, TURN, PROBE), (PERIOD, TURN, PROBE)]
    assert plant.level() == Level.OK


def test_accept_multiple_sources_takes_both_and_only_warns():
    plant = Plant(accept_multiple_sources=True)
    plant.publishers = [PROBE, ROGUE]
    assert plant.command() and plant.command(source=ROGUE)
    assert [s for _, _, s in plant.applied] == [PROBE, ROGUE]
    assert [p for _, p, _ in plant.applied] == [TURN, TURN]      # not contested: applied
    assert plant.level() == Level.WARN


def test_the_followed_source_gone_the_arbiter_switches_with_a_warning():
    plant = Plant()
    assert plant.command()
    plant.publishers = [ROGUE]              # the probe has left the graph
    assert plant.command(source=ROGUE)
    assert plant.applied[-1] == (PERIOD, TURN, ROGUE)
    assert plant.log[-1] == f"command source changed from {PROBE!r} (gone from the graph) " \
        f"to {ROGUE!r}"
    assert plant.value("command_source") == ROGUE


def test_watchdog_holds_the_safe_pattern_and_resumes():
    # test_faults: one command at 0, then silence. hold_last repeats it at 0.5 and 1.0 s
    # (silent 1.0 s is not more than command_timeout_s = 1 s); the 1.5 s period is the
    # first safe one, said once; a command at 3.0 s resumes.
    plant = Plant()
    assert plant.command()
    for _ in range(5):
        assert plant.late()
    assert [(t, p, s) for t, p, s in plant.applied] == [
        (0, TURN, PROBE), (PERIOD, TURN, PROBE), (2 * PERIOD, TURN, PROBE),
        (3 * PERIOD, SAFE, ""), (4 * PERIOD, SAFE, ""), (5 * PERIOD, SAFE, "")]
    assert [line for line in plant.log if "no command since" in line] == [
        "no command since 0.000 s (> command_timeout_s = 1 s): holding the safe pattern"]
    assert plant.value("watchdog") == "safe pattern" and plant.level() == Level.WARN
    assert plant.value("periods_by_hold_policy") == 5
    assert plant.now == 6 * PERIOD
    assert plant.command()
    assert plant.applied[-1] == (6 * PERIOD, TURN, PROBE)
    assert plant.log[-1] == f"commands are back (from {PROBE} at 3.000 s): resuming from them"
    assert plant.value("watchdog") == "ok" and plant.level() == Level.OK


@pytest.mark.parametrize("policy", ["hold_last", "safe"])
def test_a_lossy_link_is_covered_by_the_hold_policy(policy):
    # test_faults: every third command is lost; the late periods are held by the policy
    # and counted, and the books see exactly what was held.
    plant = Plant(hold_policy=policy, command_timeout_ns=10 * S)
    pattern_of = {}
    for k in range(12):
        pattern = ReflectivityPattern(0.1 * k, math.pi, 0.0, 0.9)
        pattern_of[k] = pattern
        if k % 3 == 2:
            assert plant.late()
        else:
            assert plant.command(pattern)
    assert plant.value("periods_by_hold_policy") == 4
    for k, (t, pattern, source) in enumerate(plant.applied):
        assert t == k * PERIOD
        if k % 3 != 2:
            assert (pattern, source) == (pattern_of[k], PROBE)
        elif policy == "hold_last":
            assert (pattern, source) == (pattern_of[k - 1], PROBE)
        else:
            assert (pattern, source) == (SAFE, "")


def test_a_command_past_valid_until_lapses_to_the_safe_pattern():
    plant = Plant(command_timeout_ns=10 * S)
    assert plant.command(until=PERIOD)      # valid for the period at 0 only
    assert plant.late() and plant.late()
    assert plant.applied == [(0, TURN, PROBE), (PERIOD, SAFE, ""), (2 * PERIOD, SAFE, "")]
    assert plant.value("watchdog") == "ok"  # a lapse is not the watchdog


def test_realtime_holds_the_newest_command_and_advances_on_its_own_clock():
    plant = Plant(mode="realtime", command_max_age_ns=S)
    plant.advance()                         # no command yet: the uniform film
    older = ReflectivityPattern(1.0, 1.0, 0.1, 0.8)
    assert plant.command(older, stamp=PERIOD) and plant.command(TURN, stamp=PERIOD)
    assert len(plant.applied) == 1          # commands do not step the plant
    plant.advance()
    assert plant.applied == [(0, SAFE, ""), (PERIOD, TURN, PROBE)]
    assert plant.arbiter.late() is False    # realtime never commands a hold
    for _ in range(3):                      # silence: the watchdog trips past 1 s
        plant.advance()
    assert plant.applied[-1] == (4 * PERIOD, SAFE, "") and plant.applied[-2][1] is TURN


@pytest.mark.parametrize("kw, name", [
    ({"mode": "paced"}, "mode"),
    ({"hold_policy": "last"}, "hold_policy"),
    ({"control_period_ns": 0}, "control_period_ns"),
    ({"control_period_ns": 0.5}, "control_period_ns"),
    ({"command_timeout_ns": -1}, "command_timeout_ns"),
    ({"safe_pattern": TURN}, "safe_pattern"),
])
def test_bad_configuration_raises_value_error_naming_it(kw, name):
    with pytest.raises(ValueError, match=name):
        Plant(**kw)


def test_idle_after_a_goal_the_plant_waits_its_watchdog_disarmed_and_says_ok():
    """The controller ends a goal with the uniform film and no time limit: a lockstep
    plant then waits for the next command without counting late periods, the watchdog
    does not trip, and the status is OK (before, every goal left the plant WARN,
    "holding the safe pattern", and stepping by its hold policy)."""
    plant = Plant()
    plant.command(TURN, until=plant.now + 5 * S)
    plant.command(SAFE, until=0)                     # the goal's end
    assert plant.value("idle") is True
    assert [plant.late() for _ in range(10)] == [False] * 10
    assert plant.value("periods_by_hold_policy") == 0
    assert plant.level() == Level.OK and plant.value("watchdog") == "ok"
    assert plant.applied[-1] == (PERIOD, SAFE, "")
    # The next goal's first command ends the idle wait and rearms the watchdog.
    assert plant.command(TURN, until=plant.now + 5 * S)
    assert plant.value("idle") is False
    assert [plant.late() for _ in range(3)] == [True] * 3      # hold policy again


def test_a_refusal_warns_while_it_is_recent_then_the_status_is_ok_again():
    plant = Plant()
    plant.command(TURN, until=0)
    plant.arbiter.refuse(Refused("frame", "header.frame_id = 'body'"), wall_ns=3 * S)
    arbiter = plant.arbiter
    assert arbiter.diagnostic([PROBE], wall_ns=3 * S).level == Level.WARN
    assert arbiter.diagnostic([PROBE], wall_ns=3 * S + arbiter.refusal_warn_ns - 1).level \
        == Level.WARN
    late = arbiter.diagnostic([PROBE], wall_ns=3 * S + arbiter.refusal_warn_ns)
    assert late.level == Level.OK and dict(late.values)["refused_total"] == "1"


def test_a_schedule_is_stepped_through_and_the_plant_waits_at_its_end():
    """next_command_at 5 periods on: five periods of the pattern without another
    command, then the wait (the hold policy's, as for any late command)."""
    plant = Plant()
    assert plant.command(next_ns=5 * PERIOD)
    assert plant.applied == [(k * PERIOD, TURN, PROBE) for k in range(5)]
    assert not plant.arbiter.covers(plant.now) and plant.value("commanded_to_s") == "2.500000000"
    assert plant.command(SAFE, next_ns=plant.now + 2 * PERIOD)   # the next schedule
    assert [p for _, p, _ in plant.applied[5:]] == [SAFE, SAFE] and plant.now == 7 * PERIOD


def test_the_watchdog_counts_its_silence_from_a_schedules_last_period():
    """A 4 s schedule with a 1 s watchdog: no trip inside it; after its end, the same
    1 s as after a single period's command."""
    plant = Plant()
    assert plant.command(next_ns=8 * PERIOD)                      # 0 .. 4 s
    assert [src for _, _, src in plant.applied] == [PROBE] * 8
    for _ in range(4):                                            # hold_last: 4 .. 6 s
        assert plant.late()
    # The schedule's last period starts at 3.5 s: 4.0 and 4.5 s are within 1 s of it.
    assert [src for _, _, src in plant.applied[8:]] == [PROBE, PROBE, "", ""]
    assert any("no command since" in line for line in plant.log)


@pytest.mark.parametrize("next_ns, until, why", [
    (2001 * PERIOD, 0, "longer than max_schedule_s = 1000 s"),
    (5 * PERIOD + 1, 0, "not a whole number of control periods (0.5 s)"),
    (5 * PERIOD, 4 * PERIOD, "its last period starts after valid_until = 2.000000000 s"),
])
def test_a_schedule_too_long_off_the_grid_or_lapsing_first_is_refused_by_name(next_ns, until,
                                                                             why):
    plant = Plant()
    assert not plant.command(next_ns=next_ns, until=until)
    assert plant.applied == [] and why in plant.log[-1] and "next_command_at" in plant.log[-1]
    assert plant.value("refused_out_of_range") == "1" and plant.arbiter.source is None


def test_a_schedule_that_came_late_is_taken_for_the_rest_of_its_periods():
    """The plant waited at 2.5 s for the schedule stamped there (lost once, or slower
    than the lockstep timeout); its hold policy stepped 2.5 and 3.0 s with the last
    pattern. The schedule (2.5 .. 5 s), sent again at 3.5 s, may lie that far behind now
    and is held for its remaining periods; a command of another instant, a schedule
    already over and a single period may not (the lockstep window: the present period's
    stamp only)."""
    plant = Plant()
    assert plant.command(next_ns=5 * PERIOD)                      # 0 .. 2.5 s
    assert plant.late() and plant.late()                          # hold_last 2.5, 3.0 s
    a, now, end = plant.arbiter, 7 * PERIOD, 10 * PERIOD
    assert a.late_schedule_behind_ns(5 * PERIOD, end, now) == 2 * PERIOD
    assert a.late_schedule_behind_ns(6 * PERIOD, end, now) == 0   # not where 0..2.5 ended
    assert a.late_schedule_behind_ns(5 * PERIOD, now, now) == 0   # over by now
    assert a.late_schedule_behind_ns(5 * PERIOD, 0, now) == 0     # one period
    other = ReflectivityPattern(math.pi, math.pi, 0.0, 0.9)
    assert plant.command(other, stamp=5 * PERIOD, next_ns=end)
    assert plant.applied[5:] == [(5 * PERIOD, TURN, PROBE), (6 * PERIOD, TURN, PROBE),
                                 (7 * PERIOD, other, PROBE), (8 * PERIOD, other, PROBE),
                                 (9 * PERIOD, other, PROBE)]
    assert plant.now == end and plant.value("periods_by_hold_policy") == 2
    assert a.late_schedule_behind_ns(5 * PERIOD, end + PERIOD, end) == 0   # taken
    assert plant.value("watchdog") == "ok"
