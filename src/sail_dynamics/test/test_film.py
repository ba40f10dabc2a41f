"""Film shape, eqs (2)-(6) and (26)-(29): closed forms against quadrature of the ODEs,
the paper's flatness claim, and the misprints of (2)/(4) and (27)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core.params import SailParameters
from sail_dynamics.core import film

PAPER = SailParameters()  # the paper's film parameters (text after eq (6))
QUAD_RTOL = 1e-12         # Gauss-Legendre with 80 nodes on smooth integrands


def quad(f, a, b, n=80):
    """Gauss-Legendre quadrature of f on [a, b]."""
    x, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (b - a) * x + 0.5 * (b + a)
    return 0.5 * (b - a) * np.sum(w * f(t))


def test_static_angle_is_zero_at_the_hub_and_grows():
    shape = film.static_shape(PAPER)
    assert_allclose(shape.angle_rad[0], 0.0, atol=1e-20)   # eq (5) at R = R_h
    assert np.all(np.diff(shape.angle_rad) > 0)            # slope (4) is positive
    assert np.all(np.diff(shape.deflection_m) > 0)


@pytest.mark.parametrize("radius", [5.5, 10.0, 17.3, 25.0])
def test_eq5_is_the_integral_of_eq4_with_the_ring_moment(radius):
    # Closed form (5) vs quadrature of dphi/dr = K (R_f^3 - r^3)/(r^3 (R_f^2 - r^2)).
    numeric = quad(lambda r: film.static_slope_per_m(r, PAPER), PAPER.hub_radius_m, radius)
    assert_allclose(film.static_angle_rad(radius, PAPER), numeric, rtol=QUAD_RTOL)


@pytest.mark.parametrize("radius", [6.0, 25.0])
def test_eq4_as_printed_integrates_to_the_plain_power_law(radius):
    # Printed (4): (R_f^2 - r^2) cancels, dphi/dr = K / r^3.
    k = film.static_coefficient_m(PAPER)
    numeric = quad(lambda r: k / r ** 3, PAPER.hub_radius_m, radius)
    assert_allclose(film.static_angle_as_printed_rad(radius, PAPER), numeric, rtol=QUAD_RTOL)


def test_eq6_is_eq5_at_the_edge_and_the_edge_number():
    edge = film.static_edge_angle_rad(PAPER)
    assert_allclose(edge, film.static_angle_rad(PAPER.film_radius_m, PAPER), rtol=1e-14)
    # Hand evaluation of (6): K = 4*1353*0.7/(3*299792458*7e-3*3.3) = 1.8234837e-4 m,
    # bracket 25/50 - 1/50 + ln(3)/25 = 0.52394449 1/m -> 9.5540425e-5 rad.
    assert_allclose(film.static_coefficient_m(PAPER), 1.8234837204e-4, rtol=1e-10)
    assert_allclose(edge, 9.5540425074e-05, rtol=1e-10)


def test_eq4_as_printed_edge_number_is_27_times_smaller():
    # Hand evaluation: K/2 (1/25 - 1/625) = 1.8234837e-4 * 0.0192 = 3.5010887e-6.
    assert_allclose(film.static_angle_as_printed_rad(25.0, PAPER), 3.5010887432e-06, rtol=1e-10)


def test_deflection_is_the_integral_of_sin_phi_and_meets_the_claim():
    shape = film.static_shape(PAPER, points=2001)
    # Reference: quadrature of sin(phi(r)) with phi of eq (5) (trapezoid error ~h^2).
    ref = quad(lambda r: np.sin(film.static_angle_rad(r, PAPER)),
               PAPER.hub_radius_m, PAPER.film_radius_m)
    assert_allclose(shape.edge_deflection_m, ref, rtol=1e-6)
    # Analytic reference: sin(phi) = phi to 1e-9 here, and (5) integrates in closed form,
    # int ln(r/(R_f + r)) dr = r ln r - (R_f + r) ln(R_f + r).
    rf, rh, k = PAPER.film_radius_m, PAPER.hub_radius_m, film.static_coefficient_m(PAPER)

    def log_part(r):
        return r * math.log(r) - (rf + r) * math.log(rf + r)

    analytic = k * (rf * (rf - rh) / (2 * rh ** 2) - 0.5 * rf * (1 / rh - 1 / rf)
                    + ((rf - rh) * math.log((rf + rh) / rh) + log_part(rf) - log_part(rh)) / rf)
    assert_allclose(ref, analytic, rtol=1e-8)
    assert_allclose(analytic, 1.56597e-3, rtol=1e-5)      # 1.566 mm, reported in the doc
    assert_allclose(shape.edge_ratio, ref / 25.0, rtol=1e-6)
    assert shape.edge_ratio < 2e-4                        # paper: < 0.02 % of R_f
    # Upper bound: tilting the whole film rigidly by phi(R_f) gives a ratio phi(R_f).
    assert shape.edge_ratio < shape.edge_angle_rad < 2e-4


def test_static_shape_scales_with_cos3_of_the_sun_angle():
    # Eqs (4)-(6) carry cos^3(theta): at theta = 0.5 rad the angle scales by cos^3(0.5).
    assert_allclose(film.static_edge_angle_rad(PAPER, 0.5),
                    film.static_edge_angle_rad(PAPER) * math.cos(0.5) ** 3, rtol=1e-14)


@pytest.mark.parametrize("radius", [5.2, 12.0, 25.0])
def test_eq28_is_the_integral_of_the_derived_eq27(radius):
    # (26) = (3) gives dphi/dr = 2C (R_f^2 + r^2)/r^3; its integral is the printed (28).
    rate, sin_phi = 3.5e-3, 0.999
    numeric = quad(lambda r: film.turning_slope_per_m(r, PAPER, rate, sin_phi),
                   PAPER.hub_radius_m, radius)
    assert_allclose(film.turning_angle_rad(radius, PAPER, rate, sin_phi), numeric,
                    rtol=QUAD_RTOL)


def test_eq29_edge_value_at_the_rate_limit():
    # Hand evaluation of (29): 3.5e-3/(3.3*1) * (25 - 1 + 2 ln 5) = 0.0288685 rad.
    delta = film.turning_edge_angle_rad(PAPER, 3.5e-3, 1.0)
    assert_allclose(delta, 0.028868504663, rtol=1e-10)
    assert_allclose(delta, film.turning_angle_rad(25.0, PAPER, 3.5e-3, 1.0), rtol=1e-14)
    shape = film.turning_shape(PAPER, 3.5e-3)
    assert_allclose(shape.angle_rad[0], 0.0, atol=1e-18)
    assert np.all(np.diff(shape.angle_rad) > 0)


def test_radius_and_grid_errors_name_the_argument():
    with pytest.raises(ValueError, match="radius_m"):
        film.static_angle_rad(4.0, PAPER)
    with pytest.raises(ValueError, match="radius_m"):
        film.turning_angle_rad(np.array([10.0, np.nan]), PAPER, 1e-3, 1.0)
    with pytest.raises(ValueError, match="points"):
        film.static_shape(PAPER, points=1)
    with pytest.raises(ValueError, match="angle_rad"):
        film.deflection_m(np.array([5.0, 6.0]), np.array([0.0]))
