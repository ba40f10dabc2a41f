"""Quaternion utilities: [x, y, z, w] (scalar last, as ROS ``geometry_msgs``).

A quaternion ``q_a_to_b`` rotates frame a into frame b: a vector with components
``v_a`` in a has components ``v_b = rotate(q_a_to_b, v_a)`` in b (the passive
"a to b" convention of REP 103 / tf2: ``q_body_to_inertial`` is the body's attitude).
Products follow Hamilton's rule, so ``q_a_to_c = multiply(q_b_to_c, q_a_to_b)``.

Every function accepts a leading batch shape: quaternions ``(..., 4)``, vectors
``(..., 3)``; the batch shapes broadcast.
"""

from __future__ import annotations

import numpy as np

__all__ = ["as_quaternion", "multiply", "conjugate", "normalize", "rotate",
           "rotate_inverse", "to_matrix", "from_axis_angle", "angle_between"]


def as_quaternion(q, name: str = "q") -> np.ndarray:
    """``q`` as a float array of shape (..., 4), finite and of non-zero norm.

    Raises
    ------
    ValueError
        Naming ``name`` when ``q`` has the wrong last axis, is not finite or is zero.
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise ValueError(f"{name} must have shape (..., 4) [x, y, z, w], got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name} must be finite")
    if np.any(np.linalg.norm(q, axis=-1) == 0.0):
        raise ValueError(f"{name} must have a non-zero norm")
    return q


def _as_vector(v, name: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite")
    return v


def multiply(p, q) -> np.ndarray:
    """Hamilton product ``p * q``, shape (..., 4): the rotation q followed by p."""
    p = as_quaternion(p, "p")
    q = as_quaternion(q, "q")
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack([pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw,
                     pw * qw - px * qx - py * qy - pz * qz], axis=-1)


def conjugate(q) -> np.ndarray:
    """The inverse rotation of a unit quaternion, shape (..., 4)."""
    q = as_quaternion(q)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def normalize(q) -> np.ndarray:
    """``q`` scaled to unit norm, shape (..., 4)."""
    q = as_quaternion(q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def to_matrix(q) -> np.ndarray:
    """Rotation matrix of shape (..., 3, 3) with ``v_b = R @ v_a`` for ``q_a_to_b``.

    ``q`` need not be of unit norm; it is normalised first.
    """
    x, y, z, w = np.moveaxis(normalize(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def rotate(q_a_to_b, v_a) -> np.ndarray:
    """Components in b of the vector with components ``v_a`` in a, shape (..., 3)."""
    v_a = _as_vector(v_a, "v_a")
    return np.einsum("...ij,...j->...i", to_matrix(as_quaternion(q_a_to_b, "q_a_to_b")), v_a)


def rotate_inverse(q_a_to_b, v_b) -> np.ndarray:
    """Components in a of the vector with components ``v_b`` in b, shape (..., 3)."""
    v_b = _as_vector(v_b, "v_b")
    return np.einsum("...ji,...j->...i", to_matrix(as_quaternion(q_a_to_b, "q_a_to_b")), v_b)


def from_axis_angle(axis, angle_rad) -> np.ndarray:
    """Unit quaternion (..., 4) of a rotation by ``angle_rad`` about ``axis``.

    ``axis`` (..., 3) need not be of unit norm but must not be zero.
    """
    axis = _as_vector(axis, "axis")
    angle_rad = np.asarray(angle_rad, dtype=float)
    if not np.all(np.isfinite(angle_rad)):
        raise ValueError("angle_rad must be finite")
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError("axis must not be zero")
    half = 0.5 * angle_rad[..., None]
    return np.concatenate([np.sin(half) * axis / norm, np.cos(half)], axis=-1)


def angle_between(u, v) -> np.ndarray:
    """Angle between vectors ``u`` and ``v`` (..., 3), rad in [0, pi].

    Uses atan2(|u x v|, u . v), accurate for small and near-pi angles.
    """
    u = _as_vector(u, "u")
    v = _as_vector(v, "v")
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))
