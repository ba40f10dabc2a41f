"""The node sections of a scenario (``plant:``, ``controller:``, ``power_monitor:``) and
its graph numbers, checked against what the nodes declare, before any process starts: a
misspelt name or a value of the wrong type is named, not ignored by the node or found
only when it exits."""

from __future__ import annotations

import math

from sail_controller.core.model import MODEL_PARAMETER_NAMES
from sail_controller.nodes import controller_node, power_monitor_node
from sail_core.params import ParameterError, SailParameters
from sail_core.safe_yaml import brief
from sail_dynamics.nodes import plant_node
from sail_ros_common.parameters import check_node_parameter
from sail_tools.nodes import markers_node

MARKERS_RESERVED = {"target_axis"}
"""Markers node parameters a scenario does not give: the target axis is the goal's."""


def graph_ranges(max_wall_time_s: float) -> dict:
    """``{key: (lo, hi)}`` of a scenario's graph numbers: the plant's own ranges for its
    period and speed factor, and (1 s, ``max_wall_time_s``) for ``max_wall_time_s``."""
    plant = {name: allowed for name, _, _, allowed in plant_node.NODE_PARAMETERS}
    return {"speed_factor": plant["speed_factor"],
            "control_period_s": plant["control_period_s"],
            "max_wall_time_s": (1.0, max_wall_time_s)}


def check_node_section(section: str, values: dict, sail_base: "dict | None" = None) -> None:
    """Raise ValueError, naming the key, unless every value of a scenario's node section
    (``plant``, ``controller``, ``power_monitor``, ``markers``) is a parameter the node
    declares, of its declared type and in its range; the plant and the controller also
    take sail parameters, checked by SailParameters together, over ``sail_base`` (the
    sail parameters the node is also given: the scenario's ``parameters`` for the
    plant), as the node will hold them: a hub whose two inertias are both 10 % heavier
    is a rigid body, though either alone breaks the triangle inequality."""
    specs, sail_names = {
        "plant": (plant_node.NODE_PARAMETERS, {s.name for s in SailParameters.specs()}),
        "controller": (controller_node.NODE_PARAMETERS, set(MODEL_PARAMETER_NAMES)),
        "power_monitor": (power_monitor_node.NODE_PARAMETERS, set()),
        "markers": ([p for p in markers_node.NODE_PARAMETERS if p[0] not in MARKERS_RESERVED],
                    set())}[section]
    declared = {name: (default, allowed) for name, default, _, allowed in specs}
    sail = {}
    for key, value in values.items():
        at = f"{section}.{key}" if isinstance(key, str) and key.isidentifier() \
            else f"{section}: {brief(key)}"
        if key == "use_sim_time":
            continue
        if key in sail_names and key not in declared:
            sail[key] = value
            continue
        if key not in declared:
            more = " and sail parameters (docs/parameters.md)" if sail_names else ""
            raise ValueError(f"{at}: the {section} node has no such parameter; it has "
                             f"{', '.join(sorted(declared))}{more}")
        default, allowed = declared[key]
        if not _same_kind(value, default):
            raise ValueError(f"{at} = {brief(value)}: must be {_kind_name(default)}")
        try:
            check_node_parameter(key, value, allowed)
        except ParameterError as exc:
            raise ValueError(f"{section}: {exc}") from None
    if sail:
        try:
            SailParameters.from_mapping({**(sail_base or {}), **sail})
        except ParameterError as exc:
            raise ValueError(f"{section}: {exc}") from None


def check_timeouts(controller: dict, plant: dict, mode: str) -> None:
    """Raise ValueError unless, in lockstep, the controller's ``state_timeout_s`` exceeds
    the plant's ``lockstep_timeout_s`` (each the section's value or the node's default).
    An idle lockstep plant publishes its state again only every ``lockstep_timeout_s`` of
    wall time, and a goal waits for that state: with a shorter state timeout a goal sent
    at the wrong moment ends NO_STATE before its first period (the stall test of
    test/test_faults.py failed so, now and then, with 1.5 s against the default 2 s)."""
    if mode != "lockstep":
        return
    state_s = float(controller.get("state_timeout_s",
                                   _default(controller_node.NODE_PARAMETERS, "state_timeout_s")))
    lockstep_s = float(plant.get("lockstep_timeout_s",
                                 _default(plant_node.NODE_PARAMETERS, "lockstep_timeout_s")))
    if not state_s > lockstep_s:
        raise ValueError(f"controller.state_timeout_s = {state_s!r} s must exceed "
                         f"plant.lockstep_timeout_s = {lockstep_s!r} s: an idle lockstep plant "
                         "publishes its state only that often, so a goal could end NO_STATE "
                         "before its first state")


def check_estimator_imu(controller: dict, plant: dict, estimator: bool) -> None:
    """Raise ValueError if, with ``estimator`` (the plant's ``imu`` remapped onto the
    controller's ``attitude_estimate``), the IMU comes too seldom for the controller: a
    state takes an estimate stamped within ``estimate_tolerance_periods`` of it and waits
    for one otherwise, so with ``imu_every`` periods between two IMU messages a state may
    be ``imu_every - 1`` periods from the nearest one before it, and would wait
    ``estimate_timeout_s`` and end the goal NO_STATE."""
    if not estimator:
        return
    every = int(plant.get("imu_every", _default(plant_node.NODE_PARAMETERS, "imu_every")))
    tolerance = float(controller.get("estimate_tolerance_periods", _default(
        controller_node.NODE_PARAMETERS, "estimate_tolerance_periods")))
    if every - 1 > tolerance:
        raise ValueError(f"plant.imu_every = {every!r} with estimator: true: the controller "
                         "steers on the plant's imu, and a state waits for an estimate "
                         f"within controller.estimate_tolerance_periods = {tolerance!r} "
                         f"periods of it, but the IMU comes only every {every} periods; set "
                         f"plant.imu_every to 1 (or the tolerance to at least {every - 1})")


def _default(specs, name: str):
    return next(default for key, default, _, _ in specs if key == name)


def _same_kind(value, default) -> bool:
    """``value`` can stand for a node parameter whose default is ``default`` (an integer
    where a float is meant, a whole float where an integer is)."""
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(default, bool) and isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, float) and math.isfinite(value) or isinstance(value, int)
    if isinstance(default, int):
        return isinstance(value, int) or (isinstance(value, float) and value.is_integer())
    return isinstance(value, type(default))


def _kind_name(default) -> str:
    return {bool: "true or false", float: "a number", int: "an integer",
            str: "a string"}.get(type(default), f"a {type(default).__name__}")
