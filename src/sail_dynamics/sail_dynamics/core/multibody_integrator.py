"""The integrator of the 3-D model (:mod:`.multibody`): the one place that integrates it.

Fixed-step, 4th order: the symmetric composition of Yoshida (Phys. Lett. A 150, 1990)
of a Strang splitting into (i) the exact torque-free flow, :func:`_drift`, and (ii) the
torque "kick", :func:`_kick` (q, phi frozen, so M is constant and the kick is exact).
The torque-free flow is closed form: w_xy turns in N at H_z / I_t, and
``q(t) = q(0) * rot(H_N / |H|, |H| t / I_t) * rot(z, -H_z t / I_t)`` (N rotates about the
fixed H at |H|/I_t and about its own z at -H_z/I_t). Without torque the step is exact,
so |H| and the kinetic energy are conserved to round-off over any time (an RK4 step
at 0.05 s would lose ~1e-8 of |w_xy| per step to the 2 rad/s nutation). The
quaternion is normalised after each step. Each step uses 4 torque evaluations, like RK4.

The pattern is mapped onto the panels once per substep, by :mod:`.switching` (the
phase and the schedule are its), and the inside panels are counted as they are mapped,
for the energy books.

The state is the 9 scalars of :meth:`.multibody_state.MultibodyState._components`.
The kernel is one sail on floats, compiled by numba (the component kernels of
:mod:`sail_core.attitude`, :mod:`.switching` and :func:`.srp.srp_moment` compiled as
they are); a batch of N sails is a compiled loop over it, so both run the same
operations (numba was chosen over restructured numpy: a sail's substep is some 300
floating-point operations on 9 numbers, which numpy can only do as ~150 array passes
with a temporary each; measured in docs/control.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude

from .jit import compiled, sin_cos
from .jit import compiled_parallel as _compiled_parallel
from .jit import parallel_range as _range
from .srp import Optics, srp_moment
from .switching import inside_panel_run, map_prepared, mapping_phase_rad, prepare_mapping

_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
_YOSHIDA_W0 = 1.0 - 2.0 * _YOSHIDA_W1
# (kick, drift) fractions of the step: K D K D K D K.
_KICK_0 = 0.5 * _YOSHIDA_W1
_KICK_1 = 0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1)
_DRIFT_0 = _YOSHIDA_W1
_DRIFT_1 = _YOSHIDA_W0
SMALL_HALF_ANGLE_RAD = 1e-4
"""Below this half rotation angle, sin(x)/x is taken by its series (error < x^4/120)."""
_multiply = compiled(attitude.multiply_components)
_multiply_z = compiled(attitude.multiply_z_components)
_rotate_inverse = compiled(attitude.rotate_inverse_components)


@dataclass(frozen=True)
class IntegratorConstants:
    """Constants the integrator needs, unpacked once from the parameters."""

    inertia_transverse: float    # I_t of the whole spacecraft, kg*m^2
    inertia_spin: float          # I_s of hub + film, kg*m^2
    inertia_flywheel: float      # J_w, kg*m^2, 0 without a flywheel
    flywheel_flag: float         # 1.0 with a flywheel, else 0.0
    sun: tuple                   # unit vector to the sun in I
    optics: "Optics | None"      # None: SRP off
    panel_count: int
    radial_moment_m3: float

    def kernel_constants(self) -> tuple:
        """The constants as the kernel takes them: 1 / I_t, I_s, J_w, the flywheel flag,
        the sun, SRP on, the optics' four numbers, the panel count, the radial moment,
        1 / I_s (reciprocals: the kernel multiplies where a division costs ten times
        as much)."""
        optics = (0.0, 0.0, 0.0, 0.0) if self.optics is None else self.optics.constants()
        return (1.0 / float(self.inertia_transverse), float(self.inertia_spin),
                float(self.inertia_flywheel), float(self.flywheel_flag),
                tuple(float(v) for v in self.sun), self.optics is not None,
                tuple(float(v) for v in optics), int(self.panel_count),
                float(self.radial_moment_m3), 1.0 / float(self.inertia_spin))


@compiled(fast=True)
def _drift(x, h, c):
    """Exact torque-free flow over ``h`` s (see the module docstring)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    p = (c[1] * wz + c[2] * (wz + nu)) * c[0]
    rate = math.sqrt(wx * wx + wy * wy + p * p)           # |H| / I_t
    half = 0.5 * h * rate
    sin_half, cos_half = sin_cos(half)
    if abs(half) < SMALL_HALF_ANGLE_RAD:
        s = 0.5 * h * (1.0 - half * half / 6.0)
    else:
        s = sin_half / rate
    sin_z, bw = sin_cos(0.5 * p * h)
    bz = -sin_z
    # step = rot(H_N, |H| h / I_t) * rot(z, -p h)
    step = _multiply_z((wx * s, wy * s, p * s, cos_half), bz, bw)
    # w_xy turns by -p h about z_N: cos and sin of the angle from its half-angle quaternion.
    cos_ph, sin_ph = bw * bw - bz * bz, -2.0 * bz * bw
    q = _multiply((qx, qy, qz, qw), step)
    return (q[0], q[1], q[2], q[3], cos_ph * wx - sin_ph * wy, sin_ph * wx + cos_ph * wy,
            wz, phi + wz * h, nu)


@compiled(fast=True)
def _kick(x, h, c, mx0, my0, phi0, external, has_external):
    """Exact flow of the torque alone over ``h`` s (q and phi frozen)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    tx = ty = tz = 0.0
    if c[5]:
        ux, uy, uz = _rotate_inverse((qx, qy, qz, qw), c[4])
        # The panel states were mapped for phase phi0 and turn with the film.
        sn, cs = sin_cos(phi - phi0)
        mx, my = cs * mx0 - sn * my0, sn * mx0 + cs * my0
        o = c[6]
        tx, ty, tz = srp_moment(o[0], o[1], o[2], o[3], ux, uy, uz, mx, my)
    if has_external:
        ex, ey, ez = _rotate_inverse((qx, qy, qz, qw), external)
        tx, ty, tz = tx + ex, ty + ey, tz + ez
    k = h * c[0]
    dwz = h * tz * c[9]
    return (qx, qy, qz, qw, wx + k * tx, wy + k * ty, wz + dwz, phi, nu - c[3] * dwz)


@compiled
def _integrate_one(x, pattern, external, has_external, n_steps, h, c):
    """``n_steps`` Yoshida steps of one sail: ``(x, inside_count_sum)``."""
    inside_count_sum = 0.0
    center, width, r_in, r_out = pattern
    prepared = prepare_mapping(center, width, r_in, r_out, c[7], c[8])
    for _ in range(n_steps):
        phi0 = mapping_phase_rad(x[7], x[6], h)
        mx0 = my0 = 0.0
        if c[5]:
            mx0, my0, count = map_prepared(prepared, center, width, phi0, c[7])
        else:
            count = inside_panel_run(center, width, phi0, c[7])[1]
        inside_count_sum += count
        x = _kick(x, _KICK_0 * h, c, mx0, my0, phi0, external, has_external)
        x = _drift(x, _DRIFT_0 * h, c)
        x = _kick(x, _KICK_1 * h, c, mx0, my0, phi0, external, has_external)
        x = _drift(x, _DRIFT_1 * h, c)
        x = _kick(x, _KICK_1 * h, c, mx0, my0, phi0, external, has_external)
        x = _drift(x, _DRIFT_0 * h, c)
        x = _kick(x, _KICK_0 * h, c, mx0, my0, phi0, external, has_external)
        qx, qy, qz, qw = x[0], x[1], x[2], x[3]
        inv = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        x = (qx * inv, qy * inv, qz * inv, qw * inv, x[4], x[5], x[6], x[7], x[8])
    return x, inside_count_sum


def _integrate_columns(states, patterns, externals, has_external, n_steps, h, flat, out,
                    counts):
    """:func:`_integrate_one` for every column of ``states`` (9, N) with ``patterns``
    (4, N) and ``externals`` (3, N), into ``out`` (9, N) and ``counts`` (N,); the
    constants of sail i are column i of ``flat`` (15, N), the floats of
    :func:`_flat_constants` (numba's parallel loops take no nested tuples; one sail's
    constants for all are a broadcast view, stride 0)."""
    for i in _range(states.shape[1]):
        f = flat[:, i]
        c = ((f[0], f[1], f[2], f[3], (f[4], f[5], f[6]),
              f[7] > 0.0, (f[8], f[9], f[10], f[11]), int(f[12]),
              f[13], f[14]))
        x = (states[0, i], states[1, i], states[2, i], states[3, i], states[4, i],
             states[5, i], states[6, i], states[7, i], states[8, i])
        x, count = _integrate_one(
            x, (patterns[0, i], patterns[1, i], patterns[2, i], patterns[3, i]),
            (externals[0, i], externals[1, i], externals[2, i]), has_external, n_steps, h, c)
        for k in range(9):
            out[k, i] = x[k]
        counts[i] = count


_integrate_many = compiled(_integrate_columns)
_integrate_many_parallel = _compiled_parallel(_integrate_columns)
PARALLEL_MIN_SAILS = 512
"""Batches of at least this many sails are spread over the cores (a smaller one costs
less than waking the threads)."""


def _flat_constants(c: tuple) -> np.ndarray:
    """The kernel constants as one float array (see :func:`_integrate_many`)."""
    return np.array([c[0], c[1], c[2], c[3], *c[4], float(c[5]), *c[6], float(c[7]), c[8],
                     c[9]])


def stacked_constants(constants) -> np.ndarray:
    """The kernel constants of N sails (a sequence of ``kernel_constants()`` tuples) as
    the (15, N) array :func:`integrate` takes for a batch of sails that differ (a
    dispersed campaign: each sail's inertias)."""
    return np.ascontiguousarray(np.stack([_flat_constants(c) for c in constants], axis=1))


def integrate(x, pattern, external, n_steps: int, h: float, m: IntegratorConstants,
              batch: bool = False, constants: "tuple | None" = None):
    """``n_steps`` Yoshida steps of ``h`` s from the 9 scalars ``x`` (floats for one
    sail; for ``batch``, (N,) arrays, or a (9, N) array).

    ``pattern`` is ``(center_azimuth_rad, width_rad, reflectivity_inside,
    reflectivity_outside)`` (floats, or for a batch (N,) arrays or floats), mapped at
    the start of each step for :func:`.switching.mapping_phase_rad`; ``external`` is a
    torque fixed in I, N*m, (3,) floats or for a batch three (N,) arrays, or None.
    ``constants`` is ``m.kernel_constants()``, if the caller keeps it; for a batch it
    may also be the (15, N) array of :func:`stacked_constants`, one sail's constants per
    column (``m`` is then not used). Returns ``(x,
    inside_count_sum)``: the end state (a tuple of 9 floats, or a (9, N) array) and the
    sum over the steps of the panels mapped to the inside level.
    """
    c = m.kernel_constants() if constants is None else constants
    if not batch:
        ext = (0.0, 0.0, 0.0) if external is None else tuple(external)
        return _integrate_one(tuple(x), tuple(float(v) for v in pattern), ext,
                              external is not None, n_steps, h, c)
    states = np.ascontiguousarray(x, dtype=float)
    n = states.shape[1]
    patterns = np.empty((4, n))
    patterns[:] = np.asarray(pattern, dtype=float).reshape(4, -1)
    externals = np.zeros((3, n))
    if external is not None:
        externals[:] = np.asarray(external, dtype=float).reshape(3, -1)
    out, counts = np.empty((9, n)), np.empty(n)
    if isinstance(c, np.ndarray):
        if c.shape != (15, n):
            raise ValueError(f"constants of shape {c.shape}: need (15, {n}), one column per "
                             "sail (stacked_constants)")
        flat = c
    else:
        flat = np.broadcast_to(_flat_constants(c)[:, None], (15, n))
    loop = _integrate_many_parallel if n >= PARALLEL_MIN_SAILS else _integrate_many
    loop(states, patterns, externals, external is not None, n_steps, h, flat, out, counts)
    return out, counts
