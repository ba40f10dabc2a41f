"""Phase-locked mapping of the reflectivity pattern onto the spinning panels."""

import math

import numpy as np
from numpy.testing import assert_allclose

from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_dynamics.core import switching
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
            pattern.reflectivity_outside, phase, K, geometry.radial_moment_m3, math)
        assert_allclose(got, expected_n, atol=1e-9 * geometry.radial_moment_m3)


def test_average_torque_over_a_spin_period_points_along_the_commanded_axis():
    # The sector is fixed in N while the film turns under it; sun on z_N.
    params = SailParameters()
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    torque_azimuth, width = 0.2, 1.0          # 1 rad: 11.46 panels, so the count flips
    center = sector_center_for_torque_azimuth(torque_azimuth)
    phases = np.linspace(0.0, 2 * math.pi, 7200, endpoint=False)
    mx, my = switching.reflectivity_moment(center, width, 0.1, 0.8, phases, K,
                                           geometry.radial_moment_m3, np)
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
    assert switching.switched_panel_count(*args, 0.8, math) == 36
    assert switching.switched_panel_count(0.3, math.pi, 0.1, 0.5, 0.0, K, 0.8, math) == K
    assert switching.switched_panel_count(0.3, 0.0, 0.1, 0.8, 0.0, K, 0.8, math) == 0
