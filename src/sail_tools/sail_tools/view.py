"""What the 3-D view of the sail shows at one instant, ROS-free: the film's panels with
their reflectivity, and the axes (spin axis, sun line, target axis, momentum vectors).

One place computes it for both views: the markers node (``visualization_msgs/MarkerArray``
and ``/tf`` for Foxglove and RViz, :mod:`sail_tools.nodes.markers_node`) and the run
report's 3-D animation (:mod:`sail_tools.report`). Frames are those of
:mod:`sail_core.frames`: the panels are given in the despun frame N, where the
reflectivity pattern is fixed; the axes in the inertial frame I.

The panels' reflectivity is the pattern the plant held, mapped onto the film at the
state's spin phase by :func:`sail_dynamics.core.switching.panel_reflectivities` (the map
the torque and the books use): panel k lies at azimuth ``(k + 1/2) Delta + spin_phase``
in N.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.pattern import ReflectivityPattern
from sail_core.units import TWO_PI
from sail_dynamics.core.switching import panel_reflectivities

MARKERS_PERIOD_S = 10.0
"""Simulated seconds between two marker arrays of the markers node (its default)."""
TF_PERIOD_S = 1.0
"""Simulated seconds between two ``/tf`` of the markers node (its default). A viewer
interpolates between two transforms (Foxglove's 3D panel and tf2 slerp them), and the
interpolation of a uniform spin between two phases less than half a turn apart is the
spin itself: at the paper's 1 rad/s, 1 s is 1 rad a step, a tenth of the messages of
one every 0.1 s period, and at a lockstep run's 20 to 1000 times real time 20 to 1000
messages a wall second rather than 10 times that. Faster spins want a shorter period
(the node warns past a quarter turn a step)."""
AXIS_LENGTH_FILM_RADII = 1.6
"""Length of the unit axes (spin axis, sun line, target axis), in film radii."""

MOMENTUM_LENGTH_FILM_RADII = 1.2
"""Length of a momentum vector as large as the reference momentum, in film radii."""


@dataclass(frozen=True)
class FilmGeometry:
    """The film as the view draws it: an annulus of ``panel_count`` equal sectors."""

    film_radius_m: float
    hub_radius_m: float
    panel_count: int

    def panel_corners_despun(self, spin_phase_rad: float) -> np.ndarray:
        """The corners of each panel in N at this spin phase, m, shape (K, 4, 3): inner
        start, outer start, outer end, inner end (the film plane z_N = 0)."""
        delta = TWO_PI / self.panel_count
        start = np.arange(self.panel_count) * delta + spin_phase_rad
        corners = []
        for azimuth, radius in ((start, self.hub_radius_m), (start, self.film_radius_m),
                                (start + delta, self.film_radius_m),
                                (start + delta, self.hub_radius_m)):
            corners.append(np.stack([radius * np.cos(azimuth), radius * np.sin(azimuth),
                                     np.zeros_like(azimuth)], axis=-1))
        return np.stack(corners, axis=1)


@dataclass(frozen=True)
class ViewFrame:
    """The view at one instant.

    Attributes
    ----------
    time_s : simulated time, s.
    q_despun_to_inertial : (4,) [x, y, z, w], N in I.
    spin_phase_rad : angle of x_B from x_N, rad.
    panel_reflectivity : (K,) reflectivity of each panel (panel k of the body frame).
    axes_inertial_m : {name: (3,) vector in I, m}: ``spin_axis``, ``sun_line``,
        ``target_axis`` (absent without a target) and ``momentum_hub_film``,
        ``momentum_flywheel``, ``momentum_total``, drawn from the centre of mass.
    """

    time_s: float
    q_despun_to_inertial: np.ndarray
    spin_phase_rad: float
    panel_reflectivity: np.ndarray
    axes_inertial_m: dict


def momentum_scale_m_per_n_m_s(first: SailObservation, geometry: FilmGeometry) -> float:
    """Metres per N m s for the momentum vectors of a run: the largest momentum of its
    first state is drawn MOMENTUM_LENGTH_FILM_RADII film radii long (one scale for the
    whole run, so that their change shows)."""
    largest = max(float(np.linalg.norm(v)) for v in (first.momentum_hub_film_n_m_s,
                                                      first.momentum_flywheel_n_m_s,
                                                      first.momentum_total_n_m_s))
    return MOMENTUM_LENGTH_FILM_RADII * geometry.film_radius_m / max(largest, 1e-300)


def view_frame(obs: SailObservation, pattern: ReflectivityPattern, geometry: FilmGeometry,
               momentum_scale: float, target_axis_inertial=None) -> ViewFrame:
    """The view of ``obs`` with ``pattern`` held; ``target_axis_inertial`` (3,) or None."""
    unit = AXIS_LENGTH_FILM_RADII * geometry.film_radius_m
    axes = {"spin_axis": unit * np.asarray(obs.spin_axis, dtype=float),
            "sun_line": unit * np.asarray(obs.sun_direction_inertial, dtype=float)}
    if target_axis_inertial is not None:
        target = np.asarray(target_axis_inertial, dtype=float)
        axes["target_axis"] = unit * target / np.linalg.norm(target)
    for name in ("hub_film", "flywheel", "total"):
        axes[f"momentum_{name}"] = momentum_scale * np.asarray(
            getattr(obs, f"momentum_{name}_n_m_s"), dtype=float)
    return ViewFrame(obs.time_s, attitude.normalize(obs.q_despun_to_inertial),
                     float(obs.spin_phase_rad),
                     panel_reflectivities(pattern, obs.spin_phase_rad, geometry.panel_count),
                     axes)


def reflectivity_rgb(reflectivity) -> np.ndarray:
    """Colour of film at this reflectivity, (..., 3) in [0, 1]: dark violet for an
    absorbing panel (0), bright silver for a mirror (1)."""
    r = np.clip(np.asarray(reflectivity, dtype=float), 0.0, 1.0)[..., None]
    return (1.0 - r) * np.array([0.25, 0.05, 0.35]) + r * np.array([0.85, 0.88, 0.95])
