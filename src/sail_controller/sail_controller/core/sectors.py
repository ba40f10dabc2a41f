"""The automatic choice of the sector angle: the least energy that meets a time allowance.

From the controller's model of the torque (eq 1) and the power (eq 21), for a
rest-to-rest bang-bang turn of a free body (eq 7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sail_core.optics import sector_switching_power_w
from sail_core.params import SailParameters
from sail_core.units import TWO_PI

from .model import sector_torque_n_m, transverse_inertia_kg_m2

SECTOR_CANDIDATES_RAD = tuple(TWO_PI * k / 16.0 for k in range(1, 17))
"""Sector angles the automatic choice considers: multiples of pi/8 up to 2 pi, rad."""

COS_SUN_FLOOR = 1e-6
"""cos(theta) is floored at this in the estimate, so that a turn through the sun's edge
is slow rather than impossible."""


@dataclass(frozen=True)
class SectorChoice:
    """One candidate sector angle and the turn it gives (s, J)."""

    sector_angle_rad: float
    estimated_time_s: float
    estimated_energy_j: float


def estimate_turn(params: SailParameters, sector_angle_rad: float, angle_rad: float,
                  has_flywheel: bool, cos_sun: float = 1.0) -> SectorChoice:
    """Time and energy of a rest-to-rest bang-bang turn by ``angle_rad`` of a free body
    (eq 7 with cos^3 theta frozen at ``cos_sun``): t = 2 sqrt(angle / a), the sector on
    all the time, energy = eq (21) power * t."""
    accel_rad_s2 = sector_torque_n_m(params, sector_angle_rad) \
        * max(cos_sun, COS_SUN_FLOOR) ** 3 / transverse_inertia_kg_m2(params, has_flywheel)
    time_s = 2.0 * math.sqrt(angle_rad / accel_rad_s2)
    return SectorChoice(sector_angle_rad, time_s,
                        sector_switching_power_w(params, sector_angle_rad) * time_s)


def choose_sector_angle(params: SailParameters, angle_rad: float, allowance_s: float,
                        has_flywheel: bool, cos_sun: float = 1.0,
                        candidates=SECTOR_CANDIDATES_RAD) -> "SectorChoice | None":
    """The least-energy sector angle whose estimated time meets ``allowance_s`` (0 = no
    limit); None if none does. Energy grows as sqrt(lambda) and time falls as
    1/sqrt(lambda), so this is the smallest sector that is fast enough."""
    options = [estimate_turn(params, lam, angle_rad, has_flywheel, cos_sun)
               for lam in candidates]
    feasible = [o for o in options if allowance_s <= 0.0 or o.estimated_time_s <= allowance_s]
    return min(feasible, key=lambda o: o.estimated_energy_j) if feasible else None
