"""Scenario files: the schema, and errors that name the key (no processes started)."""

import math

import pytest

from sail_bringup.paths import scenarios_dir
from sail_bringup.scenario import ScenarioError, load_scenario, scenario_from_mapping
from sail_controller.core.reorient_action import Strategy

SCENARIOS = scenarios_dir()          # the installed scenarios (share/sail_bringup)
GOAL = {"target": "turn_angle", "turn_angle_rad": 1.0}


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path):
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert sc.plant_parameters()["use_sim_time"] is True


def test_pi_expressions_and_node_parameters():
    sc = scenario_from_mapping({"parameters": {"sector_angle_rad": "pi/4"},
                                "goal": {**GOAL, "sector_angle_rad": "pi/2"},
                                "controller": {"arrive_tol_rad": 0.001}})
    assert sc.parameters["sector_angle_rad"] == math.pi / 4
    assert sc.goal_fields()["sector_angle_rad"] == math.pi / 2
    # The controller takes its model of the sail from the plant, not from a copy.
    assert sc.controller_parameters()["arrive_tol_rad"] == 0.001
    assert sc.controller_parameters()["model_source"] == "plant"
    assert "sector_angle_rad" not in sc.controller_parameters()
    assert sc.goal_fields()["strategy"] == Strategy.CLOSED_LOOP     # by default


def test_a_state_timeout_above_the_lockstep_timeout_or_in_realtime_is_taken():
    # The stall test's pair (test/test_faults.py), and realtime, where the plant runs on.
    sc = scenario_from_mapping({"goal": GOAL, "controller": {"state_timeout_s": 1.5},
                                "plant": {"lockstep_timeout_s": 0.5}})
    assert sc.controller_parameters()["state_timeout_s"] == 1.5
    scenario_from_mapping({"goal": GOAL, "mode": "realtime",
                           "controller": {"state_timeout_s": 1.5}})


def test_a_plant_section_gives_the_sail_the_plant_flies_checked_as_a_whole():
    """A sail that is not the controller's model: the plant's section gives a hub 10 %
    heavier about every axis (both inertias), the controller keeps its own. Each inertia
    was checked alone against the other's default, so the pair, a rigid body, was
    refused for the triangle inequality (I_spin 20 047 > 2 x I_transverse 20 000 kg m^2,
    the defaults: sail_core.params); the whole mapping over the scenario's parameters is
    what the plant node holds, and what is checked now."""
    from sail_core.params import SailParameters

    nominal = SailParameters()
    heavier = {"inertia_spin_kg_m2": 1.1 * nominal.inertia_spin_kg_m2,
               "inertia_transverse_kg_m2": 1.1 * nominal.inertia_transverse_kg_m2}
    sc = scenario_from_mapping({"goal": GOAL, "plant": heavier,
                                "controller": {"model_source": "parameters"}})
    assert {k: sc.plant_parameters()[k] for k in heavier} == heavier
    assert "inertia_spin_kg_m2" not in sc.controller_parameters()
    # Over the scenario's parameters: a transverse inertia given there counts.
    scenario_from_mapping({"goal": GOAL, "plant": {"inertia_spin_kg_m2": 25000.0},
                           "parameters": {"inertia_transverse_kg_m2": 13000.0}})
    with pytest.raises(ScenarioError, match="plant: parameter 'inertia_spin_kg_m2'"):
        scenario_from_mapping({"goal": GOAL, "plant": {"inertia_spin_kg_m2": 25000.0}})


def test_an_energy_budget_reaches_the_goal():
    # LEAST_TIME_IN_BUDGET needs energy_budget_j > 0 (Reorient.action); a scenario could
    # not give it, so that strategy could not be run from a file.
    from sail_bringup.run_scenario import make_goal

    sc = scenario_from_mapping({"goal": {**GOAL, "strategy": "least_time_in_budget",
                                         "energy_budget_j": "2.5e6"}})
    assert sc.goal_fields()["strategy"] == Strategy.LEAST_TIME_IN_BUDGET
    assert make_goal(sc).energy_budget_j == 2.5e6
    assert make_goal(scenario_from_mapping({"goal": GOAL})).energy_budget_j == 0.0


@pytest.mark.parametrize("data, named", [
    ({"goal": {**GOAL, "energy_budget_j": -1}}, "goal.energy_budget_j = -1.0"),
    ({"goal": {**GOAL, "energy_budget_j": "lots"}}, "goal.energy_budget_j"),
    ({"goal": GOAL, "controller": {"state_timeout_s": 1.5}},
     "controller.state_timeout_s = 1.5 s must exceed plant.lockstep_timeout_s = 2.0 s"),
    ({"goal": GOAL, "controller": {"state_timeout_s": 1.0}, "plant": {"lockstep_timeout_s": 1}},
     "controller.state_timeout_s = 1.0 s must exceed plant.lockstep_timeout_s = 1.0 s"),
    ({"goal": GOAL, "colour": "red"}, "colour"),
    ({"goal": {**GOAL, "speed": 3}}, "speed"),
    ({"goal": GOAL, "model": "quantum"}, "'model' = 'quantum'"),
    ({"goal": {"target": "spin_axis"}}, "goal.spin_axis"),
    ({"goal": GOAL, "parameters": {"film_radius_m": 2.0}}, "hub_radius_m"),
    ({"goal": GOAL, "parameters": {"reflectivity_low": "lots"}}, "parameters.reflectivity_low"),
    ({"goal": GOAL, "control_period_s": 0}, "'control_period_s' = 0.0"),
    ({"goal": GOAL, "plant": {"mode": "realtime"}}, "plant.mode"),
    ({"goal": {**GOAL, "spin_axis": [1, 2]}}, "goal.spin_axis"),
    ({}, "'goal' is missing"),
    ({"sails": {"sail_a": {"goal": GOAL, "speed_factor": 2}}}, "sails.sail_a: unknown key"),
    ({"sails": {"sail a": {"goal": GOAL}}}, "'sail a' is not a namespace"),
    ({"sails": {"sail_a": {"goal": {**GOAL, "turn_angle_rad": "lots"}}}},
     "sails.sail_a: goal.turn_angle_rad"),
    ({"sails": {"sail_a": {"goal": GOAL, "plant": {"hold_policy": "safe"}},
                "sail_b": {"goal": GOAL}}}, "plant parameter hold_policy"),
    ({"sails": []}, "'sails' must be a mapping"),
    ({"goal": GOAL, "plant": {"imu_every": 0}}, "imu_every"),
    ({"goal": GOAL, "estimator": True, "plant": {"imu_every": 2}},
     "plant.imu_every = 2 with estimator: true"),
    ({"goal": GOAL, "estimator": True, "plant": {"imu_every": 5},
      "controller": {"estimate_tolerance_periods": 3.5}},
     "controller.estimate_tolerance_periods = 3.5"),
    ({"sails": {"sail_a": {"goal": GOAL, "estimator": True, "plant": {"imu_every": 10}},
                "sail_b": {"goal": GOAL}}}, "sails.sail_a: plant.imu_every = 10"),
    ({"goal": GOAL, "markers": {"tf_period_s": -1}}, "markers: parameter 'tf_period_s' = -1"),
    ({"goal": GOAL, "markers": {"tf_period_s": "often"}}, "markers.tf_period_s"),
    ({"goal": GOAL, "markers": {"frame_rate": 30}}, "markers.frame_rate"),
    ({"goal": GOAL, "markers": {"target_axis": [0, 0, 1]}}, "markers.target_axis is the goal's"),
    ({"markers": {"tf_period_s": 0.5}, "sails": {"sail_a": {"goal": GOAL}}},
     "'markers' with 'sails'"),
])
def test_errors_name_the_key(data, named):
    with pytest.raises(ScenarioError, match=__import__("re").escape(named)):
        scenario_from_mapping(data)


def test_several_sails_each_a_whole_scenario_over_the_top_level():
    """A sail takes the top level's keys and overrides what it gives (mappings key by
    key); the plant hosts all, each sail's own values under its name."""
    sc = scenario_from_mapping({
        "name": "pair", "control_period_s": 1.0, "goal": GOAL,
        "parameters": {"film_radius_m": 20.0},
        "sails": {"sail_a": {}, "sail_b": {"model": "multibody",
                                           "parameters": {"spin_rate_rad_s": 0.5},
                                           "goal": {**GOAL, "turn_angle_rad": 0.5}}}})
    a, b = sc.sails["sail_a"], sc.sails["sail_b"]
    assert (a.name, a.model, a.goal["turn_angle_rad"]) == ("pair/sail_a", "paper", 1.0)
    assert (b.model, b.goal["turn_angle_rad"]) == ("multibody", 0.5)
    assert b.parameters == {"film_radius_m": 20.0, "spin_rate_rad_s": 0.5}
    plant = sc.plant_parameters()
    assert plant["sails"] == ["sail_a", "sail_b"] and plant["control_period_s"] == 1.0
    assert plant["sail_b"]["model"] == "multibody"
    assert plant["sail_b"]["spin_rate_rad_s"] == 0.5 and "spin_rate_rad_s" not in plant
    assert list(sc.vehicles()) == ["sail_a", "sail_b"]


def test_the_imu_is_telemetry_unless_the_controller_steers_on_it():
    """``estimator: false``: imu_every is IMU_TELEMETRY_EVERY (10), unless the scenario
    sets it; ``estimator: true``: the plant's default (every period), or a rate the
    controller's estimate tolerance covers (a state pairs with an estimate up to
    estimate_tolerance_periods away). Each sail of several has its own."""
    from sail_bringup.scenario import IMU_TELEMETRY_EVERY

    assert IMU_TELEMETRY_EVERY == 10
    assert scenario_from_mapping({"goal": GOAL}).plant_parameters()["imu_every"] == 10
    assert scenario_from_mapping({"goal": GOAL, "plant": {"imu_every": 1}}
                                 ).plant_parameters()["imu_every"] == 1
    assert "imu_every" not in scenario_from_mapping(
        {"goal": GOAL, "estimator": True}).plant_parameters()
    slow = scenario_from_mapping({"goal": GOAL, "estimator": True, "plant": {"imu_every": 5},
                                  "controller": {"estimate_tolerance_periods": 4}})
    assert slow.plant_parameters()["imu_every"] == 5
    pair = scenario_from_mapping({"goal": GOAL, "sails": {
        "sail_a": {"estimator": True}, "sail_b": {}}}).plant_parameters()
    assert "imu_every" not in pair["sail_a"] and pair["sail_b"]["imu_every"] == 10


def test_the_markers_section_sets_the_view_rates():
    """``markers:``: the markers node's rates (its defaults otherwise: tf_period_s from the
    node, markers_period_s 10 s, which the runner also waits on); the target axis and
    the film's geometry stay the goal's and the sail's."""
    from sail_tools.view import MARKERS_PERIOD_S

    plain = scenario_from_mapping({"goal": GOAL}).markers_parameters()
    assert plain["markers_period_s"] == MARKERS_PERIOD_S and "tf_period_s" not in plain
    set_ = scenario_from_mapping({"goal": GOAL, "parameters": {"film_radius_m": 30.0},
                                  "markers": {"tf_period_s": 0, "markers_period_s": 2}}
                                 ).markers_parameters()
    assert (set_["tf_period_s"], set_["markers_period_s"], set_["film_radius_m"]) == \
        (0, 2, 30.0)
