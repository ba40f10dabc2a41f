"""Phase-locked mapping of the reflectivity pattern onto the spinning panels, the substep
schedule, and the one mapping that the torque and the energy books share."""

import math

import numpy as np
from numpy.testing import assert_allclose

from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_dynamics.core import switching
from sail_dynamics.core.multibody import MultibodyModel
from sail_dynamics.core.srp import Optics, PanelGeometry, srp_torque

ROUND_OFF = 1e-12
K = 72
DELTA = 2 * math.pi / K


def _wrap(angle):
    return (angle + math.pi) % (2 * math.pi) - math.pi


def test_inside_panels_are_those_whose_centre_lies_in_the_sector():
    rng = np.random.default_rng(11)
    azimuth = (np.arange(K) + 0.5) * DELTA
    for _ in range(200):
        center, width = rng.uniform(-10, 10), rng.uniform(0, 2 * math.pi)
        phase = rng.uniform(-50, 50)
        pattern = ReflectivityPattern(center, width, 0.1, 0.8)
        inside = switching.panel_reflectivities(pattern, phase, K) == 0.1
        offset = np.array([_wrap(a + phase - center) for a in azimuth])
        expected = (offset >= -width / 2) & (offset < width / 2)
        # Disagreement only allowed for a centre within round-off of an edge.
        on_edge = np.abs(np.abs(offset) - width / 2) < 1e-9
        assert np.all((inside == expected) | on_edge)
        # Quantisation: floor or ceil of lambda / Delta panels.
        assert math.floor(width / DELTA) <= inside.sum() <= math.floor(width / DELTA) + 1


def test_closed_form_moment_equals_the_explicit_panel_sum():
    params = SailParameters()
    geometry = PanelGeometry.from_params(params)
    rng = np.random.default_rng(12)
    for _ in range(50):
        pattern = ReflectivityPattern(rng.uniform(-4, 4), rng.uniform(0, 2 * math.pi),
                                      rng.uniform(0, 1), rng.uniform(0, 1))
        phase = rng.uniform(-20, 20)
        r = switching.panel_reflectivities(pattern, phase, K)
        moment_b = (r[:, None, None] * geometry.area_m2[..., None]
                    * geometry.centroid_body_m).sum(axis=(0, 1))
        c, s = math.cos(phase), math.sin(phase)
        expected_n = [c * moment_b[0] - s * moment_b[1], s * moment_b[0] + c * moment_b[1]]
        got = switching.reflectivity_moment(
            pattern.center_azimuth_rad, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, phase, K, geometry.radial_moment_m3)
        assert_allclose(got, expected_n, atol=1e-9 * geometry.radial_moment_m3)


def test_average_torque_over_a_spin_period_points_along_the_commanded_axis():
    # The sector is fixed in N while the film turns under it; sun on z_N.
    params = SailParameters()
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    torque_azimuth, width = 0.2, 1.0          # 1 rad: 11.46 panels, so the count flips
    center = sector_center_for_torque_azimuth(torque_azimuth)
    phases = np.linspace(0.0, 2 * math.pi, 7200, endpoint=False)
    mx, my = switching.reflectivity_moment(center, width, 0.1, 0.8, phases, K,
                                           geometry.radial_moment_m3)
    tx, ty, _ = srp_torque(optics, 0.0, 0.0, 1.0, mx, my)
    direction = np.arctan2(ty, tx)
    # Instantaneous: the quantised sector's bisector is within Delta/2 of the command.
    assert np.max(np.abs([_wrap(d - torque_azimuth) for d in direction])) <= DELTA / 2 + ROUND_OFF
    # Magnitude between those of floor and ceil(lambda / Delta) panels.
    scale = optics.pressure_pa * 0.7 * geometry.radial_moment_m3 * 2
    n_lo = math.floor(width / DELTA)
    magnitude = np.hypot(tx, ty)
    assert np.all(magnitude >= scale * math.sin(n_lo * DELTA / 2) * (1 - ROUND_OFF))
    assert np.all(magnitude <= scale * math.sin((n_lo + 1) * DELTA / 2) * (1 + ROUND_OFF))
    # Over a period the ripple averages out: the phase-averaged inside fraction is the
    # sector convolved with a panel-wide box, symmetric about the command; what is
    # left is the sampling error of the average, below one phase sample.
    mean_direction = math.atan2(ty.mean(), tx.mean())
    assert abs(_wrap(mean_direction - torque_azimuth)) < 2 * math.pi / phases.size
    # and the mean magnitude is within a panel's worth of the continuous sector's.
    assert abs(math.hypot(tx.mean(), ty.mean()) / (scale * math.sin(width / 2)) - 1) < DELTA / width


def test_switched_panel_count_counts_panels_away_from_the_unpowered_level():
    args = (0.3, math.pi, 0.1, 0.8, 0.0, K)
    assert switching.switched_panel_count(*args, 0.8) == 36
    assert switching.switched_panel_count(0.3, math.pi, 0.1, 0.5, 0.0, K, 0.8) == K
    assert switching.switched_panel_count(0.3, 0.0, 0.1, 0.8, 0.0, K, 0.8) == 0


# --- One mapping for the torque and the books ------------------------------------------

BOOKS_REL = 1e-12       # the books equal the torque model's mean area to round-off
PERIOD_S = 0.1          # a control period: two integration steps of 0.05 s


def _books_and_torque_mean(phase_of_substep):
    """Over one spin revolution (63 periods of 0.1 s at 1 rad/s) of the 3-D model with a
    lambda = 1 rad sector (11.46 panels: the run flips between 11 and 12): the area the
    steps booked, and the time-mean of the switched area recomputed substep by substep
    from each substep's start state, mapped at ``phase_of_substep(phase, rate, h)``."""
    params = SailParameters()
    model = MultibodyModel(params, with_flywheel=True)
    pattern = ReflectivityPattern(sector_center_for_torque_azimuth(0.2), 1.0, 0.1, 0.8)
    n, h = switching.substep_schedule(PERIOD_S, params.integration_step_s)
    assert (n, h) == (2, 0.05)
    booked = recomputed = 0.0
    state = sub = model.initial_state()
    for _ in range(63):
        state, area_m2 = model.step(state, pattern, PERIOD_S)
        booked += area_m2 * PERIOD_S
        for _ in range(n):
            phase = phase_of_substep(float(sub.spin_phase_rad), float(sub.spin_rate_rad_s), h)
            count = switching.switched_panel_count(
                pattern.center_azimuth_rad, pattern.width_rad, pattern.reflectivity_inside,
                pattern.reflectivity_outside, phase, K, params.reflectivity_high)
            recomputed += count * model.geometry.panel_area_m2 * h
            sub = model.step(sub, pattern, h).state
    # Stepping substep by substep is the same trajectory, bit for bit.
    assert list(sub.q_despun_to_inertial) == list(state.q_despun_to_inertial)
    return booked, recomputed


def test_booked_area_is_the_time_mean_of_the_area_the_torque_used():
    # Reference: the area recomputed independently, each substep's start state mapped
    # at switching's own mapping phase (the phase the torque is computed for).
    booked, used = _books_and_torque_mean(switching.mapping_phase_rad)
    assert abs(booked - used) <= BOOKS_REL * used


def test_books_at_the_start_of_step_phase_would_differ_from_the_torque():
    # The check above can fail: books kept apart from the integrator and mapped at the
    # start-of-substep phase would, for a sector that is not a whole number of panels,
    # charge a different area than the torque used.
    _, used = _books_and_torque_mean(switching.mapping_phase_rad)
    _, start_phase = _books_and_torque_mean(lambda phase, rate, h: phase)
    assert abs(start_phase - used) > 1e-4 * used


def test_the_kernels_prepared_mapping_is_map_pattern_to_round_off():
    """The compiled kernel maps a held pattern by map_prepared (no libm call per
    mapping); the definition is map_pattern. Same run of panels, the same moment to a
    few ulps of its magnitude, over widths that flip the count and any phase."""
    geometry = PanelGeometry.from_params(SailParameters())
    rng = np.random.default_rng(7)
    for width in (0.0, 0.3, 1.0, math.pi, 5.0, 2 * math.pi):
        center = float(rng.uniform(-10.0, 10.0))
        prepared = switching.prepare_mapping(center, width, 0.1, 0.8, K,
                                             geometry.radial_moment_m3)
        for phase in rng.uniform(-1e4, 1e4, 200):
            want = switching.map_pattern(center, width, 0.1, 0.8, float(phase), K,
                                         geometry.radial_moment_m3)
            got = switching.map_prepared(prepared, center, width, float(phase), K)
            assert got[2] == want[2]
            scale = 0.7 * geometry.radial_moment_m3 * 2
            # Reference: the definition; the phase of 1e4 rad carries ~1e-12 rad itself.
            assert_allclose(got[:2], want[:2], rtol=0, atol=scale * 1e-11)
