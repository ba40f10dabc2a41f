"""Graph tier: a plant whose film is not what it is commanded, as a user's foreign GNC
node meets it. A plain rclpy publisher commands six periods of lockstep; the plant's
``command_latency_periods: 2`` and ``film_levels: two_state`` (the sail's own levels
0.85/0.15) decide what ``reflectivity_applied`` reports. References: the commands
themselves (what the film must hold two periods later, at its own levels: exact) and the
safe film before them (uniform, nothing switched)."""

from rclpy.qos import QoSProfile, ReliabilityPolicy
from test_faults import command, scenario

from fault_helpers import FaultGraph
from sail_msgs.msg import ReflectivityCommand

PERIOD_NS = 500_000_000          # the scenario's control period, 0.5 s
LATENCY = 2                      # periods
HIGH, LOW = 0.85, 0.15           # the film's own reflectivities (commanded: 0.9 and 0.0)


def test_a_slow_two_state_film_holds_each_command_two_periods_late_at_its_own_levels(
        tmp_path):
    # No hold-policy steps (a 60 s lockstep timeout): every period is one commanded.
    sc = scenario(parameters={"reflectivity_high": HIGH, "reflectivity_low": LOW},
                  plant={"lockstep_timeout_s": 60.0, "command_latency_periods": LATENCY,
                         "film_levels": "two_state"},
                  controller={"state_timeout_s": 61.0})
    with FaultGraph(sc, tmp_path, nodes=("plant",)) as fg:
        pub = fg.node.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                       QoSProfile(depth=50,
                                                  reliability=ReliabilityPolicy.RELIABLE))
        fg.spin_until(lambda: pub.get_subscription_count() > 0, 20.0, "the plant")
        for k in range(6):
            pub.publish(command(k * PERIOD_NS, center_azimuth_rad=0.1 * k))
            fg.spin_until(lambda: len(fg.applied) > k, 20.0, f"period {k}")
        applied = [fg.applied[key] for key in sorted(fg.applied)]
        fg.spin_until(lambda: fg.value("sail/plant", "command_latency_periods") == "2",
                      20.0, "the plant's status")
        assert fg.value("sail/plant", "film_levels") == "two_state"
    # The first two periods: the safe film (uniform at the film's high level, source "").
    for held in applied[:LATENCY]:
        assert (held.source, held.width_rad, held.switched_area_m2) == ("", 0.0, 0.0)
        assert held.reflectivity_inside == held.reflectivity_outside == HIGH
    # Then command k - 2, at the film's own levels (0.0 < their midpoint 0.5 is switched).
    for k, held in enumerate(applied[LATENCY:], start=LATENCY):
        assert held.source == "/fault_probe"
        assert held.center_azimuth_rad == 0.1 * (k - LATENCY)
        assert (held.reflectivity_inside, held.reflectivity_outside) == (LOW, HIGH)
        assert held.switched_area_m2 > 0.0
