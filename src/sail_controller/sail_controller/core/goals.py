"""Reorient goals and their planning: from a goal and the first observation to a law.

:func:`plan` checks the goal, resolves its target (the registry :data:`TARGETS`, one
resolver per :class:`~.reorient_action.Target`), chooses the sector angle
(:mod:`.sectors`) and builds the law of the goal's strategy (:data:`.laws.LAWS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, NamedTuple, Optional

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.registry import Registry
from sail_core.units import TWO_PI

from .geometry import flywheel_paper_turn_axis, paper_turn_axis
from .laws import LAWS, ControlLaw, LawRequest
from .profile import COS_FLOOR
from .reorient_action import ErrorCode, GoalError, Strategy, Target, choices_text
from .sectors import choose_sector_angle, planned_turn

SIDE_MIN_NORM = 1e-12
"""The spin axis counts as on the sun line when its part across it is below this."""

MIN_TURN_RAD = 1e-9
"""The sector choice plans a turn of at least this angle, rad."""

MIN_SECTOR_ANGLE_RAD = 1e-3
"""The narrowest sector a goal may name, rad: its torque is 1/3000 (paper model) to 1/2000
(3-D film) of the pi sector's (:func:`.model.torque_at_normal_n_m`); a narrower one only
makes turns that outlast the duration limit, and one of 1e-300 rad turns nothing."""

DEFAULT_MAX_DURATION_S = 86400.0
"""The longest a goal may run by default, simulated s (the controller's
``max_goal_duration_s``): one day, 5.7 times the longest scenario's turn (ikaros_like,
15 200 s)."""


@dataclass(frozen=True)
class Goal:
    """The fields of a Reorient goal in SI units. ``target_type`` and ``strategy`` are the
    message's integers (checked by :func:`plan`); ``time_allowance_s`` 0 = no limit."""

    target_type: int
    strategy: int
    target_sun_angle_rad: float = 0.0
    target_spin_axis: tuple = (0.0, 0.0, 1.0)
    target_turn_angle_rad: float = 0.0
    sector_angle_rad: float = 0.0
    time_allowance_s: float = 0.0
    energy_budget_j: float = 0.0


@dataclass(frozen=True)
class ResolvedTarget:
    """Where a goal takes z_B: the unit target in I, (3,), and, for a turn about the
    paper's OM, that axis in I (else None)."""

    axis_inertial: np.ndarray
    turn_axis_inertial: Optional[np.ndarray] = None


class Plan(NamedTuple):
    """The law that serves a goal, and the sector angle it uses, rad."""

    law: ControlLaw
    sector_angle_rad: float


TargetResolver = Callable[[Goal, SailObservation, SailParameters], ResolvedTarget]

TARGETS = Registry("target resolver")
"""The registry: the resolver of each kind of target."""


def register_target(target: Target):
    """Decorator: register the decorated resolver for goals of ``target``."""
    return TARGETS.register(Target(target))


def _invalid(message: str) -> GoalError:
    return GoalError(ErrorCode.INVALID_GOAL, message)


@register_target(Target.TURN_ANGLE)
def turn_angle_target(goal: Goal, start: SailObservation,
                      params: SailParameters) -> ResolvedTarget:
    """z_B turned by ``target_turn_angle_rad`` about the paper's OM (eq 9); on the paper's
    with-flywheel model, where the torque along OM turns the sail about its total
    momentum (eqs 25, 36-37), z_B turned by that angle about the axis the sail turns
    about with its hub at rest (:func:`.geometry.flywheel_paper_turn_axis`), with OM
    the axis of the torque."""
    if not 0.0 < goal.target_turn_angle_rad <= math.pi:
        raise _invalid(f"target_turn_angle_rad = {goal.target_turn_angle_rad!r}: must lie in "
                       "(0, pi] rad")
    turn_axis = paper_turn_axis(start, params)
    sweep_axis = flywheel_paper_turn_axis(start) \
        if start.model == "paper" and start.has_flywheel else turn_axis
    target = np.array(attitude.rotate_vector(sweep_axis, goal.target_turn_angle_rad,
                                             start.spin_axis))
    return ResolvedTarget(target, turn_axis)


@register_target(Target.SPIN_AXIS)
def spin_axis_target(goal: Goal, start: SailObservation,
                     params: SailParameters) -> ResolvedTarget:
    """z_B onto the direction ``target_spin_axis`` (I, any length)."""
    t = np.asarray(goal.target_spin_axis, dtype=float)
    t = t / max(np.max(np.abs(t)), 1e-300)    # scale first: (0, 0, 1e308) is a direction
    if np.linalg.norm(t) == 0.0:
        raise _invalid("target_spin_axis = (0, 0, 0): must be a non-zero direction")
    return ResolvedTarget(t / np.linalg.norm(t))


@register_target(Target.SUN_ANGLE)
def sun_angle_target(goal: Goal, start: SailObservation,
                     params: SailParameters) -> ResolvedTarget:
    """The nearest axis at the sun angle ``target_sun_angle_rad``: in the plane of the
    spin axis and the sun line (about OM if the spin axis is on the sun line)."""
    if not 0.0 <= goal.target_sun_angle_rad < math.pi / 2:
        raise _invalid(f"target_sun_angle_rad = {goal.target_sun_angle_rad!r}: must lie in "
                       "[0, pi/2) rad")
    z0, sun = start.spin_axis, start.sun_direction_inertial
    side = z0 - np.dot(z0, sun) * sun
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > SIDE_MIN_NORM else \
        paper_turn_axis(start, params)
    return ResolvedTarget(math.cos(goal.target_sun_angle_rad) * sun
                          + math.sin(goal.target_sun_angle_rad) * side)


def _check_fields(goal: Goal) -> "tuple[Target, Strategy]":
    if goal.target_type not in TARGETS:
        unset = " (unset: a zero-filled goal is none)" if goal.target_type == 0 else ""
        raise _invalid(f"target_type = {goal.target_type!r}{unset}: must be "
                       f"{choices_text(Target)}")
    for name in ("target_sun_angle_rad", "target_spin_axis", "target_turn_angle_rad",
                 "sector_angle_rad", "time_allowance_s", "energy_budget_j"):
        value = getattr(goal, name)
        if not np.all(np.isfinite(np.atleast_1d(np.asarray(value, dtype=float)))):
            raise _invalid(f"{name} = {value!r}: must be finite")
    if goal.strategy not in LAWS:
        raise _invalid(f"strategy = {goal.strategy!r}: must be {choices_text(Strategy)}")
    if not (goal.sector_angle_rad == 0.0
            or MIN_SECTOR_ANGLE_RAD <= goal.sector_angle_rad <= TWO_PI):
        raise _invalid(f"sector_angle_rad = {goal.sector_angle_rad!r}: must lie in "
                       f"[{MIN_SECTOR_ANGLE_RAD:g}, 2*pi] rad, or be 0 for automatic")
    if goal.time_allowance_s < 0.0:
        raise _invalid(f"time_allowance = {goal.time_allowance_s!r} s: must be >= 0 "
                       "(0 = no limit)")
    if goal.energy_budget_j < 0.0:
        raise _invalid(f"energy_budget_j = {goal.energy_budget_j!r} J: must be >= 0 "
                       "(0 = no limit)")
    if goal.strategy == Strategy.MINIMUM_ENERGY and goal.time_allowance_s <= 0.0:
        raise _invalid("time_allowance = 0: STRATEGY_MINIMUM_ENERGY needs the time "
                       "allowance it spends the least energy within (> 0 s)")
    if goal.strategy == Strategy.LEAST_TIME_IN_BUDGET and goal.energy_budget_j <= 0.0:
        raise _invalid("energy_budget_j = 0: STRATEGY_LEAST_TIME_IN_BUDGET needs the "
                       "energy budget it turns within (> 0 J)")
    return Target(goal.target_type), Strategy(goal.strategy)


def aim_of(goal: Goal) -> Strategy:
    """What the closed loop serves: the goal's strategy, or for CLOSED_LOOP the limit it
    names (an energy budget, else a time allowance, else none: minimum time). The
    paper's open loop picks an automatic sector as the least energy within the
    allowance (the smallest sector without one)."""
    if goal.strategy == Strategy.PAPER_OPEN_LOOP:
        return Strategy.MINIMUM_ENERGY
    if goal.strategy != Strategy.CLOSED_LOOP:
        return Strategy(goal.strategy)
    if goal.energy_budget_j > 0.0:
        return Strategy.LEAST_TIME_IN_BUDGET
    return Strategy.MINIMUM_ENERGY if goal.time_allowance_s > 0.0 else Strategy.MINIMUM_TIME


def check_reachable(start: SailObservation, target_axis_inertial, params: SailParameters,
                    arrive_tol_rad: float) -> None:
    """Raise INFEASIBLE if no sector can bring the spin axis from ``start`` onto the unit
    ``target_axis_inertial`` (I, (3,)) within ``arrive_tol_rad``:

    - a target at pi/2 from the sun line or beyond: the film is edge-on or lit from
      behind there, and eq (1)'s torque, which falls off as cos^n of the sun angle,
      vanishes (a law would push towards it for ever);
    - for the paper's model without flywheel, a target off the circle its spin axis
      sweeps about OM: eq (7) turns it about that axis only (a law would coast for ever
      at the closest point of the circle).
    """
    sun_angle_rad = attitude.angle_between(target_axis_inertial, start.sun_direction_inertial)
    if math.cos(sun_angle_rad) <= COS_FLOOR:
        raise GoalError(ErrorCode.INFEASIBLE, (
            f"the target is {sun_angle_rad:.4f} rad from the sun line: at pi/2 and beyond "
            "the film is edge-on or lit from behind and its torque (eq 1, cos^n of the sun "
            "angle) vanishes"))
    if start.model == "paper" and start.has_flywheel:
        n = flywheel_paper_turn_axis(start)
        z0 = start.spin_axis
        off_rad = abs(attitude.angle_between(target_axis_inertial, n) - 0.5 * math.pi)
        zp = target_axis_inertial - np.dot(target_axis_inertial, n) * n
        backwards = np.dot(np.cross(z0, zp), n) < 0.0
        if off_rad > arrive_tol_rad or backwards:
            raise GoalError(ErrorCode.INFEASIBLE, (
                f"the target is {off_rad:.4g} rad off the circle the spin axis can sweep"
                + (", and behind it" if backwards else "")
                + " (the paper's with-flywheel model turns its sail about -y_N with the "
                "hub at rest, eqs 25, 36-37, and only forwards, its rate L_sail / I_sail "
                f">= 0; arrive_tol_rad = {arrive_tol_rad!r} rad)"))
    if start.model == "paper" and not start.has_flywheel:
        om = paper_turn_axis(start, params)
        off_rad = abs(attitude.angle_between(target_axis_inertial, om)
                      - attitude.angle_between(start.spin_axis, om))
        if off_rad > arrive_tol_rad:
            raise GoalError(ErrorCode.INFEASIBLE, (
                f"the target is {off_rad:.4g} rad off the circle the spin axis can sweep "
                "(the paper's model without flywheel turns only about OM, eq 7; "
                f"arrive_tol_rad = {arrive_tol_rad!r} rad)"))


def plan(goal: Goal, start: SailObservation, params: SailParameters, control_period_s: float,
         arrive_tol_rad: float = 1e-3, rate_tol_rad_s: float = 1e-5,
         max_duration_s: float = DEFAULT_MAX_DURATION_S) -> Plan:
    """The law that serves ``goal`` from ``start``, and its sector angle.

    The closed loop's aim (:func:`aim_of`) picks the sector (``sector_angle_rad`` 0)
    and the cruise rate (:func:`.sectors.planned_turn`). A goal whose planned turn
    lasts longer than ``max_duration_s`` (simulated s) is refused before anything moves.

    Raises
    ------
    GoalError
        INVALID_GOAL (a field out of range, named with its value) or INFEASIBLE (no
        sector angle meets the time allowance or the energy budget, the target cannot be
        reached (:func:`check_reachable`), or the turn would outlast ``max_duration_s``).
    """
    target_type, strategy = _check_fields(goal)
    target = TARGETS[target_type](goal, start, params)
    turn_angle_rad = attitude.angle_between(start.spin_axis, target.axis_inertial)
    if turn_angle_rad >= MIN_TURN_RAD:
        check_reachable(start, target.axis_inertial, params, arrive_tol_rad)
    aim = aim_of(goal)
    allowance_s, budget_j = goal.time_allowance_s, goal.energy_budget_j
    if goal.sector_angle_rad > 0.0:
        choice = planned_turn(params, start, target.axis_inertial, goal.sector_angle_rad,
                              aim, allowance_s, budget_j)
    else:
        choice = None if turn_angle_rad < MIN_TURN_RAD else choose_sector_angle(
            params, start, target.axis_inertial, aim, allowance_s, budget_j)
        if choice is None and turn_angle_rad >= MIN_TURN_RAD:
            limits = " and ".join(
                [f"within the allowance of {allowance_s} s"] * (allowance_s > 0.0)
                + [f"within the energy budget of {budget_j} J"] * (budget_j > 0.0))
            raise GoalError(ErrorCode.INFEASIBLE, f"no sector angle up to 2*pi turns "
                            f"{turn_angle_rad:.4f} rad {limits}")
    if choice is not None and turn_angle_rad >= MIN_TURN_RAD \
            and not choice.estimated_time_s <= max_duration_s:
        raise GoalError(ErrorCode.INFEASIBLE, (
            f"the sector of {choice.sector_angle_rad:.4g} rad turns {turn_angle_rad:.4f} rad "
            f"in {choice.estimated_time_s:.4g} s, more than the longest a goal may run "
            f"(max_goal_duration_s = {max_duration_s!r} s)"))
    sector_rad = goal.sector_angle_rad if choice is None else choice.sector_angle_rad
    if sector_rad <= 0.0:
        sector_rad = math.pi
    cruise = math.inf if choice is None or choice.gyroscopic else choice.cruise_rate_rad_s
    law = LAWS[strategy](LawRequest(
        params, start, target.axis_inertial, turn_angle_rad, target.turn_axis_inertial,
        sector_rad, control_period_s, arrive_tol_rad, rate_tol_rad_s, aim, allowance_s,
        budget_j, cruise))
    return Plan(law, sector_rad)
