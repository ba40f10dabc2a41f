"""Graph tier: whole turns through the three node processes over DDS.

The turn time and energy are what the graph reported (the controller's Reorient result,
whose energy is the power monitor's books); the references are the ROS-free cores.
"""

import math

import numpy as np
import pytest

from graph_helpers import assert_every_status_ok
from sail_bringup.paths import scenarios_dir
from sail_bringup.run_scenario import Progress, run
from sail_bringup.scenario import load_scenario, scenario_from_mapping
from sail_controller.core.goals import Goal, plan
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant
from sail_dynamics.core.turns import turn_without_flywheel
from sail_tools.closed_loop import fly_goal

SCENARIOS = scenarios_dir()          # the installed scenarios (share/sail_bringup)
GRAPH_VS_CORE_REL = 5e-3      # the graph matches the ROS-free cores within 0.5 %
ARRIVE_TOL_RAD = 0.01         # a closed-loop turn ends within 0.01 rad of its target
RATE_TOL_RAD_S = 2e-5         # the controller's rate_tol_rad_s: "stopped"
MAX_SCHEDULE_S = 1000.0       # the controller's and the plant's max_schedule_s (defaults)


def run_graph(scenario, tmp_path):
    got = run(scenario, tmp_path / scenario.name, Progress(enabled=False))
    if got["error"] == "NONE":
        assert_every_status_ok(got)
    return got


def offline(scenario) -> dict:
    """The same plant core and the same control law in a plain loop, no ROS: the
    reference the graph must reproduce. Lockstep: one law decision per period."""
    params = SailParameters.from_mapping(scenario.parameters)
    plant = make_plant(scenario.model, params, scenario.with_flywheel)
    period = scenario.control_period_s
    goal = Goal(**scenario.goal_fields())
    state, t, energy = plant.initial_state(), 0.0, 0.0
    safe = ReflectivityPattern.uniform(params.reflectivity_high)
    controller = None
    while True:
        film = plant.film_shape(state, safe)[1]
        obs: SailObservation = plant.observe(state, t, film)
        if controller is None:
            controller = plan(goal, obs, params, period).law
        decision = controller.decide(obs)
        if decision.done:
            return {"turn_time_s": t, "energy_j": energy}
        state, area = plant.step(state, decision.pattern, period)
        energy += params.switching_power_w_m2 * area * period
        t = round((t + period) * 1e9) * 1e-9


@pytest.mark.slow
def test_table1_pi_through_the_graph_matches_the_paper_core(tmp_path):
    sc = load_scenario(SCENARIOS / "table1_pi.yaml")
    got = run_graph(sc, tmp_path)
    assert got["error"] == "NONE", got["error_msg"]
    core = turn_without_flywheel(SailParameters.from_mapping(sc.parameters))
    # Reference: the paper core (eq 7 integrated with event location, energy by eq 21).
    # The graph ends on the first 0.1 s period boundary past the target.
    assert got["turn_time_s"] == pytest.approx(core.turn_time_s, rel=GRAPH_VS_CORE_REL)
    assert got["energy_j"] == pytest.approx(core.energy_j, rel=GRAPH_VS_CORE_REL)
    assert 0.0 <= got["turn_time_s"] - core.turn_time_s <= sc.control_period_s + 1e-9
    # The graph flies it in schedules (issue 13: a few dozen rendezvous, not 6774).
    # Reference: the every-period loop of the same law on the same plant core: the same
    # period and final error to the bit, the energy to the books' rounding.
    params = SailParameters.from_mapping(sc.parameters)
    every = fly_goal(make_plant("paper", params, False), Goal(**sc.goal_fields()),
                     sc.control_period_s)
    assert got["turn_time_s"] == pytest.approx(every.time_s, abs=1e-9)
    assert got["final_error_rad"] == every.final_error_rad
    assert got["energy_j"] == pytest.approx(every.energy_j, rel=1e-12)


@pytest.mark.slow
def test_table2_pi_through_the_graph_matches_the_cores(tmp_path):
    sc = load_scenario(SCENARIOS / "table2_pi.yaml")
    got = run_graph(sc, tmp_path)
    assert got["error"] == "NONE", got["error_msg"]
    ref = offline(sc)
    # Reference: the paper flywheel plant core and the controller's law stepped
    # without ROS; the graph must add nothing and lose nothing.
    assert got["turn_time_s"] == pytest.approx(ref["turn_time_s"], rel=GRAPH_VS_CORE_REL)
    assert got["energy_j"] == pytest.approx(ref["energy_j"], rel=GRAPH_VS_CORE_REL)
    assert got["energy_j"] > 0.0


def _closed_loop(name, tmp_path):
    scenario = load_scenario(SCENARIOS / name)
    got = run_graph(scenario, tmp_path)
    assert got["error"] == "NONE", got["error_msg"]
    assert got["final_error_rad"] <= ARRIVE_TOL_RAD
    assert got["final_rate_rad_s"] <= RATE_TOL_RAD_S
    # The campaigns' ROS-free loop (./sail montecarlo's, undispersed), flown with the
    # controller's schedules where the scenario asks for them (the demo's
    # closed_loop_schedules), is the graph's law: the same periods to the last one, the
    # energy to the power monitor's summation order.
    params = SailParameters.from_mapping(scenario.parameters)
    scheduled = scenario.controller.get("closed_loop_schedules", False)
    flown = [fly_goal(make_plant(scenario.model, params, scenario.with_flywheel),
                      Goal(**scenario.goal_fields()), scenario.control_period_s,
                      scenario.controller["arrive_tol_rad"],
                      scenario.controller["rate_tol_rad_s"], max_schedule_s=schedule_s)
             for schedule_s in (MAX_SCHEDULE_S if scheduled else 0.0, 0.0)]
    assert flown[0].time_s == got["turn_time_s"]
    assert flown[0].energy_j == pytest.approx(got["energy_j"], rel=1e-9)
    # And the every-period loop (the graph's turn before the closed loop's schedules):
    # within a period, its energy within 1e-3 (src/sail_tools/test/
    # test_closed_loop_horizon.py: the demo one period sooner, the same energy to 1e-9).
    assert abs(got["turn_time_s"] - flown[1].time_s) <= scenario.control_period_s
    assert got["energy_j"] == pytest.approx(flown[1].energy_j, rel=1e-3)
    return got


@pytest.mark.slow
def test_closed_loop_turn_without_flywheel_stops_at_the_target(tmp_path):
    _closed_loop("closed_loop_paper.yaml", tmp_path)


@pytest.mark.slow
def test_closed_loop_turn_with_flywheel_stops_at_the_target(tmp_path):
    _closed_loop("closed_loop_flywheel.yaml", tmp_path)


@pytest.mark.slow
def test_closed_loop_turn_on_the_papers_flywheel_model_stops_at_the_target(tmp_path):
    # The hub-tilt law (sail_controller.core.tilt_law) through the graph: the same
    # periods and energy as the ROS-free loop; its reference's arrival is 454.9 s
    # (src/sail_tools/test/test_flywheel_references.py holds the loop within 3 %).
    got = _closed_loop("closed_loop_paper_flywheel.yaml", tmp_path)
    assert got["turn_time_s"] == pytest.approx(454.9, rel=0.03)


def test_two_lockstep_runs_are_bit_identical(tmp_path):
    spec = {"name": "determinism", "model": "multibody", "with_flywheel": True,
            "control_period_s": 1.0,
            "goal": {"target": "turn_angle", "turn_angle_rad": 0.05,
                     "strategy": "closed_loop", "sector_angle_rad": "pi"}}
    a = run(scenario_from_mapping(spec), tmp_path / "a", Progress(enabled=False))
    b = run(scenario_from_mapping(spec), tmp_path / "b", Progress(enabled=False))
    assert a["error"] == "NONE", a["error_msg"]
    for key in ("turn_time_s", "energy_j", "final_error_rad", "final_rate_rad_s"):
        assert a[key] == b[key], key          # bit-identical floats, not approximately
    assert a["energy_j"] > 0.0


def test_invalid_goal_ends_with_an_error_code_naming_the_field(tmp_path):
    spec = {"name": "bad_goal", "model": "paper", "control_period_s": 1.0,
            "goal": {"target": "turn_angle", "turn_angle_rad": 4.0,
                     "strategy": "closed_loop"}}
    got = run(scenario_from_mapping(spec), tmp_path / "bad", Progress(enabled=False))
    assert got["error"] == "INVALID_GOAL"
    assert "target_turn_angle_rad" in got["error_msg"] and "4.0" in got["error_msg"]
    assert math.isfinite(got["energy_j"]) and got["energy_j"] == 0.0


def test_deadline_that_no_sector_can_meet_is_infeasible(tmp_path):
    spec = {"name": "too_fast", "model": "paper", "control_period_s": 1.0,
            "goal": {"target": "turn_angle", "turn_angle_rad": 1.0, "strategy": "closed_loop",
                     "time_allowance_s": 60.0}}
    got = run(scenario_from_mapping(spec), tmp_path / "fast", Progress(enabled=False))
    assert got["error"] == "INFEASIBLE", got["error_msg"]
    assert "60.0" in got["error_msg"]
    np.testing.assert_equal(got["turn_time_s"], 0.0)


def test_closed_loop_through_an_external_attitude_estimate(tmp_path):
    """The controller closes the loop on a sensor_msgs/Imu estimate (here the plant's
    body-mounted IMU with noise, remapped onto attitude_estimate) instead of the truth."""
    spec = {"name": "estimator", "model": "multibody", "with_flywheel": True,
            "control_period_s": 1.0, "estimator": True,
            "plant": {"imu_orientation_stddev_rad": 1e-5, "imu_rate_stddev_rad_s": 1e-8},
            "controller": {"rate_tol_rad_s": 5e-5},
            "goal": {"target": "turn_angle", "turn_angle_rad": 0.05,
                     "strategy": "closed_loop", "sector_angle_rad": "pi"}}
    got = run(scenario_from_mapping(spec), tmp_path / "est", Progress(enabled=False))
    assert got["error"] == "NONE", got["error_msg"]
    # Judged on the truth: the result's final error is measured by the controller from
    # the estimate, so check it against a bound that holds for the 1e-5 rad noise too.
    assert got["final_error_rad"] <= ARRIVE_TOL_RAD
    assert got["energy_j"] > 0.0
