"""The closed loop's schedules (issue 13): its decision is held for as many periods as
the law, flown ahead on its own model, would decide the same
(:mod:`sail_controller.core.horizon`), and its torque estimate takes each schedule as
one interval (:meth:`~sail_controller.core.torque_estimate.TorqueRatioEstimate.held`).
ROS-free: the campaigns' loop (:func:`sail_tools.closed_loop.fly_goal`) flown every
period and with the controller's schedules, and the supervisor fed as a lockstep plant
feeds it.

References: the every-period loop of the same goal on the same plant (what the graph
flew before), within the tolerances each test states; the analytic least-squares ratio
for the estimate; the law's own state for the rollout, which must not touch it."""

import copy
import math

import numpy as np
import pytest
from schedule_harness import MAX_SCHEDULE_S, SAIL, supervised

from sail_controller.core import horizon, laws
from sail_controller.core.goals import Goal, plan
from sail_controller.core.reorient_action import Phase, Strategy, Target
from sail_controller.core.torque_estimate import TorqueRatioEstimate
from sail_controller.supervision.goal_io import SupervisorSettings
from sail_core.params import SailParameters
from sail_dynamics.core.models import make_plant
from sail_tools.closed_loop import fly_goal, starting_observation


def closed_loop_goal(angle_rad, strategy=Strategy.CLOSED_LOOP, allowance_s=0.0):
    return Goal(target_type=Target.TURN_ANGLE, strategy=strategy,
                target_turn_angle_rad=angle_rad, sector_angle_rad=math.pi,
                time_allowance_s=allowance_s)


def flown(monkeypatch, model, flywheel, goal, max_schedule_s, sail=SAIL, latency=0):
    """fly_goal at 1 s periods, and how many schedules the law was commanded."""
    schedules = []
    hold = laws.ClosedLoopTurn.hold
    monkeypatch.setattr(laws.ClosedLoopTurn, "hold",
                        lambda law, periods: schedules.append(periods) or hold(law, periods))
    got = fly_goal(make_plant(model, sail, flywheel), goal, 1.0, controller_params=SAIL,
                   latency_periods=latency, max_schedule_s=max_schedule_s)
    return got, schedules


@pytest.mark.parametrize("goal", [closed_loop_goal(1.0),
                                  closed_loop_goal(1.2, Strategy.MINIMUM_TIME),
                                  closed_loop_goal(0.5, Strategy.MINIMUM_ENERGY, 2000.0)],
                         ids=["closed_loop-1", "minimum_time-1.2", "minimum_energy-0.5"])
def test_the_paper_models_closed_loop_flies_its_every_period_turn_in_a_tenth_the_decisions(
        monkeypatch, goal):
    """The paper's model is the law's model (eq 7, cos^2): the rollout predicts each
    switch to the period, so the schedules end the turn in the every-period loop's
    period with its energy (the switched area times the time, eq 21); the final error
    moves by the sector's drift across a schedule (measured: 8e-8 rad at 1 rad)."""
    every, _ = flown(monkeypatch, "paper", False, goal, 0.0)
    scheduled, schedules = flown(monkeypatch, "paper", False, goal, MAX_SCHEDULE_S)
    assert scheduled.done and every.done
    assert scheduled.time_s == every.time_s
    assert scheduled.energy_j == pytest.approx(every.energy_j, rel=1e-12)
    assert abs(scheduled.final_error_rad - every.final_error_rad) < 1e-5
    assert scheduled.final_error_rad <= 1e-3 and scheduled.final_rate_rad_s <= 1e-5
    assert sum(schedules) == round(every.time_s)          # the schedules cover the turn
    assert len(schedules) < every.time_s / 10, len(schedules)


def test_the_demo_with_schedules_ends_within_a_period_in_a_fifth_the_decisions(monkeypatch):
    """The demo (3-D, flywheel, 1 rad): the film's torque ripples with its panels, which
    the law's model does not know, and braking on the curve the law's direction swings
    by more than the rollout's 0.01 rad, so those periods decide again. Reference: the
    every-period loop, 3269 s and 21.118 MJ; measured 3268 s in 641 schedules, the same
    energy to the bit (as many periods switched)."""
    every, _ = flown(monkeypatch, "multibody", True, closed_loop_goal(1.0), 0.0)
    scheduled, schedules = flown(monkeypatch, "multibody", True, closed_loop_goal(1.0),
                                 MAX_SCHEDULE_S)
    assert scheduled.done
    assert abs(scheduled.time_s - every.time_s) <= 1.0                 # one period
    assert scheduled.energy_j == pytest.approx(every.energy_j, rel=1e-9)
    assert scheduled.final_error_rad <= 1e-3 and scheduled.final_rate_rad_s <= 1e-5
    assert len(schedules) < every.time_s / 4, len(schedules)
    assert max(schedules) == horizon.HORIZON_MAX_PERIODS     # accelerating: the longest


@pytest.mark.parametrize("model, flywheel, scale", [("multibody", True, 1.1),
                                                    ("paper", False, 0.9)])
def test_a_sail_unlike_the_model_with_latency_still_stops_within_half_a_percent(
        monkeypatch, model, flywheel, scale):
    """A sail 10 % heavier (or lighter) than the controller's model, its commands 2
    periods late: the rollout's prediction is off, the next decision corrects it, and
    the estimate learns from the schedules. Reference: the every-period loop of the same
    sail; measured within 0.13 % in time and 0.2 % in energy. Fewer decisions than
    periods, but not many fewer on the 3-D sail (2256 for 3425 s): the commands that
    land two periods late turn its braking decision every period."""
    sail = SailParameters.from_mapping({
        "inertia_transverse_kg_m2": SAIL.inertia_transverse_kg_m2 * scale,
        "inertia_spin_kg_m2": SAIL.inertia_spin_kg_m2 * scale,
        "sail_inertia_kg_m2": SAIL.sail_inertia_kg_m2 * scale}, base=SAIL)
    every, _ = flown(monkeypatch, model, flywheel, closed_loop_goal(1.0), 0.0, sail, 2)
    scheduled, schedules = flown(monkeypatch, model, flywheel, closed_loop_goal(1.0),
                                 MAX_SCHEDULE_S, sail, 2)
    assert scheduled.done and every.done
    assert scheduled.final_error_rad <= 1e-3 and scheduled.final_rate_rad_s <= 1e-5
    assert scheduled.time_s == pytest.approx(every.time_s, rel=5e-3)
    assert scheduled.energy_j == pytest.approx(every.energy_j, rel=5e-3)
    assert len(schedules) < every.time_s


def test_the_3d_sail_without_flywheel_decides_every_period():
    """Its axis precesses about the spin's momentum: not the rollout's free body."""
    plant = make_plant("multibody", SAIL, False)
    obs = starting_observation(plant)
    law = plan(closed_loop_goal(0.1), obs, SAIL, 1.0, 1e-3, 1e-5).law
    assert law.horizon_periods(obs, law.decide(obs), 100) == 1


def test_the_rollout_leaves_the_law_as_it_was():
    """horizon_periods flies a copy: the law's estimate, band and next decision are the
    ones it had (reference: a deep copy taken before, deciding on the same state)."""
    plant = make_plant("paper", SAIL, False)
    obs = starting_observation(plant)
    law = plan(closed_loop_goal(1.0), obs, SAIL, 1.0, 1e-3, 1e-5).law
    decision = law.decide(obs)
    before = copy.deepcopy(law)
    periods = law.horizon_periods(obs, decision, 100)
    assert periods == 100 and decision.phase == Phase.ACCELERATE
    state, _ = plant.step(plant.initial_state(), decision.pattern, 1.0)
    later = plant.observe(state, 1.0, plant.film_shape(state, decision.pattern)[1])
    assert law.decide(later) == before.decide(later)
    assert np.array_equal(law.estimate.ratio, before.estimate.ratio)


def test_a_schedule_of_m_periods_weighs_as_its_m_periods():
    """A sail rho times the model: m periods one at a time, and one schedule of m, give
    the same least-squares ratio (analytic: (w0 + m rho) / (w0 + m) at normal
    incidence, w0 the prior's periods)."""
    rho, m, direction = 0.8, 7, np.array([[1.0, 0.0, 0.0]])
    each, schedule = TorqueRatioEstimate(1, 2.0, 1.0), TorqueRatioEstimate(1, 2.0, 1.0)
    for k in range(4):                       # the hold periods before: the same sector
        for estimate in (each, schedule):
            estimate.observe(float(k), direction * rho * 2.0 * k, np.ones(1))
            estimate.commanded(direction)
    for k in range(4, 4 + m):
        each.observe(float(k), direction * rho * 2.0 * k, np.ones(1))
        each.commanded(direction)
    schedule.held(m, float(m))               # the model impulse: m periods of M T
    schedule.observe(float(3 + m), direction * rho * 2.0 * (3 + m), np.ones(1))
    w = each.prior_periods                   # the four before counted nothing (not held)
    assert float(each.ratio[0]) == pytest.approx((w + m * rho) / (w + m), rel=1e-14)
    assert float(schedule.ratio[0]) == pytest.approx(float(each.ratio[0]), rel=1e-14)


def test_a_schedule_that_ends_early_or_starts_a_new_sector_gives_no_sample():
    """An observation that does not come m periods after the schedule's start (a lost or
    a cut schedule), or a schedule whose sector is new (its first periods may still
    hold the last command, under latency), counts nothing."""
    direction, other = np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    late = TorqueRatioEstimate(1, 2.0, 1.0)
    fresh = TorqueRatioEstimate(1, 2.0, 1.0)
    for k in range(4):
        for estimate in (late, fresh):
            estimate.observe(float(k), direction * 1.6 * k, np.ones(1))
            estimate.commanded(direction)
    samples = float(late.samples[0])
    late.held(5, 5.0)
    late.observe(3.0 + 6.0, direction * 1.6 * 9.0, np.ones(1))          # 6 periods, not 5
    fresh.commanded(other)
    fresh.held(5, 5.0)
    fresh.observe(3.0 + 5.0, other * 1.6 * 5.0, np.ones(1))
    assert float(late.samples[0]) == samples == float(fresh.samples[0])


def test_the_supervisor_answers_the_telemetry_without_deciding():
    """The supervisor fed as a lockstep plant feeds it (its states every 10 s inside a
    schedule): the closed loop answers those with its held decision, so the goal ends
    where fly_goal's schedules end it (reference: fly_goal with the same schedules, to
    the period). Deciding on them fed its estimate intervals the schedule had not
    ended and its band decisions it did not command."""
    goal, settings = closed_loop_goal(1.0), SupervisorSettings()
    commands, feedback = supervised(goal, "paper", False, 1.0)
    scheduled = fly_goal(make_plant("paper", SAIL, False), goal, 1.0, settings.arrive_tol_rad,
                         settings.rate_tol_rad_s, max_schedule_s=MAX_SCHEDULE_S)
    assert commands[-1].stamp_ns == round(scheduled.time_s * 1e9)
    assert len(commands) < scheduled.time_s / 10 and len(feedback) > len(commands)
