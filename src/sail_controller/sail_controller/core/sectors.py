"""The turn a sector can make, and the automatic choice of the sector angle.

:func:`planned_turn` models a goal's turn for one sector angle from the controller's
model of the sail (:mod:`.model`: the torque at normal incidence and its fall-off with
the sun angle, the inertia, eq (21)'s power) and the profile of :mod:`.profile`: for a
free body (the paper's eq (7), or the 3-D sail with its flywheel) a rest-to-rest turn
that accelerates, coasts and brakes; for a spinning sail without flywheel, whose axis
precesses at M / h, a turn at full torque all the way. :func:`choose_sector_angle` picks
the sector that serves the goal's aim best.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sail_core.observation import SailObservation
from sail_core.optics import sector_switching_power_w
from sail_core.params import SailParameters
from sail_core.units import TWO_PI

from .model import SUN_EXPONENT, torque_at_normal_n_m, transverse_inertia_kg_m2
from .profile import TurnModel, precession_time_s
from .reorient_action import Strategy

SECTOR_CANDIDATES_RAD = tuple(TWO_PI * k / 16.0 for k in range(1, 17))
"""Sector angles the automatic choice considers: multiples of pi/8 up to 2 pi, rad."""

GYROSCOPIC_RATIO = 100.0
"""The sail counts as a gyroscope when its spin momentum along z exceeds this many times
the transverse momentum of the free-body turn's peak rate."""


@dataclass(frozen=True)
class SectorChoice:
    """One sector angle and the turn it plans for an aim (s, J; W)."""

    sector_angle_rad: float
    estimated_time_s: float
    estimated_energy_j: float
    power_w: float
    cruise_rate_rad_s: float
    gyroscopic: bool


def turn_model(params: SailParameters, start: SailObservation, target_axis_inertial,
               sector_angle_rad) -> TurnModel:
    """The free-body turn model of a sector (or of each of an array of them) from
    ``start`` to the target (rad/s^2 gain = torque at normal incidence over the
    transverse inertia, rate limit ``max_sail_rate_rad_s``)."""
    torque = np.array([torque_at_normal_n_m(params, float(lam), start.model)
                       for lam in np.ravel(sector_angle_rad)]).reshape(np.shape(sector_angle_rad))
    gain = torque / transverse_inertia_kg_m2(params, start.has_flywheel)
    return TurnModel.between(start.spin_axis, target_axis_inertial,
                             start.sun_direction_inertial, gain, SUN_EXPONENT[start.model],
                             params.max_sail_rate_rad_s)


def spin_momentum_n_m_s(obs: SailObservation) -> float:
    """h = H . z_B, N*m*s: 0 for the paper's model (eq (7) ignores the spin's stiffness)."""
    return 0.0 if obs.model == "paper" else float(np.dot(obs.momentum_total_n_m_s,
                                                         obs.spin_axis))


def planned_turn(params: SailParameters, start: SailObservation, target_axis_inertial,
                 sector_angle_rad: float, aim: Strategy, allowance_s: float = 0.0,
                 budget_j: float = 0.0) -> SectorChoice:
    """The turn the sector ``sector_angle_rad`` makes for ``aim`` (MINIMUM_TIME,
    MINIMUM_ENERGY within ``allowance_s``, LEAST_TIME_IN_BUDGET within ``budget_j``)."""
    return planned_turns(params, start, target_axis_inertial, (sector_angle_rad,), aim,
                         allowance_s, budget_j)[0]


def planned_turns(params: SailParameters, start: SailObservation, target_axis_inertial,
                  sector_angles_rad, aim: Strategy, allowance_s: float = 0.0,
                  budget_j: float = 0.0) -> "list[SectorChoice]":
    """:func:`planned_turn` of each of ``sector_angles_rad``, the profile's bisections
    run once over all of them (elementwise: each equals its own plan to the bit; 16
    sectors planned one by one took 3 s of a goal's first state)."""
    angles = [float(lam) for lam in sector_angles_rad]
    model = turn_model(params, start, target_axis_inertial, np.array(angles))
    powers = [sector_switching_power_w(params, lam) for lam in angles]
    inertia = transverse_inertia_kg_m2(params, start.has_flywheel)
    h = spin_momentum_n_m_s(start)
    fastest = model.minimum_time()
    if aim == Strategy.MINIMUM_ENERGY and allowance_s > 0.0:
        plan = model.within_time(allowance_s)
    elif aim == Strategy.LEAST_TIME_IN_BUDGET and budget_j > 0.0:
        plan = model.within_torque_time(budget_j / np.array(powers))
    else:
        plan = fastest
    choices = []
    for i, (lam, power_w) in enumerate(zip(angles, powers)):
        if abs(h) > GYROSCOPIC_RATIO * inertia * float(fastest.cruise_rate_rad_s[i]):
            speed = float(model.gain_rad_s2[i]) * inertia / abs(h)
            time_s = float(precession_time_s(model.start, speed, model.angle_rad))
            choices.append(SectorChoice(lam, time_s, power_w * time_s, power_w, speed, True))
        else:
            choices.append(SectorChoice(lam, float(plan.time_s[i]),
                                        power_w * float(plan.torque_time_s[i]), power_w,
                                        float(plan.cruise_rate_rad_s[i]), False))
    return choices


def choose_sector_angle(params: SailParameters, start: SailObservation, target_axis_inertial,
                        aim: Strategy, allowance_s: float = 0.0, budget_j: float = 0.0,
                        candidates=SECTOR_CANDIDATES_RAD) -> "SectorChoice | None":
    """The sector that serves ``aim`` best: the fastest for MINIMUM_TIME, the least
    energy within ``allowance_s`` for MINIMUM_ENERGY, the fastest within ``budget_j``
    for LEAST_TIME_IN_BUDGET (0 = no limit); None if no candidate meets the limit."""
    options = planned_turns(params, start, target_axis_inertial, candidates, aim,
                            allowance_s, budget_j)
    feasible = [o for o in options
                if (allowance_s <= 0.0 or o.estimated_time_s <= allowance_s)
                and (budget_j <= 0.0 or o.estimated_energy_j <= budget_j)]
    if not feasible:
        return None
    if aim == Strategy.MINIMUM_ENERGY:
        return min(feasible, key=lambda o: (o.estimated_energy_j, o.estimated_time_s))
    return min(feasible, key=lambda o: (o.estimated_time_s, o.estimated_energy_j))

