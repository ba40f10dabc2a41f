"""The 3-D multibody plant: spinning hub + film, optional flywheel, panelled SRP.

Bodies
------
- Hub + film: one rigid axisymmetric body (the film is flat; its quasi-static
  deflection is reported, not fed back), spin inertia ``inertia_spin_kg_m2`` (I_s),
  transverse inertia ``inertia_transverse_kg_m2`` (I_x).
- Flywheel (optional): an axisymmetric rotor on the spin axis, on a frictionless
  joint (no joint torque), spin inertia ``flywheel_inertia_spin_kg_m2`` (J_w); its
  momentum is set to ``-flywheel_momentum_ratio`` times the hub + film spin momentum.
  With the flywheel the spacecraft's total transverse inertia is the paper's
  ``sail_inertia_kg_m2`` (I_sail, eq. 40): the flywheel assembly (rotor, its mount and
  whatever else the flywheel design adds) carries ``I_sail - I_x``. Without it the
  transverse inertia is I_x. Either way we call it I_t below.

Frames (see :mod:`sail_dynamics.core.command`): inertial I, body B, despun N
(z_N = z_B, no angular velocity about z_N). The centre of mass is the film centre.

Equations (gyrostat in the despun / Resal frame: Hughes, *Spacecraft Attitude
Dynamics*, ch. on gyrostats; Wie, *Space Vehicle Dynamics and Control*, sec. 6.4)
-----------------------------------------------------------------------------
State: q = ``q_despun_to_inertial``, N's rate Omega = (w_x, w_y, 0) in N, hub + film
spin rate w_z (= rate of B relative to N), spin phase phi (x_B from x_N), flywheel rate
relative to B, nu. With H_z = I_s w_z + J_w (w_z + nu), the momentum in N is
H = (I_t w_x, I_t w_y, H_z) and ``dH/dt|_N + Omega x H = M`` gives::

    I_t dw_x/dt = M_x - w_y H_z        I_s dw_z/dt = M_z      (torque on the film)
    I_t dw_y/dt = M_y + w_x H_z        J_w d(w_z + nu)/dt = 0 (frictionless joint)
    dq/dt = q * (Omega, 0) / 2         dphi/dt = w_z

The 1 rad/s spin enters only through phi and H_z, never the attitude kinematics.

Integrator
----------
Fixed-step, 4th order: the symmetric composition of Yoshida (Phys. Lett. A 150, 1990)
of a Strang splitting into (i) the exact torque-free flow and (ii) the torque "kick"
(q, phi frozen, so M is constant and the kick is exact). The torque-free flow is
closed form: w_xy turns in N at H_z / I_t, and
``q(t) = q(0) * rot(H_N / |H|, |H| t / I_t) * rot(z, -H_z t / I_t)`` (N rotates about the
fixed H at |H|/I_t and about its own z at -H_z/I_t). Without torque the step is exact,
so |H| and the kinetic energy are conserved to round-off over any time (an RK4 step
at 0.05 s would lose ~1e-8 of |w_xy| per step to the 2 rad/s nutation). The
quaternion is normalised after each step. Each step uses 4 torque evaluations, like RK4.

Switching: the pattern is mapped onto the panels once per integration step
(:mod:`sail_dynamics.core.switching`, the one place that does it), for the phase the
film will have at mid-step (phase + w_z h / 2: the switching is clocked at the
integration rate and leads by half a period, so the step-mean torque has no phase
bias); within the step the panel states are held and turn with the film.

Single-sail and batch plants run the same functions: on floats (``math``) for one
sail, on numpy arrays of shape (N,) for N sails.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern

from . import film, switching
from .srp import Optics, PanelGeometry, srp_torque

__all__ = ["MultibodyState", "PatternBatch", "MultibodyPlant"]

_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
_YOSHIDA_W0 = 1.0 - 2.0 * _YOSHIDA_W1
# (kick, drift) fractions of the step: K D K D K D K.
_KICKS = (0.5 * _YOSHIDA_W1, 0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1),
          0.5 * (_YOSHIDA_W0 + _YOSHIDA_W1), 0.5 * _YOSHIDA_W1)
_DRIFTS = (_YOSHIDA_W1, _YOSHIDA_W0, _YOSHIDA_W1)
_SMALL_HALF_ANGLE = 1e-4  # below it, sin(x)/x by its series (error < x^4/120)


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
        return self.q_despun_to_inertial.shape[0] if self.q_despun_to_inertial.ndim == 2 else None

    def _components(self) -> list:
        """The 9 state scalars (floats or (N,) arrays) the integrator works on."""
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
        # Integrator output is finite by construction when its input was; skip checks
        # (and the frozen dataclass's __setattr__: this is on the stepping path).
        state = object.__new__(cls)
        fields = state.__dict__
        stack = np.stack if isinstance(x[0], np.ndarray) else (lambda v, axis: np.array(v))
        fields["q_despun_to_inertial"] = stack(x[0:4], axis=-1)
        fields["omega_despun_xy_rad_s"] = stack(x[4:6], axis=-1)
        fields["spin_rate_rad_s"] = np.asarray(x[6], dtype=float)
        fields["spin_phase_rad"] = np.asarray(x[7], dtype=float)
        fields["flywheel_rate_rad_s"] = np.asarray(x[8], dtype=float)
        return state


@dataclass(frozen=True)
class PatternBatch:
    """Reflectivity patterns of N sails, as arrays of shape (N,) (fields as in
    :class:`~sail_dynamics.core.command.ReflectivityPattern`)."""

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


@dataclass(frozen=True)
class _Model:
    """Constants the integrator needs, unpacked once."""

    inertia_transverse: float    # I_t of the whole spacecraft
    inertia_spin: float          # I_s of hub + film
    inertia_flywheel: float      # J_w, 0 without a flywheel
    flywheel_flag: float         # 1.0 with a flywheel, else 0.0
    sun: tuple                   # unit vector to the sun in I
    optics: "Optics | None"      # None: SRP off
    panel_count: int
    radial_moment_m3: float


class MultibodyPlant:
    """The 3-D plant of one sail or of a batch of sails; no ROS, no clock.

    Parameters
    ----------
    params : the sail.
    with_flywheel : add the compensating flywheel (see the module docstring).
    sun_direction_inertial : (3,) unit vector from the sail to the sun in I, fixed.
    srp_enabled : False switches solar pressure off (torque-free and analytic tests).

    Examples
    --------
    >>> plant = MultibodyPlant(SailParameters(), with_flywheel=True)
    >>> state = plant.initial_state()
    >>> pattern = ReflectivityPattern(1.77, math.pi, 0.1, 0.8)
    >>> state = plant.step(state, pattern, 1.0)      # 20 integration steps
    """

    def __init__(self, params: SailParameters, with_flywheel: bool = False,
                 sun_direction_inertial=(0.0, 0.0, 1.0), srp_enabled: bool = True):
        if not isinstance(params, SailParameters):
            raise ValueError(f"params must be a SailParameters, got {type(params).__name__}")
        sun = np.asarray(sun_direction_inertial, dtype=float)
        if sun.shape != (3,) or not np.all(np.isfinite(sun)) \
                or abs(np.linalg.norm(sun) - 1.0) > 1e-9:
            raise ValueError("sun_direction_inertial must be a finite unit vector of shape "
                             f"(3,), got {sun_direction_inertial!r}")
        self.params = params
        self.with_flywheel = bool(with_flywheel)
        self.sun_direction_inertial = sun / np.linalg.norm(sun)
        self.geometry = PanelGeometry.from_params(params)
        self._model = _Model(
            inertia_transverse=(params.sail_inertia_kg_m2 if self.with_flywheel
                                else params.inertia_transverse_kg_m2),
            inertia_spin=params.inertia_spin_kg_m2,
            inertia_flywheel=params.flywheel_inertia_spin_kg_m2 if self.with_flywheel else 0.0,
            flywheel_flag=1.0 if self.with_flywheel else 0.0,
            sun=tuple(self.sun_direction_inertial.tolist()),
            optics=Optics.from_params(params) if srp_enabled else None,
            panel_count=self.geometry.panel_count,
            radial_moment_m3=self.geometry.radial_moment_m3)
        self._initial_axis = self.spin_axis_inertial(self.initial_state())

    @property
    def inertia_transverse_kg_m2(self) -> float:
        """Total transverse inertia I_t of the spacecraft, kg*m^2."""
        return self._model.inertia_transverse

    # --- State ----------------------------------------------------------------------
    def initial_state(self, omega_despun_xy_rad_s=(0.0, 0.0),
                      batch_size: "int | None" = None) -> MultibodyState:
        """The sail before a turn: z_B tilted from the sun line by
        ``initial_sun_angle_rad`` about x_I (paper F1, eq. (8)), spinning at
        ``spin_rate_rad_s``, flywheel (if any) at ``-flywheel_momentum_ratio`` times the
        hub + film spin momentum. ``omega_despun_xy_rad_s`` (2,) adds a transverse rate
        (nutation). ``batch_size`` N gives a batch state of N copies."""
        p = self.params
        w = np.asarray(omega_despun_xy_rad_s, dtype=float)
        if w.shape != (2,) or not np.all(np.isfinite(w)):
            raise ValueError("omega_despun_xy_rad_s must be finite of shape (2,)")
        half = 0.5 * p.initial_sun_angle_rad
        q = np.array([math.sin(half), 0.0, 0.0, math.cos(half)])
        wheel_rel = 0.0
        if self.with_flywheel:
            wheel_abs = (-p.flywheel_momentum_ratio * p.inertia_spin_kg_m2 * p.spin_rate_rad_s
                         / p.flywheel_inertia_spin_kg_m2)
            wheel_rel = wheel_abs - p.spin_rate_rad_s
        if batch_size is None:
            return MultibodyState(q, w, p.spin_rate_rad_s, 0.0, wheel_rel)
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size = {batch_size!r}: must be a positive integer")
        n = batch_size
        return MultibodyState(np.tile(q, (n, 1)), np.tile(w, (n, 1)),
                              np.full(n, p.spin_rate_rad_s), np.zeros(n), np.full(n, wheel_rel))

    # --- Stepping -------------------------------------------------------------------
    def _substeps(self, dt_s) -> "tuple[int, float]":
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
                or not math.isfinite(dt_s) or dt_s <= 0.0:
            raise ValueError(f"dt_s = {dt_s!r}: must be a finite number > 0 s")
        n = max(1, math.ceil(dt_s / self.params.integration_step_s - 1e-9))
        return n, dt_s / n

    @staticmethod
    def _torque(external_torque_inertial_n_m, batch_size):
        if external_torque_inertial_n_m is None:
            return None
        m = np.asarray(external_torque_inertial_n_m, dtype=float)
        shape = (3,) if batch_size is None else (batch_size, 3)
        if m.shape != (3,) and m.shape != shape or not np.all(np.isfinite(m)):
            raise ValueError(f"external_torque_inertial_n_m must be finite of shape {shape}")
        if batch_size is None:
            return tuple(m.tolist())
        m = np.broadcast_to(m, shape)
        return (m[:, 0], m[:, 1], m[:, 2])

    def step(self, state: MultibodyState, pattern: ReflectivityPattern, dt_s: float,
             external_torque_inertial_n_m=None) -> MultibodyState:
        """Advance one sail by ``dt_s`` s.

        ``dt_s`` is split into ``ceil(dt_s / integration_step_s)`` equal integration
        steps. The pattern is held over ``dt_s`` and re-mapped onto the panels at each
        integration step. ``external_torque_inertial_n_m`` (3,) is an extra torque fixed
        in I, N*m (for tests and disturbance studies).
        """
        if not isinstance(state, MultibodyState) or state.batch_size is not None:
            raise ValueError("state must be a single-sail MultibodyState (use step_batch)")
        if not isinstance(pattern, ReflectivityPattern):
            raise ValueError(f"pattern must be a ReflectivityPattern, got {pattern!r}")
        n, h = self._substeps(dt_s)
        x = _integrate(state._components(),
                       (pattern.center_azimuth_rad, pattern.width_rad,
                        pattern.reflectivity_inside, pattern.reflectivity_outside),
                       self._torque(external_torque_inertial_n_m, None), n, h,
                       self._model, math)
        return MultibodyState._from_components(x)

    def step_batch(self, states: MultibodyState, patterns, dt_s: float,
                   external_torque_inertial_n_m=None) -> MultibodyState:
        """Advance N sails by ``dt_s`` s, vectorised over N; as :meth:`step`.

        ``patterns`` is one :class:`ReflectivityPattern` for all sails or a
        :class:`PatternBatch` of N; the torque is (3,) or (N, 3).
        """
        if not isinstance(states, MultibodyState) or states.batch_size is None:
            raise ValueError("states must be a batch MultibodyState (see initial_state)")
        nb = states.batch_size
        if isinstance(patterns, ReflectivityPattern):
            patterns = PatternBatch.repeat(patterns, nb)
        if not isinstance(patterns, PatternBatch):
            raise ValueError("patterns must be a ReflectivityPattern or a PatternBatch")
        pat = patterns._components()
        if any(np.shape(a) != (nb,) for a in pat):
            raise ValueError(f"patterns must hold arrays of shape ({nb},)")
        n, h = self._substeps(dt_s)
        x = _integrate(states._components(), pat,
                       self._torque(external_torque_inertial_n_m, nb), n, h, self._model, np)
        return MultibodyState._from_components(x)

    # --- Observations (single or batch states) ---------------------------------------
    def q_body_to_inertial(self, state: MultibodyState) -> np.ndarray:
        """Attitude of B in I, (4,) or (N, 4): q_despun_to_inertial * rot(z, phi)."""
        return attitude.q_body_to_inertial(state.q_despun_to_inertial, state.spin_phase_rad)

    def omega_body_rad_s(self, state: MultibodyState) -> np.ndarray:
        """Angular velocity of hub + film relative to I, in B, rad/s, (3,) or (N, 3)."""
        wx, wy = attitude.despun_to_body_xy(state.omega_despun_xy_rad_s[..., 0],
                                            state.omega_despun_xy_rad_s[..., 1],
                                            state.spin_phase_rad, np)
        return np.stack(np.broadcast_arrays(wx, wy, state.spin_rate_rad_s), axis=-1)

    def spin_axis_inertial(self, state: MultibodyState) -> np.ndarray:
        """z_B (the film normal, sunlit side) in I, (3,) or (N, 3)."""
        return attitude.rotate(state.q_despun_to_inertial, (0.0, 0.0, 1.0))

    def sun_angle_rad(self, state: MultibodyState) -> np.ndarray:
        """theta: angle between the sun line and z_B, rad, () or (N,)."""
        return attitude.angle_between(self.spin_axis_inertial(state),
                                      self.sun_direction_inertial)

    def momenta_despun(self, state: MultibodyState):
        """``(hub_film, flywheel)`` angular momenta about the centre of mass, in N,
        N*m*s, each (3,) or (N, 3). The flywheel assembly carries the transverse
        inertia I_t - I_x (zero without a flywheel)."""
        p, m = self.params, self._model
        w = state.omega_despun_xy_rad_s
        hub_n = np.concatenate([p.inertia_transverse_kg_m2 * w,
                                (m.inertia_spin * state.spin_rate_rad_s)[..., None]], axis=-1)
        wheel_n = np.concatenate([
            (m.inertia_transverse - p.inertia_transverse_kg_m2) * w,
            (m.inertia_flywheel * (state.spin_rate_rad_s + state.flywheel_rate_rad_s)
)[..., None]], axis=-1)
        return hub_n, wheel_n

    def momenta_inertial(self, state: MultibodyState):
        """``(hub_film, flywheel, total)`` angular momenta about the centre of mass, in I,
        N*m*s, each (3,) or (N, 3); see :meth:`momenta_despun`."""
        hub_n, wheel_n = self.momenta_despun(state)
        hub = attitude.rotate(state.q_despun_to_inertial, hub_n)
        wheel = attitude.rotate(state.q_despun_to_inertial, wheel_n)
        return hub, wheel, hub + wheel

    def kinetic_energy_j(self, state: MultibodyState) -> np.ndarray:
        """Rotational kinetic energy of all bodies, J, () or (N,)."""
        m = self._model
        w = state.omega_despun_xy_rad_s
        return 0.5 * (m.inertia_transverse * np.sum(w * w, axis=-1)
                      + m.inertia_spin * state.spin_rate_rad_s ** 2
                      + m.inertia_flywheel * (state.spin_rate_rad_s
                                              + state.flywheel_rate_rad_s) ** 2)

    def turn_angle_rad(self, state: MultibodyState) -> np.ndarray:
        """Angle z_B has turned from its initial direction, rad, () or (N,)."""
        return attitude.angle_between(self.spin_axis_inertial(state),
                                      self.spin_axis_inertial(self.initial_state()))

    def panel_reflectivities(self, state: MultibodyState,
                             pattern: ReflectivityPattern) -> np.ndarray:
        """Reflectivity of each panel (K,) of one sail for ``pattern`` at its spin phase."""
        return switching.panel_reflectivities(pattern, float(state.spin_phase_rad),
                                              self.geometry.panel_count)

    def switched_area_m2(self, state: MultibodyState, pattern: ReflectivityPattern) -> float:
        """Film area held away from ``reflectivity_high`` (it draws power), m^2."""
        count = switching.switched_panel_count(
            pattern.center_azimuth_rad, pattern.width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, float(state.spin_phase_rad),
            self.geometry.panel_count, self.params.reflectivity_high, math)
        return count * self.geometry.panel_area_m2

    def switching_power_w(self, state: MultibodyState, pattern: ReflectivityPattern) -> float:
        """Electric power of the switched panels, eq. (21): w_s * switched area, W."""
        return self.params.switching_power_w_m2 * self.switched_area_m2(state, pattern)

    def film_shape(self, state: MultibodyState, pattern: ReflectivityPattern):
        """Quasi-static film shape of one sail, ``(cause, FilmShape)``
        (:func:`.film.quasi_static_shape`): eq (5) for the sector as quantised to whole
        panels now, eq (28) for the transverse rate |omega_xy| of the spinning film."""
        spin = float(state.spin_rate_rad_s)
        if spin <= 0.0:
            raise ValueError(f"state.spin_rate_rad_s = {spin!r}: the film deflection "
                             "model needs a positive spin rate")
        _, count = switching.inside_panel_run(
            pattern.center_azimuth_rad, pattern.width_rad, float(state.spin_phase_rad),
            self.geometry.panel_count, math)
        return film.quasi_static_shape(
            self.params, count * self.geometry.panel_width_rad, pattern.reflectivity_inside,
            pattern.reflectivity_outside, float(self.sun_angle_rad(state)),
            float(np.linalg.norm(state.omega_despun_xy_rad_s)), spin)

    def observe(self, state: MultibodyState, time_s: float,
                film_now: film.FilmShape) -> SailObservation:
        """The model-independent snapshot the plant node publishes (one sail);
        ``film_now`` is the latest :meth:`film_shape`, whose edge values it carries."""
        rot = attitude.to_matrix(state.q_despun_to_inertial)   # one matrix for every vector
        hub_n, wheel_n = self.momenta_despun(state)
        hub, wheel = rot @ hub_n, rot @ wheel_n
        axis = rot[:, 2]
        w = state.omega_despun_xy_rad_s
        return SailObservation(
            time_s=float(time_s),
            q_despun_to_inertial=state.q_despun_to_inertial.copy(),
            omega_despun_rad_s=np.array([w[0], w[1], 0.0]),
            spin_rate_rad_s=float(state.spin_rate_rad_s),
            spin_phase_rad=float(state.spin_phase_rad) % (2.0 * math.pi),
            flywheel_rate_rad_s=float(state.flywheel_rate_rad_s),
            momentum_hub_film_n_m_s=hub, momentum_flywheel_n_m_s=wheel,
            momentum_total_n_m_s=hub + wheel,
            sun_angle_rad=attitude.angle_between(axis, self.sun_direction_inertial),
            turned_angle_rad=attitude.angle_between(axis, self._initial_axis),
            film_edge_angle_rad=film_now.edge_angle_rad,
            film_edge_deflection_m=film_now.edge_deflection_m,
            model="multibody", has_flywheel=self.with_flywheel)


# --- The integrator (the one place that integrates the 3-D model) ---------------------

def _drift(x, h, m: _Model, xp):
    """Exact torque-free flow over ``h`` s (see the module docstring)."""
    qx, qy, qz, qw, wx, wy, wz, phi, nu = x
    p = (m.inertia_spin * wz + m.inertia_flywheel * (wz + nu)) / m.inertia_transverse
    rate = xp.sqrt(wx * wx + wy * wy + p * p)           # |H| / I_t
    half = 0.5 * h * rate
    series = 0.5 * h * (1.0 - half * half / 6.0)
    if xp is math:
        s = series if abs(half) < _SMALL_HALF_ANGLE else math.sin(half) / rate
    else:
        s = np.where(np.abs(half) < _SMALL_HALF_ANGLE, series,
                     np.sin(half) / np.where(rate > 0.0, rate, 1.0))
    ax, ay, az, aw = wx * s, wy * s, p * s, xp.cos(half)
    bz, bw = -xp.sin(0.5 * p * h), xp.cos(0.5 * p * h)
    # step = rot(H_N, |H| h / I_t) * rot(z, -p h)
    step = attitude.multiply_z_components((ax, ay, az, aw), bz, bw)
    cos_ph, sin_ph = bw * bw - bz * bz, -2.0 * bz * bw
    return (*attitude.multiply_components((qx, qy, qz, qw), step),
            cos_ph * wx - sin_ph * wy, sin_ph * wx + cos_ph * wy,
            wz, phi + wz * h, nu)


def _kick(x, h, m: _Model, moment0, phi0, external, xp):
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


def _integrate(x, pattern, external, n_steps: int, h: float, m: _Model, xp):
    """``n_steps`` Yoshida steps of ``h`` s; the pattern is re-mapped at each step."""
    for _ in range(n_steps):
        # Map at the mid-step phase: the held sector then straddles the command over
        # the step, so the step-mean torque has no phase bias of w_z h / 2.
        phi0 = x[7] + 0.5 * h * x[6]
        moment0 = None
        if m.optics is not None:
            moment0 = switching.reflectivity_moment(*pattern, phi0, m.panel_count,
                                                    m.radial_moment_m3, xp)
        for i in range(3):
            x = _kick(x, _KICKS[i] * h, m, moment0, phi0, external, xp)
            x = _drift(x, _DRIFTS[i] * h, m, xp)
        x = _kick(x, _KICKS[3] * h, m, moment0, phi0, external, xp)
        qx, qy, qz, qw = x[0:4]
        inv = 1.0 / xp.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        x = (qx * inv, qy * inv, qz * inv, qw * inv) + tuple(x[4:])
    return x
