"""Panelled solar-pressure model (McInnes sec. 2.6) and its relation to the paper's eq. (1)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.units import SPEED_OF_LIGHT_M_S
from sail_dynamics.core import switching
from sail_dynamics.core.srp import Optics, PanelGeometry, panel_forces_body, srp_torque

ROUND_OFF = 1e-12
N1, N2 = 0.8, 0.1


def _sun(theta, azimuth=0.3):
    return np.array([math.sin(theta) * math.cos(azimuth),
                     math.sin(theta) * math.sin(azimuth), math.cos(theta)])


def test_one_panel_force_equals_mcinnes_formula():
    # Reference: McInnes, Solar Sailing, sec. 2.6, written out here independently.
    params = SailParameters(specular_fraction=0.7, front_emissivity=0.05,
                            back_emissivity=0.55, front_lambertian_coefficient=0.79,
                            back_lambertian_coefficient=0.55)
    geometry = PanelGeometry.from_params(params)
    theta, r = 0.4, 0.6
    sun = _sun(theta)
    force = panel_forces_body(Optics.from_params(params), geometry, sun,
                              np.full(geometry.panel_count, r))[5, 3]
    p_area = params.solar_flux_w_m2 / SPEED_OF_LIGHT_M_S * geometry.area_m2[5, 3]
    s, c = 0.7, math.cos(theta)
    emission = (0.05 * 0.79 - 0.55 * 0.55) / (0.05 + 0.55)
    f_n = p_area * ((1 + r * s) * c ** 2 + 0.79 * (1 - s) * r * c + (1 - r) * emission * c)
    f_t = p_area * (1 - r * s) * c * math.sin(theta)
    assert_allclose(-force[2], f_n, rtol=ROUND_OFF)
    assert_allclose(np.hypot(force[0], force[1]), f_t, rtol=ROUND_OFF)
    # The tangential force points along the photons' in-plane travel, away from the sun.
    assert np.dot(force[:2], sun[:2]) < 0.0


def test_no_force_when_the_sun_is_behind_the_film():
    params = SailParameters()
    geometry = PanelGeometry.from_params(params)
    force = panel_forces_body(Optics.from_params(params), geometry, _sun(2.0),
                              np.full(geometry.panel_count, 0.5))
    assert_allclose(force, 0.0, atol=0.0)
    assert srp_torque(Optics.from_params(params), *_sun(2.0), 3.0, 4.0) == (0.0, 0.0, 0.0)


def test_reduced_moment_equals_the_sum_over_panel_forces():
    # Reference: sum of rho_i x F_i over every panel element.
    params = SailParameters(specular_fraction=0.8, front_emissivity=0.1, back_emissivity=0.3)
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    rng = np.random.default_rng(7)
    for _ in range(5):
        r = rng.uniform(0.0, 1.0, geometry.panel_count)
        sun = _sun(rng.uniform(0.0, 1.4), rng.uniform(0.0, 2 * math.pi))
        force = panel_forces_body(optics, geometry, sun, r)
        expected = np.cross(geometry.centroid_body_m, force).sum(axis=(0, 1))
        moment = (r[:, None, None] * geometry.area_m2[..., None]
                  * geometry.centroid_body_m).sum(axis=(0, 1))
        torque = srp_torque(optics, *sun, moment[0], moment[1])
        assert_allclose(torque, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())


def _eq1(params, lam, theta):
    """Paper eq. (1): |dM_n| = S |N2 - N1| (R_f^3 - R_h^3) / (3 c) lambda cos^3(theta)."""
    return (params.solar_flux_w_m2 * (N1 - N2)
            * (params.film_radius_m ** 3 - params.hub_radius_m ** 3)
            / (3 * SPEED_OF_LIGHT_M_S) * lam * math.cos(theta) ** 3)


def _paper_convention_sum(params, lam, theta):
    """The panel sum with eq. (1)'s assumptions: lever arm |rho| for every element (not
    its distance from the moment axis) and one more projection by cos(theta)."""
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    pattern = ReflectivityPattern(0.123, lam, N2, N1)
    inside = switching.panel_reflectivities(pattern, 0.0, geometry.panel_count) == N2
    sun = _sun(theta)
    d_force = (panel_forces_body(optics, geometry, sun, np.full(geometry.panel_count, N1))
               - panel_forces_body(optics, geometry, sun, np.full(geometry.panel_count, N2)))
    lever = np.linalg.norm(geometry.centroid_body_m, axis=-1)
    return (lever * np.abs(d_force[..., 2]))[inside].sum() * math.cos(theta)


@pytest.mark.parametrize("lam", [math.pi, math.pi / 2, math.pi / 4])
def test_paper_assumptions_reproduce_eq1_within_discretisation_error(lam):
    params = SailParameters()
    theta = 0.1
    # lambda is a whole number of 72 panels: the only error is the panel centroid's
    # radius times its area vs the integral of r dA: 1 - sinc(Delta/2).
    delta = 2 * math.pi / params.panel_count
    discretisation = 1 - math.sin(delta / 2) / (delta / 2)
    assert_allclose(_paper_convention_sum(params, lam, theta) / _eq1(params, lam, theta),
                    1 - discretisation, rtol=1e-9)
    assert discretisation < 4e-4


def test_eq1_discretisation_error_shrinks_with_panel_count():
    theta, lam = 0.1, 1.0          # 1 rad: not a whole number of panels
    errors = []
    for k in (8, 16, 32, 64, 128, 256):
        params = SailParameters(panel_count=k)
        error = abs(_paper_convention_sum(params, lam, theta) / _eq1(params, lam, theta) - 1)
        delta = 2 * math.pi / k
        assert error <= delta / lam + delta ** 2 / 24    # quantisation + centroid bound
        errors.append(error)
    # Quantisation error is O(Delta) and not monotonic; over 32x more panels it shrinks >10x.
    assert errors[-1] < errors[0] / 10


@pytest.mark.parametrize("lam", [math.pi, math.pi / 2, math.pi / 4])
def test_physical_moment_is_eq1_times_2sin_half_lambda_over_lambda_cos_theta(lam):
    # Reference: integral of P dN cos^2(theta) r sin(psi) r dr dpsi over the sector.
    params = SailParameters()
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    theta = 0.1
    sun = _sun(theta, 0.0)
    mx, my = switching.reflectivity_moment(0.4, lam, N2, N1, 0.0, geometry.panel_count,
                                           geometry.radial_moment_m3)
    torque = np.array(srp_torque(optics, *sun, mx, my))
    physical = (optics.pressure_pa * (N1 - N2) * math.cos(theta) ** 2
                * geometry.radial_moment_m3 * 2 * math.sin(lam / 2))
    assert_allclose(np.hypot(torque[0], torque[1]), physical, rtol=1e-12)
    assert_allclose(physical / _eq1(params, lam, theta),
                    2 * math.sin(lam / 2) / (lam * math.cos(theta)), rtol=1e-12)


def test_panel_forces_reject_bad_arguments():
    params = SailParameters()
    geometry, optics = PanelGeometry.from_params(params), Optics.from_params(params)
    with pytest.raises(ValueError, match="sun_body"):
        panel_forces_body(optics, geometry, [0.0, 0.0, 2.0], np.zeros(72))
    with pytest.raises(ValueError, match="reflectivity"):
        panel_forces_body(optics, geometry, [0.0, 0.0, 1.0], np.zeros(71))
    with pytest.raises(ValueError, match="panel_count"):
        PanelGeometry.from_params(params, panel_count=0)
