"""Several sails in one domain, as an integrator would run them: one plant process hosting
two sails (its ``sails`` parameter), and each sail's controller and power monitor in the
sail's namespace, started with the shipped parameter files. Findings 2 of issue 11.

The sails: the paper's model without flywheel in lockstep at a 1 s control period, each
turning by its own angle in closed loop."""

import math

import rclpy
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.srv import GetParameters
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from foreign_nodes import Client, spin_until, turn_goal
from sail_bringup.launch import NodeSpec
from sail_bringup.paths import config_file
from sail_msgs.msg import AppliedReflectivity, ReflectivityCommand

SAILS = {"sail_a": 0.05, "sail_b": 0.08}       # namespace: turn angle, rad
PLANT = {"model": "paper", "with_flywheel": False, "control_period_s": 1.0}
PERIOD = {"control_period_s": 1.0}


def flight_software(namespace: str) -> list:
    """A sail's controller and power monitor in ``namespace``, with the shipped files."""
    return [NodeSpec("sail_controller", "power_monitor", "power_monitor",
                     [config_file("power_monitor.yaml")], namespace=namespace),
            NodeSpec("sail_controller", "controller", "controller",
                     [config_file("controller.yaml")], parameters=PERIOD, namespace=namespace)]


def plant(sails=(), **extra) -> NodeSpec:
    parameters = {**PLANT, **extra}
    if sails:
        parameters["sails"] = list(sails)
    return NodeSpec("sail_dynamics", "plant", "plant", [config_file("plant.yaml")],
                    parameters=parameters)


def turns(probe, angles: dict) -> dict:
    """Send every sail its goal at once; ``{namespace: result}``."""
    ex = probe.executor_for_test
    clients = {ns: Client(probe, ex, f"/{ns}/reorient" if ns else "reorient") for ns in angles}
    handles = {ns: clients[ns].send(turn_goal(angle)) for ns, angle in angles.items()}
    answers = {ns: clients[ns].result(h) for ns, h in handles.items()}
    for ns, answer in answers.items():
        assert answer.status == GoalStatus.STATUS_SUCCEEDED, (ns, answer.result.error_msg)
    return {ns: answer.result for ns, answer in answers.items()}


def test_each_of_two_sails_in_one_plant_turns_as_it_does_alone(probe, launch):
    """Findings 2: one time authority (one /clock, never going back: before, two plants
    both published it and 34 of 193 ticks went backwards), lockstep across the sails, and
    each sail's result equal to its run alone, bit for bit (the same commands on the same
    states: a conservation of determinism, not a tolerance)."""
    alone = {}
    for ns, angle in SAILS.items():
        graph = launch(plant(), *flight_software(""), probe_node=probe)
        alone[ns] = turns(probe, {"": angle})[""]
        graph.stop()
    # Heard from here on only: a tick of a stopped graph may still be queued in the probe.
    ticks = []
    probe.create_subscription(Clock, "/clock", lambda m: ticks.append(
        m.clock.sec * 10**9 + m.clock.nanosec), 100)
    launch(plant(SAILS), *[n for ns in SAILS for n in flight_software(ns)], probe_node=probe)
    together = turns(probe, SAILS)
    for ns in SAILS:
        for field in ("turn_time_s", "energy_j", "final_error_rad", "final_rate_rad_s"):
            assert getattr(together[ns], field) == getattr(alone[ns], field), (ns, field)
    assert together["sail_a"].turn_time_s != together["sail_b"].turn_time_s  # two turns
    assert len(ticks) > 10 and all(b >= a for a, b in zip(ticks, ticks[1:]))


def test_namespaced_nodes_take_the_shipped_files_and_name_their_status(probe, launch):
    """Findings 2: the shipped parameter files apply in a namespace (before: keyed by the
    bare node name, silently ignored: use_sim_time false, the plant the wrong model), and
    every /diagnostics status names its vehicle (before: sail/plant for both)."""
    statuses = {}
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: statuses.update(
        {s.name: s for s in m.status}), 100)
    launch(plant(SAILS), *[n for ns in SAILS for n in flight_software(ns)], probe_node=probe)
    ex = probe.executor_for_test
    for fqn in ("/sail_a/controller", "/sail_b/power_monitor"):
        client = probe.create_client(GetParameters, f"{fqn}/get_parameters")
        assert client.wait_for_service(timeout_sec=10.0), fqn
        future = client.call_async(GetParameters.Request(names=["use_sim_time"]))
        spin_until(probe, ex, future.done, 10.0, f"{fqn}'s parameters")
        assert future.result().values[0].bool_value is True, fqn
    turns(probe, SAILS)
    names = [f"{ns}/{task}" for ns in SAILS for task in ("plant", "controller", "power_monitor")]
    spin_until(probe, ex, lambda: all(n in statuses for n in names), 10.0, "every status")
    for name in names:
        assert statuses[name].level == DiagnosticStatus.OK, (name, statuses[name].message)
    assert "sail/plant" not in statuses


def test_a_second_plant_on_the_domain_is_an_error_naming_both(probe, launch):
    """Finding 2 (two /clock publishers): a second plant process, which makes the clock
    go back, is reported at ERROR on every sail's status, naming both publishers."""
    statuses = {}
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: statuses.update(
        {s.name: s for s in m.status}), 100)
    launch(plant(), NodeSpec("sail_dynamics", "plant", "plant", parameters=PLANT,
                             namespace="intruder"), probe_node=probe)
    spin_until(probe, probe.executor_for_test,
               lambda: "sail/plant" in statuses
               and statuses["sail/plant"].level == DiagnosticStatus.ERROR, 15.0,
               "the ERROR on sail/plant")
    message = statuses["sail/plant"].message
    assert "/plant" in message and "/intruder/plant" in message


def _half_film(stamp_s: int) -> ReflectivityCommand:
    """Half the film low, stamped at ``stamp_s`` (whole seconds), from /test_probe."""
    msg = ReflectivityCommand(center_azimuth_rad=0.0, width_rad=math.pi,
                              reflectivity_inside=0.0, reflectivity_outside=0.9,
                              source="/test_probe")
    msg.header.stamp.sec, msg.header.frame_id = stamp_s, "despun"
    return msg


def test_a_second_writer_on_one_sails_commands_holds_that_sail_safe_and_not_the_other(
        probe, launch):
    """Issue 15, per sail: a rogue node on sail_a/reflectivity_cmd holds sail_a's film
    uniform (the safe pattern, source "") and says ERROR on sail_a/plant naming it;
    sail_b, commanded by the same probe, goes on applying its commands. No hold-policy
    steps (a 60 s lockstep timeout): every period is one the probe commanded."""
    statuses, applied = {}, {ns: {} for ns in SAILS}
    probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: statuses.update(
        {s.name: s for s in m.status}), 100)
    books = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
    reliable = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {}
    for ns in SAILS:
        probe.create_subscription(AppliedReflectivity, f"/{ns}/reflectivity_applied",
                                  lambda m, ns=ns: applied[ns].update({m.header.stamp.sec: m}),
                                  books)
        pubs[ns] = probe.create_publisher(ReflectivityCommand, f"/{ns}/reflectivity_cmd",
                                          reliable)
    launch(plant(SAILS, lockstep_timeout_s=60.0), probe_node=probe)
    ex = probe.executor_for_test
    spin_until(probe, ex, lambda: all(p.get_subscription_count() for p in pubs.values()),
               20.0, "the plant's command readers")
    k = 0

    def periods(n):
        nonlocal k
        for _ in range(n):
            for pub in pubs.values():
                pub.publish(_half_film(k))
            spin_until(probe, ex, lambda: all(k in a for a in applied.values()), 20.0,
                       f"period {k}")
            k += 1
        return {ns: [applied[ns][t] for t in range(k - n, k)] for ns in SAILS}

    alone = periods(3)
    rogue_node = rclpy.create_node("rogue", context=probe.context)
    ex.add_node(rogue_node)
    rogue_node.create_publisher(ReflectivityCommand, "/sail_a/reflectivity_cmd", reliable)
    spin_until(probe, ex, lambda: "sail_a/plant" in statuses
               and statuses["sail_a/plant"].level == DiagnosticStatus.ERROR, 20.0,
               "the ERROR on sail_a/plant")
    message = statuses["sail_a/plant"].message
    contested = periods(3)
    ex.remove_node(rogue_node)
    rogue_node.destroy_node()
    spin_until(probe, ex, lambda: statuses["sail_a/plant"].level != DiagnosticStatus.ERROR,
               20.0, "sail_a's plant to see one writer again")
    resumed = periods(3)
    assert "writers on /sail_a/reflectivity_cmd" in message and "/rogue" in message
    commanded = [("/test_probe", True)] * 3
    for ns in SAILS:
        for part in (alone, resumed):
            assert [(m.source, m.switched_area_m2 > 0) for m in part[ns]] == commanded, ns
    assert [(m.source, m.switched_area_m2) for m in contested["sail_a"]] == [("", 0.0)] * 3
    assert [(m.source, m.switched_area_m2 > 0) for m in contested["sail_b"]] == commanded
    assert statuses["sail_b/plant"].level != DiagnosticStatus.ERROR
