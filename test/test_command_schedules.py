"""Graph tier, issue 13: command schedules as a user's foreign node sends them. A plain
rclpy publisher commands the plant (lockstep, 0.5 s periods, no controller) with
``next_command_at``: the plant steps through the schedule without waiting, reports it as
one interval of the books, and waits at its end; a schedule too long, off the period
grid or before its own stamp is refused by name and moves nothing. References: the
commands themselves (the periods they cover, exactly)."""

import math

import pytest
import rclpy
from builtin_interfaces.msg import Time
from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_faults import command, scenario

from fault_helpers import FaultGraph
from sail_core.params import SailParameters
from sail_dynamics.nodes.plant_node import PlantNode
from sail_msgs.action import Reorient
from sail_msgs.msg import ReflectivityCommand
from sail_ros_common import conversions as cv

PERIOD_NS = 500_000_000


def at(t_ns):
    return Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def plant_only(tmp_path, **plant):
    # No hold-policy steps (a 60 s lockstep timeout): every period is one commanded.
    return FaultGraph(scenario(plant={"lockstep_timeout_s": 60.0, **plant},
                               controller={"state_timeout_s": 61.0}), tmp_path,
                      nodes=("plant",))


def publisher(fg):
    pub = fg.node.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                   QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    fg.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, "the plant")
    return pub


def test_a_schedule_is_stepped_without_a_rendezvous_and_booked_as_one_interval(tmp_path):
    with plant_only(tmp_path) as fg:
        pub = publisher(fg)
        pub.publish(command(0, next_command_at=at(10 * PERIOD_NS)))     # 0 .. 5 s
        fg.spin_until(lambda: len(fg.applied) >= 1, 20.0, "the schedule's interval")
        (_, start), interval = next(iter(fg.applied.items()))
        assert (start, interval.period_s, interval.source) == (0, 5.0, "/fault_probe")
        assert interval.switched_area_m2 > 0.0
        fg.spin_until(lambda: fg.value("sail/plant", "commanded_to_s") == "5.000000000",
                      20.0, "the plant's status to name the schedule's end")
        # The plant waited at 5 s: a command for 5 s is its period's (a lockstep plant
        # takes only the present period's stamp), and it is one period long.
        pub.publish(command(10 * PERIOD_NS))
        fg.spin_until(lambda: len(fg.applied) >= 2, 20.0, "the period after the schedule")
        assert sorted(t for _, t in fg.applied) == [0, 10 * PERIOD_NS]
        assert fg.applied[max(fg.applied)].period_s == 0.5


def test_a_schedule_publishes_its_state_before_its_books_and_one_clock_an_instant():
    """The plant node alone, in process, its publishers recorded: a schedule of 25
    periods of 1 s commanded at 0 (telemetry every 10 s). Reference: /clock and the
    state at 10, 20 and 25 s, each /clock before its state, and the interval's report
    (stamped 0) after the last state, which the controller waits on. Before: a /clock at
    1 s too (the interval's first period's end, though the /clock of 0 s, its start,
    had gone out with the state), and the report before the last state."""
    rclpy.init(args=["--ros-args", "-p", "control_period_s:=1.0",
                     "-p", "schedule_state_period_s:=10.0", "-p", "lockstep_timeout_s:=60.0"])
    try:
        node = PlantNode()
        sail = node.sails[0]
        sent = []
        node.pub_clock.publish = lambda m: sent.append(("clock", cv.stamp_ns(m.clock)))
        sail.pub_state.publish = lambda m: sent.append(("state", cv.stamp_ns(m.header.stamp)))
        sail.pub_applied.publish = lambda m: sent.append(
            ("applied", cv.stamp_ns(m.header.stamp), m.period_s))
        sail.on_command(command(0, next_command_at=at(25 * 10**9)))
        s = 10**9
        assert node.time_ns == 25 * s
        assert sent == [("clock", 10 * s), ("state", 10 * s), ("clock", 20 * s),
                        ("state", 20 * s), ("clock", 25 * s), ("state", 25 * s),
                        ("applied", 0, 25.0)]
        node.destroy_node()
    finally:
        rclpy.shutdown()


def test_a_schedule_too_long_off_the_grid_or_before_its_stamp_moves_nothing(tmp_path):
    hostile = [
        (command(0, next_command_at=at(21 * PERIOD_NS)), "longer than max_schedule_s = 10 s"),
        (command(0, next_command_at=at(PERIOD_NS + 1)), "not a whole number of control"),
        (command(0, next_command_at=at(0)), None),                       # 0: one period
    ]
    with plant_only(tmp_path, max_schedule_s=10.0) as fg:
        pub = publisher(fg)
        for msg, _ in hostile[:2]:
            pub.publish(msg)
        fg.spin_until(lambda: fg.value("sail/plant", "refused_out_of_range") == "2", 20.0,
                      "the refusals to be counted")
        assert fg.applied == {}
        assert "next_command_at" in fg.diagnostics["sail/plant"].message
        pub.publish(hostile[2][0])
        fg.spin_until(lambda: len(fg.applied) == 1, 20.0, "the single period")
        assert next(iter(fg.applied.values())).period_s == 0.5


# -- with the controller: the paper's open-loop profile, whose decisions stand until its
# next switch (schedules of up to the controller's max_schedule_s, 1000 s) ---------------
PROFILE = {"target": "turn_angle", "turn_angle_rad": 1.0, "strategy": "paper_open_loop",
           "sector_angle_rad": "pi"}
W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2


def profile_turn(tmp_path, **plant):
    """The profile's turn, the controller to be started apart (the plant's hold policy
    steps a period whose command is more than lockstep_timeout_s late: a fresh-clone CI
    had one at 0.05 s; the tests count them)."""
    return FaultGraph(scenario(goal=PROFILE, parameters={"sector_angle_rad": "pi"},
                               plant=plant, controller={"max_schedule_s": 1000.0}),
                      tmp_path, nodes=("plant", "power_monitor"))


def held_periods(fg) -> int:
    """Periods the plant's hold policy stepped (a command later than its timeout)."""
    return int(fg.value("sail/plant", "periods_by_hold_policy") or 0)


PERIOD_J = W_S * math.pi * SailParameters().film_radius_m ** 2 * 0.5
"""The most one period's pattern changes the books: the whole film switched, J."""


def schedules_of(seen):
    """The schedules among commands ``seen``: (stamp, next_command_at) in ns."""
    return [(cv.stamp_ns(m.header.stamp), cv.stamp_ns(m.next_command_at)) for m in seen
            if cv.stamp_ns(m.next_command_at)]


def fly(fg, passes=lambda msg, k: True):
    with fg.controller_through_relay(passes) as seen:
        result = fg.result(fg.send_goal(), timeout_s=120.0)
        fg.wait_books_settled(result)
        booked_j = float(fg.value("sail/power_monitor", "energy_j"))
    return result, booked_j, list(seen)


def test_the_controller_commands_no_schedule_longer_than_the_plant_announces(tmp_path):
    """A plant that takes schedules of at most 20 s says so on sail_description; the
    controller (max_schedule_s 1000 s) commands none longer, and the turn is the one of
    a plant that takes 1000 s ones (the profile's decisions do not depend on how its
    coasts are cut: same turn time, books to 1e-9). Before: it commanded 600 s schedules,
    each refused (out_of_range) and the turn ended without its books."""
    with profile_turn(tmp_path / "long") as fg:
        long_result, long_j, long_seen = fly(fg)
        held = held_periods(fg)
    with profile_turn(tmp_path / "short", max_schedule_s=20.0) as fg:
        result, booked_j, seen = fly(fg)
        refused = fg.value("sail/plant", "refused_total")
        held += held_periods(fg)
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert max(n - s for s, n in schedules_of(long_seen)) > 20 * 10**9    # the long ones
    assert all(n - s <= 20 * 10**9 for s, n in schedules_of(seen)), schedules_of(seen)
    assert refused in (None, "0")
    assert result.turn_time_s == long_result.turn_time_s
    # Equal to 1e-9, but for a period a slow command left to the hold policy (none on a
    # quiet machine).
    assert booked_j == pytest.approx(long_j, rel=1e-9, abs=held * PERIOD_J)
    if not held:
        assert result.final_error_rad == pytest.approx(long_result.final_error_rad, abs=1e-9)


def test_a_schedule_lost_once_is_sent_again_and_the_turn_is_the_clean_ones(tmp_path):
    """The relay drops the controller's second schedule once (the first is sent again
    at each state inside it: those copies pass). The plant waits for it
    (lockstep_timeout_s 1 s), its hold policy (hold_last) steps the schedule's first
    period with the previous pattern, and the controller sends the schedule again on
    that period's state; the plant takes it for the rest of its periods. So the turn is
    the clean one's but for the periods the hold policy stepped (one, unless a command
    was a second late under load): the same turn time (the profile's switch times are
    its plan's), the books within the energy of those periods (each at most W_S x the
    film's area x 0.5 s), the final error within 1e-3 rad. Before, the lost schedule was
    never sent again: the watchdog held the safe pattern to its end."""
    dropped = []

    def passes(msg, k):
        first = schedules_of(passes.seen)[:1]             # (sent again inside itself)
        if schedules_of([msg]) and not dropped and first and schedules_of([msg]) != first:
            dropped.append(msg)
            return False
        passes.seen.append(msg)
        return True
    passes.seen = []
    with profile_turn(tmp_path / "clean") as fg:
        clean, clean_j, _ = fly(fg)
        held = held_periods(fg)
    with profile_turn(tmp_path / "lossy", lockstep_timeout_s=1.0) as fg:
        result, booked_j, seen = fly(fg, passes)
        lossy_held = held_periods(fg)
        watchdog = fg.value("sail/plant", "watchdog")
    assert dropped, "no schedule was dropped"
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert lossy_held >= 1 and watchdog == "ok"
    assert result.turn_time_s == clean.turn_time_s
    assert abs(booked_j - clean_j) <= (lossy_held + held) * PERIOD_J
    assert result.final_error_rad == pytest.approx(clean.final_error_rad, abs=1e-3)
