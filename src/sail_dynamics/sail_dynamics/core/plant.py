"""The interface every sail model implements, so that the plant node is model-agnostic.

A model is a step function with time passed in (it never reads a clock) and a few
read-outs of its state. :func:`.models.make_plant` builds one by name; the models are
:class:`.paper_models.PaperModel` (the paper without flywheel),
:class:`.paper_models.PaperFlywheelModel` (the paper with it) and
:class:`.multibody.MultibodyModel` (3-D). The plant node
(:mod:`sail_dynamics.nodes.plant_node`) is the adapter between a model and the graph.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable

from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern

from .film import FilmShape


class Step(NamedTuple):
    """What one step of a model gives.

    Attributes
    ----------
    state : the model's state at the end of the step.
    switched_area_m2 : float (or (N,) for a batch)
        Film area held away from ``reflectivity_high`` over the step, time-averaged,
        m^2: the area the torque model used, which draws the power of eq (21).
    """

    state: Any
    switched_area_m2: Any


@runtime_checkable
class Plant(Protocol):
    """A sail model as the plant node drives it.

    Attributes
    ----------
    name : str
        The model's name in :data:`.models.MODELS`.
    has_flywheel : bool
        Whether it carries the compensating flywheel.
    params : SailParameters
        The sail.
    """

    name: str
    has_flywheel: bool
    params: SailParameters

    def initial_state(self) -> Any:
        """The sail before a turn (sun angle theta0, spinning at omega_s, at rest)."""

    def step(self, state: Any, pattern: ReflectivityPattern, dt_s: float) -> Step:
        """Advance by ``dt_s`` (s, > 0) with ``pattern`` held."""

    def observe(self, state: Any, time_s: float, film_now: FilmShape) -> SailObservation:
        """The model-independent snapshot the plant publishes; ``film_now`` is the
        latest :meth:`film_shape` (costlier than the rest, so computed every few
        periods), whose edge values it carries."""

    def film_shape(self, state: Any, pattern: ReflectivityPattern
                   ) -> "tuple[object, FilmShape]":
        """``(cause, FilmShape)`` of :func:`.film.quasi_static_shape` for ``pattern``."""
