"""The integrator of the 3-D model (:mod:`.multibody`): the one place that integrates it.

Fixed-step, 4th order: the symmetric composition of Yoshida (Phys. Lett. A 150, 1990)
of a Strang splitting into (i) the exact torque-free flow, :func:`drift`, and (ii) the
torque "kick", :func:`kick` (q, phi frozen, so M is constant and the kick is exact).
The torque-free flow is closed form: w_xy turns in N at H_z / I_t, and
``q(t) = q(0) * rot(H_N / |H|, |H| t / I_t) * rot(z, -H_z t / I_t)`` (N rotates about the
fixed H at |H|/I_t and about its own z at -H_z/I_t). Without torque the step is exact,
so |H| and the kinetic energy are conserved to round-off over any time (an RK4 step
at 0.05 s would lose ~1e-8 of |w_xy| per step to the 2 rad/s nutation). The
quaternion is normalised after each step. Each step uses 4 torque evaluations, like RK4.

The pattern is mapped onto the panels once per substep, by :mod:`.switching` (the
phase and the schedule are its), and the inside panels are counted as they are mapped,
for the energy books.

The state is the 9 scalars of :meth:`.multibody_state.MultibodyState._components`:
floats (``xp = math``) for one sail, (N,) arrays (``xp = numpy``) for N sails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude

from . import switching
from .srp import Optics, srp_torque

_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
_YOSHIDA_W0 = 1.0 - 2.0 * _YOSHIDA_W1
# (kick, drift) fractions of the step: K D K D K D K.
_KICKS = (0.5 * _YOSHIDA_W1, 0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1),
          0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1), 0.5 * _YOSHIDA_W1)
_DRIFTS = (_YOSHIDA_W1, _YOSHIDA_W0, _YOSHIDA_W1)
SMALL_HALF_ANGLE_RAD = 1e-4
"""Below this half rotation angle, sin(x)/x is taken by its series (error < x^4/120)."""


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


def drift(x, h, m: IntegratorConstants, xp):
    """Exact torque-free flow over ``h`` s (see the module docstring)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    p = (m.inertia_spin * wz + m.inertia_flywheel * (wz + nu)) / m.inertia_transverse
    rate = xp.sqrt(wx * wx + wy * wy + p * p)           # |H| / I_t
    half = 0.5 * h * rate
    series = 0.5 * h * (1.0 - half * half / 6.0)
    if xp is math:
        s = series if abs(half) < SMALL_HALF_ANGLE_RAD else math.sin(half) / rate
    else:
        s = np.where(np.abs(half) < SMALL_HALF_ANGLE_RAD, series,
                     np.sin(half) / np.where(rate > 0.0, rate, 1.0))
    ax, ay, az, aw = wx * s, wy * s, p * s, xp.cos(half)
    bz, bw = -xp.sin(0.5 * p * h), xp.cos(0.5 * p * h)
    # step = rot(H_N, |H| h / I_t) * rot(z, -p h)
    step = attitude.multiply_z_components((ax, ay, az, aw), bz, bw)
    # w_xy turns by -p h about z_N: cos and sin of the angle from its half-angle quaternion.
    cos_ph, sin_ph = bw * bw - bz * bz, -2.0 * bz * bw
    return (*attitude.multiply_components((qx, qy, qz, qw), step),
            cos_ph * wx - sin_ph * wy, sin_ph * wx + cos_ph * wy,
            wz, phi + wz * h, nu)


def kick(x, h, m: IntegratorConstants, moment0, phi0, external, xp):
    """Exact flow of the torque alone over ``h`` s (q and phi frozen)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    tx = ty = tz = 0.0
    if m.optics is not None:
        ux, uy, uz = attitude.rotate_inverse_components((qx, qy, qz, qw), m.sun)
        # The panel states were mapped for phase phi0 and turn with the film.
        c, s = xp.cos(phi - phi0), xp.sin(phi - phi0)
        mx, my = c * moment0[0] - s * moment0[1], s * moment0[0] + c * moment0[1]
        tx, ty, tz = srp_torque(m.optics, ux, uy, uz, mx, my)
    if external is not None:
        ex, ey, ez = attitude.rotate_inverse_components((qx, qy, qz, qw), external)
        tx, ty, tz = tx + ex, ty + ey, tz + ez
    k = h / m.inertia_transverse
    dwz = h * tz / m.inertia_spin
    return (qx, qy, qz, qw, wx + k * tx, wy + k * ty, wz + dwz, phi,
            nu - m.flywheel_flag * dwz)


def integrate(x, pattern, external, n_steps: int, h: float, m: IntegratorConstants, xp):
    """``n_steps`` Yoshida steps of ``h`` s from the 9 scalars ``x``.

    ``pattern`` is ``(center_azimuth_rad, width_rad, reflectivity_inside,
    reflectivity_outside)``, mapped at the start of each step for
    :func:`.switching.mapping_phase_rad`. Returns ``(x, inside_count_sum)``: the end
    state and the sum over the steps of the panels mapped to the inside level.
    """
    inside_count_sum = None
    mapping_phase_rad, map_pattern = switching.mapping_phase_rad, switching.map_pattern
    for _ in range(n_steps):
        phi0 = mapping_phase_rad(x[7], x[6], h)
        moment0 = None
        if m.optics is not None:
            mx0, my0, count = map_pattern(*pattern, phi0, m.panel_count,
                                          m.radial_moment_m3, xp)
            moment0 = (mx0, my0)
        else:
            count = switching.inside_panel_run(pattern[0], pattern[1], phi0,
                                               m.panel_count, xp)[1]
        inside_count_sum = count if inside_count_sum is None else inside_count_sum + count
        for i in range(3):
            x = kick(x, _KICKS[i] * h, m, moment0, phi0, external, xp)
            x = drift(x, _DRIFTS[i] * h, m, xp)
        x = kick(x, _KICKS[3] * h, m, moment0, phi0, external, xp)
        qx, qy, qz, qw = x[0:4]
        inv = 1.0 / xp.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        x = (qx * inv, qy * inv, qz * inv, qw * inv) + tuple(x[4:])
    return x, inside_count_sum
