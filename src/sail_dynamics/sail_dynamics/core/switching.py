"""Phase-locked switching: the one place that maps a reflectivity pattern onto the panels,
for the torque and for the energy books alike.

A :class:`~sail_core.pattern.ReflectivityPattern` is fixed in the despun frame N. The
film turns under it: panel k, centred at body azimuth psi_k = (k + 1/2) Delta, lies at
azimuth ``psi_k + spin_phase`` in N.

Quantisation rule
-----------------
A panel takes the *inside* level when its centre lies in the half-open sector
``[c - lambda/2, c + lambda/2)`` of N (c: the pattern's centre azimuth, modulo 2 pi),
otherwise the outside level. The inside panels are then a run of consecutive indices,
``count = ceil(a + lambda/Delta) - ceil(a)`` of them starting at ``first = ceil(a)``
with ``a = (c - phase - lambda/2)/Delta - 1/2``; so ``count`` is ``floor(lambda/Delta)``
or that plus one, and the quantised sector's edges lie within Delta/2 of the
commanded ones.

When the mapping happens
------------------------
A step of ``dt_s`` is cut into the substeps of :func:`substep_schedule`. At the start of
each substep the pattern is mapped (zero-order hold, as a switching controller clocked
at the integration rate would) for the film's mid-substep phase,
:func:`mapping_phase_rad`: within the substep the panel states are fixed in B and turn
with the film by ``spin_rate * h``, from half that behind the command to half ahead,
so the substep-mean torque has no phase bias. The torque ripple that remains is
described in docs/model-comparison.md. The integrator counts the inside panels as it
maps them, and the books take the step's switched area from those counts
(:func:`mean_switched_area_m2`): the area booked is the area the torque used.

All functions work on floats or on numpy arrays alike (they use numpy's functions,
which take both), and :mod:`.multibody_integrator` compiles them with numba for its
kernel, so single and batch plants share this code.
"""

from __future__ import annotations

import math

import numpy as np

from sail_core.pattern import ReflectivityPattern
from sail_core.units import TWO_PI

from .jit import in_series_range, jitable, sin_cos_or_series

__all__ = ["substep_schedule", "mapping_phase_rad", "inside_panel_run", "map_pattern",
           "reflectivity_moment", "panel_reflectivities", "switched_panels",
           "switched_panel_count", "mean_switched_area_m2"]

SCHEDULE_ROUND_OFF = 1e-9
"""A step that is a whole number of integration steps up to this fraction of one is
cut into that number (``dt_s / integration_step_s`` carries round-off), 1."""


def substep_schedule(dt_s: float, integration_step_s: float) -> "tuple[int, float]":
    """``(n, h)``: a step of ``dt_s`` s (> 0) as ``n = ceil(dt_s / integration_step_s)``
    equal substeps of ``h = dt_s / n`` s, each mapped once.

    Raises
    ------
    ValueError
        Naming ``dt_s`` when it is not a finite number > 0.
    """
    if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
            or not math.isfinite(dt_s) or dt_s <= 0.0:
        raise ValueError(f"dt_s = {dt_s!r}: must be a finite number > 0 s")
    n = max(1, math.ceil(dt_s / integration_step_s - SCHEDULE_ROUND_OFF))
    return n, dt_s / n


@jitable
def mapping_phase_rad(spin_phase_rad, spin_rate_rad_s, substep_s: float):
    """The spin phase the pattern is mapped for at the start of a substep of
    ``substep_s`` s: the film's phase at mid-substep, ``phase + rate h / 2``, rad."""
    return spin_phase_rad + 0.5 * substep_s * spin_rate_rad_s


@jitable
def inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad, panel_count: int):
    """``(first, count)``: the run of panels whose centres lie inside the sector.

    Parameters
    ----------
    center_azimuth_rad, width_rad : the pattern's sector in N, rad (float or array).
    spin_phase_rad : angle of x_B from x_N, rad (float or array).
    panel_count : K.

    Returns
    -------
    first : index (mod K) of the first inside panel; ``count`` in [0, K] panels follow.
    """
    delta = TWO_PI / panel_count
    a = (center_azimuth_rad - spin_phase_rad - 0.5 * width_rad) / delta - 0.5
    first = np.ceil(a)
    return first, np.ceil(a + width_rad / delta) - first


@jitable
def map_pattern(center_azimuth_rad, width_rad, reflectivity_inside, reflectivity_outside,
                spin_phase_rad, panel_count: int, radial_moment_m3: float):
    """Map the pattern at ``spin_phase_rad``: the reflectivity-weighted first moment
    S1 = sum A r rho of the film, in N, m^3, and the number of inside panels.

    The whole film's first moment is zero (the centre of mass is its centre), so
    S1 = (r_in - r_out) * (first moment of the inside panels). The inside run of
    ``count`` panels has first moment ``radial_moment_m3 * 2 sin(count Delta / 2)``
    along its mid azimuth (sum of a run of unit vectors: the Dirichlet kernel).

    Returns
    -------
    (moment_x_m3, moment_y_m3, inside_count) : in N, floats or arrays.
    """
    delta = TWO_PI / panel_count
    first, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                    panel_count)
    mid_azimuth_n = (first + 0.5 * count) * delta + spin_phase_rad
    magnitude = ((reflectivity_inside - reflectivity_outside) * radial_moment_m3
                 * 2.0 * np.sin(0.5 * delta * count))
    return magnitude * np.cos(mid_azimuth_n), magnitude * np.sin(mid_azimuth_n), count


@jitable
def prepare_mapping(center_azimuth_rad: float, width_rad: float, reflectivity_inside: float,
                    reflectivity_outside: float, panel_count: int, radial_moment_m3: float):
    """What :func:`map_prepared` needs of a pattern held over many mappings (floats):
    the command's direction and the moments of runs of n = floor(lambda / Delta) and
    n + 1 panels, the only counts a sector maps to."""
    delta = TWO_PI / panel_count
    n = math.floor(width_rad / delta)
    scale = (reflectivity_inside - reflectivity_outside) * radial_moment_m3 * 2.0
    return (math.cos(center_azimuth_rad), math.sin(center_azimuth_rad), float(n),
            scale * math.sin(0.5 * delta * n), scale * math.sin(0.5 * delta * (n + 1)), scale)


@jitable
def map_prepared(prepared, center_azimuth_rad: float, width_rad: float,
                 spin_phase_rad: float, panel_count: int):
    """:func:`map_pattern` of one sail (floats), factored for a pattern held over many
    mappings: the same run of panels (:func:`inside_panel_run`), its moment from
    :func:`prepare_mapping`, and its mid azimuth as the command's turned by the run's
    small offset from it, so that one mapping costs no libm call. Equal to
    :func:`map_pattern` to round-off (tested)."""
    return map_prepared_or_series(prepared, center_azimuth_rad, width_rad, spin_phase_rad,
                                  panel_count, True)[:3]


@jitable
def map_prepared_or_series(prepared, center_azimuth_rad: float, width_rad: float,
                           spin_phase_rad: float, panel_count: int, exact):
    """:func:`map_prepared` and whether its numbers are those of ``exact``: with
    ``exact`` False no libm call is made (the offset's sine and cosine by their series,
    whatever the offset; a run of another length than the two prepared ones gets no
    moment), so that a loop of it vectorizes, and the flag says whether the result is
    :func:`map_prepared`'s (``(moment_x_m3, moment_y_m3, inside_count, same)``; always
    True with ``exact``)."""
    delta = TWO_PI / panel_count
    first, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                    panel_count)
    cos_c, sin_c, n, moment_n, moment_n1, scale = prepared
    same = True
    if count == n:
        magnitude = moment_n
    elif count == n + 1.0:
        magnitude = moment_n1
    elif exact:  # pragma: no cover - a run of another length: the definition
        magnitude = scale * math.sin(0.5 * delta * count)
    else:  # pragma: no cover
        magnitude, same = 0.0, False
    offset = (first + 0.5 * count) * delta + spin_phase_rad - center_azimuth_rad
    sin_o, cos_o = sin_cos_or_series(offset, exact)
    return (magnitude * (cos_c * cos_o - sin_c * sin_o),
            magnitude * (sin_c * cos_o + cos_c * sin_o), count,
            exact or (same and in_series_range(offset)))


def reflectivity_moment(center_azimuth_rad, width_rad, reflectivity_inside,
                        reflectivity_outside, spin_phase_rad, panel_count: int,
                        radial_moment_m3: float):
    """``(moment_x_m3, moment_y_m3)`` of :func:`map_pattern`, in N, m^3."""
    return map_pattern(center_azimuth_rad, width_rad, reflectivity_inside,
                       reflectivity_outside, spin_phase_rad, panel_count,
                       radial_moment_m3)[:2]


def panel_reflectivities(pattern: ReflectivityPattern, spin_phase_rad: float,
                         panel_count: int) -> np.ndarray:
    """Reflectivity of each panel, shape (K,), for the pattern mapped at this spin phase."""
    first, count = inside_panel_run(pattern.center_azimuth_rad, pattern.width_rad,
                                    spin_phase_rad, panel_count)
    inside = (np.arange(panel_count) - first) % panel_count < count
    return np.where(inside, pattern.reflectivity_inside, pattern.reflectivity_outside)


def switched_panels(inside_count, reflectivity_inside, reflectivity_outside,
                    panel_count, unpowered_reflectivity: float):
    """Panels held away from ``unpowered_reflectivity`` (they draw power, eq. 21) when
    ``inside_count`` of ``panel_count`` take the inside level. Linear in the counts, so
    sums of counts over substeps give sums of switched panels."""
    return (inside_count * (reflectivity_inside != unpowered_reflectivity)
            + (panel_count - inside_count) * (reflectivity_outside != unpowered_reflectivity))


def switched_panel_count(center_azimuth_rad, width_rad, reflectivity_inside,
                         reflectivity_outside, spin_phase_rad, panel_count: int,
                         unpowered_reflectivity: float):
    """Number of panels held away from ``unpowered_reflectivity`` for the pattern mapped
    at ``spin_phase_rad``."""
    _, count = inside_panel_run(center_azimuth_rad, width_rad, spin_phase_rad,
                                panel_count)
    return switched_panels(count, reflectivity_inside, reflectivity_outside, panel_count,
                           unpowered_reflectivity)


def mean_switched_area_m2(inside_count_sum, substeps: int, reflectivity_inside,
                          reflectivity_outside, panel_count: int, panel_area_m2: float,
                          unpowered_reflectivity: float):
    """Time-mean switched area over a step of ``substeps`` equal substeps, m^2, from the
    sum of the inside counts the integrator mapped (the counts are whole numbers, so
    the sum and the mean are exact up to the final division and product)."""
    switched = switched_panels(inside_count_sum, reflectivity_inside, reflectivity_outside,
                               substeps * panel_count, unpowered_reflectivity)
    return switched / substeps * panel_area_m2
