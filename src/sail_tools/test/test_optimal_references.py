"""Optimal references (sail_dynamics.core.optimal, shooting on the plant itself) against
the controller's closed-form turn profile (sail_controller.core.profile, the energy
integral of the cos^n torque), and the closed loop against both.

The two are independent solves of the same minimum-time problem: the reference
integrates the plant (eq 7 for the paper's model) period by period and bisects the
switch instant until the sail stops on the target; the profile never integrates the
plant, it inverts C(x) = integral g cos^n(theta(s)) ds in closed form."""

import dataclasses
import math

import numpy as np
import pytest

from sail_controller.core import goals, sectors
from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core import optimal, optimal_precession
from sail_dynamics.core.models import make_plant
from sail_tools.campaign import RATE_NOISE_SIGMA_RAD_S, _DispersedPlant
from sail_tools.closed_loop import fly_goal

PARAMS = SailParameters()
SHOOT_VS_PROFILE_REL = 1e-4
"""The shot reference and the closed-form profile agree to this when the reference
re-aims its sector every optimal.PERIOD_S = 10 s (measured: 1.2e-4 for a long coast,
5e-5 bang-bang); re-aimed every 2 s they agree to 2e-6 (COAST_PERIOD_S)."""
COAST_PERIOD_S, COAST_VS_PROFILE_REL = 2.0, 1e-5
AIMED_VS_PROFILE_REL = 5e-4
"""The 3-D demo's aimed reference against the flat film's profile (measured: 2.6e-4)."""
LAW_VS_OPTIMUM_REL = 0.03
"""The issue's bound: the closed loop within 3 % of the reference's time."""


def _start_and_target(model, with_flywheel, turn_rad):
    plant = make_plant(model, PARAMS, with_flywheel)
    state = plant.initial_state()
    film = plant.film_shape(state, ReflectivityPattern.uniform(PARAMS.reflectivity_high))[1]
    obs = plant.observe(state, 0.0, film)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=turn_rad,
                      sector_angle_rad=math.pi)
    return plant, obs, goals.TARGETS[Target.TURN_ANGLE](goal, obs, PARAMS).axis_inertial


@pytest.mark.parametrize("turn_rad", [0.3, 1.0])
def test_minimum_time_reference_matches_the_closed_form_profile(turn_rad):
    plant, obs, target = _start_and_target("paper", False, turn_rad)
    ref = optimal.minimum_time_turn(plant, target, math.pi)
    plan = sectors.planned_turn(PARAMS, obs, target, math.pi, Strategy.MINIMUM_TIME)
    assert ref.final_error_rad < 1e-5            # the shot switch stops it on the target
    assert ref.coast_s == 0.0
    assert ref.time_s == pytest.approx(plan.estimated_time_s, rel=SHOOT_VS_PROFILE_REL)
    assert ref.energy_j == pytest.approx(plan.estimated_energy_j, rel=SHOOT_VS_PROFILE_REL)
    # Reference: without the sun angle's fall-off the bang-bang turn of eq (7) takes
    # 2 sqrt(theta I / M); the cos^3 fall-off (the axis leaves the sun) only slows it.
    bound = 2.0 * math.sqrt(turn_rad * PARAMS.inertia_transverse_kg_m2
                            / optimal.optics.normal_torque_n_m(
                                PARAMS, math.pi, PARAMS.reflectivity_high
                                - PARAMS.reflectivity_low))
    assert ref.time_s > bound


def test_coast_turn_matches_the_profile_and_lies_on_the_front():
    plant, obs, target = _start_and_target("paper", False, 0.3)
    fastest = optimal.minimum_time_turn(plant, target, math.pi)
    ref = optimal.coast_turn(plant, target, math.pi, 0.5 * fastest.accelerate_s,
                             COAST_PERIOD_S)
    assert ref.final_error_rad < 1e-5
    assert ref.coast_s > 0.0 and ref.energy_j < fastest.energy_j < 2.0 * ref.energy_j
    # The profile's coast plan that accelerates as long (its cruise rate bisected).
    model = sectors.turn_model(PARAMS, obs, target, math.pi)
    lo, hi = 0.0, float(model.peak_rate_rad_s())
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if model.plan(mid).accelerate_s < ref.accelerate_s else (lo, mid)
    profile = model.plan(0.5 * (lo + hi))
    power_w = sectors.sector_switching_power_w(PARAMS, math.pi)
    assert ref.time_s == pytest.approx(float(profile.time_s), rel=COAST_VS_PROFILE_REL)
    assert ref.energy_j == pytest.approx(power_w * float(profile.torque_time_s),
                                         rel=COAST_VS_PROFILE_REL)
    # Faster costs more energy: both points are on the front.
    assert optimal.pareto_marks([fastest, ref]) == [True, True]


def test_closed_loop_minimum_time_is_within_3_percent_of_the_reference():
    plant, obs, target = _start_and_target("paper", False, 0.3)
    ref = optimal.minimum_time_turn(plant, target, math.pi)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=0.3,
                      sector_angle_rad=math.pi)
    got = fly_goal(plant, goal, 1.0)
    assert got.done and got.final_error_rad <= 1e-3 and got.final_rate_rad_s <= 1e-5
    assert got.time_s == pytest.approx(ref.time_s, rel=LAW_VS_OPTIMUM_REL)
    assert got.energy_j == pytest.approx(ref.energy_j, rel=LAW_VS_OPTIMUM_REL)


def test_the_arrival_within_tolerances_is_the_brakes_last_stretch_short_of_the_stop():
    """A closed loop ends within its tolerances (1e-3 rad, 1e-5 rad/s); the reference
    brakes on to rest on the target, the last stretch at the target's own torque, the
    weakest of the turn: it slows by gain cos^n(theta_target) (the closed-form profile's
    gain and exponent), so the rate falls from the tolerance to zero in tol / that, the
    full sector switched all the while (its switching power, eq 21). Reference: those
    closed forms, within 2 % (the reference re-aims its sector every 10 s)."""
    plant, obs, target = _start_and_target("paper", False, 1.2)
    tol_rad, tol_rad_s = 1e-3, 1e-5
    ref = optimal.minimum_time_turn(plant, target, math.pi, tolerances=(tol_rad, tol_rad_s))
    model = sectors.turn_model(PARAMS, obs, target, math.pi)
    cos_target = float(np.dot(target, obs.sun_direction_inertial))
    braking_rad_s2 = float(model.gain_rad_s2) * cos_target ** model.end.exponent
    last_s = tol_rad_s / braking_rad_s2
    assert last_s > 50.0                    # the stretch is worth having: ~3 % of the turn
    assert ref.time_s - ref.arrival_s == pytest.approx(last_s, rel=0.02)
    power_w = sectors.sector_switching_power_w(PARAMS, math.pi)
    assert ref.energy_j - ref.arrival_energy_j == pytest.approx(power_w * last_s, rel=0.02)
    # Without tolerances there is no arrival.
    assert math.isnan(optimal.minimum_time_turn(plant, target, math.pi).arrival_s)


@pytest.mark.parametrize("model, with_flywheel, turn_rad", [
    ("paper", False, 0.1), ("paper", False, 1.2), ("multibody", True, 1.0)])
def test_closed_loop_is_within_3_percent_of_the_references_arrival_in_time_and_energy(
        model, with_flywheel, turn_rad):
    """docs/control.md's worst rows: at 1.2 rad the law was 2.2 % faster and 4.7 %
    cheaper than the reference's stop, which brakes on where the law has arrived; and the
    demo (3-D, flywheel, 1 rad) 2.8 % cheaper than a reference that stopped 1.7e-2 rad
    off the target (unaimed). Against the (aimed) reference's arrival within the law's
    tolerances, both within the issue's 3 %."""
    plant, obs, target = _start_and_target(model, with_flywheel, turn_rad)
    ref = optimal.minimum_time_turn(plant, target, math.pi, tolerances=(1e-3, 1e-5))
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=turn_rad,
                      sector_angle_rad=math.pi)
    got = fly_goal(plant, goal, 1.0)
    assert got.done and got.final_error_rad <= 1e-3 and got.final_rate_rad_s <= 1e-5
    assert got.time_s == pytest.approx(ref.arrival_s, rel=LAW_VS_OPTIMUM_REL)
    assert got.energy_j == pytest.approx(ref.arrival_energy_j, rel=LAW_VS_OPTIMUM_REL)


def test_demo_minimum_time_reference_on_the_3d_model_matches_the_profile():
    """The demo's turn (3-D model, flywheel, 1 rad, lambda = pi): the reference shot on
    the panelled 3-D film against the flat film's cos^2 profile. The 3-D sail's axis
    drifts across the great circle of a fixed turn axis (unaimed, the reference stopped
    1.7e-2 rad from the target); aimed, it stops on it, its turn axis tilted 1.9e-2 rad,
    and takes 0.85 s longer than the profile: 2.6e-4 of it (AIMED_VS_PROFILE_REL)."""
    plant, obs, target = _start_and_target("multibody", True, 1.0)
    ref = optimal.minimum_time_turn(plant, target, math.pi)
    plan = sectors.planned_turn(PARAMS, obs, target, math.pi, Strategy.MINIMUM_TIME)
    assert ref.final_error_rad < 1e-4 and abs(ref.aim_rad) > 1e-2
    assert ref.time_s == pytest.approx(plan.estimated_time_s, rel=AIMED_VS_PROFILE_REL)
    assert ref.energy_j == pytest.approx(plan.estimated_energy_j, rel=AIMED_VS_PROFILE_REL)


def test_least_time_in_budget_keeps_to_the_budget_near_the_plan():
    """An energy budget of 60 % of the bang-bang turn's: the law coasts, spends at most
    the budget (its books, eq 21) and takes the plan's time for it within 3 %."""
    plant, obs, target = _start_and_target("paper", False, 0.3)
    fastest = sectors.planned_turn(PARAMS, obs, target, math.pi, Strategy.MINIMUM_TIME)
    budget = 0.6 * fastest.estimated_energy_j
    plan = sectors.planned_turn(PARAMS, obs, target, math.pi, Strategy.LEAST_TIME_IN_BUDGET,
                                budget_j=budget)
    assert plan.estimated_energy_j == pytest.approx(budget, rel=1e-6)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.LEAST_TIME_IN_BUDGET,
                      target_turn_angle_rad=0.3, sector_angle_rad=math.pi,
                      energy_budget_j=budget)
    got = fly_goal(plant, goal, 1.0)
    assert got.done and got.final_error_rad <= 1e-3 and got.final_rate_rad_s <= 1e-5
    assert got.energy_j <= budget
    assert got.time_s == pytest.approx(plan.estimated_time_s, rel=LAW_VS_OPTIMUM_REL)


# A demo sail 22 % weaker than the controller's model (issue 14's campaign found
# every sail short of the braking margin, 0.97, took 4300-92 000 s against 3268 s).
WEAK_SAIL = SailParameters.from_mapping({
    **{key: 1.1 * getattr(PARAMS, key) for key in (
        "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2")},
    "reflectivity_low": PARAMS.reflectivity_low + 0.1})


def test_demo_on_a_weaker_sail_than_the_model_stops_within_3_percent_of_its_optimum():
    """The demo's goal (3-D model, flywheel, 1 rad, lambda = pi) flown by the controller
    that keeps the nominal model on a sail with 10 % more inertia and a contrast of 0.6
    against 0.7 (torque over inertia 0.78 of the model's), its commands 3 periods late,
    its rates through the campaign's gyro (bias and white noise). Reference: the
    minimum-time turn of that sail shot on its own plant (optimal.minimum_time_turn),
    within the issue's 3 %. Before the law estimated the torque, it was 1.18 rad off
    the target after twice that time (without latency and noise it took 98 313 s)."""
    weak = make_plant("multibody", WEAK_SAIL, True)
    state = weak.initial_state()
    film = weak.film_shape(state, ReflectivityPattern.uniform(WEAK_SAIL.reflectivity_high))[1]
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=1.0,
                      sector_angle_rad=math.pi)
    target = goals.TARGETS[Target.TURN_ANGLE](goal, weak.observe(state, 0.0, film),
                                              WEAK_SAIL).axis_inertial
    ref = optimal.minimum_time_turn(weak, target, math.pi)
    noise, bias = np.random.default_rng(14), np.array([1e-7, -1e-7, 0.0])

    def gyro(obs):
        rate = np.asarray(obs.omega_despun_rad_s, float) + bias
        rate[:2] += noise.normal(0.0, RATE_NOISE_SIGMA_RAD_S, 2)
        return dataclasses.replace(obs, omega_despun_rad_s=rate)

    got = fly_goal(_DispersedPlant(weak, PARAMS), goal, 1.0, controller_params=PARAMS,
                   latency_periods=3, sense=gyro, max_turn_s=2.0 * ref.time_s)
    assert got.done and got.final_error_rad <= 2e-3 and got.final_rate_rad_s <= 2e-5
    assert got.time_s == pytest.approx(ref.time_s, rel=LAW_VS_OPTIMUM_REL)


PRECESSION_VS_CLOSED_FORM_REL = 5e-3
"""The precession reference flown on the 3-D plant against the flat film's closed form
below: the plant's sail turns faster, the more so the farther it goes (measured, the
same at 2 s and 10 s re-aims: -0.10 % at 0.02 rad, -0.26 % at 0.05 rad, -0.62 % at
0.1 rad, the arrival alike): the panelled, deflected film's torque falls off with the
sun angle (0.1 rad at the start, growing) more slowly than the flat film's cos^2."""


@pytest.mark.parametrize("turn_rad", [0.02, 0.05])
def test_precession_reference_matches_the_closed_form_and_arrives_on_its_way(turn_rad):
    """The 3-D sail without flywheel: its axis follows H, which the torque moves at
    dH/dt = M (a spin momentum h >> the turn's), so along the great circle the axis
    turns at M0 cos^2(theta(s)) / h, theta the sun angle (the flat film's cos^2). With
    cos(theta(s)) = a cos s + b sin s = R cos(s - phi), the time to turn by s is
    T(s) = h / (M0 R^2) (tan(s - phi) + tan(phi)) (closed form, never integrating the
    plant). The reference stops on the target at T(turn) and arrives within 1e-3 rad at
    T(turn - 1e-3); its energy is the sector's power times that time (eq 21)."""
    plant, obs, target = _start_and_target("multibody", False, turn_rad)
    z0, sun = obs.spin_axis, obs.sun_direction_inertial
    assert math.acos(float(np.dot(z0, target))) == pytest.approx(turn_rad, abs=1e-12)
    tangent = target - np.dot(target, z0) * z0
    tangent /= np.linalg.norm(tangent)
    a, b = float(np.dot(sun, z0)), float(np.dot(sun, tangent))
    r, phi = math.hypot(a, b), math.atan2(b, a)
    h = float(np.dot(obs.momentum_total_n_m_s, z0))
    m0 = optimal.optics.flat_sector_torque_n_m(
        PARAMS, math.pi, PARAMS.reflectivity_high - PARAMS.reflectivity_low)

    def closed_form_s(angle_rad):
        return h / (m0 * r * r) * (math.tan(angle_rad - phi) + math.tan(phi))

    ref = optimal_precession.precession_turn(plant, target, math.pi, tolerances=(1e-3, 1e-5))
    assert ref.final_error_rad < 2e-5
    assert ref.time_s == pytest.approx(closed_form_s(turn_rad),
                                       rel=PRECESSION_VS_CLOSED_FORM_REL)
    assert ref.arrival_s == pytest.approx(closed_form_s(turn_rad - 1e-3),
                                          rel=PRECESSION_VS_CLOSED_FORM_REL)
    power_w = PARAMS.switching_power_w_m2 * optimal.optics.sector_area_m2(PARAMS, math.pi)
    assert ref.energy_j == pytest.approx(power_w * ref.time_s, rel=1e-9)
    assert ref.arrival_energy_j == pytest.approx(power_w * ref.arrival_s, rel=1e-9)


def test_the_precessing_sails_law_arrives_with_its_reference():
    """The closed loop on the 3-D sail without flywheel (it steers H; the axis follows)
    against the precession reference's arrival within the same tolerances: within
    1e-3 in time and energy (measured +1.7e-4 for both at 0.02 rad, +1.0e-4 at 0.05
    rad; the law decides once a second). Against the reference's stop on the target it
    looked 5 % faster at 0.02 rad (1 % at docs/control.md's 0.1 rad): the last 1e-3 rad,
    which a loop that ends within its tolerance does not fly."""
    plant, _, target = _start_and_target("multibody", False, 0.02)
    ref = optimal_precession.precession_turn(plant, target, math.pi, tolerances=(1e-3, 1e-5))
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=0.02,
                      sector_angle_rad=math.pi)
    law = fly_goal(plant, goal, 1.0)
    assert law.done and law.final_error_rad <= 1e-3 and law.final_rate_rad_s <= 1e-5
    assert law.time_s == pytest.approx(ref.arrival_s, rel=1e-3)
    assert law.energy_j == pytest.approx(ref.arrival_energy_j, rel=1e-3)
    assert law.time_s < 0.96 * ref.time_s
