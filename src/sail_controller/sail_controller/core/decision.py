"""What a law decides for one control period (:class:`Decision`), apart from the laws so
that every law's module can return one (:mod:`.laws`, :mod:`.tilt_law`)."""

from __future__ import annotations

from dataclasses import dataclass

from sail_core.pattern import ReflectivityPattern

from .reorient_action import Phase


@dataclass(frozen=True)
class Decision:
    """What a law decides for one control period.

    Attributes
    ----------
    pattern : the reflectivity pattern to hold, in N.
    phase : what the law is doing (``Reorient.Feedback.phase``).
    remaining_error_rad : angle still to go, rad, >= 0.
    done : the goal is reached; ``pattern`` is then the uniform film.
    """

    pattern: ReflectivityPattern
    phase: Phase
    remaining_error_rad: float
    done: bool = False
