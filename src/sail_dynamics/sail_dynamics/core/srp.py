"""Solar radiation pressure on the panelled flat film (McInnes, *Solar Sailing*, sec. 2.6).

Geometry
--------
The film between ``hub_radius_m`` (R_h) and ``film_radius_m`` (R_f) is cut into
``panel_count`` (K) azimuthal panels of width Delta = 2 pi / K, panel k centred at body
azimuth psi_k = (k + 1/2) Delta, and each panel into ``ring_count`` rings of equal
radial width. The film is flat, in the x_B y_B plane, and the centre of mass is at its
centre (axisymmetric sail), so every lever arm lies in that plane.

Optics (per unit area, for reflectivity r, sun angle theta, P = S / c)
---------------------------------------------------------------------
Normal force, pushing along -z_B (away from the sun, which is on the +z_B side)::

    f_n / P = (1 + r s) cos^2(theta) + B_f (1 - s) r cos(theta)
              + (1 - r) (eps_f B_f - eps_b B_b) / (eps_f + eps_b) cos(theta)

Tangential force, along the in-plane direction of travel of the photons::

    f_t / P = (1 - r s) cos(theta) sin(theta)

with s = ``specular_fraction``, B_f, B_b the non-Lambertian coefficients and eps_f,
eps_b the emissivities (the emission term is 0 when eps_f + eps_b = 0). A film whose
sunlit side faces away from the sun (cos(theta) <= 0) gets no force: the back side's
optics are not modelled. With s = 1 and no emission this is the paper's specular
film: f_n = P (1 + r) cos^2(theta), f_t = P (1 - r) cos(theta) sin(theta).

The moment of a flat film
-------------------------
Every element of a flat film sees the same theta, and both coefficients are linear
in r, so the moment about the centre of mass needs only the film's
reflectivity-weighted first moment ``S1 = sum_i A_i r_i rho_i`` (rho_i: the panel's
centroid, A_i rho_i its exact first moment): the r-independent part of the load is
axisymmetric and has no moment. :func:`srp_torque` is this reduction; the per-panel
forces of :func:`panel_forces_body` sum to the same moment (tested).

Relation to the paper's eq. (1)
-------------------------------
A sector of width lambda switched from N1 to N2 changes the normal-force moment by
``|N1 - N2| P cos^2(theta) (R_f^3 - R_h^3)/3 * 2 sin(lambda / 2)`` (lever arm
r sin(psi) about the moment axis). Eq. (1) prints ``lambda cos^3(theta)`` instead:
it follows if every element's lever arm is taken as its full radius r (scalar sum
of |rho| |dF|) and the force is projected once more by cos(theta). The physical
moment is therefore eq. (1) times ``2 sin(lambda / 2) / (lambda cos(theta))``
(0.637 / cos(theta) for lambda = pi, 0.900 / cos(theta) for pi/2, 0.974 / cos(theta)
for pi/4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core.params import SailParameters
from sail_core.units import SPEED_OF_LIGHT_M_S, TWO_PI

from .jit import jitable

__all__ = ["Optics", "PanelGeometry", "srp_torque", "srp_moment", "reflectivity_coefficient",
           "panel_forces_body"]


@dataclass(frozen=True)
class Optics:
    """Optical constants of the film (McInnes sec. 2.6), from :class:`SailParameters`.

    Attributes
    ----------
    pressure_pa : P = S / c, N/m^2.
    specular_fraction : s, 1.
    front_lambertian_coefficient : B_f, 1.
    emission_coefficient : (eps_f B_f - eps_b B_b) / (eps_f + eps_b), 1 (0 if no emission).
    """

    pressure_pa: float
    specular_fraction: float
    front_lambertian_coefficient: float
    emission_coefficient: float

    @classmethod
    def from_params(cls, params: SailParameters) -> "Optics":
        eps_sum = params.front_emissivity + params.back_emissivity
        emission = 0.0 if eps_sum == 0.0 else (
            (params.front_emissivity * params.front_lambertian_coefficient
             - params.back_emissivity * params.back_lambertian_coefficient) / eps_sum)
        return cls(params.solar_flux_w_m2 / SPEED_OF_LIGHT_M_S, params.specular_fraction,
                   params.front_lambertian_coefficient, emission)

    def normal_coefficients(self, cos_theta):
        """``(a0, a1)`` with f_n / P = a0 + a1 r per unit area (lit film), any shape."""
        return (cos_theta * cos_theta + self.emission_coefficient * cos_theta,
                self.reflectivity_coefficient(cos_theta))

    def reflectivity_coefficient(self, cos_theta):
        """``a1`` of :meth:`normal_coefficients`: the part of f_n / P that grows with r."""
        return reflectivity_coefficient(cos_theta, self.specular_fraction,
                                        self.front_lambertian_coefficient,
                                        self.emission_coefficient)

    def constants(self) -> tuple:
        """``(P, s, B_f, emission)``: the arguments of :func:`srp_moment`."""
        return (self.pressure_pa, self.specular_fraction, self.front_lambertian_coefficient,
                self.emission_coefficient)


@jitable
def reflectivity_coefficient(cos_theta, specular_fraction, front_lambertian_coefficient,
                             emission_coefficient):
    """The part of f_n / P per unit area that grows with r: ``s cos^2 + B_f (1 - s) cos
    - emission cos`` (floats or arrays)."""
    return (specular_fraction * cos_theta * cos_theta
            + front_lambertian_coefficient * (1.0 - specular_fraction) * cos_theta
            - emission_coefficient * cos_theta)


@dataclass(frozen=True)
class PanelGeometry:
    """The panels of the flat film, in the body frame B.

    Attributes
    ----------
    panel_count : K, azimuthal panels (each has one reflectivity state).
    ring_count : radial rings per panel.
    panel_width_rad : Delta = 2 pi / K.
    azimuth_rad : (K,) centre azimuth psi_k = (k + 1/2) Delta of each panel in B.
    ring_edges_m : (ring_count + 1,) ring boundaries from R_h to R_f.
    area_m2 : (K, ring_count) area of each panel element.
    centroid_body_m : (K, ring_count, 3) area centroid of each element, in B (z = 0).
    panel_area_m2 : area of one azimuthal panel, Delta / 2 (R_f^2 - R_h^2).
    radial_moment_m3 : (R_f^3 - R_h^3) / 3, the radial integral of r^2 dr; a sector of
        width w has first moment ``radial_moment_m3 * 2 sin(w / 2)`` along its bisector.
    """

    panel_count: int
    ring_count: int
    panel_width_rad: float
    azimuth_rad: np.ndarray
    ring_edges_m: np.ndarray
    area_m2: np.ndarray
    centroid_body_m: np.ndarray
    panel_area_m2: float
    radial_moment_m3: float

    @classmethod
    def from_params(cls, params: SailParameters, panel_count: "int | None" = None
                    ) -> "PanelGeometry":
        """Geometry of ``params``; ``panel_count`` overrides ``params.panel_count``."""
        k = params.panel_count if panel_count is None else panel_count
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise ValueError(f"panel_count = {k!r}: must be a positive integer")
        k = int(k)
        delta = TWO_PI / k
        r_h, r_f = params.hub_radius_m, params.film_radius_m
        azimuth = (np.arange(k) + 0.5) * delta
        edges = np.linspace(r_h, r_f, params.ring_count + 1)
        r_in, r_out = edges[:-1], edges[1:]
        ring_area = 0.5 * delta * (r_out ** 2 - r_in ** 2)
        # Exact first moment of an annular sector: (r_out^3 - r_in^3)/3 * 2 sin(Delta/2).
        centroid_radius = (r_out ** 3 - r_in ** 3) / 3.0 * 2.0 * math.sin(0.5 * delta) / ring_area
        area = np.broadcast_to(ring_area, (k, params.ring_count)).copy()
        centroid = np.zeros((k, params.ring_count, 3))
        centroid[..., 0] = np.cos(azimuth)[:, None] * centroid_radius
        centroid[..., 1] = np.sin(azimuth)[:, None] * centroid_radius
        return cls(k, params.ring_count, delta, azimuth, edges, area, centroid,
                   0.5 * delta * (r_f ** 2 - r_h ** 2), (r_f ** 3 - r_h ** 3) / 3.0)


def srp_torque(optics: Optics, sun_x, sun_y, sun_z, moment_x_m3, moment_y_m3):
    """Solar-pressure moment on the flat film about the centre of mass, N*m.

    Works on floats or on numpy arrays of one common shape (the batch path). All
    vectors are in one frame whose z is the film normal (B or the despun frame N:
    the formula is invariant under rotations about z).

    Parameters
    ----------
    optics : the film's optical constants.
    sun_x, sun_y, sun_z : unit vector from the sail to the sun, 1.
    moment_x_m3, moment_y_m3 : reflectivity-weighted first moment S1 = sum A r rho of
        the film, m^3 (from :func:`sail_dynamics.core.switching.reflectivity_moment`).

    Returns
    -------
    (torque_x, torque_y, torque_z) : N*m. Zero when the sun is behind the film.
    """
    return srp_moment(*optics.constants(), sun_x, sun_y, sun_z, moment_x_m3, moment_y_m3)


@jitable
def srp_moment(pressure_pa, specular_fraction, front_lambertian_coefficient,
               emission_coefficient, sun_x, sun_y, sun_z, moment_x_m3, moment_y_m3):
    """:func:`srp_torque` with the optics as its four numbers (:meth:`Optics.constants`),
    for the integrator's compiled kernel."""
    cos_theta = sun_z * (sun_z > 0.0)
    normal = pressure_pa * reflectivity_coefficient(
        cos_theta, specular_fraction, front_lambertian_coefficient, emission_coefficient)
    # rho x (-f_n z) for the normal part; rho x (-f_t_dir) for the tangential part,
    # whose r-dependent coefficient is -s P cos(theta) times the sun's in-plane part.
    tangential = pressure_pa * specular_fraction * cos_theta
    return (-normal * moment_y_m3,
            normal * moment_x_m3,
            tangential * (moment_x_m3 * sun_y - moment_y_m3 * sun_x))


def panel_forces_body(optics: Optics, geometry: PanelGeometry, sun_body,
                      reflectivity) -> np.ndarray:
    """Force on every panel element, in B, N: shape (K, ring_count, 3).

    Parameters
    ----------
    sun_body : (3,) unit vector from the sail to the sun in B.
    reflectivity : (K,) reflectivity of each azimuthal panel, in [0, 1].

    Raises
    ------
    ValueError
        Naming ``sun_body`` or ``reflectivity`` for a wrong shape or value.
    """
    sun = np.asarray(sun_body, dtype=float)
    if sun.shape != (3,) or not np.all(np.isfinite(sun)) \
            or abs(np.linalg.norm(sun) - 1.0) > 1e-9:
        raise ValueError(f"sun_body must be a finite unit vector of shape (3,), got {sun_body!r}")
    r = np.asarray(reflectivity, dtype=float)
    if r.shape != (geometry.panel_count,) or not np.all((r >= 0.0) & (r <= 1.0)):
        raise ValueError(f"reflectivity must have shape ({geometry.panel_count},) "
                         "with values in [0, 1]")
    cos_theta = max(sun[2], 0.0)
    a0, a1 = optics.normal_coefficients(cos_theta)
    f_normal = optics.pressure_pa * (a0 + a1 * r)[:, None] * geometry.area_m2
    f_tangential_over_sin = (optics.pressure_pa * cos_theta
                             * (1.0 - optics.specular_fraction * r))[:, None] * geometry.area_m2
    force = np.empty(geometry.area_m2.shape + (3,))
    # In-plane: along -(sun_x, sun_y), whose norm is sin(theta).
    force[..., 0] = -f_tangential_over_sin * sun[0]
    force[..., 1] = -f_tangential_over_sin * sun[1]
    force[..., 2] = -f_normal
    return force
