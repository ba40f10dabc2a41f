"""The 3-D multibody plant: conservation laws, analytic cases, batch and API checks."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core import attitude
from sail_core.observation import initial_observation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_dynamics.core.multibody import MultibodyModel, MultibodyState, PatternBatch

CONSERVATION = 1e-9      # relative, over 10,000 s of torque-free motion
UNIT_NORM = 1e-12
ANALYTIC = 1e-6          # relative, constant-torque turn
PRECESSION = 1e-2        # relative, gyroscope precession at M/H
ROUND_OFF = 1e-12
UNIFORM = ReflectivityPattern.uniform(0.8)


def _invariants(plant, state):
    return plant.momenta_inertial(state)[2], plant.kinetic_energy_j(state)


@pytest.mark.parametrize("with_flywheel, ratio", [(False, 1.0), (True, 0.5)])
def test_torque_free_motion_conserves_momentum_and_energy_over_10000_s(with_flywheel, ratio):
    # Reference: conservation of inertial angular momentum and kinetic energy.
    params = SailParameters(flywheel_momentum_ratio=ratio)
    plant = MultibodyModel(params, with_flywheel=with_flywheel, srp_enabled=False)
    state = plant.initial_state(omega_despun_xy_rad_s=(0.01, -0.004))   # nutation
    h0, t0 = _invariants(plant, state)
    state = plant.step(state, UNIFORM, 10_000.0).state         # 200,000 steps of 0.05 s
    h1, t1 = _invariants(plant, state)
    assert np.linalg.norm(h1 - h0) / np.linalg.norm(h0) < CONSERVATION
    assert abs(t1 / t0 - 1) < CONSERVATION
    assert abs(np.linalg.norm(state.q_despun_to_inertial) - 1) < UNIT_NORM
    assert abs(float(state.spin_phase_rad) - 10_000.0 * params.spin_rate_rad_s) < 1e-6


def _euler_rk4_reference(params, omega_body, q_body, t_end, dt):
    """Independent reference: Euler's equations of the axisymmetric body in B, RK4."""
    inertia = np.array([params.inertia_transverse_kg_m2] * 2 + [params.inertia_spin_kg_m2])

    def f(y):
        w, q = y[:3], y[3:]
        dw = np.cross(inertia * w, w) / inertia
        dq = 0.5 * attitude.multiply(q, np.append(w, 0.0))
        return np.concatenate([dw, dq])

    y = np.concatenate([omega_body, q_body])
    for _ in range(round(t_end / dt)):
        k1 = f(y)
        k2 = f(y + 0.5 * dt * k1)
        k3 = f(y + 0.5 * dt * k2)
        k4 = f(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[:3], attitude.normalize(y[3:])


def test_torque_free_nutation_matches_an_independent_euler_integration():
    params = SailParameters()
    plant = MultibodyModel(params, srp_enabled=False)
    state = plant.initial_state(omega_despun_xy_rad_s=(0.02, 0.01))
    w0, q0 = plant.omega_body_rad_s(state), plant.q_body_to_inertial(state)
    state = plant.step(state, UNIFORM, 20.0).state
    w_ref, q_ref = _euler_rk4_reference(params, w0, q0, 20.0, 1e-3)
    assert_allclose(plant.omega_body_rad_s(state), w_ref, rtol=0, atol=1e-10)
    assert_allclose(attitude.rotate(plant.q_body_to_inertial(state), np.eye(3)),
                    attitude.rotate(q_ref, np.eye(3)), atol=1e-9)


def _non_spinning(plant):
    s = plant.initial_state()
    return MultibodyState(s.q_despun_to_inertial, s.omega_despun_xy_rad_s, 0.0, 0.0,
                          s.flywheel_rate_rad_s)


def test_a_non_spinning_body_under_constant_torque_turns_by_half_m_over_i_t_squared():
    # Reference: theta = M t^2 / (2 I) for a body at rest under a constant torque.
    params = SailParameters()
    plant = MultibodyModel(params, srp_enabled=False)
    torque, t = 0.05, 600.0
    state = plant.step(_non_spinning(plant), UNIFORM, t,
                       external_torque_inertial_n_m=(torque, 0, 0)).state
    expected = 0.5 * torque / params.inertia_transverse_kg_m2 * t ** 2
    assert_allclose(plant.turned_angle_rad(state), expected, rtol=ANALYTIC)


def test_spinning_body_without_flywheel_precesses_at_m_over_h():
    # Reference: gyroscope, dH/dt = M, so the spin axis turns at M / H (towards M).
    params = SailParameters()
    plant = MultibodyModel(params, srp_enabled=False)
    torque, t = 0.05, 2000.0
    state = plant.step(plant.initial_state(), UNIFORM, t,
                       external_torque_inertial_n_m=(torque, 0, 0)).state
    momentum = params.inertia_spin_kg_m2 * params.spin_rate_rad_s
    assert_allclose(plant.turned_angle_rad(state), torque / momentum * t, rtol=PRECESSION)
    axis_change = plant.spin_axis_inertial(state) - plant.spin_axis_inertial(plant.initial_state())
    assert axis_change[0] > 0.99 * np.linalg.norm(axis_change)    # along +x_I, i.e. along M
    # The prediction for a body that does not spin (eq. 7 without the cos^3) would be
    # ~4000 times larger.
    free_body_rad = 0.5 * torque / params.inertia_transverse_kg_m2 * t ** 2
    assert free_body_rad > 30 * plant.turned_angle_rad(state)


def test_with_the_flywheel_cancelling_momentum_the_sail_turns_as_a_non_spinning_body():
    # Reference: zero total momentum: theta = M t^2 / (2 I_sail).
    params = SailParameters(flywheel_momentum_ratio=1.0)
    plant = MultibodyModel(params, with_flywheel=True, srp_enabled=False)
    torque, t = 0.05, 1200.0
    state = plant.step(plant.initial_state(), UNIFORM, t,
                       external_torque_inertial_n_m=(torque, 0, 0)).state
    expected = 0.5 * torque / params.sail_inertia_kg_m2 * t ** 2
    assert_allclose(plant.turned_angle_rad(state), expected, rtol=ANALYTIC)
    assert_allclose(plant.inertia_transverse_kg_m2, params.sail_inertia_kg_m2, rtol=0)


def test_srp_torque_changes_the_total_momentum_by_its_impulse():
    # Reference: dH/dt = M, with the physical sector moment (srp.py docstring)
    # dN P cos^2(theta) (R_f^3 - R_h^3)/3 * 2 sin(lambda/2) about the commanded axis.
    params = SailParameters()
    plant = MultibodyModel(params, with_flywheel=True)
    pattern = ReflectivityPattern(sector_center_for_torque_azimuth(0.2), math.pi, 0.1, 0.8)
    state = plant.initial_state()
    h0 = plant.momenta_inertial(state)[2]
    state = plant.step(state, pattern, 2 * math.pi * 10).state     # ten spin periods
    dh_n = attitude.rotate_inverse(state.q_despun_to_inertial,
                                   plant.momenta_inertial(state)[2] - h0)
    expected = (0.7 * params.solar_flux_w_m2 / 299_792_458.0 * math.cos(0.1) ** 2
                * (25.0 ** 3 - 5.0 ** 3) / 3 * 2) * 2 * math.pi * 10
    assert_allclose(np.hypot(dh_n[0], dh_n[1]), expected, rtol=2e-3)  # sun angle drifts
    # Mapping at mid-step leaves no phase bias (at the start of each step it would be
    # spin_rate * dt / 2 = 0.025 rad); what remains is the quantisation ripple's average.
    assert abs(math.atan2(dh_n[1], dh_n[0]) - 0.2) < 1e-3


def test_substeps_and_batch_agree_with_single_steps():
    params = SailParameters(flywheel_momentum_ratio=0.7)
    plant = MultibodyModel(params, with_flywheel=True, sun_direction_inertial=(0.0, 0.6, 0.8))
    rng = np.random.default_rng(21)
    patterns = [ReflectivityPattern(rng.uniform(-3, 3), rng.uniform(0, 6), 0.1, 0.8)
                for _ in range(4)]
    singles = [MultibodyState(attitude.normalize(rng.normal(size=4)), rng.normal(size=2) * 0.01,
                              1.0 + 0.1 * rng.normal(), rng.uniform(0, 6), -10.0) for _ in range(4)]
    batch = MultibodyState(np.stack([s.q_despun_to_inertial for s in singles]),
                           np.stack([s.omega_despun_xy_rad_s for s in singles]),
                           [float(s.spin_rate_rad_s) for s in singles],
                           [float(s.spin_phase_rad) for s in singles], [-10.0] * 4)
    batch = plant.step_batch(batch, PatternBatch.from_patterns(patterns), 1.0).state
    for i, (s, p) in enumerate(zip(singles, patterns)):
        stepped = s
        for _ in range(20):
            stepped = plant.step(stepped, p, params.integration_step_s).state
        once = plant.step(s, p, 1.0).state
        assert_allclose(once.q_despun_to_inertial, stepped.q_despun_to_inertial, atol=ROUND_OFF)
        assert_allclose(batch.q_despun_to_inertial[i], once.q_despun_to_inertial, atol=ROUND_OFF)
        assert_allclose(batch.omega_despun_xy_rad_s[i], once.omega_despun_xy_rad_s, atol=ROUND_OFF)
        assert_allclose(batch.spin_phase_rad[i], once.spin_phase_rad, atol=ROUND_OFF)


def test_initial_observation_matches_the_shared_initial_observation():
    params = SailParameters()
    plant = MultibodyModel(params)
    state0 = plant.initial_state()
    obs = plant.observe(state0, 0.0, plant.film_shape(state0, UNIFORM)[1])
    ref = initial_observation(params)
    assert_allclose(obs.q_despun_to_inertial, ref.q_despun_to_inertial, atol=ROUND_OFF)
    assert_allclose(obs.momentum_total_n_m_s, ref.momentum_total_n_m_s, atol=1e-9)
    assert_allclose(obs.sun_angle_rad, ref.sun_angle_rad, rtol=ROUND_OFF)
    with_wheel = MultibodyModel(params, with_flywheel=True)
    assert_allclose(with_wheel.momenta_inertial(with_wheel.initial_state())[2], 0.0, atol=1e-9)


def test_film_shape_uses_eq6_for_the_quantised_sector():
    from sail_dynamics.core import film
    params = SailParameters()
    plant = MultibodyModel(params)
    state = plant.initial_state()
    pattern = ReflectivityPattern(0.3, math.pi, 0.1, 0.8)        # 36 whole panels
    # At rest (no transverse rate) the shape is eq (6)'s alone, for the whole panels.
    cause, shape = plant.film_shape(state, pattern)
    assert cause == film.CAUSE_REFLECTIVITY
    assert_allclose(shape.edge_angle_rad, film.static_edge_angle_rad(params, 0.1), rtol=1e-9)
    assert plant.film_shape(state, UNIFORM)[1].edge_angle_rad == 0.0
    # The switched area a step books: 36 whole panels, the sector pi/2 (R_f^2 - R_h^2).
    assert_allclose(plant.step(state, pattern, 1.0).switched_area_m2,
                    math.pi / 2 * (25.0 ** 2 - 5.0 ** 2), rtol=1e-12)


@pytest.mark.parametrize("call, name", [
    (lambda p, s: p.step(s, UNIFORM, 0.0), "dt_s"),
    (lambda p, s: p.step(s, UNIFORM, math.nan), "dt_s"),
    (lambda p, s: p.step(s, "pi", 1.0), "pattern"),
    (lambda p, s: p.step(s, UNIFORM, 1.0, external_torque_inertial_n_m=(1.0, 2.0)),
     "external_torque_inertial_n_m"),
    (lambda p, s: p.step_batch(s, UNIFORM, 1.0), "states"),
    (lambda p, s: MultibodyState(s.q_despun_to_inertial, [math.nan, 0.0], 1.0, 0.0, 0.0),
     "omega_despun_xy_rad_s"),
    (lambda p, s: MultibodyState([0.0, 0.0, 1.0], [0.0, 0.0], 1.0, 0.0, 0.0),
     "q_despun_to_inertial"),
    (lambda p, s: MultibodyState(s.q_despun_to_inertial, [0.0, 0.0], [1.0, 2.0], 0.0, 0.0),
     "spin_rate_rad_s"),
    (lambda p, s: MultibodyModel(SailParameters(), sun_direction_inertial=(0, 0, 2)),
     "sun_direction_inertial"),
])
def test_bad_input_raises_value_error_naming_the_argument(call, name):
    plant = MultibodyModel(SailParameters())
    with pytest.raises(ValueError, match=name):
        call(plant, plant.initial_state())


def test_a_batch_spread_over_the_cores_is_bit_identical_to_single_sails():
    """Above PARALLEL_MIN_SAILS the batch loop runs on threads; every sail runs the one
    compiled kernel, so each sail's step is the single-sail step to the last bit."""
    from sail_dynamics.core.multibody_integrator import PARALLEL_MIN_SAILS
    plant = MultibodyModel(SailParameters(), with_flywheel=False)
    n = PARALLEL_MIN_SAILS + 3
    rng = np.random.default_rng(5)
    batch = plant.initial_state(batch_size=n)
    batch = MultibodyState(batch.q_despun_to_inertial, rng.normal(size=(n, 2)) * 1e-3,
                           batch.spin_rate_rad_s, rng.uniform(0, 6, n), batch.flywheel_rate_rad_s)
    patterns = PatternBatch(rng.uniform(-3, 3, n), rng.uniform(0, 6, n), np.full(n, 0.1),
                            np.full(n, 0.8))
    stepped = plant.step_batch(batch, patterns, 1.0)
    for i in rng.choice(n, 8, replace=False):
        one = MultibodyState(batch.q_despun_to_inertial[i], batch.omega_despun_xy_rad_s[i],
                             batch.spin_rate_rad_s[i], batch.spin_phase_rad[i],
                             batch.flywheel_rate_rad_s[i])
        single = plant.step(one, ReflectivityPattern(patterns.center_azimuth_rad[i],
                                                     patterns.width_rad[i], 0.1, 0.8), 1.0)
        assert np.array_equal(stepped.state.q_despun_to_inertial[i],
                              single.state.q_despun_to_inertial)
        assert stepped.switched_area_m2[i] == single.switched_area_m2
