"""A goal's control law flown on a plant core in a plain loop, no ROS: lockstep, one
decision per control period, the energy booked by eq (21) as the power monitor does.
What the graph does with the same cores (test/test_graph_turns.py checks it), for the
optimal-reference table and the campaigns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sail_controller.core.goals import Goal, plan
from sail_controller.core.schedule import schedule_periods
from sail_core import attitude
from sail_core.pattern import ReflectivityPattern

MAX_TURN_S = 1.0e6
"""A law that has not finished after this long is stopped (done False), s."""


@dataclass(frozen=True)
class Flown:
    """The end of one flown goal, s, J, rad, rad/s."""

    done: bool
    time_s: float
    energy_j: float
    final_error_rad: float
    final_rate_rad_s: float
    sector_angle_rad: float


def starting_observation(plant):
    """The plant's observation of its initial state at t = 0, the film at its unpowered
    level: what the first period of :func:`fly_goal` sees, and plans on."""
    state = plant.initial_state()
    film = plant.film_shape(state, ReflectivityPattern.uniform(plant.params.reflectivity_high))
    return plant.observe(state, 0.0, film[1])


def fly_goal(plant, goal: Goal, control_period_s: float, arrive_tol_rad: float = 1e-3,
             rate_tol_rad_s: float = 1e-5, max_turn_s: float = MAX_TURN_S,
             controller_params=None, latency_periods: int = 0, sense=None,
             max_schedule_s: float = 0.0) -> Flown:
    """Fly ``goal`` on ``plant`` from its initial state until the law is done.

    ``controller_params`` is the controller's model of the sail (default: the plant's
    own); ``latency_periods`` delays each command by that many control periods (the
    film uniform until the first arrives); ``sense(obs) -> obs`` is what the controller
    sees of the truth (default: the truth); ``max_schedule_s`` > 0: a decision holds
    for the periods of its schedule (:func:`~sail_controller.core.schedule.
    schedule_periods`), as the graph's controller commands it. The final error and rate
    are the truth's."""
    params = plant.params
    model_params = params if controller_params is None else controller_params
    state, t, energy = plant.initial_state(), 0.0, 0.0
    safe = ReflectivityPattern.uniform(params.reflectivity_high)
    pending = [safe] * latency_periods
    law, sector = None, 0.0
    period_ns = round(control_period_s * 1e9)
    allowance_ns = round((goal.time_allowance_s if goal.time_allowance_s > 0.0
                          else max_turn_s) * 1e9)
    while True:
        film = plant.film_shape(state, safe)[1]
        obs = plant.observe(state, t, film)
        seen = obs if sense is None else sense(obs)
        if law is None:
            chosen = plan(goal, seen, model_params, control_period_s, arrive_tol_rad,
                          rate_tol_rad_s)
            law, sector = chosen.law, chosen.sector_angle_rad
        decision = law.decide(seen)
        if decision.done or t >= max_turn_s:
            target = getattr(law, "target_axis_inertial", None)
            error = decision.remaining_error_rad if target is None else \
                attitude.angle_between(obs.spin_axis, target)
            return Flown(bool(decision.done), t, energy, error,
                         float(np.linalg.norm(obs.omega_inertial_rad_s)), sector)
        periods = schedule_periods(law, seen, decision, period_ns, max_schedule_s,
                                   round(t * 1e9), allowance_ns)
        for _ in range(periods):
            pending.append(decision.pattern)
            state, area = plant.step(state, pending.pop(0), control_period_s)
            energy += params.switching_power_w_m2 * area * control_period_s
            t = round((t + control_period_s) * 1e9) * 1e-9
