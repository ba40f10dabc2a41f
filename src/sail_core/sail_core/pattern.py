"""The reflectivity pattern: a sector of the film given in the despun frame N.

A :class:`ReflectivityPattern` is what the controller commands and what the plant maps
onto the spinning film (frames: :mod:`sail_core.frames`). Azimuths are measured in the
film plane from x_N towards y_N.

Sign convention
---------------
With the sun on the +z side, solar pressure pushes each film element along -z.
A sector centred at azimuth ``psi_c`` whose pressure is *lower* than the rest
therefore produces a torque along the in-plane direction at azimuth
``psi_c - pi/2``. :func:`sector_center_for_torque_azimuth` inverts that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ReflectivityPattern:
    """One commanded reflectivity pattern, fixed in the despun frame N.

    Attributes
    ----------
    center_azimuth_rad : float
        Azimuth of the sector's centre in N, rad, any finite value (taken mod 2 pi).
    width_rad : float
        Total sector angle lambda, rad, in [0, 2 pi]. 0 means no sector.
    reflectivity_inside : float
        Reflectivity of the film inside the sector, in [0, 1].
    reflectivity_outside : float
        Reflectivity of the rest of the film, in [0, 1].
    """

    center_azimuth_rad: float
    width_rad: float
    reflectivity_inside: float
    reflectivity_outside: float

    def __post_init__(self):
        for name in ("center_azimuth_rad", "width_rad",
                     "reflectivity_inside", "reflectivity_outside"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"ReflectivityPattern.{name} = {value!r}: must be a finite number")
        if not 0.0 <= self.width_rad <= 2.0 * math.pi:
            raise ValueError(f"ReflectivityPattern.width_rad = {self.width_rad!r}: "
                             "must lie in [0, 2*pi] rad")
        for name in ("reflectivity_inside", "reflectivity_outside"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"ReflectivityPattern.{name} = {getattr(self, name)!r}: "
                                 "must lie in [0, 1]")

    @classmethod
    def uniform(cls, reflectivity: float) -> "ReflectivityPattern":
        """The safe pattern: the whole film at one reflectivity, no control torque."""
        return cls(0.0, 0.0, reflectivity, reflectivity)

    @property
    def is_uniform(self) -> bool:
        """True when the pattern can produce no control torque."""
        return self.width_rad == 0.0 or self.reflectivity_inside == self.reflectivity_outside


def sector_center_for_torque_azimuth(torque_azimuth_rad: float) -> float:
    """Centre azimuth (rad, in N) of a *low*-reflectivity sector whose torque points
    along the in-plane direction at ``torque_azimuth_rad``. See the module docstring."""
    return math.remainder(torque_azimuth_rad + math.pi / 2.0, 2.0 * math.pi)
