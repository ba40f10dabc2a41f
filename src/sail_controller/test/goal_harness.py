"""The goal supervisor's test harness: a fixed plant observation, a goal, and the
helpers both supervisor test files use (wall and simulated time advance one second per
control period)."""


import dataclasses
import math

import numpy as np

from sail_controller.core.goals import Goal, plan
from sail_controller.core.reorient_action import Strategy, Target
from sail_controller.supervision.goal_io import (
    GoalResult,
    SupervisorSettings,
)
from sail_controller.supervision.goal_supervisor import GoalSupervisor
from sail_core import attitude
from sail_core.observation import SailObservation, initial_observation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.plausibility import AttitudeContinuity

S = 1_000_000_000                    # ns per s
PARAMS = SailParameters()
SETTINGS = SupervisorSettings(control_period_s=1.0, feedback_every=2, energy_wait_s=5.0,
                              state_timeout_s=10.0)
TILTED = initial_observation(PARAMS, model="paper")
AT_SUN = SailObservation(0.0, np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3),
                         model="paper")
TO_SUN = Goal(Target.SPIN_AXIS, Strategy.CLOSED_LOOP, target_spin_axis=(0.0, 0.0, 1.0),
              sector_angle_rad=math.pi)
UNIFORM = ReflectivityPattern.uniform(PARAMS.reflectivity_high)
NAN = float("nan")


def decision_of(goal, obs=TILTED):
    """The law's decision on ``obs`` (the reference for what is commanded)."""
    return plan(goal, obs, PARAMS, SETTINGS.control_period_s).law.decide(obs)


def same(a: GoalResult, b: GoalResult) -> bool:
    """Field by field, NaN equal to NaN."""
    return all(x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
               for x, y in zip(dataclasses.astuple(a), dataclasses.astuple(b)))


def run_states(sup, first_s, last_s, obs=TILTED):
    """States at first_s .. last_s (whole seconds, wall time = simulated time)."""
    return [sup.on_state(t * S, obs, t * S) for t in range(first_s, last_s + 1)]


def supervisor(settings=SETTINGS, teleports: bool = False):
    """A supervisor that has heard the power monitor's announcement (its session "");
    ``teleports``: the test's states jump from TILTED to AT_SUN (0.1 rad) in one period,
    which no sail does, to end a goal at once: its continuity rule (tested in
    test_goal_trust.py) then allows any rotation (a floor of pi rad)."""
    sup = GoalSupervisor(PARAMS, settings)
    sup.on_books_session("")
    if teleports:
        sup.continuity = AttitudeContinuity(floor_rad=math.pi)
    return sup


def q_from_axis(z):
    """A quaternion [x, y, z, w] whose z axis is the unit vector z (shortest arc): the
    laws' tests' free bodies."""
    z = np.asarray(z, float) / np.linalg.norm(z)
    axis = np.cross([0.0, 0.0, 1.0], z)
    if np.linalg.norm(axis) < 1e-15:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return attitude.from_axis_angle(axis, math.atan2(np.linalg.norm(axis), z[2]))
