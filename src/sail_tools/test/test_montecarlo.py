"""Monte Carlo campaigns: repeatable by seed, identical on local processes and on a Dask
cluster of two workers, and the dispersions within their stated bounds."""

import math

import pytest
from campaigns import paper_flywheel_campaign

from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_tools import campaign, montecarlo

# A short turn of the paper's model (0.1 rad, ~290 s at 1 s periods): ~0.1 s a case.
CAMPAIGN = montecarlo.Campaign(
    "paper", False, {"target_type": Target.TURN_ANGLE, "strategy": Strategy.CLOSED_LOOP,
                     "target_turn_angle_rad": 0.1, "sector_angle_rad": math.pi},
    1.0, seed=11)
CASES = 6


def test_dispersions_stay_within_their_bounds_and_repeat_by_seed():
    nominal = SailParameters()
    for i in range(50):
        d = montecarlo.dispersed_case(CAMPAIGN, i)
        assert d == montecarlo.dispersed_case(CAMPAIGN, i)
        for key in ("inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2"):
            assert abs(d[key] / getattr(nominal, key) - 1.0) <= montecarlo.INERTIA_SPREAD
        assert abs(d["reflectivity_high"] - nominal.reflectivity_high) <= 0.05 + 1e-15
        assert d["reflectivity_low"] <= d["reflectivity_high"] - 0.05 + 1e-15
        assert 1 <= d["latency_periods"] <= montecarlo.MAX_LATENCY_PERIODS
    other = montecarlo.Campaign(**{**CAMPAIGN.__dict__, "seed": 12})
    assert montecarlo.dispersed_case(other, 0) != montecarlo.dispersed_case(CAMPAIGN, 0)


def test_local_processes_and_a_dask_cluster_of_two_workers_give_identical_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    one = montecarlo.run_local(CAMPAIGN, CASES, workers=1)
    two = montecarlo.run_local(CAMPAIGN, CASES, workers=2)
    assert one == two
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        on_dask = montecarlo.run_dask(CAMPAIGN, CASES, client)
    assert on_dask == one
    assert [r["case"] for r in one] == list(range(CASES))
    summary = montecarlo.summary(one)
    assert summary["success_rate"] == 1.0
    paths = montecarlo.write(one, tmp_path, "test")
    assert open(paths["table"]).read().count("\n") == CASES + 1


def test_a_dispersed_film_is_switched_only_where_the_controller_switched_it():
    """The controller commands its nominal levels (0.8 off, 0.1 on); a plant whose levels
    are 0.77 and 0.13 must take the nominal 'off' as its own off: no switched area and no
    power for a uniform film (eq 21), and the sector's area when one is switched."""
    from sail_core.pattern import ReflectivityPattern
    from sail_dynamics.core.models import make_plant
    nominal = SailParameters()
    sail = SailParameters.from_mapping({"reflectivity_high": 0.77, "reflectivity_low": 0.13})
    plant = campaign._DispersedPlant(make_plant("paper", sail), nominal)
    state = plant.initial_state()
    assert plant.step(state, ReflectivityPattern.uniform(0.8), 1.0).switched_area_m2 == 0.0
    half = plant.step(state, ReflectivityPattern(0.0, math.pi, 0.1, 0.8), 1.0).switched_area_m2
    film = math.pi * (nominal.film_radius_m ** 2 - nominal.hub_radius_m ** 2)
    assert half == pytest.approx(0.5 * film, rel=1e-12)


def test_the_batch_core_flies_each_case_as_the_case_by_case_loop():
    # Reference: run_case, which flies each case alone through fly_goal (the loop the
    # graph is checked against). The batch flies the same dispersions, noise and
    # latency on DispersedBatch with decide_batch: the same periods and the same books
    # bit for bit; the final error and rate to round-off (batch rotation matrices).
    from sail_tools.montecarlo_batch import run_batch

    campaign = montecarlo.Campaign(
        "multibody", True, {"target_type": int(Target.TURN_ANGLE),
                            "strategy": int(Strategy.MINIMUM_TIME),
                            "target_turn_angle_rad": 0.3, "sector_angle_rad": math.pi},
        1.0, {}, 1e-3, 1e-5, seed=3)
    batch = run_batch(campaign, range(4))
    for row in batch:
        alone = montecarlo.run_case(campaign, row["case"])
        assert {k: row[k] for k in row if not k.startswith("final_")} == \
            {k: alone[k] for k in alone if not k.startswith("final_")}
        for key in ("final_error_rad", "final_rate_rad_s"):
            assert row[key] == pytest.approx(alone[key], rel=1e-9, abs=1e-15)
    assert len({row["latency_periods"] for row in batch}) > 1, "the latencies should differ"


def test_every_dispersed_case_ends_near_its_own_sails_minimum_time():
    """Issue 14's finding: with a 3 % braking margin on the model's torque, every sail
    whose torque over inertia fell short of it passed the target and came back (7 of
    20 demo cases took 4300-92 000 s). Six cases of a 0.3 rad flywheel turn (seed 2:
    torque over inertia 0.83 to 1.15 of the model's, latencies 1 to 3) flown by the
    campaign's batch core. Reference: each case's own sail's minimum-time turn, the
    closed-form profile planned on its true parameters (sectors.planned_turn, checked
    against shooting on the plant in test_optimal_references.py), within the issue's
    3 %."""
    from sail_controller.core import sectors
    from sail_controller.core.goals import TARGETS, Goal
    from sail_dynamics.core.models import make_plant
    from sail_tools.closed_loop import starting_observation
    from sail_tools.montecarlo_batch import run_batch

    campaign = montecarlo.Campaign(
        "multibody", True, {"target_type": int(Target.TURN_ANGLE),
                            "strategy": int(Strategy.MINIMUM_TIME),
                            "target_turn_angle_rad": 0.3, "sector_angle_rad": math.pi},
        1.0, {}, 1e-3, 1e-5, seed=2)
    nominal = SailParameters()
    shortfalls = []
    for row in run_batch(campaign, range(6)):
        sail = montecarlo.case_sail(montecarlo.dispersed_case(campaign, row["case"]), nominal)
        shortfalls.append((sail.reflectivity_high - sail.reflectivity_low)
                          / (nominal.reflectivity_high - nominal.reflectivity_low)
                          * nominal.sail_inertia_kg_m2 / sail.sail_inertia_kg_m2)
        start = starting_observation(make_plant("multibody", sail, True))
        goal = Goal(**campaign.goal)
        target = TARGETS[Target.TURN_ANGLE](goal, start, sail).axis_inertial
        best_s = sectors.planned_turn(sail, start, target, math.pi,
                                      Strategy.MINIMUM_TIME).estimated_time_s
        assert row["success"], row
        assert row["time_s"] == pytest.approx(best_s, rel=0.03), (row, shortfalls[-1])
    assert min(shortfalls) < 0.9 < 1.1 < max(shortfalls), shortfalls


def test_a_case_whose_film_levels_hide_the_switched_state_is_refused_by_name():
    """A two-state film (the graph's ``film_levels: two_state``) cannot fly a case whose
    own levels put a nominal level on the other side of their midpoint: the nominal
    0.6/0.1 film against 0.7/0.6 (midpoint 0.65 > 0.6), refused, not flown wrong."""
    own_film = montecarlo.Campaign(**{**CAMPAIGN.__dict__, "parameters": {
        "reflectivity_high": 0.6, "reflectivity_low": 0.1}})
    d = {**montecarlo.dispersed_case(own_film, 0), "reflectivity_high": 0.7,
         "reflectivity_low": 0.6}
    with pytest.raises(ValueError, match=r"levels 0.7/0.6 put a nominal level \(0.6/0.1\)"):
        campaign.run_case(own_film, 0, d)


def test_a_case_that_has_not_arrived_by_max_turn_s_stops_there_a_failure():
    """``./sail montecarlo scenarios/closed_loop_paper_flywheel.yaml --cases 4`` did not end
    in 150 s: case 0 of seed 0 (the sail's inertia 4.6 % under the controller's model)
    passed its target by 0.021 rad and rested there (its law could not turn back), and a
    case flew until 1e6 s. A case now stops at the campaign's ``max_turn_s`` (the
    controller's max_goal_duration_s, after which the graph ends a goal TIMEOUT), not
    done, not a success, counted in the summary's ``not_done``; on the batch core too
    (a 0.3 rad turn of the 3-D model takes ~480 s: stopped at 100 s). Case 0 now
    arrives in ~450 s (test_tilt_law_off_model.py): stopped at 300 s, mid-turn."""
    from sail_tools.montecarlo_batch import run_batch

    paper = paper_flywheel_campaign(seed=0, max_turn_s=300.0)
    stuck = montecarlo.run_case(paper, 0)
    assert (stuck["done"], stuck["success"], stuck["time_s"]) == (False, False, 300.0)
    assert stuck["final_error_rad"] > 10 * paper.arrive_tol_rad       # really not there
    multibody = montecarlo.Campaign(
        "multibody", True, {"target_type": int(Target.TURN_ANGLE),
                            "strategy": int(Strategy.MINIMUM_TIME),
                            "target_turn_angle_rad": 0.3, "sector_angle_rad": math.pi},
        1.0, {}, 1e-3, 1e-5, seed=3, max_turn_s=100.0)
    rows = run_batch(multibody, range(2))
    assert [(r["done"], r["success"], r["time_s"]) for r in rows] == [(False, False, 100.0)] * 2
    assert montecarlo.summary(rows + [stuck])["not_done"] == 3


def test_a_late_film_does_not_drive_the_hub_tilt_laws_gain_to_zero(monkeypatch):
    """``./sail montecarlo scenarios/closed_loop_paper_flywheel.yaml --cases 100 --seed 1``
    died of a ZeroDivisionError in case 9 (1 period of command latency): the film held
    the first sector a period late, w stayed at rest, the law's least squares gave the
    gain G = 0, and its flight of the stop divided by it (in the graph, the controller's
    callback fault would have aborted the goal). The estimate is now kept within
    GAIN_BAND of the rigid triangle's; case 9 arrives (reference: the campaign's own
    success rule, twice the tolerances)."""
    import sail_controller.core.tilt_law as tilt

    paper = paper_flywheel_campaign(seed=1, max_turn_s=3000.0)
    assert montecarlo.dispersed_case(paper, 9)["latency_periods"] == 1
    gains = []
    estimate = tilt.HubTiltTurn._estimate

    def recorded(law, t_s, w):
        v = estimate(law, t_s, w)
        gains.append(law.gain_rad_s3)          # the first: the model's, nothing measured
        return v

    monkeypatch.setattr(tilt.HubTiltTurn, "_estimate", recorded)
    row = montecarlo.run_case(paper, 9)
    assert row["success"], row
    ratios = [g / gains[0] for g in gains]
    assert min(ratios) == pytest.approx(tilt.GAIN_BAND[0], rel=1e-12)       # the floor, hit
    assert max(ratios) <= tilt.GAIN_BAND[1]
