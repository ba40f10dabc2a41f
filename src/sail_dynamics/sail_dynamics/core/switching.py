"""Phase-locked switching: the one place that maps a reflectivity pattern onto the panels.

A :class:`~sail_dynamics.core.command.ReflectivityPattern` is fixed in the despun
frame N. The film turns under it: panel k, centred at body azimuth
psi_k = (k + 1/2) Delta, lies at azimuth ``psi_k + spin_phase`` in N.

Quantisation rule
-----------------
A panel takes the *inside* level when its centre lies in the half-open sector
``[c - lambda/2, c + lambda/2)`` of N (c: the pattern's centre azimuth, modulo 2 pi),
otherwise the outside level. The inside panels are then a run of consecutive indices,
``count = ceil(a + lambda/Delta) - ceil(a)`` of them starting at ``first = ceil(a)``
with ``a = (c - phase - lambda/2)/Delta - 1/2``; so ``count`` is ``floor(lambda/Delta)``
or that plus one, and the quantised sector's edges lie within Delta/2 of the
commanded ones.

The plant re-maps once per integration step (zero-order hold, as a switching
controller clocked at the integration rate would), for the film's mid-step phase:
within a step the panel states are fixed in B and turn with the film by
``spin_rate * dt``, from half that behind the command to half ahead. The resulting
torque ripple is described in docs/model-comparison.md.

All functions work on floats (pass ``xp=math``) or on numpy arrays (``xp=numpy``, the
batch path), so single and batch plants share this code.
"""

from __future__ import annotations

import math

import numpy as np

from sail_core.pattern import ReflectivityPattern
from sail_core.units import TWO_PI

__all__ = ["inside_panel_run", "reflectivity_moment", "panel_reflectivities",
           "switched_panel_count"]


def inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad, panel_count: int, xp=np):
    """``(first, count)``: the run of panels whose centres lie inside the sector.

    Parameters
    ----------
    center_azimuth_rad, width_rad : the pattern's sector in N, rad (float or array).
    spin_phase_rad : angle of x_B from x_N, rad (float or array).
    panel_count : K.
    xp : ``math`` for floats, ``numpy`` for arrays.

    Returns
    -------
    first : index (mod K) of the first inside panel; ``count`` in [0, K] panels follow.
    """
    delta = TWO_PI / panel_count
    a = (center_azimuth_rad - spin_phase_rad - 0.5 * width_rad) / delta - 0.5
    first = xp.ceil(a)
    return first, xp.ceil(a + width_rad / delta) - first


def reflectivity_moment(center_azimuth_rad, width_rad, reflectivity_inside,
                        reflectivity_outside, spin_phase_rad, panel_count: int,
                        radial_moment_m3: float, xp=np):
    """Reflectivity-weighted first moment S1 = sum A r rho of the film, in N, m^3.

    The whole film's first moment is zero (the centre of mass is its centre), so
    S1 = (r_in - r_out) * (first moment of the inside panels). The inside run of
    ``count`` panels has first moment ``radial_moment_m3 * 2 sin(count Delta / 2)``
    along its mid azimuth (sum of a run of unit vectors: the Dirichlet kernel).

    Returns
    -------
    (moment_x_m3, moment_y_m3) in N, float or arrays.
    """
    delta = TWO_PI / panel_count
    first, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                    panel_count, xp)
    mid_azimuth_n = (first + 0.5 * count) * delta + spin_phase_rad
    magnitude = ((reflectivity_inside - reflectivity_outside) * radial_moment_m3
                 * 2.0 * xp.sin(0.5 * delta * count))
    return magnitude * xp.cos(mid_azimuth_n), magnitude * xp.sin(mid_azimuth_n)


def panel_reflectivities(pattern: ReflectivityPattern, spin_phase_rad: float,
                         panel_count: int) -> np.ndarray:
    """Reflectivity of each panel, shape (K,), for the pattern at this spin phase."""
    first, count = inside_panel_run(pattern.center_azimuth_rad, pattern.width_rad,
                                    spin_phase_rad, panel_count, math)
    inside = (np.arange(panel_count) - first) % panel_count < count
    return np.where(inside, pattern.reflectivity_inside, pattern.reflectivity_outside)


def switched_panel_count(center_azimuth_rad, width_rad, reflectivity_inside,
                         reflectivity_outside, spin_phase_rad, panel_count: int,
                         unpowered_reflectivity: float, xp=np):
    """Number of panels held away from ``unpowered_reflectivity`` (they draw power, eq. 21)."""
    _, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                panel_count, xp)
    return (count * (reflectivity_inside != unpowered_reflectivity)
            + (panel_count - count) * (reflectivity_outside != unpowered_reflectivity))
