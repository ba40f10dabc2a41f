"""The paper's optics of a switched sector, written once: the torque of eq (1) and the
power of eq (21), with the areas they need. Used by the paper model, the controller's
laws and the plant's energy reports alike. SI units; ``params`` is a
:class:`~sail_core.params.SailParameters`.

Paper symbol -> our name: S -> solar_flux_w_m2, N1 - N2 -> reflectivity difference,
R_f -> film_radius_m, R_h -> hub_radius_m, lambda -> sector_angle_rad,
w_s -> switching_power_w_m2.
"""

from __future__ import annotations

import math

from .pattern import ReflectivityPattern
from .units import SPEED_OF_LIGHT_M_S


def normal_torque_n_m(params, sector_angle_rad: float, reflectivity_difference: float
                      ) -> float:
    """Eq (1) without its ``cos^3(theta)``: ``S (N1 - N2)(R_f^3 - R_h^3) / (3c) * lambda``,
    N*m, for a sector of ``sector_angle_rad`` whose reflectivity differs from the rest of
    the film by ``reflectivity_difference`` (rest minus sector)."""
    return (params.solar_flux_w_m2 * reflectivity_difference
            * (params.film_radius_m ** 3 - params.hub_radius_m ** 3)
            / (3.0 * SPEED_OF_LIGHT_M_S) * sector_angle_rad)


def flat_sector_torque_n_m(params, sector_angle_rad: float, reflectivity_difference: float
                           ) -> float:
    """The moment of a switched sector of a flat specular film at normal incidence,
    ``S (N1 - N2)(R_f^3 - R_h^3) / (3c) * 2 sin(lambda / 2)``, N*m: the lever arm of
    each element is its distance from the moment axis (r sin psi), where eq (1) takes
    its full radius (the sum of a sector's unit vectors is ``2 sin(lambda / 2)``, not
    lambda). At a sun angle theta it scales as cos^2(theta) (McInnes, *Solar Sailing*,
    sec. 2.6; the 3-D model's panelled film, ``sail_dynamics.core.srp``, gives this for
    a whole number of panels)."""
    return normal_torque_n_m(params, 2.0 * math.sin(0.5 * sector_angle_rad),
                             reflectivity_difference)


def switching_power_w(switching_power_w_m2: float, switched_area_m2: float) -> float:
    """Eq (21): the power that holds ``switched_area_m2`` of film switched,
    ``w_s * A``, W (``switching_power_w_m2`` is w_s, W/m^2)."""
    return switching_power_w_m2 * switched_area_m2


def sector_switching_power_w(params, sector_angle_rad: float) -> float:
    """Eq (21) for a sector of angle lambda: ``w_s * lambda/2 * (R_f^2 - R_h^2)``, W."""
    return switching_power_w(params.switching_power_w_m2,
                             sector_area_m2(params, sector_angle_rad))


def sector_area_m2(params, sector_angle_rad: float) -> float:
    """Film area of a sector of angle lambda, ``lambda/2 (R_f^2 - R_h^2)``, m^2."""
    return 0.5 * sector_angle_rad * (params.film_radius_m ** 2 - params.hub_radius_m ** 2)


def film_area_m2(params) -> float:
    """Area of the whole film annulus, ``pi (R_f^2 - R_h^2)``, m^2."""
    return math.pi * (params.film_radius_m ** 2 - params.hub_radius_m ** 2)


def switched_area_m2(params, pattern: ReflectivityPattern, inside_area_m2: float) -> float:
    """The area of ``pattern`` held away from ``reflectivity_high`` (the film's
    unpowered state), m^2: what draws the power of eq (21). ``inside_area_m2`` is the
    area inside the pattern's sector (exact, or as quantised to panels)."""
    high = params.reflectivity_high
    return ((inside_area_m2 if pattern.reflectivity_inside != high else 0.0)
            + ((film_area_m2(params) - inside_area_m2)
               if pattern.reflectivity_outside != high else 0.0))
