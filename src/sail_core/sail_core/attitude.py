"""Attitude: the one quaternion and rotation module of the project.

Quaternions are ``[x, y, z, w]`` (scalar last, as ROS ``geometry_msgs``). A quaternion
``q_a_to_b`` rotates frame a into frame b: a vector with components ``v_a`` in a has
components ``v_b = rotate(q_a_to_b, v_a)`` in b (the passive "a to b" convention of
REP 103 / tf2: ``q_body_to_inertial`` is the body's attitude). Products follow
Hamilton's rule, so ``q_a_to_c = multiply(q_b_to_c, q_a_to_b)``. The frames themselves
are defined in :mod:`sail_core.frames`.

Three levels, each written once:

- component kernels (``*_components``, :func:`despun_to_body_xy`, ...) take and return
  tuples of floats or of equal-shape numpy arrays, so the integrator's inner loop (one
  sail on floats, or N sails on arrays) runs them without building arrays;
- array functions (:func:`multiply`, :func:`rotate`, ...) validate their arguments and
  accept a leading batch shape: quaternions ``(..., 4)``, vectors ``(..., 3)``;
- rotation matrices (:func:`to_matrix`, :func:`from_matrix`, :func:`axis_angle_matrix`)
  with ``v_b = R @ v_a``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["as_quaternion", "multiply", "multiply_components", "multiply_z_components",
           "conjugate", "normalize", "rotate", "rotate_inverse",
           "rotate_inverse_components", "to_matrix", "from_matrix", "from_axis_angle",
           "axis_angle_matrix", "rotate_vector", "rotation_angle_rad", "angle_between",
           "rotation_between_rad",
           "angular_velocity_from_matrix_rate",
           "q_body_to_inertial", "despun_to_body_xy", "body_to_despun_xy"]


# --- Component kernels ---------------------------------------------------------------
def multiply_components(p, q) -> tuple:
    """Hamilton product ``p * q`` of two quaternions given as ``(x, y, z, w)`` tuples of
    floats or arrays: the rotation q followed by p."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz)


def multiply_z_components(p, qz, qw) -> tuple:
    """``p * (0, 0, qz, qw)``: :func:`multiply_components` with a rotation about z, the
    terms that are zero left out (the integrator composes one every drift)."""
    px, py, pz, pw = p
    return (px * qw + py * qz, py * qw - px * qz, pw * qz + pz * qw, pw * qw - pz * qz)


def rotate_inverse_components(q, v) -> tuple:
    """Components in a of the vector ``v`` = (x, y, z) given in b, for ``q_a_to_b`` =
    (x, y, z, w): ``R(q)^T v`` for a unit quaternion (floats or arrays)."""
    qx, qy, qz, qw = q
    vx, vy, vz = v
    return ((1.0 - 2.0 * (qy * qy + qz * qz)) * vx + 2.0 * (qx * qy + qz * qw) * vy
            + 2.0 * (qx * qz - qy * qw) * vz,
            2.0 * (qx * qy - qz * qw) * vx + (1.0 - 2.0 * (qx * qx + qz * qz)) * vy
            + 2.0 * (qy * qz + qx * qw) * vz,
            2.0 * (qx * qz + qy * qw) * vx + 2.0 * (qy * qz - qx * qw) * vy
            + (1.0 - 2.0 * (qx * qx + qy * qy)) * vz)


def despun_to_body_xy(x, y, spin_phase_rad, xp=math) -> tuple:
    """In-plane components in B of a vector with components (x, y) in N: B is N turned
    about z by the spin phase (rad). ``xp``: ``math`` for floats, ``numpy`` for arrays."""
    c, s = xp.cos(spin_phase_rad), xp.sin(spin_phase_rad)
    return c * x + s * y, -s * x + c * y


def body_to_despun_xy(x, y, spin_phase_rad, xp=math) -> tuple:
    """The inverse of :func:`despun_to_body_xy`: in-plane components in N of (x, y) in B."""
    c, s = xp.cos(spin_phase_rad), xp.sin(spin_phase_rad)
    return c * x - s * y, s * x + c * y


# --- Arrays ---------------------------------------------------------------------------
def as_quaternion(q, name: str = "q") -> np.ndarray:
    """``q`` as a float array of shape (..., 4), finite and of non-zero norm.

    Raises
    ------
    ValueError
        Naming ``name`` when ``q`` has the wrong last axis, is not finite or is zero.
    """
    if type(q) is np.ndarray and q.shape == (4,) and q.dtype == np.float64:
        # One quaternion (the controller's continuity check, every state): the checks
        # below on floats, the same errors.
        x, y, z, w = q.tolist()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)
                and math.isfinite(w)):
            raise ValueError(f"{name} must be finite")
        if x * x + y * y + z * z + w * w == 0.0:
            raise ValueError(f"{name} must have a non-zero norm")
        return q
    q = np.asarray(q, dtype=float)
    if q.ndim == 0 or q.shape[-1] != 4:
        raise ValueError(f"{name} must have shape (..., 4) [x, y, z, w], got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name} must be finite")
    if np.any(np.linalg.norm(q, axis=-1) == 0.0):
        raise ValueError(f"{name} must have a non-zero norm")
    return q


def _as_vector(v, name: str) -> np.ndarray:
    if type(v) is np.ndarray and v.shape == (3,) and v.dtype == np.float64:
        # One float vector, the closed loop's every call (~3 us less than the checks
        # below, which raise the same errors).
        if not (math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])):
            raise ValueError(f"{name} must be finite")
        return v
    v = np.asarray(v, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite")
    return v


def multiply(p, q) -> np.ndarray:
    """Hamilton product ``p * q``, shape (..., 4): the rotation q followed by p."""
    p = np.moveaxis(as_quaternion(p, "p"), -1, 0)
    q = np.moveaxis(as_quaternion(q, "q"), -1, 0)
    return np.stack(multiply_components(p, q), axis=-1)


def conjugate(q) -> np.ndarray:
    """The inverse rotation of a unit quaternion, shape (..., 4)."""
    q = as_quaternion(q)
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def rotation_between_rad(p, q) -> float:
    """Angle of the rotation that takes attitude ``p`` to attitude ``q`` (unit
    quaternions (4,) of one frame in another), rad in [0, pi]: ``2 atan2(|v|, |w|)`` of
    ``q * conj(p)``, accurate for small angles and blind to the sign of either."""
    q, p = as_quaternion(q, "q"), as_quaternion(p, "p")
    if q.shape == p.shape == (4,):
        # On floats: conjugate's products by -1 are exact negations, the product's
        # operations the same; ~20 us less a call.
        px, py, pz, pw = p.tolist()
        x, y, z, w = multiply_components(q.tolist(), (-px, -py, -pz, pw))
    else:
        x, y, z, w = multiply_components(q, conjugate(p))
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))


def normalize(q) -> np.ndarray:
    """``q`` scaled to unit norm, shape (..., 4)."""
    q = as_quaternion(q)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def to_matrix(q) -> np.ndarray:
    """Rotation matrix of shape (..., 3, 3) with ``v_b = R @ v_a`` for ``q_a_to_b``.

    ``q`` need not be of unit norm; it is normalised first.
    """
    if len(np.shape(q)) == 1 and len(q) == 4:
        return _matrix_of_one(q)
    x, y, z, w = np.moveaxis(normalize(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def _matrix_of_one(q) -> np.ndarray:
    """:func:`to_matrix` of one quaternion on floats, without the batch machinery, which
    costs ten times the arithmetic for a single (4,) quaternion (the controller builds
    one every period). The same operations on the same values: the same bits as the
    batch path (test_attitude checks it on 2e4 quaternions of any norm)."""
    x, y, z, w = (float(c) for c in q)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z) and math.isfinite(w)):
        raise ValueError("q must be finite")
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        raise ValueError("q must have a non-zero norm")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def rotate(q_a_to_b, v_a) -> np.ndarray:
    """Components in b of the vector with components ``v_a`` in a, shape (..., 3)."""
    v_a = _as_vector(v_a, "v_a")
    return np.einsum("...ij,...j->...i", to_matrix(as_quaternion(q_a_to_b, "q_a_to_b")), v_a)


def rotate_inverse(q_a_to_b, v_b) -> np.ndarray:
    """Components in a of the vector with components ``v_b`` in b, shape (..., 3)."""
    q = np.moveaxis(normalize(as_quaternion(q_a_to_b, "q_a_to_b")), -1, 0)
    v = np.moveaxis(_as_vector(v_b, "v_b"), -1, 0)
    return np.stack(np.broadcast_arrays(*rotate_inverse_components(q, v)), axis=-1)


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


def q_body_to_inertial(q_despun_to_inertial, spin_phase_rad) -> np.ndarray:
    """Attitude of the spinning body B in I, (4,) or (N, 4): N turned about z_N by the
    spin phase, ``q_despun_to_inertial * (0, 0, sin(phi/2), cos(phi/2))``."""
    q = np.moveaxis(as_quaternion(q_despun_to_inertial, "q_despun_to_inertial"), -1, 0)
    half = 0.5 * np.asarray(spin_phase_rad, dtype=float)
    return np.stack(multiply_z_components(q, np.sin(half), np.cos(half)), axis=-1)


def cross3(u, v) -> np.ndarray:
    """``u x v`` of two vectors of shape (3,), (3,): np.cross's products and differences,
    to the bit, without its ~20 us of array handling (the closed loop decides with it
    each period, and its rollout each period it predicts)."""
    u0, u1, u2 = u.tolist() if type(u) is np.ndarray else u      # floats: the same values
    v0, v1, v2 = v.tolist() if type(v) is np.ndarray else v
    return np.array([u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0])


def norm3(v) -> float:
    """``np.linalg.norm(v)`` of one float vector ``v`` (3,), to the bit (its sqrt of
    ``v.dot(v)``), without its ~3 us of argument handling."""
    return math.sqrt(v.dot(v))


def angle_between(u, v):
    """Angle between vectors ``u`` and ``v`` (..., 3), rad in [0, pi].

    Uses atan2(|u x v|, u . v), accurate for small and near-pi angles. One pair of
    vectors gives a float (BLAS dot and norm); a batch an array (row sums).
    """
    u = _as_vector(u, "u")
    v = _as_vector(v, "v")
    if u.ndim == 1 and v.ndim == 1:
        return math.atan2(norm3(cross3(u, v)), float(np.dot(u, v)))
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


# --- Rotation matrices and Rodrigues ---------------------------------------------------
def rotate_vector(axis, angle_rad: float, v) -> tuple:
    """``v`` rotated by ``angle_rad`` about the unit ``axis`` (Rodrigues), as a tuple of
    three floats; ``axis`` and ``v`` are sequences of three floats."""
    k0, k1, k2 = axis
    v0, v1, v2 = v
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    d = (1.0 - c) * (k0 * v0 + k1 * v1 + k2 * v2)
    return (c * v0 + s * (k1 * v2 - k2 * v1) + d * k0,
            c * v1 + s * (k2 * v0 - k0 * v2) + d * k1,
            c * v2 + s * (k0 * v1 - k1 * v0) + d * k2)


def axis_angle_matrix(axis, angle_rad: float) -> np.ndarray:
    """The matrix of :func:`rotate_vector`, shape (3, 3) (columns: rotated basis vectors)."""
    axis = axis.tolist() if type(axis) is np.ndarray else axis     # floats: the same values
    return np.array([rotate_vector(axis, angle_rad, e) for e in _BASIS]).T


_BASIS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def rotation_angle_rad(matrix) -> float:
    """The angle (rad, in [0, pi]) of the rotation ``matrix`` (3, 3): acos((tr - 1) / 2)."""
    return math.acos(min(1.0, max(-1.0, 0.5 * (float(np.trace(matrix)) - 1.0))))


def from_matrix(matrix) -> np.ndarray:
    """Unit quaternion ``[x, y, z, w]`` (w >= 0) of a rotation matrix, shape (4,).

    ``v_b = matrix @ v_a`` corresponds to ``q_a_to_b`` (Shepperd's method).
    """
    m = np.asarray(matrix, dtype=float)
    if m.shape != (3, 3):
        raise ValueError(f"matrix shape = {m.shape}: must be (3, 3)")
    tr = np.trace(m)
    cands = [tr, m[0, 0], m[1, 1], m[2, 2]]
    i = int(np.argmax(cands))
    if i == 0:
        w = 0.5 * math.sqrt(1.0 + tr)
        q = np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
                      (m[1, 0] - m[0, 1]) / (4 * w), w])
    else:
        j, k = (i % 3), ((i + 1) % 3)
        a = i - 1
        s = 2.0 * math.sqrt(1.0 + m[a, a] - m[j, j] - m[k, k])
        q = np.empty(4)
        q[a] = 0.25 * s
        q[j] = (m[j, a] + m[a, j]) / s
        q[k] = (m[k, a] + m[a, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    q /= np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q


def angular_velocity_from_matrix_rate(matrix, matrix_rate) -> np.ndarray:
    """Angular velocity of frame a relative to b, in a, shape (3,), from the rotation
    ``matrix`` (3, 3) with ``v_b = matrix @ v_a`` and its time derivative ``matrix_rate``
    (3, 3), per s: the vector of the skew matrix ``matrix^T @ matrix_rate`` (its
    antisymmetric part, so a ``matrix_rate`` from a finite difference gives no
    spurious symmetric error), rad/s."""
    skew = np.asarray(matrix).T @ np.asarray(matrix_rate)
    return 0.5 * np.array([skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0],
                           skew[1, 0] - skew[0, 1]])
