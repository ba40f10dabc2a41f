"""Declaring the controller package's ROS parameters with descriptions and ranges.

``specs`` are tuples ``(name, default, description, allowed)``: ``allowed`` is a closed
``(lo, hi)`` range for numbers, a tuple of strings for a choice, or None. A value
outside it is refused with a message naming the parameter, the value and the range,
at start-up (ValueError) and on later changes (the set is refused).
"""

from __future__ import annotations

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node


def check(name, value, allowed) -> None:
    """Raise ValueError if ``value`` of parameter ``name`` is outside ``allowed``."""
    if allowed is None:
        return
    if isinstance(allowed[0], str):
        if value not in allowed:
            raise ValueError(f"parameter '{name}' = {value!r} is invalid: allowed one of "
                             + ", ".join(repr(a) for a in allowed))
    elif not (allowed[0] <= value <= allowed[1]):
        raise ValueError(f"parameter '{name}' = {value!r} is invalid: allowed a number in "
                         f"[{allowed[0]!r}, {allowed[1]!r}]")


def declare(node: Node, specs) -> dict:
    """Declare ``specs`` on ``node``; return ``{name: value}`` (see the module doc)."""
    values, ranges = {}, {}
    for name, default, description, allowed in specs:
        desc = ParameterDescriptor(description=description)
        if allowed is not None and isinstance(allowed[0], str):
            desc.additional_constraints = "one of: " + ", ".join(allowed)
        elif allowed is not None and isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(allowed[0]), to_value=float(allowed[1]), step=0.0)]
        elif allowed is not None and isinstance(default, int) and not isinstance(default, bool):
            desc.integer_range = [IntegerRange(from_value=int(allowed[0]),
                                               to_value=int(allowed[1]), step=1)]
        ranges[name] = allowed
        values[name] = node.declare_parameter(name, default, desc).value
        check(name, values[name], allowed)

    def on_set(changes):
        for p in changes:
            if p.name in ranges:
                try:
                    check(p.name, p.value, ranges[p.name])
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    return values
