"""Controller core tier: the closed loop on sails that are not its model (issue 14's
Monte Carlo findings), against an analytic free body (eq 7's double integrator, the sun
kept on z so that cos = 1), and the torque estimate it brakes on, alone. No ROS, no
plant package."""

import math

import numpy as np
import pytest

from goal_harness import q_from_axis
from sail_controller.core import laws, torque_estimate
from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters

PARAMS = SailParameters()


def _fly_free_body(law, torque_scale, latency_periods=0, max_periods=20000):
    """A free body (eq 7; the sun kept on z, so cos = 1) whose sector gives
    ``torque_scale`` times the law's model torque, each command reaching the film
    ``latency_periods`` periods late (the uniform film before the first). Returns the
    periods flown, the final axis and rate."""
    period, inertia = law.control_period_s, law.inertia_kg_m2
    z, omega = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    pending = [None] * latency_periods
    for k in range(max_periods):
        q = q_from_axis(z)
        obs = SailObservation(k * period, q, attitude.to_matrix(q).T @ omega,
                              inertia * omega, sun_direction_inertial=z, model="multibody")
        d = law.decide(obs)
        if d.done:
            return k, z, omega
        pending.append((d.pattern, obs.rotation))
        held = pending.pop(0)
        torque = np.zeros(3)
        if held is not None and not held[0].is_uniform:
            psi = held[0].center_azimuth_rad - math.pi / 2
            torque = torque_scale * law.torque_n_m \
                * (held[1] @ np.array([math.cos(psi), math.sin(psi), 0.0]))
        omega = omega + torque * period / inertia
        angle = np.linalg.norm(omega) * period
        if angle > 0.0:
            z = np.array(attitude.rotate_vector(omega / np.linalg.norm(omega), angle, z))
            z = z / np.linalg.norm(z)
    pytest.fail(f"no arrival in {max_periods} periods")


@pytest.mark.parametrize("torque_scale, latency_periods", [
    (0.78, 3), (0.78, 0), (1.25, 3), (1.0, 0)])
def test_closed_loop_stops_in_near_minimum_time_on_a_sail_that_is_not_its_model(
        torque_scale, latency_periods):
    """Issue 14's campaign: sails whose torque over inertia fell short of the model's by
    more than the braking margin (3 %) passed the target and came back (7 of 20 demo
    cases took 4300-92 000 s against 3268 s). The law now brakes on the torque it
    estimates from the rate changes. Reference: the bang-bang turn of the true sail,
    2 sqrt(theta I / (scale M)) (no fall-off: the sun stays on z), within the issue's
    3 %; and the estimate within 1 % of the true scale."""
    turn, period = 0.3, 1.0
    target = np.array([math.sin(turn), 0.0, math.cos(turn)])
    law = laws.ClosedLoopTurn(PARAMS, target, math.pi, period)
    periods, z, omega = _fly_free_body(law, torque_scale, latency_periods)
    assert attitude.angle_between(z, target) <= 2e-3
    assert np.linalg.norm(omega) <= 2e-5
    optimum_s = 2.0 * math.sqrt(turn * law.inertia_kg_m2 / (torque_scale * law.torque_n_m))
    assert periods * period == pytest.approx(optimum_s, rel=0.03)
    assert float(law.estimate.ratio[0]) == pytest.approx(torque_scale, rel=0.01)


@pytest.mark.parametrize("latency_periods", [0, 1, 3])
def test_a_coast_turn_does_not_chatter_when_its_commands_come_late(latency_periods):
    """Issue 14's deadline campaign (0.5 rad within 3000 s, bang-coast-bang): with its
    commands 3 periods late the law chattered between accelerating and braking through
    the coast, 8.67 MJ against 2.63 MJ on time. Free body, no fall-off, cruise at half
    the bang-bang peak sqrt(theta g). Reference: the plan's sector time, accelerate and
    brake, 2 v / g (v the cruise rate, g = M / I); the law's within 5 % + 2 periods, its
    turn time within 3 % of the plan's, 2 v / g + (theta - v^2 / g) / v."""
    turn, period = 0.3, 1.0
    target = np.array([math.sin(turn), 0.0, math.cos(turn)])
    probe = laws.ClosedLoopTurn(PARAMS, target, math.pi, period)
    gain = probe.torque_n_m / probe.inertia_kg_m2
    cruise = 0.5 * math.sqrt(turn * gain)
    law = laws.ClosedLoopTurn(PARAMS, target, math.pi, period, cruise_rate_rad_s=cruise)
    held = []
    decide = law.decide

    def counting(obs):
        d = decide(obs)
        held.append(not d.pattern.is_uniform)
        return d

    law.decide = counting
    periods, z, omega = _fly_free_body(law, 1.0, latency_periods)
    assert attitude.angle_between(z, target) <= 2e-3 and np.linalg.norm(omega) <= 2e-5
    sector_s = 2.0 * cruise / gain
    assert sum(held) * period <= 1.05 * sector_s + 2 * period
    plan_s = sector_s + (turn - cruise ** 2 / gain) / cruise
    assert periods * period == pytest.approx(plan_s, rel=0.03)


def test_torque_estimate_through_bias_noise_and_latency_and_within_its_bounds():
    """The estimator alone, on a free body's momentum (dH = scale M cos^n dt along the
    command held 3 periods late), read through a gyro with a constant bias and white
    noise of the campaign's size relative to the demo's acceleration (sigma_y ~ 0.2 of
    a period's impulse). Reference: the true scale, within 1 % after 1000 periods; a
    sail 5 times the model is clipped at the bound; commands that change each period
    give no sample."""
    torque_n_m, period, inertia = 0.03, 1.0, 40000.0
    rng = np.random.default_rng(7)
    direction = np.array([[1.0, 0.0, 0.0]])

    def flown(scale, commands, latency=3):
        est = torque_estimate.TorqueRatioEstimate(1, torque_n_m, period)
        omega, bias = np.zeros(3), np.array([3e-7, -2e-7, 0.0])
        held = [np.zeros((1, 3))] * latency
        for k in range(1000):
            cos_n = math.cos(0.1 + 4e-4 * k) ** 2
            seen = omega + bias + np.r_[rng.normal(0.0, 1e-7, 2), 0.0]
            est.observe(k * period, inertia * seen[None], np.array([cos_n]))
            command = commands(k)
            est.commanded(command)
            held.append(command)
            omega = omega + scale * torque_n_m * cos_n * period / inertia * held.pop(0)[0]
        return est

    # Every interval counts once the first HOLD_PERIODS commands are held, with the
    # model's impulse x_k = the mean cos^n of its two ends.
    cos_n = np.cos(0.1 + 4e-4 * np.arange(1000)) ** 2
    counted = np.sum((0.5 * (cos_n[:-1] + cos_n[1:]))[torque_estimate.HOLD_PERIODS - 1:] ** 2)
    for scale in (0.78, 1.27):
        est = flown(scale, lambda k: direction)
        assert float(est.ratio[0]) == pytest.approx(scale, rel=0.01)
        assert float(est.samples[0]) == pytest.approx(counted, rel=1e-9)
    assert float(flown(5.0, lambda k: direction).ratio[0]) == torque_estimate.RATIO_BOUNDS[1]
    alternating = flown(0.5, lambda k: direction * (-1.0) ** k)
    assert float(alternating.samples[0]) == 0.0 and float(alternating.ratio[0]) == 1.0
    with pytest.raises(ValueError, match="hold_periods = 0"):
        torque_estimate.TorqueRatioEstimate(1, torque_n_m, period, hold_periods=0)


def test_the_one_case_estimate_equals_the_arrays_estimate_to_the_bit():
    """:class:`~torque_estimate.OneRatioEstimate` (the law's, on floats) against
    :class:`~torque_estimate.TorqueRatioEstimate` of two cases fed the same case (its
    array operations), over 3000 random periods: steady and changing commands, the
    uniform film, schedules of 2 to 6 periods (``held``), late and repeated states.
    Reference: the arrays' ratio and samples, equal to the bit at every period."""
    torque_n_m, period = 0.03, 1.0
    rng = np.random.default_rng(11)
    one = torque_estimate.OneRatioEstimate(torque_n_m, period)
    arrays = torque_estimate.TorqueRatioEstimate(2, torque_n_m, period)
    time_s, momentum, direction = 0.0, rng.normal(size=3) * 1e3, np.array([1.0, 0.0, 0.0])
    periods = 1
    for k in range(3000):
        step = rng.choice([1.0, 1.0, 1.0, 0.0, 2.0, 0.7])    # late, repeated, off grid
        dt_s = (periods if rng.uniform() < 0.8 else step) * period
        time_s += dt_s
        periods = 1
        cos_n = float(rng.uniform(0.2, 1.0))
        # A sail 1.1 times the model (a ratio inside the bounds, so that every rounding
        # shows), with noise, on a large momentum.
        momentum = momentum + 1.1 * torque_n_m * cos_n * dt_s * direction \
            + rng.normal(size=3) * 1e-4
        got = one.observe_one(time_s, momentum.tolist(), cos_n)
        want = arrays.observe(time_s, np.stack([momentum, momentum]), np.array([cos_n] * 2))
        assert got == want[0] == want[1] and one.samples[0] == arrays.samples[0], k
        kind = rng.integers(5)
        if kind == 0:                                              # uniform film
            one.commanded_one(None)
            arrays.commanded(np.zeros((2, 3)))
            continue
        if kind == 1:                                              # a new direction
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
        one.commanded_one(direction.tolist())
        arrays.commanded(np.stack([direction, direction]))
        if kind == 2:                                              # a schedule
            periods, impulse = int(rng.integers(2, 7)), float(rng.uniform(0.0, 6.0))
            one.held(periods, impulse)
            arrays.held(periods, impulse)
    assert one.samples[0] > 100.0 and np.array_equal(one.ratio, arrays.ratio[:1])
    assert torque_estimate.RATIO_BOUNDS[0] < one.ratio_one < torque_estimate.RATIO_BOUNDS[1]


@pytest.mark.parametrize("torque_scale, latency_periods", [(0.8, 0), (0.8, 3), (1.2, 3)])
def test_a_turn_within_an_allowance_meets_it_on_a_sail_that_is_not_its_model(
        torque_scale, latency_periods):
    """Issue 14's deadline campaign (0.5 rad within 3000 s): 28 of 100 sails weaker than
    the model overran the allowance by up to 2.4 %: the law cruised at the model's plan.
    It now cruises at the plan of the sail it estimates (ClosedLoopTurn.cruise_rad_s).
    Free body, no fall-off (the sun on z), g = M / I: the slowest cruise that meets T
    is v = (g T - sqrt(g^2 T^2 - 4 g theta)) / 2 (bang-coast-bang, 2 v / g + (theta -
    v^2 / g) / v = T), the model's table of it at allowances s T, the true sail's with
    scale * g. Reference: the true sail's plan lasts exactly T; the law's turn within
    3 % of it and not past it by more than 2 periods."""
    turn, period = 0.3, 1.0
    target = np.array([math.sin(turn), 0.0, math.cos(turn)])
    probe = laws.ClosedLoopTurn(PARAMS, target, math.pi, period)
    gain = probe.torque_n_m / probe.inertia_kg_m2
    allowance_s = 1.5 * 2.0 * math.sqrt(turn / gain)          # 1.5 x the bang-bang time

    def cruise(g, t):
        return 0.5 * (g * t - np.sqrt(np.maximum(g * g * t * t - 4.0 * g * turn, 0.0)))

    table = (laws.CRUISE_SCALES, cruise(gain, allowance_s * laws.CRUISE_SCALES))
    law = laws.ClosedLoopTurn(PARAMS, target, math.pi, period,
                              cruise_rate_rad_s=float(cruise(gain, allowance_s)),
                              cruise_table=table)
    periods, z, omega = _fly_free_body(law, torque_scale, latency_periods)
    assert attitude.angle_between(z, target) <= 2e-3 and np.linalg.norm(omega) <= 2e-5
    assert periods * period == pytest.approx(allowance_s, rel=0.03)
    assert periods * period <= allowance_s + 2 * period
    # Its cruise is the true sail's own plan (the table's interpolation: 1e-4).
    assert float(law.cruise_rad_s(torque_scale)) == pytest.approx(
        float(cruise(torque_scale * gain, allowance_s)), rel=1e-4)


def test_a_goal_within_an_allowance_plans_the_models_cruise_at_each_torque_ratio():
    """plan() of a least-energy goal within an allowance gives the law its table: at
    ratio 1 the plan's own cruise, to the bit; the others as the sectors module plans
    them at the scaled allowance."""
    from sail_controller.core import goals, sectors
    from sail_controller.core.reorient_action import Strategy, Target

    start = SailObservation(0.0, q_from_axis(np.array([math.sin(0.2), 0.0, math.cos(0.2)])),
                            np.zeros(3), np.zeros(3), model="multibody", has_flywheel=True)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_ENERGY, target_turn_angle_rad=0.5,
                      sector_angle_rad=math.pi, time_allowance_s=3000.0)
    law = goals.plan(goal, start, PARAMS, 1.0).law
    scales, rates = law.cruise_table
    assert law.cruise_rad_s(1.0) == law.cruise_rate_rad_s
    k = 5
    alone = sectors.turn_model(PARAMS, start, law.target_axis_inertial, math.pi).within_time(
        3000.0 * scales[k])
    assert rates[k] == float(alone.cruise_rate_rad_s)
    assert np.all(np.diff(rates) <= 0.0)       # more time, a slower cruise
