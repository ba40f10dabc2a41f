"""What the controller assumes about the sail: a :class:`~sail_core.params.SailParameters`.

It is the controller's *model*, declared on the controller node under the names the
plant uses (one YAML file can serve both), and it need not equal the plant's truth.
The laws read only the parameters in :data:`MODEL_PARAMETER_NAMES`; the others keep
the paper's defaults and are never used by the flight software.
"""

from __future__ import annotations

from sail_core.optics import flat_sector_torque_n_m, normal_torque_n_m
from sail_core.params import SailParameters

SUN_EXPONENT = {"paper": 3, "multibody": 2}
"""The power of cos(theta) the torque of a sector falls off with: eq (1)'s cos^3 in the
paper's model, a flat film's cos^2 in the 3-D model (:func:`torque_at_normal_n_m`)."""

MODEL_PARAMETER_NAMES = (
    "solar_flux_w_m2", "film_radius_m", "hub_radius_m", "reflectivity_high",
    "reflectivity_low", "inertia_spin_kg_m2", "inertia_transverse_kg_m2",
    "sail_inertia_kg_m2", "flywheel_momentum_ratio", "switching_power_w_m2",
    "turn_axis_angle_rad", "max_sail_rate_rad_s")
"""The sail parameters the controller's laws use (and its node declares)."""


def sector_torque_n_m(params: SailParameters, sector_angle_rad: float) -> float:
    """Eq (1) at theta = 0 for a sector switched from ``reflectivity_high`` to
    ``reflectivity_low``: ``|dM_n| = S (N1 - N2)(R_f^3 - R_h^3) / (3c) * lambda``, N*m."""
    return normal_torque_n_m(params, sector_angle_rad,
                             params.reflectivity_high - params.reflectivity_low)


def torque_at_normal_n_m(params: SailParameters, sector_angle_rad: float, model: str) -> float:
    """The torque of a sector at normal incidence as the plant's model gives it, N*m:
    eq (1) for the paper's model (:func:`sector_torque_n_m`), the flat film's
    ``2 sin(lambda / 2)`` lever sum for the 3-D model
    (:func:`sail_core.optics.flat_sector_torque_n_m`). Either falls off as
    cos(theta)^``SUN_EXPONENT[model]``."""
    if model == "paper":
        return sector_torque_n_m(params, sector_angle_rad)
    return flat_sector_torque_n_m(params, sector_angle_rad,
                                  params.reflectivity_high - params.reflectivity_low)


def transverse_inertia_kg_m2(params: SailParameters, has_flywheel: bool) -> float:
    """The inertia the torque turns, kg*m^2: the whole sail about the total momentum
    with the flywheel (eq 40, I_sail), hub + film about a transverse axis without (I_x)."""
    return params.sail_inertia_kg_m2 if has_flywheel else params.inertia_transverse_kg_m2
