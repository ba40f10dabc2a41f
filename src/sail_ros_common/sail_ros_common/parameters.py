"""ROS parameters of the nodes: every SailParameters field, and each node's own,
declared with description, unit and range, and validated at start-up.

An integer is taken where a float is meant and a whole float where an integer is
(``film_radius_m: 40`` in a parameter file, ``-p film_radius_m:=40``, or a set at run
time), as rclpy's typed parameters would otherwise refuse them.

They are read-only: a node builds its model and loops from them once, so a change
at run time could not be applied and is refused by the parameter service (rclpy's
"read-only parameter" reason) rather than silently accepted. Restart a node with a
new ``--params-file`` to change them.

Glue between rclpy and :mod:`sail_core.params`; no physics here.
"""

from __future__ import annotations

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from sail_core.params import ParameterError, SailParameters


def _descriptor(spec) -> ParameterDescriptor:
    desc = ParameterDescriptor(
        description=f"{spec.description} Unit: {spec.unit}.",
        additional_constraints=f"allowed: {spec.allowed()}", read_only=True)
    if spec.kind == "int":
        desc.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    else:
        # ROS ranges are closed; open ends are enforced by SailParameters itself.
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    return desc


def _number_as(value, default):
    """``value`` as the type of ``default`` when it is the same number (an int for a
    float, a whole float for an int); otherwise ``value`` unchanged."""
    if isinstance(value, bool) or isinstance(default, bool):
        return value
    if isinstance(default, float) and isinstance(value, int):
        try:
            return float(value)
        except OverflowError:
            return value
    if isinstance(default, int) and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _declare(node: Node, name: str, default, descriptor: ParameterDescriptor):
    """``node.declare_parameter``, its override (``--params-file``, ``-p``) first taken
    as the type of ``default`` (:func:`_number_as`); returns the value."""
    # rclpy keeps a node's overrides in Node._parameter_overrides (no public accessor in
    # rclpy 7), and refuses one of another type than the default's at declaration.
    overrides = getattr(node, "_parameter_overrides", {})
    if name in overrides:
        value = _number_as(overrides[name].value, default)
        if value is not overrides[name].value:
            overrides[name] = Parameter(name, value=value)
    if not getattr(node, "_sail_numbers_as_declared", False):
        node.add_pre_set_parameters_callback(
            lambda params: [_as_declared(node, p) for p in params])
        node._sail_numbers_as_declared = True
    return node.declare_parameter(name, default, descriptor).value


def _as_declared(node: Node, param: Parameter) -> Parameter:
    """A parameter set at run time, its number taken as the declared type."""
    if not node.has_parameter(param.name):
        return param
    declared = node.get_parameter(param.name).value
    value = _number_as(param.value, declared)
    return param if value is param.value else Parameter(param.name, value=value)


def declare_sail_parameters(node: Node, names=None, prefix: str = "",
                            base: "SailParameters | None" = None) -> SailParameters:
    """Declare the sail parameters on ``node`` (all of them, or only ``names``), each
    named ``prefix + name``; keep the validated set in ``node.sail_parameters`` (when
    there is no prefix) and return it.

    Values come from the node's parameter overrides (``--params-file``) over ``base``'s
    (default: the paper's); parameters not declared keep their defaults. Every value gets
    the checks of :class:`SailParameters` (ranges and cross-checks): an invalid one
    raises :class:`ParameterError` naming the parameter, the value and the allowed range.
    """
    values = {}
    defaults = base.to_dict() if base is not None else {}
    for spec in SailParameters.specs():
        if names is not None and spec.name not in names:
            continue
        default = defaults.get(spec.name, spec.default)
        default = int(default) if spec.kind == "int" else float(default)
        values[spec.name] = _declare(node, prefix + spec.name, default, _descriptor(spec))
    try:
        params = SailParameters.from_mapping(values)
    except ParameterError as exc:
        if not prefix:
            raise
        raise ParameterError(prefix + exc.key, exc.value, exc.allowed) from None
    if not prefix:
        node.sail_parameters = params
    return params


def declare_node_parameters(node: Node, specs, settable=(), on_set=None) -> dict:
    """Declare the node's own parameters and return ``{name: value}``.

    ``specs``: tuples ``(name, default, description, allowed)`` where ``allowed`` is a
    ``(lo, hi)`` closed range for numbers or a tuple of strings for a choice; booleans
    take ``None``. A value outside ``allowed`` (NaN included) raises
    :class:`ParameterError` naming the parameter, the value and the range.

    The parameters named in ``settable`` (thresholds, timeouts, tolerances) may be set
    while the node runs: each new value is checked against its ``allowed`` (a refusal
    names it, and nothing changes), then ``on_set({name: value, ...})`` applies them.
    All others are read-only.
    """
    values = {}
    for name, default, description, allowed in specs:
        desc = ParameterDescriptor(description=description, read_only=name not in settable)
        if isinstance(allowed, tuple) and allowed and isinstance(allowed[0], str):
            desc.additional_constraints = "one of: " + ", ".join(allowed)
        elif allowed is not None and isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(allowed[0]), to_value=float(allowed[1]), step=0.0)]
        elif allowed is not None and isinstance(default, int) and not isinstance(default, bool):
            desc.integer_range = [IntegerRange(from_value=int(allowed[0]),
                                               to_value=int(allowed[1]), step=1)]
        value = _declare(node, name, default, desc)
        check_node_parameter(name, value, allowed)
        values[name] = value
    if settable:
        node.add_on_set_parameters_callback(_settable_callback(specs, settable, on_set))
    return values


def _settable_callback(specs, settable, on_set):
    allowed_by_name = {name: allowed for name, _, _, allowed in specs if name in settable}

    def callback(parameters):
        changed = {p.name: p.value for p in parameters if p.name in allowed_by_name}
        try:
            for name, value in changed.items():
                check_node_parameter(name, value, allowed_by_name[name])
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if changed and on_set is not None:
            on_set(changed)
        return SetParametersResult(successful=True)
    return callback


def check_node_parameter(name, value, allowed) -> None:
    """Raise ParameterError if ``value`` of parameter ``name`` is outside ``allowed``."""
    if allowed is None:
        return
    if isinstance(allowed[0], str):
        if value not in allowed:
            raise ParameterError(name, value, "one of " + ", ".join(repr(a) for a in allowed))
    elif not (allowed[0] <= value <= allowed[1]):
        raise ParameterError(name, value, f"a number in [{allowed[0]!r}, {allowed[1]!r}]")
