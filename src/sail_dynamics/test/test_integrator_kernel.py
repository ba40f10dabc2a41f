"""The 3-D model's vectorized batch kernel against the kernel it replaced.

Reference: the kernel of main at 8f13a58 (``_drift``, ``_kick``, ``_integrate_one`` of
multibody_integrator.py, ``map_prepared`` of switching.py and ``sin_cos`` of jit.py),
copied below as it was. Its helpers (the quaternion products, the SRP moment, the
panel run, the mapping's preparation) are unchanged and imported.

- Run as Python, the reference is its source's IEEE operations in order. The new
  kernel is compiled without fast-math, so a sail stepped alone and a sail of a batch
  (vectorized, or stepped again by the scalar kernel when an angle leaves the series'
  range) must equal it bit for bit.
- Compiled as main compiled it (fast-math in the drift and the kick), it gave the
  numbers of MAINS_2000_S (recorded from main's plant); the new kernel must give them
  to round-off (bounds below). Fast-math results depend on how LLVM compiles them, so
  the reference compiled here would not stand for main's.
"""

import math

import numpy as np
import pytest

from sail_core import attitude
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_core.units import TWO_PI
from sail_dynamics.core import multibody_integrator as mi
from sail_dynamics.core.jit import SERIES_ANGLE_RAD
from sail_dynamics.core.multibody import MultibodyModel, MultibodyState, PatternBatch
from sail_dynamics.core.multibody_batch import DispersedBatch
from sail_dynamics.core.srp import srp_moment
from sail_dynamics.core.switching import (
    inside_panel_run,
    mapping_phase_rad,
    prepare_mapping,
    substep_schedule,
)

_S3, _S5, _S7, _S9, _S11 = (1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0)
_C2, _C4, _C6, _C8, _C10 = (0.5, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0)
ROUND_OFF_Q = 1e-13
ROUND_OFF_RATE_RAD_S = 1e-15
"""Bounds on the change of q's components and of the rates over 2000 s (40 000
substeps) against main's compiled kernel (fast-math in its drift and kick, each
rewrite an ulp, 1.1e-16; the flow is a product of rotations, so they add as a random
walk: ~1e-16 * sqrt(40 000 * 30) ~ 1e-13 at most); measured 1.9e-14 and 5e-17."""


# --- The reference: main's kernel, as it was ----------------------------------------
# (main called the quaternion products compiled on their own: _mul, _mul_z, _rot_inv)
_mul = attitude.multiply_components
_mul_z = attitude.multiply_z_components
_rot_inv = attitude.rotate_inverse_components


def ref_sin_cos(x):
    if abs(x) < SERIES_ANGLE_RAD:
        x2 = x * x
        return (x * (1.0 - x2 * _S3 * (1.0 - x2 * _S5 * (1.0 - x2 * _S7 * (
                    1.0 - x2 * _S9 * (1.0 - x2 * _S11))))),
                1.0 - x2 * _C2 * (1.0 - x2 * _C4 * (1.0 - x2 * _C6 * (
                    1.0 - x2 * _C8 * (1.0 - x2 * _C10)))))
    return math.sin(x), math.cos(x)


def ref_map_prepared(prepared, center_azimuth_rad, width_rad, spin_phase_rad, panel_count):
    delta = TWO_PI / panel_count
    first, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                    panel_count)
    cos_c, sin_c, n, moment_n, moment_n1, scale = prepared
    if count == n:
        magnitude = moment_n
    elif count == n + 1.0:
        magnitude = moment_n1
    else:
        magnitude = scale * math.sin(0.5 * delta * count)
    sin_o, cos_o = ref_sin_cos((first + 0.5 * count) * delta + spin_phase_rad
                               - center_azimuth_rad)
    return (magnitude * (cos_c * cos_o - sin_c * sin_o),
            magnitude * (sin_c * cos_o + cos_c * sin_o), count)


def ref_drift(x, h, c):
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    p = (c[1] * wz + c[2] * (wz + nu)) * c[0]
    rate = math.sqrt(wx * wx + wy * wy + p * p)
    half = 0.5 * h * rate
    sin_half, cos_half = ref_sin_cos(half)
    if abs(half) < mi.SMALL_HALF_ANGLE_RAD:
        s = 0.5 * h * (1.0 - half * half / 6.0)
    else:
        s = sin_half / rate
    sin_z, bw = ref_sin_cos(0.5 * p * h)
    bz = -sin_z
    step = _mul_z((wx * s, wy * s, p * s, cos_half), bz, bw)
    cos_ph, sin_ph = bw * bw - bz * bz, -2.0 * bz * bw
    q = _mul((qx, qy, qz, qw), step)
    return (q[0], q[1], q[2], q[3], cos_ph * wx - sin_ph * wy, sin_ph * wx + cos_ph * wy,
            wz, phi + wz * h, nu)


def ref_kick(x, h, c, mx0, my0, phi0, external, has_external):
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    tx = ty = tz = 0.0
    if c[5]:
        ux, uy, uz = _rot_inv((qx, qy, qz, qw), c[4])
        sn, cs = ref_sin_cos(phi - phi0)
        mx, my = cs * mx0 - sn * my0, sn * mx0 + cs * my0
        o = c[6]
        tx, ty, tz = srp_moment(o[0], o[1], o[2], o[3], ux, uy, uz, mx, my)
    if has_external:
        ex, ey, ez = _rot_inv((qx, qy, qz, qw), external)
        tx, ty, tz = tx + ex, ty + ey, tz + ez
    k = h * c[0]
    dwz = h * tz * c[9]
    return (qx, qy, qz, qw, wx + k * tx, wy + k * ty, wz + dwz, phi, nu - c[3] * dwz)


def ref_integrate_one(x, pattern, external, has_external, n_steps, h, c, kick=ref_kick,
                      drift=ref_drift, map_prepared=ref_map_prepared):
    k0, k1 = 0.5 * mi._YOSHIDA_W1, 0.5 * (mi._YOSHIDA_W0 + mi._YOSHIDA_W1)
    d0, d1 = mi._YOSHIDA_W1, mi._YOSHIDA_W0
    inside_count_sum = 0.0
    center, width, r_in, r_out = pattern
    prepared = prepare_mapping(center, width, r_in, r_out, c[7], c[8])
    for _ in range(n_steps):
        phi0 = mapping_phase_rad(x[7], x[6], h)
        mx0 = my0 = 0.0
        if c[5]:
            mx0, my0, count = map_prepared(prepared, center, width, phi0, c[7])
        else:
            count = inside_panel_run(center, width, phi0, c[7])[1]
        inside_count_sum += count
        x = kick(x, k0 * h, c, mx0, my0, phi0, external, has_external)
        x = drift(x, d0 * h, c)
        x = kick(x, k1 * h, c, mx0, my0, phi0, external, has_external)
        x = drift(x, d1 * h, c)
        x = kick(x, k1 * h, c, mx0, my0, phi0, external, has_external)
        x = drift(x, d0 * h, c)
        x = kick(x, k0 * h, c, mx0, my0, phi0, external, has_external)
        qx, qy, qz, qw = x[0], x[1], x[2], x[3]
        inv = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        x = (qx * inv, qy * inv, qz * inv, qw * inv, x[4], x[5], x[6], x[7], x[8])
    return x, inside_count_sum


# --- Cases ---------------------------------------------------------------------------

def _plant(panel_count=72, with_flywheel=True, srp=True):
    return MultibodyModel(SailParameters(panel_count=panel_count), with_flywheel=with_flywheel,
                          sun_direction_inertial=(0.0, 0.6, 0.8), srp_enabled=srp)


def _random_sails(plant, n, rng, spin_scale=(0.5, 2.5)):
    """n sails of ``plant`` in random attitudes, rates and spin phases (spin rates up to
    2.5 times nominal: drift angles beyond the series' range) with random patterns."""
    base = plant.initial_state(batch_size=n)
    states = MultibodyState(
        np.array([attitude.normalize(q) for q in rng.normal(size=(n, 4))]),
        rng.normal(size=(n, 2)) * 1e-2, base.spin_rate_rad_s * rng.uniform(*spin_scale, n),
        rng.uniform(0.0, 6.0, n), base.flywheel_rate_rad_s)
    patterns = PatternBatch(rng.uniform(-3.0, 3.0, n), rng.uniform(0.0, 6.0, n),
                            np.full(n, 0.1), np.full(n, 0.8))
    return states, patterns


def _sail(states, i):
    return MultibodyState(states.q_despun_to_inertial[i], states.omega_despun_xy_rad_s[i],
                          states.spin_rate_rad_s[i], states.spin_phase_rad[i],
                          states.flywheel_rate_rad_s[i])


def _pattern(patterns, i):
    return ReflectivityPattern(*(float(a[i]) for a in patterns._components()))


def _components(state):
    return np.array(state._components(), dtype=float)


def _step_columns(plant, states, patterns, dt):
    """The batch kernel on N sails: ``(x (9, N), counts (N,), sails stepped again by the
    scalar kernel)``."""
    n, h = substep_schedule(dt, plant.params.integration_step_s)
    x = np.ascontiguousarray(np.array(states._components(), dtype=float))
    pat = np.ascontiguousarray(np.array(patterns._components(), dtype=float))
    out, counts = np.empty_like(x), np.empty(x.shape[1])
    scalar = mi._integrate_many(x, pat, mi._NO_EXTERNALS, False, n, h,
                                mi._flat_constants(plant._kernel), out, counts)
    return out, counts, scalar, n, h


CASES = [  # (panels, flywheel, SRP): 12 panels put the mapping's offset beyond the series
    (72, True, True), (72, False, True), (12, True, True), (72, True, False)]


@pytest.mark.parametrize("panel_count, with_flywheel, srp", CASES)
def test_batch_and_single_sails_are_the_old_kernels_arithmetic_bit_for_bit(
        panel_count, with_flywheel, srp):
    plant = _plant(panel_count, with_flywheel, srp)
    rng = np.random.default_rng(panel_count + 2 * with_flywheel + 4 * srp)
    n = 130                                      # a full block of 128 and a partial one
    states, patterns = _random_sails(plant, n, rng)
    dt = 0.35                                    # 7 substeps of 0.05 s
    out, counts, scalar, steps, h = _step_columns(plant, states, patterns, dt)
    batch = plant.step_batch(states, patterns, dt)
    for i in range(n):
        x, count = ref_integrate_one(tuple(_components(_sail(states, i))),
                                     tuple(float(a[i]) for a in patterns._components()),
                                     (0.0, 0.0, 0.0), False, steps, h, plant._kernel)
        single = plant.step(_sail(states, i), _pattern(patterns, i), dt)
        assert np.array_equal(out[:, i], x), i
        assert counts[i] == count
        assert np.array_equal(_components(single.state), x), i
        assert np.array_equal(np.array(batch.state._components())[:, i], x), i
        assert batch.switched_area_m2[i] == single.switched_area_m2
    # Both paths of the batch kernel were taken: with SRP some sails by the vectorized
    # loops, others (the fast spinners; with 12 panels, whose half-width of 0.26 rad is
    # beyond the series' range, most) again by the scalar one; without SRP all by it.
    if not srp:
        assert scalar == n
    elif panel_count == 12:
        assert n // 2 < scalar < n
    else:
        assert 0 < scalar < n


def test_an_external_torque_takes_the_scalar_kernel_with_the_old_arithmetic():
    plant = _plant()
    rng = np.random.default_rng(7)
    n = 40
    states, patterns = _random_sails(plant, n, rng)
    torque = rng.normal(size=(n, 3)) * 1e-3
    batch = plant.step_batch(states, patterns, 0.35, external_torque_inertial_n_m=torque)
    steps, h = substep_schedule(0.35, plant.params.integration_step_s)
    for i in range(n):
        x, _ = ref_integrate_one(tuple(_components(_sail(states, i))),
                                 tuple(float(a[i]) for a in patterns._components()),
                                 tuple(torque[i]), True, steps, h, plant._kernel)
        assert np.array_equal(np.array(batch.state._components())[:, i], x), i


def test_a_dispersed_batch_is_each_sails_own_step_bit_for_bit():
    """Sails that differ in their inertias share one vectorized block (their inertias
    in its rows); each comes out as its own model steps it alone."""
    rng = np.random.default_rng(11)
    p = SailParameters()
    models = [MultibodyModel(p.replace(inertia_spin_kg_m2=p.inertia_spin_kg_m2 * s,
                                       inertia_transverse_kg_m2=p.inertia_transverse_kg_m2 * s,
                                       sail_inertia_kg_m2=p.sail_inertia_kg_m2 * s),
                             with_flywheel=True)
              for s in rng.uniform(0.9, 1.1, 150)]
    batch = DispersedBatch(models)
    states = batch.initial_state()
    pattern = ReflectivityPattern(sector_center_for_torque_azimuth(0.3), 2.0, 0.1, 0.8)
    patterns = PatternBatch.repeat(pattern, len(models))
    stepped = batch.step(states, patterns, 1.0)
    x = np.ascontiguousarray(np.array(states._components(), dtype=float))
    out, counts = np.empty_like(x), np.empty(len(models))
    assert mi._integrate_many(x, np.array(patterns._components()), mi._NO_EXTERNALS, False,
                              20, 0.05, batch._constants, out, counts) == 0
    for i, model in enumerate(models):
        single = model.step(model.initial_state(), pattern, 1.0)
        assert np.array_equal(np.array(stepped.state._components())[:, i],
                              _components(single.state)), i


# What main's plant (8f13a58, its kernel compiled as main compiled it) gave for the
# demo's sail under its sector for 2000 s, 1 s steps from the initial state: the 9
# components (q, w_x, w_y, w_z, phi, nu), printed with repr.
MAINS_2000_S = {
    True: (0.6537533963902902, 0.13115642607628017, 0.008219650998112438,
           0.7452093168664268, 0.0010326127781391653, 0.00023382054424577153,
           1.0000461392941, 2000.056568265194, -11.000046139293783),
    False: (0.04965918100274169, 0.0015815986851198626, 7.914678326327053e-05,
            0.9987649663577126, -1.7357903307996923e-06, 2.4186079488483777e-06,
            1.000059181654491, 2000.060919990793, 0.0),
}


@pytest.mark.parametrize("with_flywheel", [True, False])
def test_the_new_kernel_is_mains_compiled_kernel_to_round_off(with_flywheel):
    """What the plant computes now against what it computed before: main's numbers
    (above). The fast-math of main's drift and kick let LLVM fuse products into sums
    and reorder sums, each rewrite a change of an ulp; over 40 000 substeps they add to
    1.9e-14 in q (measured), 5e-17 rad/s in the rates and an ulp of phi."""
    params = SailParameters()
    plant = MultibodyModel(params, with_flywheel=with_flywheel)
    pattern = ReflectivityPattern(sector_center_for_torque_azimuth(params.turn_axis_angle_rad),
                                  params.sector_angle_rad, params.reflectivity_low,
                                  params.reflectivity_high)
    state = plant.initial_state()
    for _ in range(2000):
        state = plant.step(state, pattern, 1.0).state
    x, old = _components(state), np.array(MAINS_2000_S[with_flywheel])
    assert np.max(np.abs(x[:4] - old[:4])) <= ROUND_OFF_Q
    assert np.max(np.abs(x[4:7] - old[4:7])) <= ROUND_OFF_RATE_RAD_S
    assert abs(x[7] - old[7]) <= 4.0 * math.ulp(old[7])
    assert abs(x[8] - old[8]) <= ROUND_OFF_RATE_RAD_S


def test_a_run_of_sails_shares_one_mapping_preparation_only_for_the_same_pattern():
    """The batch prepares a pattern once for consecutive sails with the same one: sails
    whose patterns differ only in a zero's sign, or alternate, come out as alone."""
    plant = _plant()
    n = 8
    states = plant.initial_state(batch_size=n)
    centre = np.array([0.0, -0.0, 0.0, 0.0, 1.5, 1.5, -0.0, 1.5])
    patterns = PatternBatch(centre, np.full(n, 2.0), np.full(n, 0.1), np.full(n, 0.8))
    batch = plant.step_batch(states, patterns, 1.0)
    for i in range(n):
        single = plant.step(_sail(states, i), _pattern(patterns, i), 1.0)
        assert np.array_equal(np.array(batch.state._components())[:, i],
                              _components(single.state)), i
