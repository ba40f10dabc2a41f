"""Controller core tier: the laws and the energy books against analytic plants (no ROS,
no plant package): a free rigid body (eq 7's double integrator) and a pure gyroscope."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_controller.core import reorient as core
from sail_controller.core.energy import EnergyLedger

MODEL = core.SailModel()


def _q_from_axis(z):
    """A quaternion [x, y, z, w] whose z axis is the unit vector z (shortest arc)."""
    z = np.asarray(z, float) / np.linalg.norm(z)
    axis = np.cross([0.0, 0.0, 1.0], z)
    s = np.linalg.norm(axis)
    angle = math.atan2(s, z[2])
    if s < 1e-15:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.concatenate([axis / s * math.sin(angle / 2), [math.cos(angle / 2)]])


def _torque_of(pattern, rot, model):
    """The torque direction a pattern asks for (ReflectivityCommand.msg convention:
    a low sector centred at psi pushes along psi - pi/2), magnitude eq (1) at theta=0."""
    if pattern.width_rad == 0.0:
        return np.zeros(3)
    psi = pattern.center_azimuth_rad - math.pi / 2
    return model.torque_n_m(pattern.width_rad) * (rot @ np.array([math.cos(psi), math.sin(psi), 0]))


def test_pattern_for_torque_follows_the_message_convention():
    meas = core.Measurement(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))
    p = core.pattern_for_torque([0.0, 1.0, 0.0], meas, math.pi, MODEL)
    assert p.center_azimuth_rad == pytest.approx(math.pi)      # +y torque: sector at psi = pi
    assert (p.reflectivity_inside, p.reflectivity_outside) == (0.1, 0.8)
    assert core.pattern_for_torque([0.0, 0.0, 1.0], meas, math.pi, MODEL).width_rad == 0.0


def test_sector_choice_is_the_least_energy_that_meets_the_allowance():
    options = [core.estimate_turn(MODEL, lam, 1.0, False) for lam in core.SECTOR_CANDIDATES_RAD]
    # Reference: t = 2 sqrt(theta/a) falls as 1/sqrt(lambda), E = P t rises as sqrt(lambda).
    assert all(a.estimated_time_s > b.estimated_time_s for a, b in zip(options, options[1:]))
    assert all(a.estimated_energy_j < b.estimated_energy_j for a, b in zip(options, options[1:]))
    allowance = options[7].estimated_time_s * 1.0001
    choice = core.choose_sector_angle(MODEL, 1.0, allowance, False)
    assert choice.sector_angle_rad == options[7].sector_angle_rad
    assert core.choose_sector_angle(MODEL, 1.0, 1.0, False) is None
    assert core.choose_sector_angle(MODEL, 1.0, 0.0, False).sector_angle_rad == \
        core.SECTOR_CANDIDATES_RAD[0]


@pytest.mark.parametrize("gyroscopic", [False, True], ids=["free body", "gyroscope"])
def test_closed_loop_arrives_and_stops(gyroscopic):
    """Free body: dH/dt = M, omega = H / I (eq 7 with cos^3 = 1: the sun is kept on z).
    Gyroscope: H = h z + I omega with h = 20000 N m s >> I omega; the axis follows H."""
    period, inertia = 1.0, MODEL.inertia_transverse_kg_m2
    turn = 0.03 if gyroscopic else 0.3    # the gyroscope precesses at M/h ~ 2e-6 rad/s
    target = np.array([math.sin(turn), 0.0, math.cos(turn)])
    law = core.ClosedLoopTurn(MODEL, target, math.pi, period)
    h = 20000.0 if gyroscopic else 0.0
    z, omega = np.array([0.0, 0.0, 1.0]), np.zeros(3)
    for k in range(200000):
        momentum = h * z + inertia * omega
        meas = core.Measurement(k * period, _q_from_axis(z), core.rotation_matrix(
            _q_from_axis(z)).T @ omega, momentum, sun_direction_inertial=z,
            model="multibody")
        d = law.decide(meas)
        if d.done:
            break
        momentum = momentum + _torque_of(d.pattern, meas.rotation, MODEL) * period
        if gyroscopic:
            z_new = momentum / np.linalg.norm(momentum)
            omega = np.cross(z, z_new) / period
        else:
            omega = momentum / inertia
            angle = np.linalg.norm(omega) * period
            z_new = z if angle == 0.0 else core.rotate(z, omega / np.linalg.norm(omega), angle)
        z = z_new / np.linalg.norm(z_new)
    else:
        pytest.fail("no arrival")
    assert core.angle_between(z, target) <= 2e-3
    assert np.linalg.norm(omega) <= 2e-5


def test_goal_validation_names_the_field():
    meas = core.Measurement(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))
    with pytest.raises(core.GoalError, match="target_turn_angle_rad = 4.0"):
        core.plan(core.Goal(core.TARGET_TURN_ANGLE, core.STRATEGY_CLOSED_LOOP,
                            target_turn_angle_rad=4.0), meas, MODEL, 1.0)
    with pytest.raises(core.GoalError, match="strategy = 7"):
        core.plan(core.Goal(core.TARGET_TURN_ANGLE, 7, target_turn_angle_rad=1.0), meas, MODEL, 1.0)
    with pytest.raises(core.GoalError, match="target_spin_axis"):
        core.plan(core.Goal(core.TARGET_SPIN_AXIS, 1, target_spin_axis=(0, 0, float("nan"))),
                  meas, MODEL, 1.0)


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
