"""Scenario files: what one run of the graph is. Loading, validation, node parameters.

Schema (YAML; every key optional except ``goal``; unknown keys are errors naming the key)::

    name: table1_pi                 # default: the file name
    description: "..."
    model: paper                    # paper | multibody
    with_flywheel: false
    mode: lockstep                  # lockstep | realtime
    speed_factor: 1.0               # realtime only
    control_period_s: 0.1
    parameters:                     # sail parameters, named as in the core (SailParameters)
      sector_angle_rad: 3.141592653589793
    goal:
      target: turn_angle            # turn_angle | spin_axis | sun_angle
      turn_angle_rad: 1.0           # target: turn_angle (about the paper's axis OM)
      spin_axis: [0.0, 0.5, 0.8]    # target: spin_axis (inertial frame)
      sun_angle_rad: 0.3            # target: sun_angle
      strategy: closed_loop         # paper_open_loop | closed_loop | minimum_time |
                                    # minimum_energy | least_time_in_budget
      sector_angle_rad: auto        # a number (rad), an expression like pi/4, or auto
      time_allowance_s: 0           # simulated s; 0 = no limit
      energy_budget_j: 0            # switching energy allowed, J; 0 = no limit
    controller: {arrive_tol_rad: 0.002, ...}   # controller node parameters
    plant: {imu_rate_stddev_rad_s: 0.0, ...}   # plant node parameters (not model/mode/...);
                                    # imu_every: 10 unless estimator: true (then 1)
    power_monitor: {power_budget_w: 10000.0}   # power monitor node parameters
    markers: {tf_period_s: 1.0, markers_period_s: 10.0}   # the markers node (one sail)
    estimator: false                # true: close the loop through sensor_msgs/Imu (the
                                    # plant's body IMU remapped onto attitude_estimate;
                                    # a plant.imu_every that would starve it is refused)
    max_wall_time_s: 600            # give up after this much wall time

Numbers may be written as expressions of pi (``pi/4``, ``2*pi``); an integer is taken
where a float is meant (``film_radius_m: 40``). ``name`` names the run folder
(``runs/NAME-TIME``), so it is one folder name: letters, digits, ``_``, ``-``, ``.`` and
``+``, not starting with ``.`` or ``-``. The node sections take the names the nodes
declare, each checked against its node's type and range. Files are read by
:func:`sail_core.safe_yaml.load_yaml_file` (limits on size, depth and aliases).

Several sails in one domain (one plant hosting them all, one /clock; each sail's
controller and power monitor in its namespace)::

    sails:                          # namespace: what this sail has of its own
      sail_a: {goal: {...}}
      sail_b: {model: multibody, with_flywheel: true, goal: {...}}

Each sail takes the top level's model, with_flywheel, parameters, goal, controller,
plant, power_monitor and estimator, and overrides what it gives (mappings key by key);
mode, speed_factor, control_period_s and max_wall_time_s are the graph's (and there is
no markers node, so no ``markers:``). Each sail is
then a whole scenario: :meth:`Scenario.sails` holds them, and each is the single-sail
run that sail must equal.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from sail_controller.core.reorient_action import Strategy, Target, scenario_name
from sail_core.safe_yaml import YamlFileError, brief, load_yaml_file

from .node_sections import check_estimator_imu, check_node_section, check_timeouts, graph_ranges

SAIL_KEYS = {"model", "with_flywheel", "parameters", "goal", "controller", "plant",
             "power_monitor", "estimator"}
"""What each of several sails may give of its own."""
TOP_KEYS = SAIL_KEYS | {"name", "description", "mode", "speed_factor", "control_period_s",
                        "max_wall_time_s", "sails", "markers"}
GOAL_KEYS = {"target", "turn_angle_rad", "spin_axis", "sun_angle_rad", "strategy",
             "sector_angle_rad", "time_allowance_s", "energy_budget_j"}
# The Reorient constants under their scenario names ("turn_angle", "closed_loop").
TARGETS = {scenario_name(t): int(t) for t in Target}
STRATEGIES = {scenario_name(s): int(s) for s in Strategy}
PLANT_RESERVED = {"model", "with_flywheel", "mode", "speed_factor", "control_period_s"}
RUN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}")
"""A scenario's name: one folder name (``runs/NAME-TIME``), never a path out of ``runs/``."""
IMU_TELEMETRY_EVERY = 10
"""The plant's ``imu_every`` where nothing steers on the IMU (``estimator: false``):
telemetry, at ``film_shape_every``'s default rate; with ``estimator: true`` the plant's
default, every period. ``plant: {imu_every: N}`` sets it."""
MAX_WALL_TIME_S = 7 * 86400.0
"""Longest ``max_wall_time_s``, s: a week. The longest shipped scenario runs for minutes;
past a week a run is not waited for, it is forgotten."""
MAX_TIME_ALLOWANCE_S = float(2**31 - 1)
"""Longest ``goal.time_allowance_s``, s: the goal carries it in a builtin_interfaces
Duration, whose ``sec`` is an int32."""


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the file, the key and the value."""


def parse_number(value, where: str) -> float:
    """A number or an expression of pi (``pi``, ``pi/4``, ``2*pi``, ``0.5pi``), finite."""
    from sail_core.params import parse_number as parse_text

    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ScenarioError(f"{where} = {brief(value)}: must be a number")
    try:
        out = float(value) if not isinstance(value, str) else parse_text(value)
    except (ValueError, OverflowError):
        raise ScenarioError(f"{where} = {brief(value)}: must be a number or an expression "
                            "of pi such as pi/4") from None
    if not math.isfinite(out):
        raise ScenarioError(f"{where} = {brief(value)}: must be finite")
    return out


@dataclass
class Scenario:
    name: str
    path: "Path | None"
    description: str = ""
    model: str = "paper"
    with_flywheel: bool = False
    mode: str = "lockstep"
    speed_factor: float = 1.0
    control_period_s: float = 0.1
    parameters: dict = field(default_factory=dict)
    goal: dict = field(default_factory=dict)
    controller: dict = field(default_factory=dict)
    plant: dict = field(default_factory=dict)
    power_monitor: dict = field(default_factory=dict)
    markers: dict = field(default_factory=dict)
    estimator: bool = False
    max_wall_time_s: float = 600.0
    sails: dict = field(default_factory=dict)   # several sails: {namespace: Scenario}

    def vehicles(self) -> dict:
        """``{namespace: Scenario}``: the sails, or ``{"": self}`` for one sail."""
        return self.sails or {"": self}

    # -- the goal as Reorient fields ------------------------------------------------
    def goal_fields(self) -> dict:
        g = self.goal
        return dict(
            target_type=TARGETS[g["target"]],
            strategy=STRATEGIES[g.get("strategy", "closed_loop")],
            target_turn_angle_rad=g.get("turn_angle_rad", 0.0),
            target_spin_axis=tuple(g.get("spin_axis", (0.0, 0.0, 1.0))),
            target_sun_angle_rad=g.get("sun_angle_rad", 0.0),
            sector_angle_rad=g.get("sector_angle_rad", 0.0),
            time_allowance_s=g.get("time_allowance_s", 0.0),
            energy_budget_j=g.get("energy_budget_j", 0.0))

    # -- the three nodes' parameters ------------------------------------------------
    def plant_parameters(self) -> dict:
        """The plant's parameters; for several sails, the graph's values and each sail's
        own under its name (``sails``, ``sail_a: {model: ..., film_radius_m: ...}``)."""
        if self.sails:
            return _hosting_plant_parameters(self.sails)
        return {"use_sim_time": True,
                "model": self.model, "with_flywheel": self.with_flywheel, "mode": self.mode,
                "speed_factor": self.speed_factor, "control_period_s": self.control_period_s,
                **({} if self.estimator else {"imu_every": IMU_TELEMETRY_EVERY}),
                **self.parameters, **self.plant}

    def controller_parameters(self) -> dict:
        """The controller takes its model of the sail from the plant's sail_description
        (``model_source: plant``), not from a copy of the parameters; a model given in
        the scenario's ``controller:`` section is compared with the plant's."""
        return {"use_sim_time": True, "control_period_s": self.control_period_s,
                "attitude_source": "estimate" if self.estimator else "truth",
                "model_source": "plant", **self.controller}

    def power_monitor_parameters(self) -> dict:
        keep = {k: float(v) for k, v in self.parameters.items() if k == "switching_power_w_m2"}
        return {"use_sim_time": True, **keep, **self.power_monitor}

    def markers_parameters(self) -> dict:
        """The markers node: the film's geometry, and the goal's target for z_B in I as
        the controller resolves it from the sail's initial state (none drawn for a goal
        the controller will refuse)."""
        import numpy as np

        from sail_controller.core.goals import TARGETS, Goal
        from sail_controller.core.reorient_action import GoalError
        from sail_core.observation import initial_observation
        from sail_core.params import SailParameters
        from sail_tools.view import MARKERS_PERIOD_S

        params = SailParameters.from_mapping(self.parameters)
        goal = Goal(**self.goal_fields())
        start = initial_observation(params, self.model, self.with_flywheel)
        try:
            target = TARGETS[Target(goal.target_type)](goal, start, params).axis_inertial
        except GoalError:
            target = np.zeros(3)
        return {"use_sim_time": True, "markers_period_s": MARKERS_PERIOD_S, **self.markers,
                "film_radius_m": params.film_radius_m,
                "hub_radius_m": params.hub_radius_m, "panel_count": params.panel_count,
                "target_axis": [float(v) for v in np.asarray(target)]}


def _choice(data, key, allowed, where, default):
    value = data.get(key, default)
    if value not in allowed:
        raise ScenarioError(f"{where}: '{key}' = {brief(value)}: must be one of "
                            + ", ".join(repr(a) for a in allowed))
    return value


def _mapping(data, key, where) -> dict:
    value = data.get(key, {}) or {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where}: '{key}' must be a mapping of name: value")
    return dict(value)


def load_scenario(path: "str | Path") -> Scenario:
    """Read and validate a scenario file (see the module docstring for the schema)."""
    path = Path(path)
    try:
        data = load_yaml_file(path)
    except YamlFileError as exc:
        raise ScenarioError(str(exc)) from None
    return scenario_from_mapping(data, path)


def scenario_from_mapping(data, path: "Path | None" = None, where: "str | None" = None,
                          sail_of: "str | None" = None) -> Scenario:
    """Validate a scenario's mapping; ``sail_of``: the name of the scenario of several
    sails this one is a sail of (its name is then ``NAME/NS``)."""
    where = where or (str(path) if path else "<scenario>")
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: must be a mapping with at least a 'goal'")
    unknown = set(data) - TOP_KEYS
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {_names(unknown)}; allowed: "
                            f"{sorted(TOP_KEYS)}")
    name = data.get("name", path.stem if path else "scenario")
    if sail_of is None and (not isinstance(name, str) or not RUN_NAME.fullmatch(name)):
        origin = "" if "name" in data else " (the file name)"
        raise ScenarioError(f"{where}: 'name' = {brief(name)}{origin}: must be one folder "
                            "name of letters, digits, _ - . + (it names the run folder "
                            "runs/NAME-TIME)")
    if "sails" in data:
        return _several_sails(data, path, where, name)
    if "goal" not in data:
        raise ScenarioError(f"{where}: 'goal' is missing")
    sc = Scenario(name=name, path=path, description=str(data.get("description", "")))
    sc.model = _choice(data, "model", ("paper", "multibody"), where, "paper")
    sc.mode = _choice(data, "mode", ("lockstep", "realtime"), where, "lockstep")
    for key in ("with_flywheel", "estimator"):
        value = data.get(key, False)
        if not isinstance(value, bool):
            raise ScenarioError(f"{where}: '{key}' = {brief(value)}: must be true or false")
        setattr(sc, key, value)
    for key, (lo, hi) in graph_ranges(MAX_WALL_TIME_S).items():
        if key in data:
            value = parse_number(data[key], f"{where}: '{key}'")
            if not lo <= value <= hi:
                raise ScenarioError(f"{where}: '{key}' = {value!r}: must be in "
                                    f"[{lo!r}, {hi!r}]")
            setattr(sc, key, value)
    sc.parameters = {k: (parse_number(v, f"{where}: parameters.{k}")
                         if not isinstance(v, int) or isinstance(v, bool) else v)
                     for k, v in _mapping(data, "parameters", where).items()}
    _check_sail_parameters(sc.parameters, where)
    sc.controller = _mapping(data, "controller", where)
    sc.power_monitor = _mapping(data, "power_monitor", where)
    sc.plant = _mapping(data, "plant", where)
    sc.markers = _mapping(data, "markers", where)
    if "target_axis" in sc.markers:
        raise ScenarioError(f"{where}: markers.target_axis is the goal's (the runner draws "
                            "the target the controller resolves from it)")
    try:
        for section in ("controller", "power_monitor", "markers"):
            check_node_section(section, getattr(sc, section))
        check_node_section("plant", sc.plant, sail_base=sc.parameters)
        check_timeouts(sc.controller, sc.plant, sc.mode)
        check_estimator_imu(sc.controller, sc.plant, sc.estimator)
    except ValueError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    reserved = PLANT_RESERVED & set(sc.plant)
    if reserved:
        raise ScenarioError(f"{where}: plant.{sorted(reserved)[0]} belongs at the top level")

    goal = data["goal"]
    if not isinstance(goal, dict):
        raise ScenarioError(f"{where}: 'goal' must be a mapping")
    if unknown := set(goal) - GOAL_KEYS:
        raise ScenarioError(f"{where}: unknown goal key(s) {_names(unknown)}; allowed: "
                            f"{sorted(GOAL_KEYS)}")
    g = {"target": _choice(goal, "target", tuple(TARGETS), f"{where}: goal", None),
         "strategy": _choice(goal, "strategy", tuple(STRATEGIES), f"{where}: goal",
                             "closed_loop")}
    needs = {"turn_angle": "turn_angle_rad", "spin_axis": "spin_axis",
             "sun_angle": "sun_angle_rad"}[g["target"]]
    if needs not in goal:
        raise ScenarioError(f"{where}: goal.target = {g['target']!r} needs goal.{needs}")
    for key in ("turn_angle_rad", "sun_angle_rad", "time_allowance_s", "energy_budget_j"):
        if key in goal:
            g[key] = parse_number(goal[key], f"{where}: goal.{key}")
    if g.get("energy_budget_j", 0.0) < 0.0:
        raise ScenarioError(f"{where}: goal.energy_budget_j = {g['energy_budget_j']!r}: "
                            "must be >= 0 J (0 = no limit)")
    if not 0.0 <= g.get("time_allowance_s", 0.0) <= MAX_TIME_ALLOWANCE_S:
        raise ScenarioError(f"{where}: goal.time_allowance_s = {g['time_allowance_s']!r}: "
                            f"must be in [0, {MAX_TIME_ALLOWANCE_S!r}] s (0 = no limit)")
    if "spin_axis" in goal:
        axis = goal["spin_axis"]
        if not (isinstance(axis, list) and len(axis) == 3):
            raise ScenarioError(f"{where}: goal.spin_axis = {brief(axis)}: must be a list of 3 "
                                "numbers (a direction in the inertial frame)")
        g["spin_axis"] = [parse_number(v, f"{where}: goal.spin_axis") for v in axis]
    sector = goal.get("sector_angle_rad", "auto")
    g["sector_angle_rad"] = 0.0 if sector == "auto" else \
        parse_number(sector, f"{where}: goal.sector_angle_rad")
    sc.goal = g
    return sc


def _several_sails(data: dict, path, where: str, name: str) -> Scenario:
    """A scenario of several sails: each a whole scenario of its own (module docstring)."""
    # The plant's rule for a sail's name, checked before any process starts.
    from sail_dynamics.nodes.plant_node import SAIL_NAME

    sails = data["sails"]
    if not isinstance(sails, dict) or not sails:
        raise ScenarioError(f"{where}: 'sails' must be a mapping of namespace: settings")
    if "markers" in data:
        raise ScenarioError(f"{where}: 'markers' with 'sails': the markers node draws one "
                            "sail, and a run of several has none")
    graph = {k: v for k, v in data.items() if k != "sails"}
    vehicles = {}
    for ns, own in sails.items():
        at = f"{where}: sails.{ns}"
        if not isinstance(ns, str) or not SAIL_NAME.fullmatch(ns):
            raise ScenarioError(f"{where}: sails: {brief(ns)} is not a namespace (letters, digits "
                                "and _, starting with a letter)")
        own = own or {}
        if not isinstance(own, dict):
            raise ScenarioError(f"{at}: must be a mapping")
        if unknown := set(own) - SAIL_KEYS:
            raise ScenarioError(f"{at}: unknown key(s) {_names(unknown)}; a sail may give "
                                f"{sorted(SAIL_KEYS)} (the others are the graph's)")
        merged = {**graph, "name": f"{name}/{ns}"}
        for key, value in own.items():
            both = isinstance(value, dict) and isinstance(graph.get(key), dict)
            merged[key] = {**graph[key], **value} if both else value
        vehicles[ns] = scenario_from_mapping(merged, path, where=at, sail_of=name)
    first = next(iter(vehicles.values()))
    sc = Scenario(name=name, path=path, description=str(data.get("description", "")),
                  mode=first.mode, speed_factor=first.speed_factor,
                  control_period_s=first.control_period_s,
                  max_wall_time_s=first.max_wall_time_s, sails=vehicles)
    try:
        sc.plant_parameters()
    except ScenarioError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return sc


def _hosting_plant_parameters(sails: dict) -> dict:
    """One plant for ``sails``: a sail's model, flywheel, IMU and sail parameters are its
    own; every other plant parameter is the plant's, and must be the same for all."""
    from sail_core.params import SailParameters
    from sail_dynamics.nodes.plant_node import PER_SAIL

    own_keys = set(PER_SAIL) | {spec.name for spec in SailParameters.specs()}
    shared = {ns: {k: v for k, v in sail.plant_parameters().items() if k not in own_keys}
              for ns, sail in sails.items()}
    first, *others = shared
    for ns in others:
        for key in sorted(set(shared[ns]) | set(shared[first])):
            if shared[ns].get(key, "(unset)") != shared[first].get(key, "(unset)"):
                raise ScenarioError(
                    f"sails.{ns}: plant parameter {key} = {shared[ns].get(key, '(unset)')!r} "
                    f"differs from sails.{first}'s ({shared[first].get(key, '(unset)')!r}): "
                    "one plant hosts every sail, and it is the plant's")
    values = {"sails": list(sails), **shared[first]}
    for ns, sail in sails.items():
        values[ns] = {k: v for k, v in sail.plant_parameters().items() if k in own_keys}
    return values


def _check_sail_parameters(values: dict, where: str) -> None:
    """Validate the sail parameters with the plant core's own rules, when importable.

    The runner is operator tooling, not a node: it may use the plant's parameter
    vocabulary so that a bad value is named before any process starts.
    """
    from sail_core.params import ParameterError, SailParameters

    try:
        SailParameters.from_mapping(values)
    except ParameterError as exc:
        raise ScenarioError(f"{where}: parameters: {exc}") from None


def _names(keys) -> str:
    """Keys for a message, sorted as text (a file's keys may be of any type)."""
    return brief(sorted(str(k) for k in keys))

