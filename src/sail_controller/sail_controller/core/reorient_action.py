"""The constants of ``sail_msgs/action/Reorient`` as the core's enums.

The generated message is the source of truth; the core may not import it (it runs
without ROS), so it mirrors each group of constants as an :class:`~enum.IntEnum` whose
members carry the constant's name without its prefix. ``test_reorient_constants``
(message tier) checks that the two agree, both ways.

=============== =========================== ==========================================
enum            message constants           where
=============== =========================== ==========================================
:class:`Target`    ``Goal.TARGET_*``        the kind of target of a goal
:class:`Strategy`  ``Goal.STRATEGY_*``      the control law that serves it
:class:`Phase`     ``Feedback.PHASE_*``     what the law does in a control period
:class:`ErrorCode` ``Result.*``             how the goal ended
=============== =========================== ==========================================

Scenario files name targets and strategies in lower case (``turn_angle``,
``closed_loop``): :func:`scenario_name` gives that name.
"""

from __future__ import annotations

from enum import IntEnum


class Target(IntEnum):
    """What the goal asks for (``Reorient.Goal.TARGET_*``; 0, a zero-filled goal, is
    none of them)."""

    SUN_ANGLE = 1          # the angle between the sun line and z_B
    SPIN_AXIS = 2          # z_B onto a direction in I
    TURN_ANGLE = 3         # z_B turned by an angle about the paper's axis OM (eq 9)


class Strategy(IntEnum):
    """Which control law serves the goal (``Reorient.Goal.STRATEGY_*``)."""

    PAPER_OPEN_LOOP = 1    # the paper's profiles of Tables 1 and 2
    CLOSED_LOOP = 2        # arrives and stops: the aim below that the goal's limits name
    MINIMUM_TIME = 3       # arrives and stops as fast as the sector can
    MINIMUM_ENERGY = 4     # arrives and stops with the least energy within the allowance
    LEAST_TIME_IN_BUDGET = 5   # arrives and stops as fast as the energy budget allows


class Phase(IntEnum):
    """What the law does in one control period (``Reorient.Feedback.PHASE_*``)."""

    ACCELERATE = 1
    COAST = 2
    BRAKE = 3
    HOLD = 4
    CONTROL = 5
    FREE_TURN = 6


class ErrorCode(IntEnum):
    """How a goal ended (``Reorient.Result.*``)."""

    NONE = 0
    INVALID_GOAL = 1
    TIMEOUT = 2
    INFEASIBLE = 3
    CANCELLED = 4
    NO_STATE = 5
    ABORTED = 6
    NO_ENERGY = 7
    CONTESTED = 8


MESSAGE_PREFIX = {Target: "TARGET_", Strategy: "STRATEGY_", Phase: "PHASE_", ErrorCode: ""}
"""The prefix of each enum's constants in the message: ``Target.SUN_ANGLE`` is
``Reorient.Goal.TARGET_SUN_ANGLE``."""


def message_name(member: IntEnum) -> str:
    """The name of ``member``'s constant in ``sail_msgs/action/Reorient``."""
    return MESSAGE_PREFIX[type(member)] + member.name


def scenario_name(member: IntEnum) -> str:
    """The name scenario files use for ``member``: ``Target.TURN_ANGLE`` -> ``turn_angle``."""
    return member.name.lower()


def choices_text(enum_type) -> str:
    """``"A (0), B (1) or C (2)"`` with the message names, for error messages."""
    names = [f"{message_name(m)} ({m.value})" for m in enum_type]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " or " + names[-1]


class GoalError(ValueError):
    """A goal that cannot be served: ``code`` is :attr:`ErrorCode.INVALID_GOAL` or
    :attr:`ErrorCode.INFEASIBLE`, the message names the field and the value."""

    def __init__(self, code: ErrorCode, message: str):
        super().__init__(message)
        self.code = ErrorCode(code)
