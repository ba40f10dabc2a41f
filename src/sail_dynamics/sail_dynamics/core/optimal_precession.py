"""The optimal reference of a spinning sail without flywheel (the 3-D model): its axis
follows H, which the torque moves at dH/dt = M (a spin momentum h much larger than the
turn's), so it precesses at M / h at right angles to the torque and stops when the
torque does. The least time is the full sector steered along the great circle to the
target all the way; no coast can help. ROS-free, on the plant itself, as
:mod:`.optimal`'s references are (its flight, arrival and result)."""

from __future__ import annotations

import math

import numpy as np

from sail_core import attitude

from .optimal import MAX_TURN_S, PERIOD_S, ReferenceTurn, _Flight


def precession_turn(plant, target_axis_inertial, sector_angle_rad: float,
                    period_s: float = PERIOD_S, tolerances=None) -> ReferenceTurn:
    """A spinning sail's turn at full sector, the torque along the great circle's
    tangent towards the target each period (dH/dt = M moves the axis along M / h), until
    the axis is no nearer the target after a period than before. With ``tolerances``
    ``(rad, rad/s)``, its arrival within them too (the axis moves only while the torque
    acts, so it arrives on its way, not in a brake)."""
    flight = _Flight(plant, target_axis_inertial, sector_angle_rad, period_s)
    state, t, energy = flight.state0, 0.0, 0.0
    w_s = flight.params.switching_power_w_m2
    obs = plant.observe(state, t, flight.film)
    error = attitude.angle_between(obs.spin_axis, flight.target)
    h = float(np.dot(obs.momentum_total_n_m_s, obs.spin_axis))
    # (t s, |omega| rad/s, error rad, energy J) at each period's end, for the arrival.
    flight.approach = [(t, float(np.linalg.norm(obs.omega_inertial_rad_s)), error, energy)]
    while t < MAX_TURN_S:
        z = obs.spin_axis
        toward = flight.target - np.dot(flight.target, z) * z
        pattern = flight._pattern(obs, math.copysign(1.0, h) * toward)
        step_s = period_s
        state_new, area = plant.step(state, pattern, step_s)
        obs_new = plant.observe(state_new, t + step_s, flight.film)
        error_new = attitude.angle_between(obs_new.spin_axis, flight.target)
        if error_new >= error:
            break
        state, obs, error, t = state_new, obs_new, error_new, t + step_s
        energy += w_s * area * step_s
        flight.approach.append((t, float(np.linalg.norm(obs.omega_inertial_rad_s)), error,
                               energy))
    arrival = flight.arrival(*tolerances) if tolerances else (math.nan, math.nan)
    return ReferenceTurn(sector_angle_rad, t, 0.0, 0.0, energy, error, *arrival)
