"""The single-writer rule (issue 15): a second writer on a topic with one owner, from a
plain rclpy node, while a goal runs. Before, ten forged "arrived" states made a closed-loop
goal end NONE with the sail 0.004 rad into a 0.3 rad turn; here, on 8884aac, the
forger's states, stamped one period ahead, made the plant's next state look like a
restart and the goal ended ABORTED, blaming the plant.

The graph: the paper's model without flywheel in lockstep at a 1 s control period, a
closed-loop 0.3 rad turn about OM (513 periods when undisturbed)."""

import rclpy
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from test_foreign_nodes import graph

from foreign_nodes import Client, spin_until, turn_goal
from sail_core import attitude
from sail_msgs.action import Reorient
from sail_msgs.msg import SailState

LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
TURN_RAD = 0.3
PERIOD_S = 1.0


def _arrived(start: SailState, last: SailState) -> SailState:
    """The state after ``last`` with the attitude of the turn's end from ``start`` and no
    rate: x_N is the paper model's OM, so the target is N turned by TURN_RAD about its
    own x."""
    q = attitude.multiply(
        [start.q_despun_to_inertial.x, start.q_despun_to_inertial.y,
         start.q_despun_to_inertial.z, start.q_despun_to_inertial.w],
        attitude.from_axis_angle([1.0, 0.0, 0.0], TURN_RAD))
    forged = SailState()
    forged.header = last.header
    forged.header.stamp.sec += round(PERIOD_S)          # the instant the controller awaits
    forged.model, forged.spin_rate_rad_s = last.model, last.spin_rate_rad_s
    forged.spin_phase_rad, forged.sun_angle_rad = last.spin_phase_rad, last.sun_angle_rad
    (forged.q_despun_to_inertial.x, forged.q_despun_to_inertial.y,
     forged.q_despun_to_inertial.z, forged.q_despun_to_inertial.w) = (float(c) for c in q)
    return forged


def _turn_under_way(probe, launch):
    """The graph, a goal 20 states into its turn: ``(states, status, executor, client,
    goal handle)``; ``status`` maps each /diagnostics name to (level, message,
    key-values)."""
    states, status = [], {}

    def on_diagnostics(msg):
        for s in msg.status:
            status[s.name] = (s.level, s.message, {kv.key: kv.value for kv in s.values})

    probe.create_subscription(SailState, "sail_state", states.append, LATCHED)
    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
    graph(launch, probe, controller={"diagnostics_every": 1})
    ex = probe.executor_for_test
    client = Client(probe, ex)
    handle = client.send(turn_goal(TURN_RAD))
    spin_until(probe, ex, lambda: len(states) > 20, 60.0, "the turn under way")
    return states, status, ex, client, handle


def test_forged_arrived_states_end_the_goal_contested_not_none(probe, launch):
    states, status, ex, client, handle = _turn_under_way(probe, launch)
    forger = rclpy.create_node("forger", context=probe.context)
    forger_ex = SingleThreadedExecutor(context=probe.context)
    forger_ex.add_node(forger)
    try:
        pub = forger.create_publisher(SailState, "sail_state", LATCHED)
        for _ in range(10):
            pub.publish(_arrived(states[0], states[-1]))
            ex.spin_once(timeout_sec=0.05)
            forger_ex.spin_once(timeout_sec=0.0)
        answer = client.result(handle, timeout_s=60.0)
        assert answer.status == GoalStatus.STATUS_ABORTED
        assert answer.result.error_code == Reorient.Result.CONTESTED, answer.result.error_msg
        assert "writers on /sail_state" in answer.result.error_msg
        assert "/forger" in answer.result.error_msg
        spin_until(probe, ex, lambda: status.get("sail/controller", (None,))[0]
                   == DiagnosticStatus.ERROR, 10.0, "the controller's ERROR")
        assert "/forger" in status["sail/controller"][1]
    finally:
        forger_ex.shutdown()
        forger.destroy_node()


def test_a_second_clock_writer_ends_the_goal_contested_and_its_leap_ahead_is_refused(
        probe, launch):
    """/clock has one owner (issue 15). Before, the controller did not count /clock's
    writers: with a forger on it the goal went on, and a forged leap 10^6 s ahead was
    believed (every later time of the plant then a step back, refused)."""
    states, status, ex, client, handle = _turn_under_way(probe, launch)
    forger = rclpy.create_node("clock_forger", context=probe.context)
    forger_ex = SingleThreadedExecutor(context=probe.context)
    forger_ex.add_node(forger)
    try:
        pub = forger.create_publisher(Clock, "/clock", QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE))
        # Matched by the readers of /clock (controller, power monitor): the goal ends on
        # the count of writers alone, whatever the forger publishes.
        spin_until(probe, ex, lambda: pub.get_subscription_count() >= 2, 20.0,
                   "the forger matched")
        leap = Clock()
        leap.clock.sec = states[-1].header.stamp.sec + 10**6
        pub.publish(leap)
        forger_ex.spin_once(timeout_sec=0.0)
        answer = client.result(handle, timeout_s=60.0)
        assert answer.status == GoalStatus.STATUS_ABORTED
        assert answer.result.error_code == Reorient.Result.CONTESTED, answer.result.error_msg
        assert "writers on /clock" in answer.result.error_msg
        assert "/clock_forger" in answer.result.error_msg and "/plant" in answer.result.error_msg
        spin_until(probe, ex, lambda: status.get("sail/controller", (None,))[0]
                   == DiagnosticStatus.ERROR, 10.0, "the controller's ERROR")
        assert "/clock_forger" in status["sail/controller"][1]
        # The leap: refused by the controller's clock guard (a step far longer than the
        # plant's 1 s ones while two write /clock), so its time stays the plant's.
        pub.publish(leap)
        forger_ex.spin_once(timeout_sec=0.0)
        spin_until(probe, ex, lambda: int(status.get("sail/controller", (0, "", {}))[2]
                                          .get("clock_refused", "0")) >= 1, 20.0,
                   "the leap refused")
        assert "jumped" in status["sail/controller"][2]["clock_refused_last"]
    finally:
        forger_ex.shutdown()
        forger.destroy_node()
