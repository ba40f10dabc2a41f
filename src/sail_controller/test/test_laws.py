"""Controller core tier: the laws, the sector choice, the goal planner and its registries,
the external estimate, and the energy books, against analytic plants (no ROS, no plant
package): a free rigid body (eq 7's double integrator) and a pure gyroscope."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from goal_harness import q_from_axis
from sail_controller.core import goals, laws, sectors
from sail_controller.core.energy import EnergyLedger
from sail_controller.core.estimate import AttitudeEstimate, observation_with_estimate
from sail_controller.core.geometry import pattern_for_torque
from sail_controller.core.model import MODEL_PARAMETER_NAMES, sector_torque_n_m
from sail_controller.core.reorient_action import ErrorCode, GoalError, Phase, Strategy, Target
from sail_core import attitude, frames
from sail_core.observation import SailObservation
from sail_core.params import SailParameters

PARAMS = SailParameters()
ROUND_OFF = 1e-15            # a few ulps of numbers of order 1
AT_REST = SailObservation(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))


def _torque_of(pattern, rot):
    """The torque a pattern asks for (sail_core.pattern's convention: a low sector centred
    at psi pushes along psi - pi/2), magnitude eq (1) at theta = 0."""
    if pattern.width_rad == 0.0:
        return np.zeros(3)
    psi = pattern.center_azimuth_rad - math.pi / 2
    return sector_torque_n_m(PARAMS, pattern.width_rad) \
        * (rot @ np.array([math.cos(psi), math.sin(psi), 0.0]))


def test_the_model_is_the_sail_parameters_and_eq1_is_the_optics_one():
    assert all(name in SailParameters.__dataclass_fields__ for name in MODEL_PARAMETER_NAMES)
    # Reference: eq (1) at theta = 0, S (N1 - N2)(R_f^3 - R_h^3) lambda / (3c), with the
    # paper's numbers: 1353 * 0.7 * 15500 * pi / (3 * 299792458) = 5.1353...e-2 N m.
    expected = 1353.0 * 0.7 * (25.0 ** 3 - 5.0 ** 3) * math.pi / (3.0 * 299_792_458.0)
    assert sector_torque_n_m(PARAMS, math.pi) == pytest.approx(expected, rel=1e-15)


def test_pattern_for_torque_follows_the_sign_convention():
    p = pattern_for_torque([0.0, 1.0, 0.0], AT_REST, math.pi, PARAMS)
    assert p.center_azimuth_rad == pytest.approx(math.pi)      # +y torque: sector at psi = pi
    assert (p.reflectivity_inside, p.reflectivity_outside) == (0.1, 0.8)
    assert pattern_for_torque([0.0, 0.0, 1.0], AT_REST, math.pi, PARAMS).is_uniform


def test_sector_choice_is_the_least_energy_that_meets_the_allowance():
    # A 1 rad turn of the paper's model from the sun line (AT_REST: z on the sun).
    start = SailObservation(0.0, AT_REST.q_despun_to_inertial, np.zeros(3), np.zeros(3),
                            model="paper", has_flywheel=False)
    target = np.array([math.sin(1.0), 0.0, math.cos(1.0)])
    options = [sectors.planned_turn(PARAMS, start, target, lam, Strategy.MINIMUM_TIME)
               for lam in sectors.SECTOR_CANDIDATES_RAD]
    # Reference: the bang-bang time scales as 1/sqrt(torque), torque ~ lambda (eq 1), and
    # E = P t with P ~ lambda (eq 21): t falls as 1/sqrt(lambda), E rises as sqrt(lambda).
    times = np.array([o.estimated_time_s for o in options])
    energies = np.array([o.estimated_energy_j for o in options])
    lams = np.array(sectors.SECTOR_CANDIDATES_RAD)
    assert_allclose(times * np.sqrt(lams), times[0] * math.sqrt(lams[0]), rtol=1e-9)
    assert_allclose(energies / np.sqrt(lams), energies[0] / math.sqrt(lams[0]), rtol=1e-9)
    aim = Strategy.MINIMUM_ENERGY
    assert sectors.choose_sector_angle(PARAMS, start, target, aim, 1.0) is None
    # Without a limit the least energy is the smallest sector's bang-bang turn.
    assert sectors.choose_sector_angle(PARAMS, start, target, aim).sector_angle_rad == lams[0]
    # Within an allowance T every sector whose bang-bang time meets it can coast; at
    # constant torque a the torque time is T - sqrt(T^2 - 4 theta / a), so E = P (T -
    # sqrt(T^2 - 4 theta / a)) falls with lambda (P ~ a ~ lambda): the largest wins.
    allowance = times[7] * 1.0001
    choice = sectors.choose_sector_angle(PARAMS, start, target, aim, allowance)
    within = [sectors.planned_turn(PARAMS, start, target, lam, aim, allowance)
              for lam in lams[7:]]
    assert all(o.estimated_time_s <= allowance for o in within)
    assert all(a.estimated_energy_j > b.estimated_energy_j for a, b in zip(within, within[1:]))
    assert choice == within[-1]
    # An energy budget: the fastest sector whose turn fits it.
    budget = energies[4] * 1.0001
    fastest = sectors.choose_sector_angle(PARAMS, start, target,
                                          Strategy.LEAST_TIME_IN_BUDGET, budget_j=budget)
    assert fastest.estimated_energy_j <= budget
    assert fastest.estimated_time_s <= times[4]


@pytest.mark.parametrize("aim,allowance_s,budget_j", [
    (Strategy.MINIMUM_TIME, 0.0, 0.0), (Strategy.MINIMUM_ENERGY, 3000.0, 0.0),
    (Strategy.LEAST_TIME_IN_BUDGET, 0.0, 5e6)])
@pytest.mark.parametrize("model,flywheel", [("paper", False), ("multibody", True),
                                            ("multibody", False)])
def test_the_sectors_planned_at_once_are_each_planned_alone_to_the_bit(
        model, flywheel, aim, allowance_s, budget_j):
    """The automatic sector choice plans its 16 sectors in one pass of the profile's
    bisections (planning them one by one took 3 s of the deadline goal's first state,
    in the controller's state callback); each sector's turn is the one planned alone
    (shape () arrays against shape (16,): elementwise numpy, bit for bit)."""
    spin_n_m_s = 0.0 if flywheel else 5e5            # the spinning film's momentum, z_B
    start = SailObservation(0.0, AT_REST.q_despun_to_inertial, np.zeros(3),
                            np.array([0.0, 0.0, spin_n_m_s]), model=model,
                            has_flywheel=flywheel)
    target = np.array([math.sin(0.5), 0.0, math.cos(0.5)])
    together = sectors.planned_turns(PARAMS, start, target, sectors.SECTOR_CANDIDATES_RAD,
                                     aim, allowance_s, budget_j)
    for lam, choice in zip(sectors.SECTOR_CANDIDATES_RAD, together):
        alone = sectors.turn_model(PARAMS, start, target, lam)
        if choice.gyroscopic:      # a closed form, sector by sector
            assert choice == sectors.planned_turn(PARAMS, start, target, lam, aim,
                                                  allowance_s, budget_j)
            continue
        plan = {Strategy.MINIMUM_TIME: lambda: alone.minimum_time(),
                Strategy.MINIMUM_ENERGY: lambda: alone.within_time(allowance_s),
                Strategy.LEAST_TIME_IN_BUDGET: lambda: alone.within_torque_time(
                    budget_j / choice.power_w)}[aim]()
        assert (choice.estimated_time_s, choice.cruise_rate_rad_s) == \
            (float(plan.time_s), float(plan.cruise_rate_rad_s))
        assert choice.estimated_energy_j == choice.power_w * float(plan.torque_time_s)
    # The spinning film without flywheel precesses (h = 5e5 N m s); the others turn.
    gyroscope = model == "multibody" and not flywheel
    assert [c.gyroscopic for c in together] == [gyroscope] * len(together)


@pytest.mark.parametrize("gyroscopic", [False, True], ids=["free body", "gyroscope"])
def test_closed_loop_arrives_and_stops(gyroscopic):
    """Free body: dH/dt = M, omega = H / I (eq 7 with cos^3 = 1: the sun is kept on z).
    Gyroscope: H = h z + I omega with h = 20000 N m s >> I omega; the axis follows H."""
    period, inertia = 1.0, PARAMS.inertia_transverse_kg_m2
    turn = 0.03 if gyroscopic else 0.3    # the gyroscope precesses at M/h ~ 2e-6 rad/s
    target = np.array([math.sin(turn), 0.0, math.cos(turn)])
    law = laws.ClosedLoopTurn(PARAMS, target, math.pi, period)
    h = 20000.0 if gyroscopic else 0.0
    z, omega = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    for k in range(200000):
        momentum = h * z + inertia * omega
        q = q_from_axis(z)
        obs = SailObservation(k * period, q, attitude.to_matrix(q).T @ omega, momentum,
                              sun_direction_inertial=z, model="multibody")
        d = law.decide(obs)
        if d.done:
            assert d.phase == Phase.HOLD and d.pattern.is_uniform
            break
        assert d.phase in (Phase.ACCELERATE, Phase.COAST, Phase.BRAKE)
        momentum = momentum + _torque_of(d.pattern, obs.rotation) * period
        if gyroscopic:
            z_new = momentum / np.linalg.norm(momentum)
            omega = np.cross(z, z_new) / period
        else:
            omega = momentum / inertia
            angle = np.linalg.norm(omega) * period
            z_new = z if angle == 0.0 else np.array(
                attitude.rotate_vector(omega / np.linalg.norm(omega), angle, z))
        z = z_new / np.linalg.norm(z_new)
    else:
        pytest.fail("no arrival")
    # Reference: the law's own "done" tolerances (arrive_tol_rad, rate_tol_rad_s).
    assert attitude.angle_between(z, target) <= 2e-3
    assert np.linalg.norm(omega) <= 2e-5


def test_open_loop_turn_holds_the_sector_until_the_commanded_angle_is_turned():
    law = laws.OpenLoopTurn(PARAMS, AT_REST, 0.5, math.pi, [1.0, 0.0, 0.0])
    # Reference: z rotated by 0.5 rad about x_I is (0, -sin 0.5, cos 0.5).
    assert_allclose(law.target_axis_inertial, [0.0, -math.sin(0.5), math.cos(0.5)],
                    atol=ROUND_OFF)
    first = law.decide(AT_REST)
    assert (first.phase, first.done, first.remaining_error_rad) == (Phase.ACCELERATE, False, 0.5)
    beyond = attitude.rotate_vector([1.0, 0.0, 0.0], 0.5 + 1e-9, [0.0, 0.0, 1.0])
    there = SailObservation(1.0, q_from_axis(beyond), np.zeros(3), np.zeros(3))
    last = law.decide(there)
    assert (last.phase, last.done, last.remaining_error_rad) == (Phase.HOLD, True, 0.0)
    assert last.pattern.is_uniform


def test_goal_validation_names_the_field():
    with pytest.raises(GoalError, match="target_turn_angle_rad = 4.0") as info:
        goals.plan(goals.Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP,
                              target_turn_angle_rad=4.0), AT_REST, PARAMS, 1.0)
    assert info.value.code == ErrorCode.INVALID_GOAL
    with pytest.raises(GoalError, match=r"strategy = 7: must be STRATEGY_PAPER_OPEN_LOOP \(1\), "
                                        r"STRATEGY_CLOSED_LOOP \(2\), STRATEGY_MINIMUM_TIME \(3\)"):
        goals.plan(goals.Goal(Target.TURN_ANGLE, 7, target_turn_angle_rad=1.0), AT_REST,
                   PARAMS, 1.0)
    with pytest.raises(GoalError, match=r"target_type = 9: must be TARGET_SUN_ANGLE \(1\), "
                                        r"TARGET_SPIN_AXIS \(2\) or TARGET_TURN_ANGLE \(3\)"):
        goals.plan(goals.Goal(9, Strategy.CLOSED_LOOP), AT_REST, PARAMS, 1.0)
    with pytest.raises(GoalError, match="target_spin_axis"):
        goals.plan(goals.Goal(Target.SPIN_AXIS, Strategy.PAPER_OPEN_LOOP,
                              target_spin_axis=(0, 0, float("nan"))),
                   AT_REST, PARAMS, 1.0)
    with pytest.raises(GoalError, match="no turn axis") as info:
        goals.plan(goals.Goal(Target.SPIN_AXIS, Strategy.PAPER_OPEN_LOOP), AT_REST, PARAMS, 1.0)
    assert info.value.code == ErrorCode.INVALID_GOAL
    with pytest.raises(GoalError, match="allowance of 60.0 s") as info:
        goals.plan(goals.Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=1.0,
                              time_allowance_s=60.0), AT_REST, PARAMS, 1.0)
    assert info.value.code == ErrorCode.INFEASIBLE


def test_every_strategy_and_target_kind_is_served_through_the_registries():
    assert set(laws.LAWS) == set(Strategy) and set(goals.TARGETS) == set(Target)
    kinds = {Strategy.CLOSED_LOOP: laws.ClosedLoopTurn, Strategy.PAPER_OPEN_LOOP: laws.OpenLoopTurn}
    for strategy, law_type in kinds.items():
        plan = goals.plan(goals.Goal(Target.TURN_ANGLE, strategy, target_turn_angle_rad=1.0,
                                     sector_angle_rad=math.pi), AT_REST, PARAMS, 1.0)
        assert type(plan.law) is law_type and plan.sector_angle_rad == math.pi
        assert isinstance(plan.law, laws.ControlLaw)
    with_wheel = SailObservation(0.0, AT_REST.q_despun_to_inertial, np.zeros(3), np.zeros(3),
                                 has_flywheel=True)
    plan = goals.plan(goals.Goal(Target.TURN_ANGLE, Strategy.PAPER_OPEN_LOOP,
                                 target_turn_angle_rad=1.0), with_wheel, PARAMS, 1.0)
    assert type(plan.law) is laws.OpenLoopFlywheelTurn
    # Reference: the spin axis is on the sun line (z_I), so the target is turned about
    # the paper's OM, 0.3 rad from the sun line.
    sun = goals.plan(goals.Goal(Target.SUN_ANGLE, Strategy.CLOSED_LOOP, target_sun_angle_rad=0.3),
                     AT_REST, PARAMS, 1.0)
    assert attitude.angle_between(sun.law.target_axis_inertial, [0.0, 0.0, 1.0]) == \
        pytest.approx(0.3, abs=ROUND_OFF)
    with pytest.raises(ValueError, match="already registered"):
        laws.register_law(Strategy.CLOSED_LOOP)(laws.closed_loop)
    with pytest.raises(ValueError, match="already registered"):
        goals.register_target(Target.SUN_ANGLE)(goals.sun_angle_target)


def test_the_plan_builds_the_law_its_registry_names(monkeypatch):
    built = []

    def fake(request):
        built.append(request)
        return laws.ClosedLoopTurn(request.params, request.target_axis_inertial,
                                   request.sector_angle_rad, request.control_period_s)
    monkeypatch.setitem(laws.LAWS, Strategy.CLOSED_LOOP, fake)
    goals.plan(goals.Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.5,
                          sector_angle_rad=1.0), AT_REST, PARAMS, 2.0, 1e-3, 1e-6)
    (request,) = built
    assert (request.turn_angle_rad, request.sector_angle_rad, request.control_period_s,
            request.arrive_tol_rad, request.rate_tol_rad_s) == \
        (pytest.approx(0.5, abs=ROUND_OFF), 1.0, 2.0, 1e-3, 1e-6)
    assert request.turn_axis_inertial is not None       # a turn about the paper's OM


@pytest.mark.parametrize("frame", [frames.BODY, frames.DESPUN])
def test_an_estimate_of_the_truth_gives_the_truth_back(frame):
    """The plant's body IMU (q_body_to_inertial, omega in B) of a tilted, spinning sail:
    taking out the spin phase must give N's attitude and rate back."""
    q_despun = attitude.from_axis_angle([1.0, 2.0, 0.5], 0.4)
    truth = SailObservation(3.0, q_despun, np.array([1e-3, -2e-3, 0.0]), np.zeros(3),
                            spin_rate_rad_s=0.9, spin_phase_rad=2.1, has_flywheel=True)
    if frame == frames.BODY:
        estimate = AttitudeEstimate(3_000_000_000, frame, truth.q_body_to_inertial(),
                                    truth.omega_body_rad_s())
    else:
        estimate = AttitudeEstimate(3_000_000_000, frame, q_despun, truth.omega_despun_rad_s)
    got = observation_with_estimate(truth, estimate, PARAMS)
    assert_allclose(attitude.to_matrix(got.q_despun_to_inertial), truth.rotation, atol=ROUND_OFF)
    assert_allclose(got.omega_despun_rad_s, truth.omega_despun_rad_s, atol=ROUND_OFF)
    # Reference: the model's momentum, I_z omega_s (1 - ratio) z_B + I_sail omega_t, with
    # the ratio 1 of the paper's flywheel: the spin part cancels.
    assert_allclose(got.momentum_total_n_m_s,
                    PARAMS.sail_inertia_kg_m2 * truth.omega_inertial_rad_s, atol=1e-12)
    assert (got.spin_phase_rad, got.time_s, got.has_flywheel) == (2.1, 3.0, True)


def test_ledger_books_eq21_exactly_skips_replays_and_reports_gaps():
    ledger = EnergyLedger(7.0)
    area = math.pi / 2 * (25.0 ** 2 - 5.0 ** 2)
    for k in range(6774):
        assert ledger.add_period(k * 100_000_000, 0.1, area) == "booked"
    # Reference: eq (21) x time, power constant: 7 * (pi/2) * 600 * 677.4 s.
    assert_allclose(ledger.energy_j, 7.0 * area * 677.4, rtol=1e-14)
    total = ledger.energy_j
    # A replayed history (a restarted monitor): not booked twice.
    assert ledger.add_period(0, 0.1, area) == "duplicate"
    assert ledger.energy_j == total and ledger.duplicates == 1
    with pytest.raises(ValueError, match="straddles"):
        ledger.add_period(677_350_000_000, 0.1, area)
    with pytest.raises(ValueError, match="switched_area_m2 = nan"):
        ledger.add_period(10**12, 0.1, float("nan"))
    # 1 s never reported: booked around, and the gap is counted.
    assert ledger.add_period(678_400_000_000, 0.1, area) == "gap"
    assert ledger.gap_s == pytest.approx(1.0, abs=1e-12)


def test_ledger_checkpoint_round_trip_is_exact_and_refuses_bad_files():
    ledger = EnergyLedger(7.0)
    ledger.start_turn(0)
    for k in range(1000):
        ledger.add_period(k * 100_000_000, 0.1, 1.0 + k * 1e-3)
    back = EnergyLedger.from_dict(json.loads(json.dumps(ledger.to_dict())))
    # Conservation: the books resume bit for bit (compensated sums carried too).
    assert back.energy_j == ledger.energy_j and back.turn_energy_j == ledger.turn_energy_j
    assert back.integrated_to_ns == ledger.integrated_to_ns and back.turn_active
    bad = ledger.to_dict() | {"total": [float("nan"), 0.0]}
    with pytest.raises(ValueError, match="energy_j"):
        EnergyLedger.from_dict(bad)
    with pytest.raises(ValueError, match="periods"):
        EnergyLedger.from_dict({k: v for k, v in ledger.to_dict().items() if k != "periods"})


def test_the_aims_need_their_limits_and_closed_loop_picks_by_them():
    turn = dict(target_turn_angle_rad=0.3, sector_angle_rad=math.pi)
    for strategy, field_name in ((Strategy.MINIMUM_ENERGY, "time_allowance"),
                                 (Strategy.LEAST_TIME_IN_BUDGET, "energy_budget_j")):
        with pytest.raises(GoalError, match=f"{field_name} = 0") as info:
            goals.plan(goals.Goal(Target.TURN_ANGLE, strategy, **turn), AT_REST, PARAMS, 1.0)
        assert info.value.code == ErrorCode.INVALID_GOAL
    for bad in (-1.0, float("nan")):
        with pytest.raises(GoalError, match="energy_budget_j"):
            goals.plan(goals.Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, energy_budget_j=bad,
                                  **turn), AT_REST, PARAMS, 1.0)
    closed = Strategy.CLOSED_LOOP
    assert goals.aim_of(goals.Goal(Target.TURN_ANGLE, closed)) == Strategy.MINIMUM_TIME
    assert goals.aim_of(goals.Goal(Target.TURN_ANGLE, closed, time_allowance_s=9.0)) \
        == Strategy.MINIMUM_ENERGY
    assert goals.aim_of(goals.Goal(Target.TURN_ANGLE, closed, time_allowance_s=9.0,
                                   energy_budget_j=1.0)) == Strategy.LEAST_TIME_IN_BUDGET


def test_one_arcs_ends_are_the_batchs_to_the_bit():
    """Arc.from_end of one arc ((3,) vectors: the closed loop's every decision) computes
    its a and b on floats. Reference: the same arcs as rows of a batch (numpy's arrays),
    equal to the bit, and the braking speed on them as on numpy's scalars; a tangent of
    zero (the target on the axis) gives b = 0 as the batch's."""
    from sail_controller.core.profile import Arc, braking_speed_rad_s
    rng = np.random.default_rng(9)
    ends, towards = rng.normal(size=(3000, 3)), rng.normal(size=(3000, 3))
    ends /= np.linalg.norm(ends, axis=1)[:, None]
    towards /= np.linalg.norm(towards, axis=1)[:, None]
    ends[0] = towards[0] = [0.0, 0.0, 1.0]               # the target on the axis
    sun = np.array([0.3, -0.2, 0.9])
    sun /= np.linalg.norm(sun)
    batch = Arc.from_end(ends, towards, sun, 2)
    for k in range(len(ends)):
        one = Arc.from_end(ends[k], towards[k], sun, 2)
        assert (one.a, one.b) == (batch.a[k], batch.b[k]), k
        # numpy's scalars, as from_end gave them before (a batch's vector loops may
        # round its sines differently in the last bit):
        before = Arc(np.float64(batch.a[k]), np.float64(batch.b[k]), 2)
        assert braking_speed_rad_s(one, 1e-6, 0.4) == braking_speed_rad_s(before, 1e-6, 0.4)
    assert Arc.from_end(ends[0], towards[0], sun, 2).b == batch.b[0] == 0.0


def test_the_peak_rate_of_a_turn_of_next_to_nothing_is_a_small_number_not_nan():
    """A turn from an axis 1e-17 to 1e-6 rad off the target (a goal already met; CI ci80
    warned "invalid value encountered in sqrt" in test_goal_trust): the peak rate is
    finite, and at most sqrt(2 g angle), the bound of a torque that never exceeds its
    gain (cos^n <= 1, so the capacity C(x) <= g x). Before: NaN in 1476 of 20 000."""
    from sail_controller.core.profile import TurnModel
    rng = np.random.default_rng(0)
    gain_rad_s2 = 1e-6
    for _ in range(2000):
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        b = a + 10 ** rng.uniform(-17, -6) * rng.normal(size=3)
        b /= np.linalg.norm(b)
        sun = rng.normal(size=3)
        turn = TurnModel.between(a, b, sun / np.linalg.norm(sun), gain_rad_s2, 3)
        with np.errstate(invalid="raise"):
            peak = turn.peak_rate_rad_s()
        assert 0.0 <= peak <= math.sqrt(2.0 * gain_rad_s2 * turn.angle_rad) * (1 + 1e-12)
