"""Integration as a GNC integrator does it: the graph's nodes with a foreign estimator,
action client and listeners written with plain rclpy (foreign_nodes.py), knowing only
the installed interfaces. Each test is one finding of issue 11 that it reproduces.

The graph: the paper's model without flywheel in lockstep at a 1 s control period, and a
closed-loop 0.05 rad turn (a few hundred periods, seconds of wall time)."""

import math

import pytest
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from foreign_nodes import Client, Estimator, spin_until, turn_goal
from sail_bringup.launch import NodeSpec
from sail_msgs.action import Reorient
from sail_msgs.msg import AppliedReflectivity

PERIOD_S = 1.0
SIM = {"use_sim_time": True, "control_period_s": PERIOD_S}


def graph(launch, probe, controller=None, plant=None):
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={**SIM, "model": "paper", **(plant or {})}),
           NodeSpec("sail_controller", "power_monitor", "power_monitor",
                    parameters={"use_sim_time": True}),
           NodeSpec("sail_controller", "controller", "controller",
                    parameters={**SIM, **(controller or {})}), probe_node=probe)


class Watch:
    """What a plain listener hears: the /diagnostics statuses and the applied periods."""

    def __init__(self, node):
        self.status, self.applied = {}, []
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        node.create_subscription(AppliedReflectivity, "reflectivity_applied",
                                 self.applied.append,
                                 QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                            reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def _on_diagnostics(self, msg):
        for s in msg.status:
            self.status[s.name] = (s.level, s.message, {kv.key: kv.value for kv in s.values})

    def level(self, name):
        return self.status.get(name, (None,))[0]


def test_an_estimator_of_our_own_best_effort_in_base_link_with_its_own_stamps(probe, launch):
    """Findings 1 (frame, QoS, stamps): a best-effort estimator in base_link stamping 30 ms
    after the plant closes the turn (before: frame refused, QoS incompatible, exact-stamp
    pairing: the goal hung EXECUTING)."""
    estimator = Estimator(probe)
    graph(launch, probe, controller={"attitude_source": "estimate"})
    client = Client(probe, probe.executor_for_test)
    answer = client.result(client.send(turn_goal()))
    assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.error_msg
    assert answer.result.final_error_rad < 1e-3 and estimator.sent > 10


def test_a_dead_estimator_ends_the_goal_no_state_with_the_film_uniform(probe, launch):
    """Finding 1 (estimator dies): the goal ends NO_STATE within estimate_timeout_s, the
    message names the estimate, the film is left uniform (before: EXECUTING for ever, the
    sail turning)."""
    estimator = Estimator(probe)
    watch = Watch(probe)
    graph(launch, probe, controller={"attitude_source": "estimate", "estimate_timeout_s": 2.0})
    client = Client(probe, probe.executor_for_test)
    handle = client.send(turn_goal(0.5))
    ex = probe.executor_for_test
    spin_until(probe, ex, lambda: len(watch.applied) > 20, 30.0, "the turn under way")
    estimator.stop()
    answer = client.result(handle, timeout_s=30.0)
    assert answer.status == GoalStatus.STATUS_ABORTED
    assert answer.result.error_code == Reorient.Result.NO_STATE
    assert "no attitude estimate" in answer.result.error_msg
    assert math.isfinite(answer.result.turn_time_s) and answer.result.turn_time_s > 0.0
    spin_until(probe, ex, lambda: watch.applied[-1].width_rad == 0.0
               or watch.applied[-1].reflectivity_inside == watch.applied[-1].reflectivity_outside,
               10.0, "the uniform film")


def test_a_cancel_ends_in_canceled_even_when_the_estimator_is_gone(probe, launch):
    """Finding 1 (cancel): accepted, then CANCELED within cancel_wait_s and a tick
    (before: CANCELING for ever)."""
    estimator = Estimator(probe)
    watch = Watch(probe)
    graph(launch, probe, controller={"attitude_source": "estimate"})
    client = Client(probe, probe.executor_for_test)
    handle = client.send(turn_goal(0.5))
    spin_until(probe, probe.executor_for_test, lambda: len(watch.applied) > 10, 30.0,
               "the turn under way")
    estimator.stop()
    client.cancel(handle)
    answer = client.result(handle, timeout_s=10.0)
    assert answer.status == GoalStatus.STATUS_CANCELED
    assert answer.result.error_code == Reorient.Result.CANCELLED


def test_a_zero_filled_goal_is_refused_and_nothing_moves(probe, launch):
    """Finding 6: a Reorient.Goal() with every field 0 is INVALID_GOAL, and the plant
    never holds a sector (before: a valid powered turn to the sun)."""
    watch = Watch(probe)
    graph(launch, probe)
    client = Client(probe, probe.executor_for_test)
    answer = client.result(client.send(Reorient.Goal()))
    assert answer.result.error_code == Reorient.Result.INVALID_GOAL
    assert "target_type = 0" in answer.result.error_msg
    assert all(a.width_rad == 0.0 or a.reflectivity_inside == a.reflectivity_outside
               for a in watch.applied)


def test_a_superseded_goal_reports_what_it_spent(probe, launch):
    """Finding 6: goal A, superseded mid-turn by goal B, reports its turn time, energy and
    error (before: 0 s, 0 J and 0 rad after minutes of turning)."""
    watch = Watch(probe)
    graph(launch, probe)
    client = Client(probe, probe.executor_for_test)
    first = client.send(turn_goal(0.5))
    spin_until(probe, probe.executor_for_test, lambda: len(watch.applied) > 20, 30.0,
               "the first turn under way")
    second = client.send(turn_goal(0.05))
    a = client.result(first, timeout_s=60.0).result
    assert a.error_code == Reorient.Result.ABORTED and "superseded" in a.error_msg
    assert a.turn_time_s >= 20 * PERIOD_S and a.energy_j > 0.0
    assert 0.0 < a.final_error_rad < 0.5 and math.isfinite(a.final_rate_rad_s)
    b = client.result(second).result
    assert b.error_code == Reorient.Result.NONE, b.error_msg


def test_diagnostics_are_ok_after_a_goal_and_warn_only_while_a_refusal_is_recent(probe, launch):
    """Finding 4: after a goal every status is OK (before: the plant stayed WARN, holding
    the safe pattern; one refusal kept the controller WARN for ever)."""
    watch = Watch(probe)
    graph(launch, probe, controller={"refusal_warn_s": 1.0})
    names = ("sail/plant", "sail/controller", "sail/power_monitor")
    ex = probe.executor_for_test
    # The probe's /diagnostics reader matched every node's writer before the goal, so the
    # statuses after it are the nodes' and not discovery's pace (a fresh-clone CI heard
    # no status of one of the three for 10 s after a turn of 3 s).
    spin_until(probe, ex, lambda: all(n in watch.status for n in names), 30.0,
               "a status of every node before the goal")
    client = Client(probe, ex)
    assert client.result(client.send(turn_goal())).result.error_code == Reorient.Result.NONE
    for _ in range(2):       # the statuses are current (once a second) and stay OK
        watch.status.clear()
        spin_until(probe, ex, lambda: all(n in watch.status for n in names), 10.0,
                   "a status of every node")
        assert {n: watch.level(n) for n in names} == dict.fromkeys(names, DiagnosticStatus.OK)
    # A hostile energy report from a second writer.
    from sail_msgs.msg import EnergyReport
    rogue = probe.create_publisher(EnergyReport, "energy", QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    spin_until(probe, ex, lambda: rogue.get_subscription_count() > 0, 10.0, "a reader")
    rogue.publish(EnergyReport(energy_j=float("nan")))
    # A second writer on energy is ERROR while it is there (issue 15's single-writer
    # rule), then OK again once it has left and refusal_warn_s has passed.
    spin_until(probe, ex, lambda: watch.level("sail/controller") == DiagnosticStatus.ERROR,
               10.0, "the controller's ERROR")
    assert "2 writers on /energy" in watch.status["sail/controller"][1]
    # The writer stays until its report was taken: discovery says ERROR before the
    # sample arrives, and a writer destroyed first never delivers it (under two CPU
    # burners: refused_total 0).
    spin_until(probe, ex, lambda: watch.status["sail/controller"][2].get("refused_total")
               == "1", 10.0, "the controller to refuse the NaN report")
    probe.destroy_publisher(rogue)
    spin_until(probe, ex, lambda: watch.level("sail/controller") == DiagnosticStatus.OK,
               10.0, "the controller's OK again")
    assert watch.status["sail/controller"][2]["refused_total"] == "1"


def test_a_controller_configured_with_another_sail_says_so_at_error(probe, launch):
    """Finding 7: the controller's model comes from the plant's sail_description; a model
    set on it that differs is an ERROR naming the parameter (before: a silent copy)."""
    watch = Watch(probe)
    graph(launch, probe, controller={"inertia_spin_kg_m2": 15000.0})
    spin_until(probe, probe.executor_for_test,
               lambda: watch.level("sail/controller") == DiagnosticStatus.ERROR, 15.0,
               "the controller's ERROR")
    message = watch.status["sail/controller"][1]
    assert "inertia_spin_kg_m2 = 15000.0 here, 20000.0 at the plant" in message


def _set(probe, node_name, name, value):
    client = probe.create_client(SetParameters, f"/{node_name}/set_parameters")
    assert client.wait_for_service(timeout_sec=10.0)
    kind = ParameterType.PARAMETER_DOUBLE
    request = SetParameters.Request(parameters=[Parameter(
        name=name, value=ParameterValue(type=kind, double_value=value))])
    future = client.call_async(request)
    spin_until(probe, probe.executor_for_test, future.done, 10.0, "the parameter service")
    return future.result().results[0]


@pytest.mark.parametrize("node_name, name, value, ok, words", [
    ("power_monitor", "power_budget_w", 500.0, True, ""),
    ("controller", "state_timeout_s", 5.0, True, ""),
    ("controller", "arrive_tol_rad", 5.0, False, "arrive_tol_rad"),
    ("plant", "film_radius_m", 30.0, False, "read-only"),
    ("plant", "command_timeout_s", 2.0, True, "")])
def test_thresholds_are_settable_at_run_time_and_the_sail_is_not(probe, launch, node_name,
                                                                   name, value, ok, words):
    """Finding 8: thresholds are set with validation; physical parameters stay read-only."""
    graph(launch, probe)
    result = _set(probe, node_name, name, value)
    assert result.successful is ok, result.reason
    assert words in result.reason


def test_default_and_best_effort_listeners_hear_every_topic(probe, launch):
    """Every topic a user may listen to is heard with rclpy's default QoS and with
    best-effort (sensor-data) QoS alike; the one published once (sail_description, as
    robot_description is) needs a reliable, transient local reader, which ``ros2 topic
    echo`` picks by itself from the publisher's offer."""
    from action_msgs.msg import GoalStatusArray
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu
    from std_msgs.msg import String

    from sail_msgs.msg import (
        EnergyReport,
        FilmShape,
        ReflectivityCommand,
        SailDescription,
        SailState,
    )
    topics = {"/clock": Clock, "/sail_state": SailState, "/sail_description": SailDescription,
              "/imu": Imu, "/film_shape": FilmShape, "/reflectivity_cmd": ReflectivityCommand,
              "/reflectivity_applied": AppliedReflectivity, "/energy": EnergyReport,
              "/diagnostics": DiagnosticArray, "/reorient/_action/status": GoalStatusArray,
              "/energy_session": String}
    # Published once, latched: heard with transient local, and reliably (a best-effort
    # reader may miss the one sample, by its contract).
    once = {"/sail_description", "/energy_session"}
    heard = {}
    for reliability, tag in ((ReliabilityPolicy.RELIABLE, "default"),
                             (ReliabilityPolicy.BEST_EFFORT, "best_effort")):
        for name, kind in topics.items():
            if name in once and reliability == ReliabilityPolicy.BEST_EFFORT:
                continue
            durability = DurabilityPolicy.TRANSIENT_LOCAL if name in once \
                else DurabilityPolicy.VOLATILE
            heard[(name, tag)] = []
            probe.create_subscription(kind, name, heard[(name, tag)].append, QoSProfile(
                depth=10, reliability=reliability, durability=durability))
    graph(launch, probe)
    client = Client(probe, probe.executor_for_test)
    assert client.result(client.send(turn_goal())).result.error_code == Reorient.Result.NONE
    try:
        spin_until(probe, probe.executor_for_test, lambda: all(heard.values()), 10.0,
                   "every topic on both QoS")
    except AssertionError:
        raise AssertionError(f"not heard: {sorted(k for k, v in heard.items() if not v)}") from None
    assert client.feedback                           # the action's feedback came too
