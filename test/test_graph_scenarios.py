"""Graph tier: the realistic scenarios of scenarios/ run to their goal.

Numbers come from the graph (the controller's Reorient result over DDS); the bounds are
stated beside each assertion.
"""

import math

import pytest

from graph_helpers import assert_every_status_ok
from sail_bringup.paths import scenarios_dir
from sail_bringup.run_scenario import Progress, run
from sail_bringup.scenario import load_scenario
from sail_core.params import SailParameters

SCENARIOS = scenarios_dir()          # the installed scenarios (share/sail_bringup)
ARRIVE_TOL_RAD = 0.01         # a closed-loop turn ends within 0.01 rad of its target


def run_file(name, tmp_path):
    sc = load_scenario(SCENARIOS / f"{name}.yaml")
    got = run(sc, tmp_path / sc.name, Progress(enabled=False))
    assert_every_status_ok(got)
    return sc, got


@pytest.mark.slow
def test_ikaros_like_turn_arrives_and_books_its_energy(tmp_path):
    sc, got = run_file("ikaros_like", tmp_path)
    assert got["error"] == "NONE", got["error_msg"]
    assert got["final_error_rad"] < ARRIVE_TOL_RAD, got
    p = SailParameters.from_mapping(sc.parameters)
    # Power of a pi sector, eq (21): w_s x half the annulus. The sector is never wider.
    power_w = p.switching_power_w_m2 * math.pi / 2 * (p.film_radius_m ** 2 - p.hub_radius_m ** 2)
    assert math.isfinite(got["energy_j"]), got   # every period booked (no start-up loss)
    assert 0.0 < got["energy_j"] <= power_w * got["turn_time_s"] * (1 + 1e-9)


@pytest.mark.slow
def test_deadline_turn_meets_its_allowance_with_a_smaller_sector(tmp_path):
    sc, got = run_file("deadline", tmp_path)
    assert got["error"] == "NONE", got["error_msg"]
    assert got["turn_time_s"] <= sc.goal["time_allowance_s"]
    assert 0.0 < got["sector_angle_rad"] < math.pi   # least energy that is fast enough
    assert got["final_error_rad"] < ARRIVE_TOL_RAD, got


@pytest.mark.slow
def test_external_estimator_turn_arrives_on_the_noisy_imu(tmp_path):
    sc, got = run_file("external_estimator", tmp_path)
    assert sc.estimator
    assert got["error"] == "NONE", got["error_msg"]
    assert got["final_error_rad"] < ARRIVE_TOL_RAD, got
    assert math.isfinite(got["energy_j"]) and got["energy_j"] > 0.0


@pytest.mark.timeout(120)
def test_a_goal_never_answered_ends_the_run_at_max_wall_time_s(tmp_path, monkeypatch):
    """CI on work39 (a loaded machine): a replayed campaign case waited 600 s, until
    pytest's timeout, for the answer to its goal; the runner's wait for acceptance had no
    deadline. A goal whose answer never comes (the client's future never done, as a lost
    goal request leaves it) now ends the run with GraphTimeout at max_wall_time_s."""
    from rclpy.action import ActionClient
    from rclpy.task import Future

    from sail_bringup.launch import GraphTimeout
    from sail_bringup.scenario import scenario_from_mapping

    monkeypatch.setattr(ActionClient, "send_goal_async", lambda self, *a, **k: Future())
    sc = scenario_from_mapping({"max_wall_time_s": 8, "goal": {
        "target": "turn_angle", "turn_angle_rad": 0.1}})
    with pytest.raises(GraphTimeout, match="goal unanswered after max_wall_time_s 8"):
        run(sc, tmp_path, Progress(enabled=False))
