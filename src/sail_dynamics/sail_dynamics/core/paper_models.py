"""The paper's reduced models as stepping plants, ROS-free: :class:`PaperModel` (no
flywheel, eqs (7)-(21)) and :class:`PaperFlywheelModel` (with it, eqs (7), (22)-(40)).
Both implement :class:`.plant.Plant`.

Each steps the right-hand side its turn script integrates (:mod:`.turns`):
:func:`.paper_equations.derivative_without_flywheel` and
:func:`.momentum_triangle.derivative_with_flywheel`, by RK4 with the input held
(:func:`.integrate.rk4_held_input`). The switched area of a step is the sector's,
``lambda/2 (R_f^2 - R_h^2)``, exact: these models have no panels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, optics
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern

from . import film
from .integrate import rk4_held_input
from .momentum_triangle import (
    MomentumTriangle,
    attitude_j,
    cos_sun_angle_j,
    derivative_with_flywheel,
    momentum_triangle,
    total_momentum_axis,
)
from .paper_equations import (
    TorqueInput,
    cos_sun_angle,
    derivative_without_flywheel,
    initial_attitude,
    turn_axis,
)
from .plant import Step

_Z = (0.0, 0.0, 1.0)


def _check_params(params) -> SailParameters:
    if not isinstance(params, SailParameters):
        raise ValueError(f"params = {params!r}: must be a SailParameters")
    return params


def _sector_area_m2(params: SailParameters, pattern: ReflectivityPattern) -> float:
    """Eq (21)'s area: the sector lambda/2 (R_f^2 - R_h^2), exact (no panels)."""
    return optics.switched_area_m2(params, pattern,
                                   optics.sector_area_m2(params, pattern.width_rad))


@dataclass(frozen=True)
class PaperState:
    """State of :class:`PaperModel` (the no-flywheel model, eqs (7)-(20)).

    Attributes
    ----------
    time_s : float
        Simulation time, s.
    turned_angle_rad : float
        Angle turned about OM from the initial attitude, rad (paper: theta1).
    turn_rate_rad_s : float
        d theta1/dt, rad/s.
    spin_rate_rad_s : float
        Spin rate of hub + film about z_B, rad/s (paper: omega_s).
    spin_phase_rad : float
        Angle of B about z_N from N, rad (ours; the paper has no spin phase).
    """

    time_s: float
    turned_angle_rad: float
    turn_rate_rad_s: float
    spin_rate_rad_s: float
    spin_phase_rad: float

    def vector(self) -> np.ndarray:
        """``[theta1, dtheta1/dt, omega_s, spin phase]`` as used by
        :func:`.paper_equations.derivative_without_flywheel`."""
        return np.array([self.turned_angle_rad, self.turn_rate_rad_s, self.spin_rate_rad_s,
                         self.spin_phase_rad])


class PaperModel:
    """The paper's no-flywheel model as a plant: ``step(state, pattern, dt_s)``.

    Supports what eqs (7)-(20) describe: a turn about the fixed axis OM (only the
    torque component along OM acts) and the spin-rate change of (20). The flywheel
    configuration is :class:`PaperFlywheelModel`.
    """

    name = "paper"
    has_flywheel = False

    def __init__(self, params: SailParameters):
        self.params = _check_params(params)

    def initial_state(self) -> PaperState:
        """At rest in the initial attitude (sun angle theta0), spinning at omega_s."""
        return PaperState(0.0, 0.0, 0.0, self.params.spin_rate_rad_s, 0.0)

    def step(self, state: PaperState, pattern: ReflectivityPattern, dt_s: float) -> Step:
        """Advance by ``dt_s`` (s, > 0) with ``pattern`` held; RK4 sub-steps of at most
        :data:`.integrate.TURN_STEP_S`."""
        u = TorqueInput.from_pattern(pattern, self.params)
        x = rk4_held_input(lambda t, xx: derivative_without_flywheel(t, xx, u, self.params),
                           state.time_s, state.vector(), dt_s)
        return Step(PaperState(state.time_s + dt_s, float(x[0]), float(x[1]), float(x[2]),
                               math.remainder(float(x[3]), 2.0 * math.pi)),
                    _sector_area_m2(self.params, pattern))

    def sun_angle_rad(self, state: PaperState) -> float:
        """theta, eq (12): angle between the sun line and the sail normal, rad."""
        return math.acos(min(1.0, max(-1.0, float(cos_sun_angle(state.turned_angle_rad,
                                                                 self.params)))))

    def despun_to_inertial(self, state: PaperState) -> np.ndarray:
        """Rotation matrix N -> I, shape (3, 3): ``F1 F2 Rz(alpha)``, eqs (8)-(11)
        (Rz(alpha) puts x_N on OM)."""
        return (initial_attitude(self.params)
                @ attitude.axis_angle_matrix(turn_axis(self.params), state.turned_angle_rad)
                @ attitude.axis_angle_matrix(_Z, self.params.turn_axis_angle_rad))

    def q_body_to_inertial(self, state: PaperState) -> np.ndarray:
        """Attitude of B in I as a unit quaternion ``[x, y, z, w]`` (scalar last, as
        geometry_msgs/Quaternion), shape (4,): ``F1 F2 Rz(alpha) Rz(spin phase)``."""
        return attitude.q_body_to_inertial(attitude.from_matrix(self.despun_to_inertial(state)),
                                           state.spin_phase_rad)

    def observe(self, state: PaperState, time_s: float,
                film_now: film.FilmShape) -> SailObservation:
        """The snapshot of :class:`.plant.Plant`: N turns about OM = x_N at dtheta1/dt;
        the momentum is that of hub + film (no flywheel)."""
        p = self.params
        n_to_i = self.despun_to_inertial(state)
        hub = (p.inertia_spin_kg_m2 * state.spin_rate_rad_s * n_to_i[:, 2]
               + p.inertia_transverse_kg_m2 * state.turn_rate_rad_s * n_to_i[:, 0])
        return SailObservation(
            time_s=float(time_s),
            q_despun_to_inertial=attitude.from_matrix(n_to_i),
            omega_despun_rad_s=np.array([state.turn_rate_rad_s, 0.0, 0.0]),
            spin_rate_rad_s=state.spin_rate_rad_s,
            spin_phase_rad=state.spin_phase_rad % (2.0 * math.pi),
            flywheel_rate_rad_s=0.0,
            momentum_hub_film_n_m_s=hub, momentum_flywheel_n_m_s=np.zeros(3),
            momentum_total_n_m_s=hub.copy(),
            sun_angle_rad=self.sun_angle_rad(state),
            turned_angle_rad=abs(state.turned_angle_rad),
            film_edge_angle_rad=film_now.edge_angle_rad,
            film_edge_deflection_m=film_now.edge_deflection_m,
            model=self.name, has_flywheel=False)

    def film_shape(self, state: PaperState, pattern: ReflectivityPattern):
        """Eq (5) for the sector plus eq (28) at the turn rate |dtheta1/dt|."""
        return film.quasi_static_shape(
            self.params, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, self.sun_angle_rad(state),
            abs(state.turn_rate_rad_s), state.spin_rate_rad_s)


@dataclass(frozen=True)
class PaperFlywheelState:
    """State of :class:`PaperFlywheelModel` (the with-flywheel model, eqs (7), (22)-(40)).

    Attributes
    ----------
    time_s : float
        Simulation time, s.
    hub_tilt_rad : float
        Tilt of the hub about OM from the initial attitude, rad (paper: theta1, eq 7).
    hub_tilt_rate_rad_s : float
        d theta1/dt, rad/s.
    sail_angle_rad : float
        Angle the sail has turned about its total momentum, rad (paper: vartheta, eq 25).
    spin_rate_rad_s : float
        Spin rate of hub + film about z_B, rad/s (paper: omega_s; constant in this
        model, see :func:`.momentum_triangle.derivative_with_flywheel`).
    spin_phase_rad : float
        Angle of B about z_N from N, rad (ours; the paper has no spin phase).
    """

    time_s: float
    hub_tilt_rad: float
    hub_tilt_rate_rad_s: float
    sail_angle_rad: float
    spin_rate_rad_s: float
    spin_phase_rad: float

    def vector(self) -> np.ndarray:
        """``[theta1, dtheta1/dt, vartheta]`` as used by
        :func:`.momentum_triangle.derivative_with_flywheel`."""
        return np.array([self.hub_tilt_rad, self.hub_tilt_rate_rad_s, self.sail_angle_rad])


RATE_STEP_S = 1e-2
"""Time step of the central difference that gives the angular velocity of N, s: the
attitude then moves by ~1e-5 rad, truncation and round-off both below 1e-11 rad/s."""


class PaperFlywheelModel:
    """The paper's with-flywheel model as a plant: ``step(state, pattern, dt_s)``.

    The right-hand side is :func:`.momentum_triangle.derivative_with_flywheel`, the one
    :func:`.turns.turn_with_flywheel` integrates: eq (7) tilts the hub about OM (only
    the torque component along OM acts), and the sail turns about its total momentum at
    omega_sail(theta1) of the momentum triangle, eq (25). Under the pattern sequence of
    the reconstructed script (+OM sector, -OM sector, uniform) it reproduces that
    script; under any other command it follows the same equations. The reduced
    model's attitude J (38) is a function of (theta1, vartheta), so tilting the hub
    after the sail has turned also moves the axis of the turn already made (the paper's
    model, not rigid-body mechanics; the 3-D model has none of this).

    Frames: N is J (38) times ``Rz(alpha)``: z_N is the film normal, and the fixed twist
    Rz(alpha) puts x_N on the image of OM under J, i.e. exactly on OM before the sail
    turns (vartheta = 0; F4 is a rotation about OM) and carried along by the turn
    about the total momentum after. The torque is mapped along x_N (azimuth 0 in N) as
    in :class:`PaperModel`. B is N turned by the spin phase about z_N.
    """

    name = "paper"
    has_flywheel = True

    def __init__(self, params: SailParameters):
        self.params = _check_params(params)

    def initial_state(self) -> PaperFlywheelState:
        """At rest in the initial attitude (sun angle theta0), spinning at omega_s, the
        flywheel cancelling the spin momentum (L_sail = 0)."""
        return PaperFlywheelState(0.0, 0.0, 0.0, 0.0, self.params.spin_rate_rad_s, 0.0)

    def step(self, state: PaperFlywheelState, pattern: ReflectivityPattern, dt_s: float
             ) -> Step:
        """Advance by ``dt_s`` (s, > 0) with ``pattern`` held: RK4 sub-steps of at most
        :data:`.integrate.TURN_STEP_S` of the right-hand side; the spin phase advances
        at the constant omega_s."""
        u = TorqueInput.from_pattern(pattern, self.params)
        x = rk4_held_input(lambda t, xx: derivative_with_flywheel(t, xx, u, self.params),
                           state.time_s, state.vector(), dt_s)
        return Step(PaperFlywheelState(
            state.time_s + dt_s, float(x[0]), float(x[1]), float(x[2]),
            state.spin_rate_rad_s,
            math.remainder(state.spin_phase_rad + state.spin_rate_rad_s * dt_s, 2.0 * math.pi)),
            _sector_area_m2(self.params, pattern))

    def momentum_triangle(self, state: PaperFlywheelState) -> MomentumTriangle:
        """Eqs (23)-(25), (29), (31)-(34) at the state's hub tilt."""
        return momentum_triangle(state.hub_tilt_rad, self.params)

    def sail_rate_rad_s(self, state: PaperFlywheelState) -> float:
        """omega_sail = L_sail / I_sail, eq (25), rad/s (>= 0, about the total momentum)."""
        return self.momentum_triangle(state).sail_rate_rad_s

    def sun_angle_rad(self, state: PaperFlywheelState) -> float:
        """theta, eq (39): angle between the sun line and the film normal, rad."""
        c = cos_sun_angle_j(self.momentum_triangle(state), state.sail_angle_rad, self.params)
        return math.acos(min(1.0, max(-1.0, c)))

    def _despun_to_inertial(self, hub_tilt_rad: float, sail_angle_rad: float) -> np.ndarray:
        return (attitude_j(momentum_triangle(hub_tilt_rad, self.params), sail_angle_rad,
                           self.params)
                @ attitude.axis_angle_matrix(_Z, self.params.turn_axis_angle_rad))

    def despun_to_inertial(self, state: PaperFlywheelState) -> np.ndarray:
        """Rotation matrix N -> I, shape (3, 3): ``J Rz(alpha) = F1 F4 F5 Rz(alpha)``,
        eq (38) (z_N = film normal; x_N = OM while vartheta = 0)."""
        return self._despun_to_inertial(state.hub_tilt_rad, state.sail_angle_rad)

    def turned_angle_rad(self, state: PaperFlywheelState) -> float:
        """Rotation angle of J (38) relative to the initial attitude F1, rad: the angle
        :func:`.turns.turn_with_flywheel` stops at."""
        tri = self.momentum_triangle(state)
        return attitude.rotation_angle_rad(initial_attitude(self.params).T
                                           @ attitude_j(tri, state.sail_angle_rad, self.params))

    def omega_despun_rad_s(self, state: PaperFlywheelState) -> np.ndarray:
        """Angular velocity of N relative to I, in N, rad/s, shape (3,).

        ``omega = vee(N^T dN/dt)`` with ``dN/dt = dN/dtheta1 * dtheta1/dt + dN/dvartheta
        * omega_sail`` (central difference, :data:`RATE_STEP_S`): the rate of the
        published attitude itself. It is ``(dtheta1/dt)(1 - d delta/d theta1)`` about OM
        (F4 turns by kappa = theta1 - delta, eq 35) plus omega_sail about the total
        momentum (F5, eq 37) plus the drift of ON with zeta(theta1). With the hub at rest
        (dtheta1/dt = 0, the free turn) it is exactly omega_sail along the total
        momentum. During control d delta/d theta1 is about 2.2, so the hub rate alone
        would give the wrong sign about OM. One-sided where the difference would cross
        theta1 = 0 (ON flips there).
        """
        rate, w = state.hub_tilt_rate_rad_s, self.sail_rate_rad_s(state)
        th, sail = state.hub_tilt_rad, state.sail_angle_rad
        lo, hi = -RATE_STEP_S, RATE_STEP_S
        if th == 0.0 or (th + lo * rate) * th <= 0.0:
            lo = 0.0
        if th != 0.0 and (th + hi * rate) * th <= 0.0:
            hi = 0.0
        if lo == hi:
            return np.zeros(3)  # pragma: no cover - only for |rate| beyond all reason
        n = self._despun_to_inertial(th, sail)
        dn = (self._despun_to_inertial(th + hi * rate, sail + hi * w)
              - self._despun_to_inertial(th + lo * rate, sail + lo * w)) / (hi - lo)
        return attitude.angular_velocity_from_matrix_rate(n, dn)

    def momenta_inertial(self, state: PaperFlywheelState
                         ) -> "tuple[np.ndarray, np.ndarray, np.ndarray]":
        """Angular momenta (hub + film L_c, flywheel L_wheel, total) in I, N*m*s, each
        shape (3,), from the triangle, eqs (22)-(24), (31).

        Placed as the paper's frames place them (our choice): L_c (23) along the film
        normal, the total L_c + L_wheel = -L_sail ON (22), (24) along the axis of the
        turn (36) (ON at zeta (31) from the film normal), and L_wheel the difference,
        whose magnitude is then ``flywheel_momentum_ratio * I_z omega_s`` (law of
        cosines). All three move with J (38); the total is fixed in I while the hub is at
        rest (F5 turns about ON).
        """
        tri = self.momentum_triangle(state)
        j = attitude_j(tri, state.sail_angle_rad, self.params)
        on = np.array(total_momentum_axis(tri, self.params))
        hub_film = j @ np.array([0.0, 0.0, tri.system_momentum])
        total = j @ (-tri.sail_momentum * on)
        return hub_film, total - hub_film, total

    def flywheel_rate_rad_s(self, state: PaperFlywheelState) -> float:
        """Flywheel rate about z_B relative to B, rad/s: the flywheel spins at
        ``-flywheel_momentum_ratio I_z omega_s / I_wheel`` in I (as
        :meth:`.multibody.MultibodyModel.initial_state`), the body at omega_s."""
        p = self.params
        return (-p.flywheel_momentum_ratio * p.inertia_spin_kg_m2 * p.spin_rate_rad_s
                / p.flywheel_inertia_spin_kg_m2 - state.spin_rate_rad_s)

    def observe(self, state: PaperFlywheelState, time_s: float,
                film_now: film.FilmShape) -> SailObservation:
        """The snapshot of :class:`.plant.Plant`, from the triangle and J (38)."""
        hub, wheel, total = self.momenta_inertial(state)
        return SailObservation(
            time_s=float(time_s),
            q_despun_to_inertial=attitude.from_matrix(self.despun_to_inertial(state)),
            omega_despun_rad_s=self.omega_despun_rad_s(state),
            spin_rate_rad_s=state.spin_rate_rad_s,
            spin_phase_rad=state.spin_phase_rad % (2.0 * math.pi),
            flywheel_rate_rad_s=self.flywheel_rate_rad_s(state),
            momentum_hub_film_n_m_s=hub, momentum_flywheel_n_m_s=wheel,
            momentum_total_n_m_s=total,
            sun_angle_rad=self.sun_angle_rad(state),
            turned_angle_rad=self.turned_angle_rad(state),
            film_edge_angle_rad=film_now.edge_angle_rad,
            film_edge_deflection_m=film_now.edge_deflection_m,
            model=self.name, has_flywheel=True)

    def film_shape(self, state: PaperFlywheelState, pattern: ReflectivityPattern):
        """Eq (5) for the sector plus eq (28) at the sail rate omega_sail (25)."""
        return film.quasi_static_shape(
            self.params, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, self.sun_angle_rad(state),
            self.sail_rate_rad_s(state), state.spin_rate_rad_s)
