"""Graph tier, issue 15: strings and arrays past their bounds are refused by the real
nodes, and the refusal on ``/diagnostics`` names the field and its bound without quoting
the value.

A plain rclpy probe sends each hostile message to the node that reads it:

- the plant's own ``sail_description`` with ``parameter_names`` holding one real name a
  million times (on main the controller took it, and kept the whole message as the
  plant's description; the power monitor took its speed factor);
- a ``sail_state`` (controller), a ``reflectivity_cmd`` (plant) and a
  ``reflectivity_applied`` (power monitor) whose ``header.frame_id`` is 1 MB (on main
  the refusal quoted it whole: the node logged it and sent it in ``refused_last`` on
  every /diagnostics message).

Then a turn ends NONE with energy equal to eq (21) summed over the plant's applied
reports (the monitor's compensated sum against a plain sum, 1e-9).
"""

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from fault_helpers import FaultGraph
from sail_controller.core.goals import Goal
from sail_core.params import SailParameters
from sail_dynamics.core.models import make_plant
from sail_msgs.action import Reorient
from sail_msgs.msg import AppliedReflectivity, ReflectivityCommand, SailDescription, SailState
from sail_ros_common import qos
from sail_tools.closed_loop import fly_goal

W_S = 7.0                        # the paper's switching_power_w_m2, W/m^2
BOOKS_REL = 1e-9
HUGE = 10**6                     # elements of an array, characters of a string
MAX_LINE_CHARS = 300             # a refusal is one line of the log and of /diagnostics
TURN = {
    "name": "bounds_turn", "model": "paper", "with_flywheel": False, "control_period_s": 0.5,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
HOSTILE_WRITER = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_strings_and_arrays_past_their_bounds_are_refused_by_name_and_cost_nothing(tmp_path):
    with FaultGraph(dict(TURN), tmp_path / "bounds") as fg:
        seen = []
        fg.node.create_subscription(SailDescription, "sail_description", seen.append,
                                    qos.LATCHED)
        plant = fg.spin_until(lambda: seen and seen[0], 10.0, "the plant's description")

        def refused(status: str, field: str, says: str, before: int):
            """Wait until ``status`` counts a refusal more than ``before`` and its last
            names ``field``; return that line."""
            def last():
                count = int(fg.value(status, "refused_total") or 0)
                line = fg.value(status, "refused_last") or ""
                return line if count > before and field in line else None
            line = fg.spin_until(last, 20.0, f"{status} to refuse {field}")
            assert len(line) <= MAX_LINE_CHARS, line[:MAX_LINE_CHARS]
            assert says in line, line
            return line

        def count(status: str) -> int:
            fg.spin_until(lambda: fg.value(status, "refused_total") is not None, 10.0,
                          f"{status}'s status")
            return int(fg.value(status, "refused_total"))

        # One real name a million times (the values are the plant's film radius).
        before = {s: count(s) for s in ("sail/controller", "sail/power_monitor")}
        hostile = SailDescription(
            header=plant.header, model=plant.model, has_flywheel=plant.has_flywheel,
            mode=plant.mode, control_period_s=plant.control_period_s,
            speed_factor=plant.speed_factor, plant_run_id=plant.plant_run_id,
            parameter_names=["film_radius_m"] * HUGE, parameter_values=[40.0] * HUGE)
        writer = fg.node.create_publisher(SailDescription, "sail_description", HOSTILE_WRITER)
        writer.publish(hostile)
        for status in before:
            refused(status, "parameter_names", "parameter_names has 1000000 elements: "
                    "at most 256", before[status])
        fg.node.destroy_publisher(writer)

        frame = Header(frame_id="x" * HUGE)
        quoted = "header.frame_id = a string of 1000000 characters"
        for topic, msg_type, status in (
                ("sail_state", SailState, "sail/controller"),
                ("reflectivity_cmd", ReflectivityCommand, "sail/plant"),
                ("reflectivity_applied", AppliedReflectivity, "sail/power_monitor")):
            before = count(status)
            writer = fg.node.create_publisher(msg_type, topic, HOSTILE_WRITER)
            fg.spin_until(lambda: writer.get_subscription_count() >= 1, 10.0,
                          f"a reader of {topic}")
            writer.publish(msg_type(header=frame))
            refused(status, "header.frame_id", quoted, before)
            fg.node.destroy_publisher(writer)

        fg.spin_until(lambda: all(len(fg.node.get_publishers_info_by_topic(t)) <= 1 for t in (
            "sail_state", "reflectivity_cmd", "reflectivity_applied")), 30.0,
            "the hostile writers to leave discovery")
        result = fg.result(fg.send_goal())
        fg.wait_books_settled(result)
        reference = fg.applied_energy_j(W_S)
        fg.graph.check()
        codes = fg.graph.stop()
    assert codes == dict.fromkeys(codes, 0), codes
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    assert result.energy_j == pytest.approx(reference, rel=BOOKS_REL)


def test_a_plant_that_starts_during_a_contest_is_believed_once_it_is_over(tmp_path):
    """A neighbour's writer on sail_description when the plant starts: the plant's first
    (latched, once) description came while the monitor counted two writers, was refused
    'announced while contested', and was never heard again: every period was held and
    every goal ended NO_ENERGY (this file's first test, under load in CI). Once the
    neighbour leaves, the monitor reads the latched topic again and believes the plant."""
    monitor = "sail/power_monitor"
    with FaultGraph(dict(TURN), tmp_path / "late", nodes=("power_monitor", "controller")) as fg:
        neighbour = fg.node.create_publisher(SailDescription, "sail_description",
                                             HOSTILE_WRITER)
        with fg.apart("plant"):
            fg.spin_until(lambda: "announced while 2 writers on sail_description"
                          in (fg.value(monitor, "refused_last") or ""), 20.0,
                          "the monitor to refuse the plant's announcement while contested")
            fg.node.destroy_publisher(neighbour)
            run = fg.spin_until(lambda: fg.value(monitor, "plant_announced"), 20.0,
                                "the monitor to believe the plant once the neighbour left")
            result = fg.result(fg.send_goal())
            fg.wait_books_settled(result)
            reference = fg.applied_energy_j(W_S)
            fg.graph.check()
    assert run == next(iter(fg.applied))[0]
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    # Reference: eq (21) over the plant's own applied reports.
    assert result.energy_j == pytest.approx(reference, rel=BOOKS_REL)


def test_a_forged_description_changes_neither_the_controllers_plant_run_nor_its_model(
        tmp_path):
    """A neighbour's well-formed sail_description of another run and half the film
    radius, while the plant runs: on main the controller believed it (its plant_run_id
    became the forger's; with model_source: plant it planned the turn with the forged
    film). Now it is refused ('announced while 2 writers on sail_description'), the
    controller says ERROR naming the topic while the neighbour writes, and the turn after
    it left is the plant's own."""
    controller = "sail/controller"
    spec = dict(TURN, controller={"arrive_tol_rad": 2e-3, "rate_tol_rad_s": 2e-5})
    with FaultGraph(spec, tmp_path / "forged") as fg:
        seen = []
        fg.node.create_subscription(SailDescription, "sail_description", seen.append,
                                    qos.LATCHED)
        plant = fg.spin_until(lambda: seen and seen[0], 10.0, "the plant's description")
        names = list(plant.parameter_names)
        values = list(plant.parameter_values)
        values[names.index("film_radius_m")] *= 0.5
        forged = SailDescription(
            header=plant.header, model=plant.model, has_flywheel=plant.has_flywheel,
            mode=plant.mode, control_period_s=plant.control_period_s,
            speed_factor=plant.speed_factor, plant_run_id="f00dfeed",
            parameter_names=names, parameter_values=values)
        writer = fg.node.create_publisher(SailDescription, "sail_description", HOSTILE_WRITER)
        writer.publish(forged)
        refused = fg.spin_until(
            lambda: "'f00dfeed' announced while" in (fg.value(controller, "refused_last")
                                                     or "") and fg.value(controller,
                                                                         "refused_last"),
            20.0, "the controller to refuse the forged description")
        fg.spin_until(lambda: "writers on /sail_description" in
                      fg.diagnostics[controller].message, 20.0,
                      "the controller to say ERROR naming sail_description")
        assert fg.value(controller, "plant_run_id") == plant.plant_run_id
        fg.node.destroy_publisher(writer)
        fg.spin_until(lambda: len(fg.node.get_publishers_info_by_topic("sail_description"))
                      <= 1, 30.0, "the neighbour to leave discovery")
        result = fg.result(fg.send_goal())
        fg.graph.check()
    assert "2 writers on /sail_description" in refused, refused
    assert fg.value(controller, "plant_run_id") == plant.plant_run_id
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    # Reference: the same goal flown on the plant's own sail by the ROS-free loop (the
    # graph's law, test_graph_turns.py): the same periods to the last one.
    sc = fg.sc
    flown = fly_goal(make_plant(sc.model, SailParameters.from_mapping(sc.parameters),
                                sc.with_flywheel),
                     Goal(**sc.goal_fields()), sc.control_period_s,
                     sc.controller["arrive_tol_rad"], sc.controller["rate_tol_rad_s"])
    assert result.turn_time_s == pytest.approx(flown.time_s, abs=1e-9)
