"""The state of the 3-D model (:mod:`.multibody`) and the patterns of a batch of sails,
ROS-free.

One sail holds arrays of the shapes given; a batch of N sails has a leading axis N. The
integrator (:mod:`.multibody_integrator`) works on the state's 9 scalars
(:meth:`MultibodyState._components`), floats for one sail or (N,) arrays for N.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from sail_core import attitude
from sail_core.pattern import ReflectivityPattern

__all__ = ["MultibodyState", "PatternBatch"]


@dataclass(frozen=True)
class MultibodyState:
    """State of one sail (arrays of the shapes given) or of N sails (leading axis N).

    Attributes
    ----------
    q_despun_to_inertial : (4,) or (N, 4), unit quaternion [x, y, z, w] of N in I.
    omega_despun_xy_rad_s : (2,) or (N, 2), rate of N relative to I, x_N and y_N
        components, rad/s (its z component is 0 by definition of N). Equal to the
        transverse body rate expressed in N.
    spin_rate_rad_s : () or (N,), w_z: hub + film rate about z_B relative to I, which
        is also the rate of B relative to N, rad/s.
    spin_phase_rad : () or (N,), angle of x_B from x_N about z_N, rad (not wrapped).
    flywheel_rate_rad_s : () or (N,), flywheel rate about z_B relative to B, rad/s
        (0 without a flywheel).
    """

    q_despun_to_inertial: np.ndarray
    omega_despun_xy_rad_s: np.ndarray
    spin_rate_rad_s: np.ndarray
    spin_phase_rad: np.ndarray
    flywheel_rate_rad_s: np.ndarray

    def __post_init__(self):
        q = attitude.as_quaternion(self.q_despun_to_inertial, "q_despun_to_inertial")
        batch = q.shape[:-1]
        if len(batch) > 1:
            raise ValueError("q_despun_to_inertial must have shape (4,) or (N, 4), "
                             f"got {q.shape}")
        object.__setattr__(self, "q_despun_to_inertial", q)
        for name, shape in (("omega_despun_xy_rad_s", batch + (2,)),
                            ("spin_rate_rad_s", batch), ("spin_phase_rad", batch),
                            ("flywheel_rate_rad_s", batch)):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be finite")
            object.__setattr__(self, name, value)

    @property
    def batch_size(self) -> "int | None":
        """N for a batch state, None for one sail."""
        flat = self.__dict__.get("_flat")          # (9,) or (9, N): without making a field
        if flat is not None:
            return flat.shape[1] if flat.ndim == 2 else None
        return self.q_despun_to_inertial.shape[0] if self.q_despun_to_inertial.ndim == 2 else None

    def _components(self):
        """The 9 state scalars (floats or (N,) arrays) the integrator works on; for a
        state the integrator made, the (9,) or (9, N) array its fields are views of
        (floats for one sail)."""
        flat = self.__dict__.get("_flat")
        if flat is not None:
            return flat.tolist() if flat.ndim == 1 else flat
        q = self.q_despun_to_inertial
        w = self.omega_despun_xy_rad_s
        if q.ndim == 1:
            return (q.tolist() + w.tolist()
                    + [float(self.spin_rate_rad_s), float(self.spin_phase_rad),
                       float(self.flywheel_rate_rad_s)])
        return [q[:, 0], q[:, 1], q[:, 2], q[:, 3], w[:, 0], w[:, 1],
                self.spin_rate_rad_s, self.spin_phase_rad, self.flywheel_rate_rad_s]

    @classmethod
    def _from_components(cls, x) -> "MultibodyState":
        # On the stepping path: the integrator's output is finite when its input was,
        # so the checks (and the frozen dataclass's __setattr__) are skipped. The fields
        # are views of one array of the 9 components, (9,) for one sail, built in one
        # call, or (9, N), the integrator's own output, for N ((N, k) fields as
        # transposes: the next step reads each component contiguously).
        state = object.__new__(cls)
        fields = state.__dict__
        if isinstance(x, np.ndarray) and x.ndim == 2:
            flat = x
            fields["q_despun_to_inertial"] = flat[0:4].T
            fields["omega_despun_xy_rad_s"] = flat[4:6].T
        elif isinstance(x[0], np.ndarray):
            flat = np.array(x, dtype=float)
            fields["q_despun_to_inertial"] = flat[0:4].T
            fields["omega_despun_xy_rad_s"] = flat[4:6].T
        else:
            # One sail: its fields are made when first read (__getattr__); a state that
            # is only stepped again never makes them.
            fields["_flat"] = np.array(x, dtype=float)
            return state
        fields["spin_rate_rad_s"] = flat[6, ...]
        fields["spin_phase_rad"] = flat[7, ...]
        fields["flywheel_rate_rad_s"] = flat[8, ...]
        fields["_flat"] = flat
        return state

    def __getattr__(self, name):
        # Called only for an attribute the instance lacks: a field of a one-sail state
        # made by _from_components, a view of its components, kept once made.
        part = _FIELD_PARTS.get(name)
        flat = self.__dict__.get("_flat")
        if part is None or flat is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        value = flat[part]
        self.__dict__[name] = value
        return value


_FIELD_PARTS = {"q_despun_to_inertial": slice(0, 4), "omega_despun_xy_rad_s": slice(4, 6),
                "spin_rate_rad_s": (6, Ellipsis), "spin_phase_rad": (7, Ellipsis),
                "flywheel_rate_rad_s": (8, Ellipsis)}
"""Where each field of a one-sail state lies in its 9 components."""


@dataclass(frozen=True)
class PatternBatch:
    """Reflectivity patterns of N sails, as arrays of shape (N,) (fields as in
    :class:`~sail_core.pattern.ReflectivityPattern`)."""

    center_azimuth_rad: np.ndarray
    width_rad: np.ndarray
    reflectivity_inside: np.ndarray
    reflectivity_outside: np.ndarray

    @classmethod
    def from_patterns(cls, patterns: Sequence[ReflectivityPattern]) -> "PatternBatch":
        """Stack validated patterns."""
        for i, p in enumerate(patterns):
            if not isinstance(p, ReflectivityPattern):
                raise ValueError(f"patterns[{i}] must be a ReflectivityPattern, got {p!r}")
        return cls(*(np.array([getattr(p, f) for p in patterns], dtype=float)
                     for f in ("center_azimuth_rad", "width_rad",
                               "reflectivity_inside", "reflectivity_outside")))

    @classmethod
    def repeat(cls, pattern: ReflectivityPattern, n: int) -> "PatternBatch":
        """The same pattern for ``n`` sails."""
        return cls(*(np.full(n, float(getattr(pattern, f))) for f in (
            "center_azimuth_rad", "width_rad", "reflectivity_inside", "reflectivity_outside")))

    def _components(self):
        return (self.center_azimuth_rad, self.width_rad,
                self.reflectivity_inside, self.reflectivity_outside)
