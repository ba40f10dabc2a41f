"""Film shape of the spinning sail: eqs (2)-(6) (static, under the reflectivity torque)
and eqs (26)-(29) (while the sail turns about its total momentum).

The film is a membrane held flat by the spin. A torque bends it out of the hub plane;
``phi(r)`` (paper: φ) is the angle between the film and the hub plane at radius ``r``,
measured in the plane OYZ where it is largest. The paper obtains it by equating, for
the ring between ``r`` and ``R_f``, the bending moment with the membrane-tension
moment (3). The deflection out of the hub plane follows as
``z(r) = integral from R_h to r of sin(phi(s)) ds`` (the film is inextensible along a
radius; :func:`deflection_m` integrates it with the trapezoid rule on the grid).

What the paper prints and what follows from its own ingredients
----------------------------------------------------------------
Eq (2) as printed gives the ring moment as ``S (N2-N1) (R_f^2 - r^2) lambda/(3c)``.
That is a force (N), not a moment: the moment of the ring follows from (1) with
``R_h -> r``, i.e. ``(R_f^3 - r^3)``. With the printed (2), the ``(R_f^2 - r^2)`` of
(3) cancels and (4) reads ``dphi/dr = K / r^3`` (units 1/m^2 where a slope needs 1/m:
dimensionally wrong by one length), whose integral is ``K/2 (1/R_h^2 - 1/r^2)``
(:func:`static_angle_as_printed_rad`). With ``(R_f^3 - r^3)`` instead, (4) becomes

    dphi/dr = K (R_f^3 - r^3) / (r^3 (R_f^2 - r^2)) = K (R_f/r^3 + 1/(r (R_f + r)))

whose integral from ``R_h`` to ``R`` is *exactly* the printed closed form (5),
log term included; (6) is (5) at ``R = R_f``. So (5)-(6) are right and (2), (4) carry a
misprint. The model uses the derived slope, i.e. eqs (5)-(6)
(:func:`static_angle_rad`); the as-printed form is kept for the comparison.

The same happens in (27): as printed its slope has ``r^2`` in the denominator (again
off by one length); equating (26) with (3) gives ``r^3``, and the integral of that is the
printed (28), whose edge value is (29). The model uses (28)-(29).

Here ``K = 4 S (N1 - N2) lambda cos^3(theta) / (3 c pi sigma (3 + mu) omega_s^2)``, m
(:func:`static_coefficient_m`). The paper writes ``N2 - N1`` (negative, a sign of the
deflection direction); we return the magnitude, i.e. phi >= 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core.params import SailParameters
from sail_core.units import SPEED_OF_LIGHT_M_S

DEFAULT_GRID_POINTS = 401
"""Radial grid points of :func:`static_shape` / :func:`turning_shape` (hub to edge)."""


@dataclass(frozen=True)
class FilmShape:
    """A film profile on a radial grid from the hub edge to the film edge.

    Attributes
    ----------
    radius_m : ndarray, shape (n,)
        Radii from ``R_h`` to ``R_f``, m.
    angle_rad : ndarray, shape (n,)
        Film angle phi(r) to the hub plane, rad; 0 at the hub.
    deflection_m : ndarray, shape (n,)
        Out-of-plane deflection z(r) = int_{R_h}^{r} sin(phi) dr, m.
    """

    radius_m: np.ndarray
    angle_rad: np.ndarray
    deflection_m: np.ndarray

    @property
    def edge_angle_rad(self) -> float:
        """phi(R_f), rad (eq 6 or eq 29)."""
        return float(self.angle_rad[-1])

    @property
    def edge_deflection_m(self) -> float:
        """z(R_f), m."""
        return float(self.deflection_m[-1])

    @property
    def edge_ratio(self) -> float:
        """z(R_f) / R_f, 1: the quantity of the paper's "< 0.02 % of R_f" claim."""
        return self.edge_deflection_m / float(self.radius_m[-1])


def radial_grid_m(params: SailParameters, points: int = DEFAULT_GRID_POINTS) -> np.ndarray:
    """Uniform radii from ``R_h`` to ``R_f`` inclusive, m, shape (points,)."""
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ValueError(f"points = {points!r}: must be an integer >= 2")
    return np.linspace(params.hub_radius_m, params.film_radius_m, points)


def _check_radius(radius_m, params: SailParameters) -> np.ndarray:
    r = np.asarray(radius_m, dtype=float)
    tol = 1e-12 * params.film_radius_m
    if not np.all(np.isfinite(r)) or np.any(r < params.hub_radius_m - tol) \
            or np.any(r > params.film_radius_m + tol):
        raise ValueError(f"radius_m = {radius_m!r}: must lie in [hub_radius_m, film_radius_m]"
                         f" = [{params.hub_radius_m!r}, {params.film_radius_m!r}] m")
    return r


# --- Static shape under the reflectivity torque: eqs (2)-(6) ------------------------

def static_coefficient_m(params: SailParameters, sun_angle_rad: float = 0.0) -> float:
    """The common factor K of eqs (4)-(6), m.

    ``K = 4 S (N1 - N2) lambda cos^3(theta) / (3 c pi sigma (3 + mu) omega_s^2)``.
    ``sun_angle_rad`` is theta (the paper evaluates the shape at theta = 0). K is a
    slope coefficient of the membrane, not the torque of eq (1), which has its one
    place in :func:`sail_core.optics.normal_torque_n_m`.
    """
    p = params
    return (4.0 * p.solar_flux_w_m2 * (p.reflectivity_high - p.reflectivity_low)
            * p.sector_angle_rad * math.cos(sun_angle_rad) ** 3
            / (3.0 * SPEED_OF_LIGHT_M_S * math.pi * p.film_areal_density_kg_m2
               * (3.0 + p.poisson_ratio) * p.spin_rate_rad_s ** 2))


def static_slope_per_m(radius_m, params: SailParameters, sun_angle_rad: float = 0.0):
    """dphi/dr of eq (4) with the ring moment ``(R_f^3 - r^3)`` (see module doc), 1/m.

    Uses ``(R_f^3 - r^3)/(R_f^2 - r^2) = (R_f^2 + R_f r + r^2)/(R_f + r)`` so that the
    edge ``r = R_f`` is regular. Shape of ``radius_m``.
    """
    r = _check_radius(radius_m, params)
    rf = params.film_radius_m
    return (static_coefficient_m(params, sun_angle_rad)
            * (rf * rf + rf * r + r * r) / (r ** 3 * (rf + r)))


def static_angle_rad(radius_m, params: SailParameters, sun_angle_rad: float = 0.0):
    """phi(R), eq (5) as printed (= the integral of :func:`static_slope_per_m`), rad.

    ``phi(R) = K (R_f/(2 R_h^2) - R_f/(2 R^2) + ln[(R_f + R_h) R / (R_h (R_f + R))] / R_f)``.
    Shape of ``radius_m``; at ``R = R_f`` this is eq (6).
    """
    r = _check_radius(radius_m, params)
    rf, rh = params.film_radius_m, params.hub_radius_m
    return static_coefficient_m(params, sun_angle_rad) * (
        rf / (2.0 * rh ** 2) - rf / (2.0 * r ** 2)
        + np.log((rf + rh) * r / (rh * (rf + r))) / rf)


def static_edge_angle_rad(params: SailParameters, sun_angle_rad: float = 0.0) -> float:
    """phi(R_f), eq (6), rad:
    ``K (R_f/(2 R_h^2) - 1/(2 R_f) + ln[(R_f + R_h)/(2 R_h)] / R_f)``."""
    rf, rh = params.film_radius_m, params.hub_radius_m
    return static_coefficient_m(params, sun_angle_rad) * (
        rf / (2.0 * rh ** 2) - 1.0 / (2.0 * rf) + math.log((rf + rh) / (2.0 * rh)) / rf)


def static_angle_as_printed_rad(radius_m, params: SailParameters, sun_angle_rad: float = 0.0):
    """The integral of eq (4) *as printed* (``dphi/dr = K/r^3``): ``K/2 (1/R_h^2 - 1/R^2)``.

    Dimensionally inconsistent (1/m); the number is the one obtained with lengths in
    metres. Kept only to show what the printed (4) would give. Shape of ``radius_m``.
    """
    r = _check_radius(radius_m, params)
    return 0.5 * static_coefficient_m(params, sun_angle_rad) * (
        1.0 / params.hub_radius_m ** 2 - 1.0 / r ** 2)


# --- Shape while the sail turns about its total momentum: eqs (26)-(29) ------------

def turning_coefficient(params: SailParameters, sail_rate_rad_s: float,
                        sin_momentum_angle: float) -> float:
    """The common factor of eqs (28)-(29), 1:
    ``omega_sail sin(phi_) / ((3 + mu) omega_s)``; omega_sail in rad/s, phi_ of eq (33)."""
    return (sail_rate_rad_s * sin_momentum_angle
            / ((3.0 + params.poisson_ratio) * params.spin_rate_rad_s))


def turning_angle_rad(radius_m, params: SailParameters, sail_rate_rad_s: float,
                      sin_momentum_angle: float):
    """phi(R) while turning, eq (28), rad (the integral of (27) with ``r^3``, see module doc):
    ``C (R_f^2/R_h^2 - R_f^2/R^2 + 2 ln(R/R_h))``, C from :func:`turning_coefficient`."""
    r = _check_radius(radius_m, params)
    rf, rh = params.film_radius_m, params.hub_radius_m
    return turning_coefficient(params, sail_rate_rad_s, sin_momentum_angle) * (
        rf ** 2 / rh ** 2 - rf ** 2 / r ** 2 + 2.0 * np.log(r / rh))


def turning_edge_angle_rad(params: SailParameters, sail_rate_rad_s: float,
                           sin_momentum_angle: float) -> float:
    """delta ≈ phi(R_f), eq (29), rad: the angle between film and hub momenta."""
    rf, rh = params.film_radius_m, params.hub_radius_m
    return turning_coefficient(params, sail_rate_rad_s, sin_momentum_angle) * (
        rf ** 2 / rh ** 2 - 1.0 + 2.0 * math.log(rf / rh))


def turning_slope_per_m(radius_m, params: SailParameters, sail_rate_rad_s: float,
                        sin_momentum_angle: float):
    """dphi/dr from equating (26) with (3): ``2 C (R_f^2 + r^2) / r^3``, 1/m.

    The printed (27) has ``r^2`` instead of ``r^3`` (a misprint: (28) is the integral
    of this form). Shape of ``radius_m``.
    """
    r = _check_radius(radius_m, params)
    return (2.0 * turning_coefficient(params, sail_rate_rad_s, sin_momentum_angle)
            * (params.film_radius_m ** 2 + r * r) / r ** 3)


# --- Profiles ------------------------------------------------------------------------

def deflection_m(radius_m: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """z(r) = int_{r[0]}^{r} sin(phi) dr by the trapezoid rule, m, shape (n,)."""
    s = np.sin(np.asarray(angle_rad, dtype=float))
    r = np.asarray(radius_m, dtype=float)
    if r.ndim != 1 or s.shape != r.shape or r.size < 2:
        raise ValueError("radius_m and angle_rad: must be 1-D arrays of the same length >= 2")
    return np.concatenate(([0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(r))))


def static_shape(params: SailParameters, sun_angle_rad: float = 0.0,
                 points: int = DEFAULT_GRID_POINTS) -> FilmShape:
    """The film under the reflectivity torque, eqs (5)-(6), on ``points`` radii."""
    r = radial_grid_m(params, points)
    phi = static_angle_rad(r, params, sun_angle_rad)
    return FilmShape(r, phi, deflection_m(r, phi))


def turning_shape(params: SailParameters, sail_rate_rad_s: float,
                  sin_momentum_angle: float = 1.0,
                  points: int = DEFAULT_GRID_POINTS) -> FilmShape:
    """The film while the sail turns at ``sail_rate_rad_s``, eqs (28)-(29)."""
    r = radial_grid_m(params, points)
    phi = turning_angle_rad(r, params, sail_rate_rad_s, sin_momentum_angle)
    return FilmShape(r, phi, deflection_m(r, phi))


# --- The published shape: both loads at once ---------------------------------------

CAUSE_NONE, CAUSE_REFLECTIVITY, CAUSE_TURN = 0, 1, 2
"""Which moment a film shape balances (sail_msgs/FilmShape.CAUSE_*)."""

PUBLISHED_POINTS = 21
"""Radii at which the plant publishes the film shape, hub to edge."""


def quasi_static_shape(params: SailParameters, sector_angle_rad: float, reflectivity_a: float,
                       reflectivity_b: float, sun_angle_rad: float, sail_rate_rad_s: float,
                       spin_rate_rad_s: float, points: int = PUBLISHED_POINTS
                       ) -> "tuple[int, FilmShape]":
    """The film under both of its loads, ``(cause, shape)``: eq (5) for a switched
    sector of ``sector_angle_rad`` between reflectivities a and b (0 or equal levels: no
    sector) plus eq (28) for a turn at ``sail_rate_rad_s`` (sin phi_ = 1, the largest),
    with the film spinning at ``spin_rate_rad_s``. ``cause`` names the larger load."""
    spin = params.replace(spin_rate_rad_s=spin_rate_rad_s)
    radius = radial_grid_m(params, points)
    angle = np.zeros_like(radius)
    cause = CAUSE_NONE
    if sail_rate_rad_s > 0.0:
        angle = angle + turning_angle_rad(radius, spin, sail_rate_rad_s, 1.0)
        cause = CAUSE_TURN
    if reflectivity_a != reflectivity_b and sector_angle_rad > 0.0 \
            and math.cos(sun_angle_rad) > 0.0:
        levels = spin.replace(reflectivity_high=max(reflectivity_a, reflectivity_b),
                              reflectivity_low=min(reflectivity_a, reflectivity_b),
                              sector_angle_rad=min(sector_angle_rad, 2.0 * math.pi))
        static = static_angle_rad(radius, levels, sun_angle_rad)
        if cause == CAUSE_NONE or np.abs(static[-1]) > np.abs(angle[-1]):
            cause = CAUSE_REFLECTIVITY
        angle = angle + static
    return cause, FilmShape(radius, angle, deflection_m(radius, angle))
