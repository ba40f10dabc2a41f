"""The sail models by name: :data:`MODELS` and :func:`make_plant`."""

from __future__ import annotations

from sail_core.params import SailParameters

from .paper_models import PaperFlywheelModel, PaperModel
from .plant import Plant

MODELS = ("paper", "multibody")


def make_plant(model: str, params: SailParameters, with_flywheel: bool = False) -> Plant:
    """The :class:`.plant.Plant` of ``model`` ("paper" or "multibody") for ``params``,
    with or without the compensating flywheel."""
    if model == "paper":
        return PaperFlywheelModel(params) if with_flywheel else PaperModel(params)
    if model == "multibody":
        from .multibody import MultibodyModel  # its kernel's numba: only when flown
        return MultibodyModel(params, with_flywheel=with_flywheel)
    raise ValueError(f"model = {model!r}: must be one of {', '.join(MODELS)}")
