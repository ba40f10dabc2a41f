"""The paper's turn scripts, ROS-free (equation numbers are the paper's).

- :func:`turn_without_flywheel`, eqs (7)-(21), Table 1: the hub + film is turned about
  the fixed axis OM by the normal solar-pressure torque of a switched sector, eq (7),
  with the incidence theta of eq (12); the tangential torque changes the spin rate,
  eqs (17)-(20); holding the sector switched costs the power of eq (21).
- :func:`turn_with_flywheel`, eqs (22)-(40), Table 2: the torque tilts hub + film away
  from a flywheel of opposite momentum; the resulting total momentum, eq (24), turns
  the whole sail at omega_sail = L_sail / I_sail, eq (25). The paper does not give the
  procedure in full (it cites an eq (41) that does not exist); the one reconstructed
  here is described in that function's docstring and in docs/paper-reproduction.md.

The stepping forms of the same equations, for the plant node, are in
:mod:`.paper_models`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, optics
from sail_core.params import ParameterError, SailParameters

from .integrate import (
    ANGLE_XTOL_RAD,
    MAX_TURN_TIME_S,
    SWITCH_XTOL_S,
    TURN_STEP_S,
    find_root,
    integrate_to_event,
)
from .momentum_triangle import (
    MomentumTriangle,
    attitude_j,
    cos_sun_angle_j,
    derivative_with_flywheel,
    momentum_triangle,
    tilt_for_sail_rate_rad,
)
from .paper_equations import (
    TorqueInput,
    cos_sun_angle,
    derivative_without_flywheel,
    initial_attitude,
    paper_pattern,
    spin_acceleration_rad_s2,
    tangential_axis_angle_rad,
)


@dataclass(frozen=True)
class TurnResult:
    """A turn without flywheel, eqs (7)-(21). Histories have shape (n,), sampled at the
    integrator's steps; the last sample is the arrival at the target angle.

    Attributes
    ----------
    turn_time_s : float
        Time to turn by ``params.turn_angle_rad`` from rest, s (Table 1, column 2).
    power_w : float
        Switching power, eq (21), W (constant: the sector stays switched).
    energy_j : float
        power_w * turn_time_s, J (Table 1, column 4).
    spin_rate_change_rad_s : float
        omega_s(end) - omega_s(0) from eq (20), rad/s (Table 1, column 3).
    time_s, turned_angle_rad, turn_rate_rad_s, sun_angle_rad, spin_rate_rad_s,
    tangential_axis_angle_rad, effective_sector_rad, tangential_torque_n_m,
    cumulative_energy_j : ndarray
        t; theta1 (the angle turned about OM); dtheta1/dt; theta (12); omega_s (20);
        beta (17); chi (18); Delta M_t (19); W(t) (21).
    """

    turn_time_s: float
    power_w: float
    energy_j: float
    spin_rate_change_rad_s: float
    time_s: np.ndarray
    turned_angle_rad: np.ndarray
    turn_rate_rad_s: np.ndarray
    sun_angle_rad: np.ndarray
    spin_rate_rad_s: np.ndarray
    tangential_axis_angle_rad: np.ndarray
    effective_sector_rad: np.ndarray
    tangential_torque_n_m: np.ndarray
    cumulative_energy_j: np.ndarray


def turn_without_flywheel(params: SailParameters, step_s: float = TURN_STEP_S,
                          max_time_s: float = MAX_TURN_TIME_S) -> TurnResult:
    """Turn the sail by ``params.turn_angle_rad`` about OM from rest, eqs (7)-(21).

    The paper's sector (lambda = ``sector_angle_rad``, N2 in N1) is switched for the
    whole turn; eq (7) with cos^3(theta) of eq (12) is integrated by RK4 and stopped
    exactly at theta1 = turn_angle_rad; eq (20) is integrated alongside. A turn not done
    within ``max_time_s`` raises :class:`.integrate.TurnNotReached`.
    """
    u = TorqueInput.from_pattern(paper_pattern(params), params)
    target = params.turn_angle_rad
    times, states = integrate_to_event(
        lambda t, x: derivative_without_flywheel(t, x, u, params), 0.0,
        np.array([0.0, 0.0, params.spin_rate_rad_s, 0.0]),
        lambda t, x: x[0] - target, step_s, max_time_s)
    theta1 = states[:, 0]
    cos_theta = np.clip(cos_sun_angle(theta1, params), -1.0, 1.0)
    beta = np.array([tangential_axis_angle_rad(v, params) for v in theta1])
    moment = params.inertia_spin_kg_m2 * np.array(
        [spin_acceleration_rad_s2(v, c, u, params) for v, c in zip(theta1, cos_theta)])
    power = optics.sector_switching_power_w(params, params.sector_angle_rad)
    return TurnResult(
        turn_time_s=float(times[-1]), power_w=power, energy_j=power * float(times[-1]),
        spin_rate_change_rad_s=float(states[-1, 2] - states[0, 2]),
        time_s=times, turned_angle_rad=theta1, turn_rate_rad_s=states[:, 1],
        sun_angle_rad=np.arccos(cos_theta), spin_rate_rad_s=states[:, 2],
        tangential_axis_angle_rad=beta,
        effective_sector_rad=beta * params.sector_angle_rad / math.pi,
        tangential_torque_n_m=moment,
        cumulative_energy_j=power * times)


@dataclass(frozen=True)
class FlywheelTurnResult:
    """A turn with the compensating flywheel (reconstructed procedure, see
    :func:`turn_with_flywheel`). Histories have shape (n,).

    Attributes
    ----------
    control_time_s : float
        Time the reflectivity is switched, s (Table 2, column 2).
    switch_time_s : float
        When the sector is moved from +OM to -OM (accelerate, then brake the tilt), s.
    turn_time_s : float
        Total time until the sail has turned by turn_angle_rad, s (Table 2, column 3).
    power_w, energy_j : float
        Eq (21) power, W, and power * control_time_s, J (Table 2, column 4).
    final_triangle : MomentumTriangle
        The momenta held during the free turn (omega_sail at its limit).
    time_s, hub_tilt_rad, hub_tilt_rate_rad_s, sail_angle_rad, sail_rate_rad_s,
    film_lag_rad, system_tilt_rad, sun_angle_rad, rotation_angle_rad,
    cumulative_energy_j : ndarray
        t; theta1; dtheta1/dt; vartheta; omega_sail (25); delta (29); gamma (34);
        theta from J (38)-(39); total rotation angle of J relative to F1; W(t).
    """

    control_time_s: float
    switch_time_s: float
    turn_time_s: float
    power_w: float
    energy_j: float
    final_triangle: MomentumTriangle
    time_s: np.ndarray
    hub_tilt_rad: np.ndarray
    hub_tilt_rate_rad_s: np.ndarray
    sail_angle_rad: np.ndarray
    sail_rate_rad_s: np.ndarray
    film_lag_rad: np.ndarray
    system_tilt_rad: np.ndarray
    sun_angle_rad: np.ndarray
    rotation_angle_rad: np.ndarray
    cumulative_energy_j: np.ndarray


def turn_with_flywheel(params: SailParameters, step_s: float = TURN_STEP_S,
                       max_time_s: float = MAX_TURN_TIME_S) -> FlywheelTurnResult:
    """Turn the sail with the compensating flywheel, eqs (7), (21), (22)-(40).

    Reconstructed procedure (the paper's eq (41) is missing; each choice is marked
    "choice" in the code and listed in docs/paper-reproduction.md):

    1. Target tilt. The sail rate omega_sail(theta1) of eqs (23)-(25), (29), (31)-(34)
       grows with the hub tilt theta1; the control phase must end at the tilt
       theta1* where omega_sail = max_sail_rate_rad_s, and end *at rest* (d theta1/dt
       = 0), otherwise eq (7) would keep tilting the hub and omega_sail would exceed
       its limit.
    2. Control phase. The paper's sector drives theta1 by eq (7) along +OM until a
       switch time, then the sector is moved to -OM and brakes the tilt; the switch
       time is found by shooting so that theta1 comes to rest exactly at theta1*.
       Meanwhile the sail turns about its total momentum by vartheta at the rate (25).
    3. Free phase. Reflectivity uniform (no power); the triangle is frozen and the sail
       turns at the limit rate until the total rotation of the attitude J, eq (38),
       reaches turn_angle_rad.

    Energy is eq (21) times the control time (the sector is switched throughout). A
    control phase that lasts more than ``max_time_s`` raises
    :class:`.integrate.TurnNotReached`.
    """
    # Choice: the control phase ends where omega_sail reaches its limit (the paper's
    # text after (29)), with the triangle solved quasi-statically at each tilt.
    theta_end = tilt_for_sail_rate_rad(params.max_sail_rate_rad_s, params)
    # Choice: accelerate with the paper's sector along +OM, then brake with the same
    # sector moved to -OM, so that the tilt stops at theta_end (bang-bang). Eq (7) keeps
    # I_x of hub + film (the paper's I_c.x) as the inertia of the tilt.
    drive = TorqueInput.from_pattern(paper_pattern(params, 1.0), params)
    brake = TorqueInput.from_pattern(paper_pattern(params, -1.0), params)

    def control_phase(t_switch: float):
        t1, x1 = integrate_to_event(
            lambda t, x: derivative_with_flywheel(t, x, drive, params),
            0.0, np.zeros(3), lambda t, x: t - t_switch, step_s, max_time_s)
        t2, x2 = integrate_to_event(
            lambda t, x: derivative_with_flywheel(t, x, brake, params),
            t1[-1], x1[-1], lambda t, x: -x[1], step_s, max_time_s)
        return np.concatenate((t1, t2[1:])), np.concatenate((x1, x2[1:]))

    def overshoot(t_switch: float) -> float:
        return control_phase(t_switch)[1][-1, 0] - theta_end

    # Bracket the switch time around the constant-torque estimate theta* = a t_s^2
    # (accelerate for t_s, brake for t_s); the cos^3 factor only slows the tilt.
    a = drive.normal_torque_n_m / params.inertia_transverse_kg_m2
    lo, hi = 0.5 * math.sqrt(theta_end / a), 2.0 * math.sqrt(theta_end / a)
    g_lo, g_hi = overshoot(lo), overshoot(hi)
    while g_hi < 0.0:
        lo, g_lo, hi = hi, g_hi, 2.0 * hi
        g_hi = overshoot(hi)
    t_switch = find_root(overshoot, lo, hi, g_lo, g_hi, SWITCH_XTOL_S)
    times, states = control_phase(t_switch)
    control_time = float(times[-1])

    # Choice: in the free phase the reflectivity is uniform, the triangle stays as it
    # was at theta_end (no torque: nothing changes the momenta) and the sail turns at
    # the limit rate; the turn is done when the rotation angle of J (38) relative to
    # the initial attitude F1 reaches turn_angle_rad.
    final = momentum_triangle(theta_end, params)
    sail_angle_c = float(states[-1, 2])
    target = params.turn_angle_rad

    def rotation_left(sail_angle: float) -> float:
        return attitude.rotation_angle_rad(initial_attitude(params).T
                                           @ attitude_j(final, sail_angle, params)) - target

    g_c, g_pi = rotation_left(sail_angle_c), rotation_left(math.pi)
    if g_c >= 0.0:
        sail_angle_end = sail_angle_c
    elif g_pi < 0.0:
        raise ParameterError("turn_angle_rad", target,
                             f"at most {g_pi + target!r} rad, the largest rotation a turn "
                             "about the total momentum reaches with these parameters")
    else:
        sail_angle_end = find_root(rotation_left, sail_angle_c, math.pi, g_c, g_pi,
                                   ANGLE_XTOL_RAD)
    turn_time = control_time + (sail_angle_end - sail_angle_c) / final.sail_rate_rad_s

    # Histories: the integrator's samples in the control phase, then the free turn.
    free_t = np.linspace(control_time, turn_time, 64)[1:]
    free_sail = sail_angle_c + (free_t - control_time) * final.sail_rate_rad_s
    tris = [momentum_triangle(v, params) for v in states[:, 0]] + [final] * free_t.size
    sail = np.concatenate((states[:, 2], free_sail))
    attitudes = [attitude_j(tr, s, params) for tr, s in zip(tris, sail)]
    power = optics.sector_switching_power_w(params, params.sector_angle_rad)
    time_s = np.concatenate((times, free_t))
    return FlywheelTurnResult(
        control_time_s=control_time, switch_time_s=float(t_switch), turn_time_s=turn_time,
        power_w=power, energy_j=power * control_time, final_triangle=final,
        time_s=time_s,
        hub_tilt_rad=np.array([tr.hub_tilt_rad for tr in tris]),
        hub_tilt_rate_rad_s=np.concatenate((states[:, 1], np.zeros(free_t.size))),
        sail_angle_rad=sail,
        sail_rate_rad_s=np.array([tr.sail_rate_rad_s for tr in tris]),
        film_lag_rad=np.array([tr.film_lag_rad for tr in tris]),
        system_tilt_rad=np.array([tr.system_tilt_rad for tr in tris]),
        sun_angle_rad=np.arccos(np.clip([cos_sun_angle_j(tr, v, params)
                                         for tr, v in zip(tris, sail)], -1.0, 1.0)),
        rotation_angle_rad=np.array([attitude.rotation_angle_rad(initial_attitude(params).T @ m)
                                     for m in attitudes]),
        cumulative_energy_j=power * np.minimum(time_s, control_time))
