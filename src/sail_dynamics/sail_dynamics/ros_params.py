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


def declare_node_parameters(node: Node, specs) -> dict:
    """Declare the node's own parameters and return ``{name: value}``.

    ``specs``: tuples ``(name, default, description, allowed)`` where ``allowed`` is a
    ``(lo, hi)`` closed range for numbers or a tuple of strings for a choice; booleans
    take ``None``. A value outside ``allowed`` raises :class:`ParameterError` naming the
    parameter, the value and the range; later changes are refused the same way.
    """
    values, checks = {}, {}
    for name, default, description, allowed in specs:
        desc = ParameterDescriptor(description=description)
        if isinstance(allowed, tuple) and allowed and isinstance(allowed[0], str):
            desc.additional_constraints = "one of: " + ", ".join(allowed)
        elif allowed is not None and isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(allowed[0]), to_value=float(allowed[1]), step=0.0)]
        elif allowed is not None and isinstance(default, int) and not isinstance(default, bool):
            desc.integer_range = [IntegerRange(from_value=int(allowed[0]),
                                               to_value=int(allowed[1]), step=1)]
        checks[name] = allowed
        value = node.declare_parameter(name, default, desc).value
        _check_node_parameter(name, value, allowed)
        values[name] = value

    def on_set(changes):
        for p in changes:
            if p.name in checks:
                try:
                    _check_node_parameter(p.name, p.value, checks[p.name])
                except ParameterError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values


def _check_node_parameter(name, value, allowed):
    if allowed is None:
        return
    if isinstance(allowed[0], str):
        if value not in allowed:
            raise ParameterError(name, value, "one of " + ", ".join(repr(a) for a in allowed))
    elif not (allowed[0] <= value <= allowed[1]):
        raise ParameterError(name, value, f"a number in [{allowed[0]!r}, {allowed[1]!r}]")
