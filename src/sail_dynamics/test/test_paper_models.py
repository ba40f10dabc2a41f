"""The paper's models as stepping plants (PaperModel, PaperFlywheelModel): they reproduce
the turn scripts, follow the command convention, and publish consistent attitudes,
rates and momenta.

References: the turn scripts of sail_dynamics.core.turns (same right-hand sides) and
analytic solutions written out in each test.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core import attitude
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core import turns
from sail_dynamics.core.paper_equations import initial_attitude, paper_pattern
from sail_dynamics.core.paper_models import (
    PaperFlywheelModel,
    PaperFlywheelState,
    PaperModel,
    PaperState,
)

PAPER = SailParameters()


def torque_per_inertia(params):
    """a = S (N1 - N2)(R_f^3 - R_h^3) lambda / (3 c I_x), rad/s^2 (eq 7 without cos^3)."""
    return (params.solar_flux_w_m2 * (params.reflectivity_high - params.reflectivity_low)
            * (params.film_radius_m ** 3 - params.hub_radius_m ** 3) * params.sector_angle_rad
            / (3 * 299792458.0 * params.inertia_transverse_kg_m2))


# --- PaperModel ---------------------------------------------------------------------

def test_plant_steps_reproduce_the_turn_time():
    # Same derivative as turn_without_flywheel; 0.1 s steps resolve 677 s to 0.015 %.
    plant = PaperModel(PAPER)
    state, pattern = plant.initial_state(), paper_pattern(PAPER)
    while state.turned_angle_rad < PAPER.turn_angle_rad:
        state = plant.step(state, pattern, 0.1).state
    assert_allclose(state.time_s, turns.turn_without_flywheel(PAPER).turn_time_s, rtol=1e-3)


@pytest.mark.parametrize("center,inside,outside,sign", [
    (math.pi / 2, 0.1, 0.8, 1.0),     # low sector at +pi/2: torque along +OM
    (-math.pi / 2, 0.1, 0.8, -1.0),   # low sector at -pi/2: torque along -OM
    (math.pi / 2, 0.8, 0.1, -1.0),    # high sector at +pi/2: reversed
    (0.0, 0.1, 0.8, 0.0),             # torque along azimuth -pi/2, normal to OM
])
def test_plant_torque_sign_follows_the_command_convention(center, inside, outside, sign):
    plant = PaperModel(PAPER)
    s = plant.step(plant.initial_state(), ReflectivityPattern(center, math.pi, inside, outside),
                   10.0).state
    # theta1 = a cos^3(theta0) t^2/2 to first order: a = 5.1279e-6 rad/s^2 (eq 7).
    expected = sign * 0.5 * torque_per_inertia(PAPER) * math.cos(0.1) ** 3 * 100.0
    assert_allclose(s.turned_angle_rad, expected, rtol=2e-3, atol=1e-15)


def test_plant_coasts_under_a_uniform_pattern():
    plant = PaperModel(PAPER)
    s0 = PaperState(5.0, 0.3, 1e-3, 1.0, 0.0)
    s1 = plant.step(s0, ReflectivityPattern.uniform(0.8), 20.0).state
    # No torque: theta1 += rate dt, rates unchanged, spin phase += omega_s dt (mod 2 pi).
    assert_allclose([s1.time_s, s1.turned_angle_rad, s1.turn_rate_rad_s, s1.spin_rate_rad_s],
                    [25.0, 0.32, 1e-3, 1.0], rtol=1e-14)
    assert_allclose(s1.spin_phase_rad, math.remainder(20.0, 2 * math.pi), rtol=1e-12)


def test_plant_quaternion_gives_the_sun_angle_of_eq12():
    plant = PaperModel(PAPER)
    rng = np.random.default_rng(5)
    for th, ph in zip(rng.uniform(-1.5, 1.5, 10), rng.uniform(-3, 3, 10)):
        s = PaperState(0.0, float(th), 0.0, 1.0, float(ph))
        x, y, z, w = plant.q_body_to_inertial(s)
        assert_allclose(x * x + y * y + z * z + w * w, 1.0, rtol=1e-14)
        # z component of q z_B q*: 1 - 2(x^2 + y^2) = cos(theta), inertial +z = sun.
        assert_allclose(1 - 2 * (x * x + y * y), math.cos(plant.sun_angle_rad(s)), atol=1e-13)
        # x_N = OM: the N frame's x axis is the turn axis, eq (9), rotated by F1.
        m = plant.despun_to_inertial(s)
        om = initial_attitude(PAPER) @ np.array([math.cos(0.2), math.sin(0.2), 0.0])
        assert_allclose(m[:, 0], om, atol=1e-14)


def test_plant_refuses_bad_arguments():
    with pytest.raises(ValueError, match="params"):
        PaperModel({"film_radius_m": 25.0})
    plant = PaperModel(PAPER)
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="dt_s"):
            plant.step(plant.initial_state(), paper_pattern(PAPER), bad)
    with pytest.raises(ValueError, match="direction"):
        paper_pattern(PAPER, 0.5)


# --- PaperFlywheelModel -------------------------------------------------------------

def scripted_pattern(k, dt_s, script):
    """The reconstructed script's pattern held over step k (zero-order hold: the
    pattern in force at the step's start): +OM sector, -OM sector, uniform."""
    t = k * dt_s
    if t < script.switch_time_s:
        return paper_pattern(PAPER, 1.0)
    if t < script.control_time_s:
        return paper_pattern(PAPER, -1.0)
    return ReflectivityPattern.uniform(PAPER.reflectivity_high)


def test_flywheel_plant_steps_reproduce_the_script():
    # Same right-hand side as turn_with_flywheel (derivative_with_flywheel). The 0.1 s hold
    # moves the switch and the end of control by < 0.1 s each; the residual tilt rate
    # (~a dt, a = 5.1e-6 rad/s^2) then drifts theta1 over the 234 s free turn, which
    # moves the total time by up to ~0.5 %.
    script, dt = turns.turn_with_flywheel(PAPER), 0.1
    plant = PaperFlywheelModel(PAPER)
    state, k = plant.initial_state(), 0
    while plant.turned_angle_rad(state) < PAPER.turn_angle_rad:
        state = plant.step(state, scripted_pattern(k, dt, script), dt).state
        k += 1
    assert_allclose(state.time_s, script.turn_time_s, rtol=5e-3)
    assert_allclose(state.hub_tilt_rad, script.final_triangle.hub_tilt_rad, rtol=1e-2)
    assert abs(state.hub_tilt_rate_rad_s) <= 2 * dt * torque_per_inertia(PAPER)


def test_flywheel_plant_stays_at_rest_under_a_uniform_pattern():
    plant = PaperFlywheelModel(PAPER)
    s = plant.initial_state()
    for _ in range(5):
        s = plant.step(s, ReflectivityPattern.uniform(0.8), 20.0).state
    # No torque, no tilt: L_sail = 0 (equal, opposite momenta), so the sail does not turn.
    assert [s.hub_tilt_rad, s.hub_tilt_rate_rad_s, s.sail_angle_rad] == [0.0, 0.0, 0.0]
    assert plant.sail_rate_rad_s(s) == 0.0 and plant.turned_angle_rad(s) == 0.0
    assert_allclose(plant.sun_angle_rad(s), PAPER.initial_sun_angle_rad, rtol=1e-14)
    assert_allclose(plant.omega_despun_rad_s(s), np.zeros(3), atol=1e-15)
    assert_allclose(s.spin_phase_rad, math.remainder(100.0, 2 * math.pi), rtol=1e-12)


def test_flywheel_plant_observables_follow_eqs_24_38_39():
    plant = PaperFlywheelModel(PAPER)
    s = PaperFlywheelState(0.0, 0.0131893, 0.0, 0.4, 1.0, 0.0)
    tri = plant.momentum_triangle(s)
    n = plant.despun_to_inertial(s)
    assert_allclose(n.T @ n, np.eye(3), atol=1e-15)
    # z_N = film normal, eq (39): z_I . z_N = cos(theta).
    assert_allclose(n[2, 2], math.cos(plant.sun_angle_rad(s)), rtol=1e-14)
    hub, wheel, total = plant.momenta_inertial(s)
    # Eqs (22)-(24): |L_c|, |L_wheel| = I_z omega_s, |total| = L_sail = 140 N m s.
    assert_allclose([np.linalg.norm(hub), np.linalg.norm(wheel), np.linalg.norm(total)],
                    [tri.system_momentum, 20000.0, tri.sail_momentum], rtol=1e-12)
    assert_allclose(tri.sail_momentum, 140.0, rtol=1e-5)
    # Hub at rest: N turns at omega_sail along the total momentum (eq 25, our sense).
    assert_allclose(n @ plant.omega_despun_rad_s(s),
                    tri.sail_rate_rad_s * total / np.linalg.norm(total), atol=1e-12)
    # Flywheel rate relative to B: -I_z omega_s / I_wheel - omega_s = -10 - 1 rad/s.
    assert_allclose(plant.flywheel_rate_rad_s(s), -11.0, rtol=1e-14)


def test_flywheel_plant_rate_integrates_its_attitude():
    # During control (hub accelerating) the published omega of N must carry N from one
    # step to the next: N(t + dt) = N(t) exp([omega(t + dt/2)] dt) to O(dt^3).
    plant, dt = PaperFlywheelModel(PAPER), 0.05
    s = plant.step(plant.initial_state(), paper_pattern(PAPER), 30.0).state
    mid = plant.step(s, paper_pattern(PAPER), dt / 2).state
    end = plant.step(s, paper_pattern(PAPER), dt).state
    w = plant.omega_despun_rad_s(mid)
    predicted = plant.despun_to_inertial(s) @ attitude.axis_angle_matrix(
        w / np.linalg.norm(w), np.linalg.norm(w) * dt)
    assert_allclose(predicted, plant.despun_to_inertial(end), atol=1e-10)
    # The film tilts against the hub: kappa = theta1 - delta falls (d delta/d theta1 > 1).
    assert w[0] < 0 < s.hub_tilt_rate_rad_s


def test_flywheel_plant_refuses_bad_arguments():
    with pytest.raises(ValueError, match="params"):
        PaperFlywheelModel(None)
    plant = PaperFlywheelModel(PAPER)
    for bad in (0.0, float("inf"), False):
        with pytest.raises(ValueError, match="dt_s"):
            plant.step(plant.initial_state(), paper_pattern(PAPER), bad)
