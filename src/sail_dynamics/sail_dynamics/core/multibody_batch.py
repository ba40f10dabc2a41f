"""Sails that differ, stepped as one batch: the 3-D model (:mod:`.multibody`) of N sails
whose inertias and film levels are each their own (a dispersed Monte Carlo campaign),
on the same compiled kernel as :meth:`.multibody.MultibodyModel.step_batch`, with
sail i's constants in column i (:func:`.multibody_integrator.stacked_constants`).

Frames are :mod:`sail_core.frames`': inertial I, despun N. The observations are the
few arrays a closed-loop law takes (``ClosedLoopTurn.decide_batch``), not whole
:class:`~sail_core.observation.SailObservation` objects.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from sail_core import attitude

from . import switching
from .multibody import MultibodyModel
from .multibody_integrator import integrate, stacked_constants
from .multibody_state import MultibodyState, PatternBatch
from .plant import Step


def _panels(model: MultibodyModel) -> tuple:
    g = model.geometry
    return g.panel_count, g.panel_area_m2, g.radial_moment_m3


class DispersedBatch:
    """N :class:`~.multibody.MultibodyModel` sails stepped together.

    Parameters
    ----------
    models : the sails, one model each; they may differ in their inertias and film
        levels, and must share the rest (flywheel or not, the sun, the panels, the
        integration step), which the kernel takes once.
    """

    def __init__(self, models: Sequence[MultibodyModel]):
        models = list(models)
        if not models:
            raise ValueError("models: need at least one sail")
        first = models[0]
        for i, m in enumerate(models):
            if not isinstance(m, MultibodyModel):
                raise ValueError(f"models[{i}] must be a MultibodyModel, got {type(m).__name__}")
            same = (m.has_flywheel == first.has_flywheel
                    and np.array_equal(m.sun_direction_inertial, first.sun_direction_inertial)
                    and _panels(m) == _panels(first)
                    and m.params.integration_step_s == first.params.integration_step_s)
            if not same:
                raise ValueError(f"models[{i}] differs from models[0] in more than its "
                                 "inertias and film levels (flywheel, sun, panels or step)")
        self.models, self._first = models, first
        self.sun_direction_inertial = first.sun_direction_inertial
        self._constants = stacked_constants([m._kernel for m in models])
        self.reflectivity_high = np.array([m.params.reflectivity_high for m in models])
        self.reflectivity_low = np.array([m.params.reflectivity_low for m in models])
        self._inertia_spin = np.array([m._model.inertia_spin for m in models])
        self._inertia_flywheel = np.array([m._model.inertia_flywheel for m in models])

    def __len__(self) -> int:
        return len(self.models)

    def initial_state(self) -> MultibodyState:
        """Each sail's own :meth:`~.multibody.MultibodyModel.initial_state`, as one batch."""
        columns = np.array([m.initial_state()._components() for m in self.models]).T
        return MultibodyState._from_components(list(columns))

    def step(self, states: MultibodyState, patterns: PatternBatch, dt_s: float) -> Step:
        """Advance every sail by ``dt_s`` s with its pattern held (the patterns carry each
        sail's own levels); the switched areas, m^2, (N,), count a panel switched when it
        is held away from that sail's ``reflectivity_high`` (eq 21)."""
        pat = patterns._components()
        n, h = switching.substep_schedule(dt_s, self._first.params.integration_step_s)
        x, inside = integrate(states._components(), pat, None, n, h, self._first._model,
                              batch=True, constants=self._constants)
        geometry = self._first.geometry
        return Step(MultibodyState._from_components(x), switching.mean_switched_area_m2(
            inside, n, pat[2], pat[3], geometry.panel_count, geometry.panel_area_m2,
            self.reflectivity_high))

    @staticmethod
    def rotation(states: MultibodyState) -> np.ndarray:
        """N -> I rotation matrices, (N, 3, 3)."""
        return attitude.to_matrix(states.q_despun_to_inertial)

    @staticmethod
    def omega_despun_rad_s(states: MultibodyState) -> np.ndarray:
        """Angular velocity of N relative to I, in N, (N, 3), rad/s (z is 0)."""
        w = states.omega_despun_xy_rad_s
        return np.stack([w[:, 0], w[:, 1], np.zeros(len(w))], axis=1)

    def spin_momentum_n_m_s(self, states: MultibodyState) -> np.ndarray:
        """h = H . z_B, N*m*s, (N,): hub + film and flywheel along the spin axis
        (:meth:`~.multibody.MultibodyModel.momenta_despun`'s z components)."""
        spin = states.spin_rate_rad_s
        return (self._inertia_spin * spin
                + self._inertia_flywheel * (spin + states.flywheel_rate_rad_s))
