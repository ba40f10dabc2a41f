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


@pytest.mark.parametrize("data, named", [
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
])
def test_errors_name_the_key(data, named):
    with pytest.raises(ScenarioError, match=__import__("re").escape(named)):
        scenario_from_mapping(data)
