"""Graph tier, issue 14: cases of a Monte Carlo campaign flown again through the node
graph (``./sail montecarlo SCENARIO --replay K``) equal the campaign's loop, which flies
each case as the batch core does (src/sail_tools/test/test_montecarlo.py::
test_the_batch_core_flies_each_case_as_the_case_by_case_loop).

A case replayed is dispersed where the graph can be: the plant's inertias and film levels
and the command latency (its scenario section: ``film_levels: two_state``,
``command_latency_periods``), the controller keeping the model's sail (``model_source:
parameters``); not the rate bias and noise (the graph's controller steers on the truth).
References:
the campaign's ROS-free loop (``sail_tools.campaign.run_case``) of the same case; the
same period, energies within 1e-9 (the power monitor's compensated sum against the
loop's plain one, as test_graph_turns.py bounds it).
"""

import csv
import json

import pytest

from sail_bringup import montecarlo_cli, montecarlo_replay
from sail_core.params import SailParameters

# A 0.3 rad closed-loop turn of the paper's model in 1 s periods: ~900 periods, a few
# seconds through the graph.
SCENARIO = """\
name: replay_turn
model: paper
control_period_s: 1.0
controller: {arrive_tol_rad: 1.0e-3, rate_tol_rad_s: 1.0e-5}
goal: {target: turn_angle, turn_angle_rad: 0.3, strategy: closed_loop, sector_angle_rad: pi}
"""


def campaign(tmp_path, replays=2):
    path = tmp_path / "replay_turn.yaml"
    path.write_text(SCENARIO)
    out = tmp_path / "campaign"
    code = montecarlo_cli.main([str(path), "--cases", "6", "--seed", "3", "--workers", "1",
                                "--replay", str(replays), "--output", str(out)])
    with open(out / "replay.csv") as f:
        return code, list(csv.DictReader(f))


def test_dispersed_cases_through_the_graph_equal_the_campaigns_loop(tmp_path, capsys):
    code, rows = campaign(tmp_path)
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == 0
    assert [int(r["case"]) for r in rows] == [0, 5] == summary["replay"]["cases"]
    nominal = SailParameters()
    for row in rows:
        # The plant flew a sail that is not the controller's model: its inertia, its
        # film's levels, and 1 to 3 periods of command latency.
        assert abs(float(row["inertia_spin_kg_m2"]) / nominal.inertia_spin_kg_m2 - 1) > 1e-3
        assert abs(float(row["reflectivity_high"]) - nominal.reflectivity_high) > 1e-4
        assert abs(float(row["reflectivity_low"]) - nominal.reflectivity_low) > 1e-4
        assert 1 <= int(row["latency_periods"]) <= 3
        assert row["graph_error"] == "NONE" and row["agrees"] == "True"
        # The same period (the loop's time is a float sum of its periods).
        assert float(row["graph_time_s"]) == pytest.approx(float(row["loop_time_s"]),
                                                           abs=1e-9)
        assert float(row["graph_energy_j"]) == pytest.approx(float(row["loop_energy_j"]),
                                                           rel=1e-9)
    # The two sails' turns differ: the dispersion reached the plant (s, to the period).
    assert rows[0]["graph_time_s"] != rows[1]["graph_time_s"]


def test_a_graph_whose_law_is_not_the_campaigns_fails_the_replay(tmp_path, monkeypatch,
                                                                 capsys):
    """The check can fail: a controller that plans with the plant's own sail (its
    announcement, ``model_source: plant``), not the campaign's model, flies another
    turn; the replay says so and ``./sail montecarlo`` exits 1."""
    real = montecarlo_replay.case_scenario

    def told_the_truth(scenario, campaign_, index, d):
        sc = real(scenario, campaign_, index, d)
        sc.controller = {**sc.controller, "model_source": "plant"}
        return sc

    monkeypatch.setattr(montecarlo_replay, "case_scenario", told_the_truth)
    code, rows = campaign(tmp_path)
    assert code == 1
    assert "differ from the campaign's loop" in capsys.readouterr().err
    assert any(r["agrees"] == "False" for r in rows), rows


@pytest.mark.parametrize("left_out", ["command_latency_periods", "film_levels"])
def test_a_plant_without_the_cases_latency_or_film_levels_fails_the_replay(
        tmp_path, monkeypatch, capsys, left_out):
    """The latency and the film's levels reach the plant and matter: a plant given the
    case's sail but not ``left_out`` flies another turn than the campaign's loop."""
    real = montecarlo_replay.graph_plant
    monkeypatch.setattr(montecarlo_replay, "graph_plant",
                        lambda d: {k: v for k, v in real(d).items() if k != left_out})
    code, rows = campaign(tmp_path, replays=1)
    assert code == 1
    assert "differ from the campaign's loop" in capsys.readouterr().err
    assert rows[0]["agrees"] == "False", rows


def test_the_replayed_cases_spread_over_the_campaign():
    assert montecarlo_replay.sample(100, 0) == []
    assert montecarlo_replay.sample(100, 1) == [0]
    assert montecarlo_replay.sample(100, 5) == [0, 25, 50, 74, 99]
    assert montecarlo_replay.sample(3, 3) == [0, 1, 2]
