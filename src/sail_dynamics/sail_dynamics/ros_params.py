"""ROS parameters of the plant: every SailParameters field, declared with its
description and range, and validated as one set on every change.

Glue between rclpy and :mod:`sail_dynamics.core.params`; no physics here.
"""

from __future__ import annotations

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node

from .core.params import ParameterError, SailParameters


def _descriptor(spec) -> ParameterDescriptor:
    desc = ParameterDescriptor(
        description=f"{spec.description} Unit: {spec.unit}.",
        additional_constraints=f"allowed: {spec.allowed()}")
    if spec.kind == "int":
        desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    else:
        # ROS ranges are closed; open ends are enforced by SailParameters itself.
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    return desc


def declare_sail_parameters(node: Node) -> SailParameters:
    """Declare every sail parameter on ``node``; keep the validated set in
    ``node.sail_parameters`` and return it.

    Values come from the node's parameter overrides (``--params-file``) over the
    paper's defaults. An invalid value raises :class:`ParameterError` naming the
    parameter, the value and the allowed range. Later changes through the parameter
    services are validated the same way and refused as a whole if invalid.
    """
    values = {}
    for spec in SailParameters.specs():
        default = int(spec.default) if spec.kind == "int" else float(spec.default)
        values[spec.name] = node.declare_parameter(
            spec.name, default, _descriptor(spec)).value
    node.sail_parameters = SailParameters.from_mapping(values)

    def on_set(changes):
        try:
            node.sail_parameters = SailParameters.from_mapping(
                {p.name: p.value for p in changes if p.name in values},
                base=node.sail_parameters)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return node.sail_parameters
