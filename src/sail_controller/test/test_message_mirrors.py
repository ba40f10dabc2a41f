"""Message tier: the core's mirrors of the generated messages agree with them, and the
controller's outputs become messages unchanged (messages built without a context; one
test makes the controller node to read its parameter descriptors)."""

import math

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.parameter import Parameter

from sail_controller.core.model import MODEL_PARAMETER_NAMES
from sail_controller.core.reorient_action import (
    MESSAGE_PREFIX,
    ErrorCode,
    Phase,
    Strategy,
    Target,
    message_name,
)
from sail_controller.nodes.controller_node import ControllerNode
from sail_controller.nodes.reorient_request import feedback_msg, result_msg
from sail_controller.supervision.goal_supervisor import Feedback, GoalResult
from sail_core.params import SailParameters
from sail_core.status import Level
from sail_msgs.action import Reorient

MIRRORS = {Reorient.Goal: (Target, Strategy), Reorient.Result: (ErrorCode,),
           Reorient.Feedback: (Phase,)}


def _constants(message_type) -> dict:
    return {name: getattr(message_type, name) for name in dir(message_type)
            if name.isupper() and isinstance(getattr(message_type, name), int)}


@pytest.mark.parametrize("message_type", list(MIRRORS), ids=lambda t: t.__name__)
def test_every_reorient_constant_has_a_core_member_of_the_same_name_and_value(message_type):
    mirrored = {message_name(m): int(m) for enum in MIRRORS[message_type] for m in enum}
    # Both ways: nothing in the message that the core lacks, nothing in the core the
    # message lacks, and the same value under each name.
    assert _constants(message_type) == mirrored
    assert set(MESSAGE_PREFIX) == {e for enums in MIRRORS.values() for e in enums}


def test_levels_are_those_of_diagnostic_status():
    assert {level.name: bytes([level]) for level in Level} == {
        "OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
        "ERROR": DiagnosticStatus.ERROR}


def test_feedback_and_result_become_messages_unchanged():
    fb = feedback_msg(Feedback(0.25, 3_500_000_001, 12.5, 2.5, Phase.BRAKE))
    assert (fb.remaining_error_rad, fb.time_elapsed.sec, fb.time_elapsed.nanosec, fb.energy_j,
            fb.power_w, fb.phase) == (0.25, 3, 500_000_001, 12.5, 2.5,
                                      Reorient.Feedback.PHASE_BRAKE)
    res = result_msg(GoalResult(ErrorCode.ABORTED, "stalled", 4.0,
                                                sector_angle_rad=math.pi))
    assert (res.error_code, res.error_msg, res.turn_time_s, res.sector_angle_rad) == \
        (Reorient.Result.ABORTED, "stalled", 4.0, math.pi)
    # NaN is "unknown" in the result (Reorient.action).
    assert math.isnan(res.energy_j) and math.isnan(res.final_error_rad) \
        and math.isnan(res.final_rate_rad_s)


def test_the_controller_declares_its_model_with_the_sail_parameters_units_and_ranges():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = ControllerNode(context=context,
                              parameter_overrides=[Parameter("hub_radius_m", value=4.0)])
        specs = {s.name: s for s in SailParameters.specs()}
        for name in MODEL_PARAMETER_NAMES:
            desc = node.describe_parameter(name)
            spec = specs[name]
            # Reference: the parameter's own metadata in sail_core.params.
            assert f"Unit: {spec.unit}." in desc.description, name
            assert desc.additional_constraints == f"allowed: {spec.allowed()}", name
            assert (desc.floating_point_range[0].from_value,
                    desc.floating_point_range[0].to_value) == (spec.lo, spec.hi), name
        assert node.supervisor.params.hub_radius_m == 4.0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
