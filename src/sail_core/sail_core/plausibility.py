"""Plausibility of the states a node is fed: an attitude continuous with the rates
reported beside it. ROS-free, so the bound is tested against analytic motions.

Kinematics: a frame turning at angular velocity omega(t) moves, between two instants
dt apart, by a rotation of angle at most the integral of |omega(t)| over dt (the rotation
angle is the geodesic distance on SO(3); a path is never shorter than it). Under one
control period's pattern the rate changes smoothly and little (solar-pressure torques:
|omega| of the paper model, eqs (7) and (34), is monotonic over a period), so
``max(|omega_1|, |omega_2|) * dt`` bounds the motion, with :data:`RATE_MARGIN` for the
rest (the multibody film's flexing, a rate that turns over inside the period) and
:data:`ANGLE_FLOOR_RAD` for rounding. A state that moved further was not made by the
dynamics: a forged one, or one from another simulation.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from . import attitude
from .refusals import Refused
from .units import NS_PER_S

RATE_MARGIN = 0.5
"""Relative margin on the larger reported rate. The worst real states of the scenarios'
turns (flown on the plant cores) moved 1.106 times it (``ikaros_like``: the multibody
model without flywheel, whose rate swings inside a period as the film flexes), 1.072
times (``table2_pi_4``, the paper's flywheel model), 1.000 elsewhere."""

ANGLE_FLOOR_RAD = 1e-6
"""Attitude change always allowed, rad: rounding of float64 quaternions and of the
rates (1e-6 rad is 1/300 of the arrival tolerances, 1e-3 rad, the goals use)."""


def attitude_step_bound_rad(omega_1_rad_s, omega_2_rad_s, dt_s: float,
                            rate_margin: float = RATE_MARGIN,
                            floor_rad: float = ANGLE_FLOOR_RAD) -> float:
    """The largest rotation (rad) an attitude reported with angular velocity
    ``omega_1_rad_s`` and, ``dt_s`` seconds later (>= 0), ``omega_2_rad_s`` (vectors (3,)
    in any one frame each, rad/s) can have made: ``(1 + rate_margin) * max(|omega_1|,
    |omega_2|) * dt_s + floor_rad`` (see the module docstring)."""
    rate = max(attitude.norm3(np.asarray(omega_1_rad_s, dtype=float)),
               attitude.norm3(np.asarray(omega_2_rad_s, dtype=float)))
    return (1.0 + rate_margin) * rate * dt_s + floor_rad


class AttitudeContinuity:
    """Refuses a state whose attitude moved more than its rates allow since the last
    state believed (:func:`attitude_step_bound_rad`).

    The reference is the last state passed; a refused state does not move it, so a
    forged state cannot pull the next real one off. It starts again (:meth:`reset`) at
    a new simulation (the plant's new session) and when time goes back (a restart).
    """

    def __init__(self, rate_margin: float = RATE_MARGIN, floor_rad: float = ANGLE_FLOOR_RAD):
        self.rate_margin, self.floor_rad = rate_margin, floor_rad
        self._last: Optional[tuple] = None   # (stamp ns, q, omega) of the last believed

    def reset(self) -> None:
        self._last = None

    def check(self, stamp_ns: int, q, omega_rad_s, frame: str = "N") -> None:
        """Believe the attitude ``q`` (4,) stamped ``stamp_ns`` with angular velocity
        ``omega_rad_s`` (3,), or raise :class:`Refused` (``implausible``)."""
        last = self._last
        if last is not None and stamp_ns >= last[0]:
            dt_s = (stamp_ns - last[0]) / NS_PER_S
            moved = attitude.rotation_between_rad(last[1], q)
            bound = attitude_step_bound_rad(last[2], omega_rad_s, dt_s, self.rate_margin,
                                            self.floor_rad)
            if moved > bound:
                raise Refused("implausible", (
                    f"the attitude moved {moved:.6g} rad in {dt_s:.9g} s, more than the "
                    f"rates allow ({bound:.6g} rad: |omega_{frame}| {np.linalg.norm(last[2]):.6g}"
                    f" then {np.linalg.norm(omega_rad_s):.6g} rad/s, margin "
                    f"{self.rate_margin:g}): not the dynamics"))
        self._last = (stamp_ns, np.array(q, dtype=float), np.array(omega_rad_s, dtype=float))
