"""The integrator of the 3-D model (:mod:`.multibody`): the one place that integrates it.

This file is long because a substep's arithmetic is written once, as stage functions
that the one-sail kernel and the vectorised batch kernel both call: split in two files,
the two paths could drift apart, and their being bit for bit equal is this file's
contract (src/sail_dynamics/test/test_integrator_kernel.py).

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
The kernel is compiled by numba without fast-math (the component kernels of
:mod:`sail_core.attitude`, :mod:`.switching` and :func:`.srp.srp_moment` compiled as
they are). One sail runs :func:`_integrate_one`, on floats. A batch of N sails runs in
blocks of :data:`BLOCK_SAILS`, each step of a block as three loops over its sails that
LLVM vectorizes (4 sails per AVX2 instruction): the loops take every sine and cosine
by its series, and a sail whose angles left the series' range is stepped again by
:func:`_integrate_one`. Without fast-math every operation is IEEE, in source order,
in either, so a sail of a batch comes out bit for bit as the same sail stepped alone
(numba was chosen over restructured numpy: a sail's substep is some 300
floating-point operations on 9 numbers, which numpy can only do as ~150 array passes
with a temporary each; measured in docs/control.md; docs/performance.md, "The batch
core", has the figures of this kernel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude

from .jit import compiled, element, in_series_range, sin_cos_or_series
from .jit import compiled_parallel as _compiled_parallel
from .jit import parallel_range as _range
from .srp import Optics, srp_moment
from .switching import inside_panel_run, map_prepared_or_series, mapping_phase_rad, prepare_mapping

_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
_YOSHIDA_W0 = 1.0 - 2.0 * _YOSHIDA_W1
# (kick, drift) fractions of the step: K D K D K D K.
_KICK_0 = 0.5 * _YOSHIDA_W1
_KICK_1 = 0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1)
_DRIFT_0 = _YOSHIDA_W1
_DRIFT_1 = _YOSHIDA_W0
SMALL_HALF_ANGLE_RAD = 1e-4
"""Below this half rotation angle, sin(x)/x is taken by its series (error < x^4/120)."""
_multiply = compiled(attitude.multiply_components, inline=True)
_multiply_z = compiled(attitude.multiply_z_components, inline=True)
_rotate_inverse = compiled(attitude.rotate_inverse_components, inline=True)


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


@compiled(inline=True)
def _drift(x, h, c, exact):
    """Exact torque-free flow over ``h`` s (see the module docstring); and whether its
    two angles are in :func:`.jit.in_series_range` (without ``exact`` the numbers are
    those of ``exact`` only then)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    p = (c[1] * wz + c[2] * (wz + nu)) * c[0]
    rate = math.sqrt(wx * wx + wy * wy + p * p)           # |H| / I_t
    half = 0.5 * h * rate
    sin_half, cos_half = sin_cos_or_series(half, exact)
    if abs(half) < SMALL_HALF_ANGLE_RAD:
        s = 0.5 * h * (1.0 - half * half / 6.0)
    else:
        s = sin_half / rate
    turn = 0.5 * p * h
    sin_z, bw = sin_cos_or_series(turn, exact)
    bz = -sin_z
    # step = rot(H_N, |H| h / I_t) * rot(z, -p h)
    step = _multiply_z((wx * s, wy * s, p * s, cos_half), bz, bw)
    # w_xy turns by -p h about z_N: cos and sin of the angle from its half-angle quaternion.
    cos_ph, sin_ph = bw * bw - bz * bz, -2.0 * bz * bw
    q = _multiply((qx, qy, qz, qw), step)
    return ((q[0], q[1], q[2], q[3], cos_ph * wx - sin_ph * wy, sin_ph * wx + cos_ph * wy,
             wz, phi + wz * h, nu),
            in_series_range(half) & in_series_range(turn))


@compiled(inline=True)
def _kick(x, h, c, mx0, my0, phi0, external, has_external, srp, exact):
    """Exact flow of the torque alone over ``h`` s (q and phi frozen); and whether its
    angle is in :func:`.jit.in_series_range` (see :func:`_drift`). ``srp`` is ``c[5]``
    (a constant where the caller knows it)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    tx = ty = tz = 0.0
    in_range = True
    if srp:
        ux, uy, uz = _rotate_inverse((qx, qy, qz, qw), c[4])
        # The panel states were mapped for phase phi0 and turn with the film.
        sn, cs = sin_cos_or_series(phi - phi0, exact)
        in_range = in_series_range(phi - phi0)
        mx, my = cs * mx0 - sn * my0, sn * mx0 + cs * my0
        o = c[6]
        tx, ty, tz = srp_moment(o[0], o[1], o[2], o[3], ux, uy, uz, mx, my)
    if has_external:
        ex, ey, ez = _rotate_inverse((qx, qy, qz, qw), external)
        tx, ty, tz = tx + ex, ty + ey, tz + ez
    k = h * c[0]
    dwz = h * tz * c[9]
    return (qx, qy, qz, qw, wx + k * tx, wy + k * ty, wz + dwz, phi, nu - c[3] * dwz), in_range


# One Yoshida step, K D K D K D K then the quaternion's normalisation, in three parts:
# the mapping, the first five stages and the last two. The batch runs each part as one
# loop over a block of sails (a loop of the whole step is too large for LLVM to
# vectorize); one sail runs them in turn.

@compiled(inline=True)
def _map(x, prepared, center, width, h, c, srp, exact):
    """The pattern mapped for the step: ``(mx0, my0, phi0, inside_count, in_range)``."""
    phi0 = mapping_phase_rad(x[7], x[6], h)
    mx0 = my0 = 0.0
    in_range = True
    if srp:
        mx0, my0, count, in_range = map_prepared_or_series(prepared, center, width, phi0,
                                                           c[7], exact)
    else:
        count = inside_panel_run(center, width, phi0, c[7])[1]
    return mx0, my0, phi0, count, in_range


@compiled(inline=True)
def _first_stages(x, h, c, mx0, my0, phi0, external, has_external, srp, exact):
    """K D K D K of the step: ``(x, in_range)``."""
    x, r0 = _kick(x, _KICK_0 * h, c, mx0, my0, phi0, external, has_external, srp, exact)
    x, r1 = _drift(x, _DRIFT_0 * h, c, exact)
    x, r2 = _kick(x, _KICK_1 * h, c, mx0, my0, phi0, external, has_external, srp, exact)
    x, r3 = _drift(x, _DRIFT_1 * h, c, exact)
    x, r4 = _kick(x, _KICK_1 * h, c, mx0, my0, phi0, external, has_external, srp, exact)
    return x, r0 & r1 & r2 & r3 & r4


@compiled(inline=True)
def _last_stages(x, h, c, mx0, my0, phi0, external, has_external, srp, exact):
    """D K of the step and the normalisation of q: ``(x, in_range)``."""
    x, r0 = _drift(x, _DRIFT_0 * h, c, exact)
    x, r1 = _kick(x, _KICK_0 * h, c, mx0, my0, phi0, external, has_external, srp, exact)
    qx, qy, qz, qw = x[0], x[1], x[2], x[3]
    inv = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    return (qx * inv, qy * inv, qz * inv, qw * inv, x[4], x[5], x[6], x[7], x[8]), r0 & r1


@compiled
def _integrate_one(x, pattern, external, has_external, n_steps, h, c):
    """``n_steps`` Yoshida steps of one sail: ``(x, inside_count_sum)``."""
    inside_count_sum = 0.0
    center, width, r_in, r_out = pattern
    prepared = prepare_mapping(center, width, r_in, r_out, c[7], c[8])
    for _ in range(n_steps):
        mx0, my0, phi0, count, _r = _map(x, prepared, center, width, h, c, c[5], True)
        inside_count_sum += count
        x, _r = _first_stages(x, h, c, mx0, my0, phi0, external, has_external, c[5], True)
        x, _r = _last_stages(x, h, c, mx0, my0, phi0, external, has_external, c[5], True)
    return x, inside_count_sum


@compiled(inline=True)
def _constants(flat, row, i):
    """Sail i's kernel constants from the 15 floats of :func:`_flat_constants`: rows
    ``row:row + 15`` of column i of ``flat``, or ``flat`` (15,) itself (``row``, ``i``
    unused: the constants of every sail)."""
    def f(k):
        return element(flat, row + k, i)
    return ((f(0), f(1), f(2), f(3), (f(4), f(5), f(6)),
             f(7) > 0.0, (f(8), f(9), f(10), f(11)), int(f(12)),
             f(13), f(14)))


@compiled(inline=True)
def _load(states, i):
    return (states[0, i], states[1, i], states[2, i], states[3, i], states[4, i],
            states[5, i], states[6, i], states[7, i], states[8, i])


@compiled(inline=True)
def _store(states, i, x):
    states[0, i], states[1, i], states[2, i], states[3, i] = x[0], x[1], x[2], x[3]
    states[4, i], states[5, i], states[6, i], states[7, i] = x[4], x[5], x[6], x[7]
    states[8, i] = x[8]


BLOCK_SAILS = 128
"""Sails a batch steps together through one step's three loops (their workspace,
26 kB, stays in the L1 cache from loop to loop)."""

# A block's workspace: one array (26, n), column j for sail lo + j; one array, so that
# LLVM needs few run-time checks that the loops' loads and stores do not overlap.
_STAGED = 9          # mx0, my0, phi0 of the step's mapping (rows 0-8: the state)
_COUNT = 12          # the inside count, summed over the steps
_IN_RANGE = 13       # 1.0 while every angle was in the series' range
_PREPARED = 14       # prepare_mapping's 6 numbers
_PATTERN = 20        # the pattern's centre and width
_INERTIAS = 22       # the sail's 1 / I_t, I_s, J_w, 1 / I_s (its constants 0, 1, 2, 14)
_ROWS = 26
_OWN_CONSTANTS = (0, 1, 2, 14)
"""The constants in which the sails of a block may differ and still be vectorized (the
inertias: a dispersed campaign's sails); a block whose sails differ in another is
stepped sail by sail by :func:`_integrate_one`."""


@compiled(inline=True)
def _sail_constants(w, j, flat, shared):
    """Sail j's constants: ``shared``, with its own inertias for a batch of sails that
    differ (``flat`` 2-D)."""
    if flat.ndim == 1:
        return shared
    c = shared
    return ((w[_INERTIAS, j], w[_INERTIAS + 1, j], w[_INERTIAS + 2, j], c[3], c[4], c[5],
             c[6], c[7], c[8], w[_INERTIAS + 3, j]))


@compiled(inline=True)
def _staged(w, j):
    return w[_STAGED, j], w[_STAGED + 1, j], w[_STAGED + 2, j]


@compiled(inline=True)
def _note_range(w, j, in_range):
    w[_IN_RANGE, j] = w[_IN_RANGE, j] * (1.0 if in_range else 0.0)


# The loops of one step of a block of sails with solar pressure and no external torque
# (srp, has_external and exact are constants in them), each its own function (a loop
# of the whole step is too large for LLVM to vectorize).

@compiled
def _map_loop(w, h, flat, shared):
    for j in range(w.shape[1]):
        p = _PREPARED
        mx0, my0, phi0, count, r = _map(
            _load(w, j), (w[p, j], w[p + 1, j], w[p + 2, j], w[p + 3, j], w[p + 4, j],
                          w[p + 5, j]),
            w[_PATTERN, j], w[_PATTERN + 1, j], h, _sail_constants(w, j, flat, shared),
            True, False)
        w[_STAGED, j], w[_STAGED + 1, j], w[_STAGED + 2, j] = mx0, my0, phi0
        w[_COUNT, j] += count
        _note_range(w, j, r)


@compiled
def _first_loop(w, h, flat, shared):
    for j in range(w.shape[1]):
        mx0, my0, phi0 = _staged(w, j)
        x, r = _first_stages(_load(w, j), h, _sail_constants(w, j, flat, shared),
                             mx0, my0, phi0, (0.0, 0.0, 0.0), False, True, False)
        _store(w, j, x)
        _note_range(w, j, r)


@compiled
def _last_loop(w, h, flat, shared):
    for j in range(w.shape[1]):
        mx0, my0, phi0 = _staged(w, j)
        x, r = _last_stages(_load(w, j), h, _sail_constants(w, j, flat, shared),
                            mx0, my0, phi0, (0.0, 0.0, 0.0), False, True, False)
        _store(w, j, x)
        _note_range(w, j, r)


@compiled(inline=True)
def _same(a, b):
    """Whether two floats are the same number, the sign of a zero included."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@compiled
def _integrate_block(lo, hi, states, patterns, externals, has_external, n_steps, h, flat,
                     out, counts):
    """:func:`_integrate_one` of the sails ``lo:hi`` of a batch, vectorized across them
    when they have solar pressure and no external torque (see
    :func:`_integrate_columns`); returns how many it stepped by :func:`_integrate_one`."""
    n = hi - lo
    w = np.empty((_ROWS, n))
    shared = _constants(flat, 0, lo)
    vectorized = shared[5] and not has_external
    key = (np.nan, 0.0, 0.0, 0.0, 0, 0.0)
    prepared = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for j in range(n):
        i = lo + j
        for k in range(9):
            w[k, j] = states[k, i]
        c = _constants(flat, 0, i)
        if flat.ndim == 2:
            for k in range(4):
                w[_INERTIAS + k, j] = element(flat, _OWN_CONSTANTS[k], i)
            for k in range(15):
                if k != 0 and k != 1 and k != 2 and k != 14:
                    vectorized = vectorized and element(flat, k, i) == element(flat, k, lo)
        # prepare_mapping's libm calls once for a run of sails with the same pattern
        # (the same numbers: the same operations on the same inputs, zeros' signs too).
        sail_key = (patterns[0, i], patterns[1, i], patterns[2, i], patterns[3, i], c[7],
                    c[8])
        if not (_same(sail_key[0], key[0]) and _same(sail_key[1], key[1])
                and _same(sail_key[2], key[2]) and _same(sail_key[3], key[3])
                and sail_key[4] == key[4] and _same(sail_key[5], key[5])):
            key = sail_key
            prepared = prepare_mapping(patterns[0, i], patterns[1, i], patterns[2, i],
                                       patterns[3, i], c[7], c[8])
        for k in range(6):
            w[_PREPARED + k, j] = prepared[k]
        w[_PATTERN, j], w[_PATTERN + 1, j] = patterns[0, i], patterns[1, i]
        w[_COUNT, j] = 0.0
        w[_IN_RANGE, j] = 1.0
    if vectorized:
        for _ in range(n_steps):
            _map_loop(w, h, flat, shared)
            _first_loop(w, h, flat, shared)
            _last_loop(w, h, flat, shared)
    scalar = 0
    for j in range(n):
        i = lo + j
        if vectorized and w[_IN_RANGE, j] != 0.0:
            for k in range(9):
                out[k, i] = w[k, j]
            counts[i] = w[_COUNT, j]
        else:
            scalar += 1
            # An angle out of the series' range (or a run of another length, or a block
            # the loops do not take): this sail by the scalar kernel, with libm.
            external = (0.0, 0.0, 0.0)
            if has_external:
                external = (externals[0, i], externals[1, i], externals[2, i])
            x, count = _integrate_one(
                _load(states, i), (patterns[0, i], patterns[1, i], patterns[2, i],
                                   patterns[3, i]),
                external, has_external, n_steps, h, _constants(flat, 0, i))
            _store(out, i, x)
            counts[i] = count
    return scalar


def _integrate_columns(states, patterns, externals, has_external, n_steps, h, flat, out,
                       counts):
    """:func:`_integrate_one` for every column of ``states`` (9, N) with ``patterns``
    (4, N) and ``externals`` (3, N), into ``out`` (9, N) and ``counts`` (N,); the
    constants of sail i are column i of ``flat`` (15, N), or ``flat`` (15,) for all,
    the floats of :func:`_flat_constants`.

    The sails go in blocks of :data:`BLOCK_SAILS`, each step of a block as three loops
    over its sails (the mapping, the first five stages, the last two), which LLVM
    vectorizes: 4 or 8 sails per instruction. A vectorized loop cannot call libm, so it
    takes every sine and cosine by the series (:func:`.jit.series_sin_cos`) and notes
    whether each angle was in the series' range; a sail with an angle outside it is
    stepped again by :func:`_integrate_one`. Without fast-math each sail's arithmetic is
    the same IEEE operations in either loop, so every sail comes out bit for bit as
    :func:`_integrate_one` steps it alone. Returns the number of sails stepped by
    :func:`_integrate_one`."""
    n = states.shape[1]
    scalar = 0
    for b in _range((n + BLOCK_SAILS - 1) // BLOCK_SAILS):
        scalar += _integrate_block(b * BLOCK_SAILS, min(n, (b + 1) * BLOCK_SAILS), states,
                                   patterns, externals, has_external, n_steps, h, flat, out,
                                   counts)
    return scalar


_integrate_many = compiled(_integrate_columns)
_integrate_many_parallel = _compiled_parallel(_integrate_columns)
PARALLEL_MIN_SAILS = 512
"""Batches of at least this many sails are spread over the cores (a smaller one costs
less than waking the threads)."""


_NO_EXTERNALS = np.zeros((3, 1))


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
        return _integrate_one(tuple(x), (float(pattern[0]), float(pattern[1]),
                                         float(pattern[2]), float(pattern[3])),
                              ext, external is not None, n_steps, h, c)
    states = np.ascontiguousarray(x, dtype=float)
    n = states.shape[1]
    patterns = np.empty((4, n))
    for k in range(4):
        patterns[k] = pattern[k]
    externals = _NO_EXTERNALS          # not read without an external torque
    if external is not None:
        externals = np.empty((3, n))
        for k in range(3):
            externals[k] = external[k]
    out, counts = np.empty((9, n)), np.empty(n)
    if isinstance(c, np.ndarray):
        if c.shape != (15, n):
            raise ValueError(f"constants of shape {c.shape}: need (15, {n}), one column per "
                             "sail (stacked_constants)")
        flat = c
    else:
        flat = _flat_constants(c)
    loop = _integrate_many_parallel if n >= PARALLEL_MIN_SAILS else _integrate_many
    loop(states, patterns, externals, external is not None, n_steps, h, flat, out, counts)
    return out, counts
