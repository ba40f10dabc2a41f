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
