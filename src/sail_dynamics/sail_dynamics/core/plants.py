"""One interface over the plant models, so that the plant node is model-agnostic.

``make_plant(model, params, with_flywheel)`` returns an object with

- ``initial_state()``,
- ``step(state, pattern, dt_s) -> state`` (the core's own step function),
- ``observe(state, time_s, film) -> SailObservation`` (``film``: the latest
  :class:`~.film.FilmShape`, whose edge values the observation carries; the shape is
  costlier than the rest, so the node computes it every few periods),
- ``switched_area_m2(state, pattern, dt_s)``: film area held away from
  ``reflectivity_high`` over the next ``dt_s``, time-averaged, m^2 (what draws the
  power of eq 21),
- ``film_shape(state, pattern) -> (cause, FilmShape)`` (:func:`.film.quasi_static_shape`).

The models themselves live in :mod:`.paper_model` and :mod:`.multibody`.
"""

from __future__ import annotations

import math

import numpy as np

from sail_core import attitude, optics
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern

from . import film, switching
from .multibody import MultibodyPlant
from .paper_model import PaperFlywheelPlant, PaperPlant

MODELS = ("paper", "multibody")


class PaperModel:
    """The paper's reduced model behind the common interface: eqs (7)-(21) without the
    flywheel (:class:`PaperPlant`), eqs (7), (22)-(40) with it (:class:`PaperFlywheelPlant`)."""

    name = "paper"

    def __init__(self, params: SailParameters, with_flywheel: bool = False):
        self.params = params
        self.has_flywheel = bool(with_flywheel)
        self.core = PaperFlywheelPlant(params) if with_flywheel else PaperPlant(params)

    def initial_state(self):
        return self.core.initial_state()

    def step(self, state, pattern: ReflectivityPattern, dt_s: float):
        return self.core.step(state, pattern, dt_s)

    def _motion(self, state):
        """(omega of N in N, momenta (hub + film, flywheel, total) in I, turn angle)."""
        if self.has_flywheel:
            core = self.core
            return (core.omega_nonspinning_rad_s(state), core.momenta_inertial(state),
                    core.turn_angle_rad(state))
        p = self.params
        n_to_i = self.core.nonspinning_to_inertial(state)
        hub = (p.inertia_spin_kg_m2 * state.spin_rate_rad_s * n_to_i[:, 2]
               + p.inertia_transverse_kg_m2 * state.theta1_rate_rad_s * n_to_i[:, 0])  # x_N = OM
        return (np.array([state.theta1_rate_rad_s, 0.0, 0.0]), (hub, np.zeros(3), hub.copy()),
                abs(state.theta1_rad))

    def observe(self, state, time_s: float, film_now: film.FilmShape) -> SailObservation:
        omega, (hub, wheel, total), turn = self._motion(state)
        return SailObservation(
            time_s=float(time_s),
            q_despun_to_inertial=attitude.from_matrix(self.core.nonspinning_to_inertial(state)),
            omega_despun_rad_s=omega,
            spin_rate_rad_s=state.spin_rate_rad_s,
            spin_phase_rad=state.spin_phase_rad % (2.0 * math.pi),
            flywheel_rate_rad_s=(self.core.flywheel_rate_rad_s(state) if self.has_flywheel
                                 else 0.0),
            momentum_hub_film_n_m_s=hub, momentum_flywheel_n_m_s=wheel,
            momentum_total_n_m_s=total,
            sun_angle_rad=self.core.sun_angle_rad(state), turned_angle_rad=turn,
            film_edge_angle_rad=film_now.edge_angle_rad,
            film_edge_deflection_m=film_now.edge_deflection_m,
            model=self.name, has_flywheel=self.has_flywheel)

    def switched_area_m2(self, state, pattern: ReflectivityPattern, dt_s: float) -> float:
        """Eq (21)'s area: the sector lambda/2 (R_f^2 - R_h^2), exact (no panels)."""
        return optics.switched_area_m2(self.params, pattern,
                                       optics.sector_area_m2(self.params, pattern.width_rad))

    def film_shape(self, state, pattern: ReflectivityPattern):
        """Eq (5) for the sector plus eq (28) at the turn rate: |dtheta1/dt| without the
        flywheel, omega_sail (25) with it."""
        rate = (self.core.sail_rate_rad_s(state) if self.has_flywheel
                else abs(state.theta1_rate_rad_s))
        return film.quasi_static_shape(
            self.params, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, self.core.sun_angle_rad(state), rate,
            state.spin_rate_rad_s)


class MultibodyModel:
    """The 3-D model (:mod:`.multibody`) behind the common interface."""

    name = "multibody"

    def __init__(self, params: SailParameters, with_flywheel: bool = False):
        self.params = params
        self.has_flywheel = bool(with_flywheel)
        self.core = MultibodyPlant(params, with_flywheel=with_flywheel)

    def initial_state(self):
        return self.core.initial_state()

    def step(self, state, pattern: ReflectivityPattern, dt_s: float):
        return self.core.step(state, pattern, dt_s)

    def observe(self, state, time_s: float, film_now: film.FilmShape) -> SailObservation:
        return self.core.observe(state, time_s, film_now)

    def switched_area_m2(self, state, pattern: ReflectivityPattern, dt_s: float) -> float:
        """Whole panels, as the integrator maps them: the pattern is re-mapped at the
        start of each integration step, so the area is averaged over those steps."""
        n = max(1, math.ceil(dt_s / self.params.integration_step_s - 1e-9))
        h = dt_s / n
        phases = float(state.spin_phase_rad) + float(state.spin_rate_rad_s) * h * np.arange(n)
        counts = switching.switched_panel_count(
            pattern.center_azimuth_rad, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, phases, self.core.geometry.panel_count,
            self.params.reflectivity_high, np)
        return float(np.mean(counts)) * self.core.geometry.panel_area_m2

    def film_shape(self, state, pattern: ReflectivityPattern):
        return self.core.film_shape(state, pattern)


def make_plant(model: str, params: SailParameters, with_flywheel: bool = False):
    """The plant of ``model`` ("paper" or "multibody") for ``params``."""
    if model == "paper":
        return PaperModel(params, with_flywheel)
    if model == "multibody":
        return MultibodyModel(params, with_flywheel)
    raise ValueError(f"model = {model!r}: must be one of {', '.join(MODELS)}")
