"""Graph tier, issue 13: command schedules as a user's foreign node sends them. A plain
rclpy publisher commands the plant (lockstep, 0.5 s periods, no controller) with
``next_command_at``: the plant steps through the schedule without waiting, reports it as
one interval of the books, and waits at its end; a schedule too long, off the period
grid or before its own stamp is refused by name and moves nothing. References: the
commands themselves (the periods they cover, exactly)."""

from builtin_interfaces.msg import Time
from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_faults import command, scenario

from fault_helpers import FaultGraph
from sail_msgs.msg import ReflectivityCommand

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
