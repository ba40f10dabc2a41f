"""The 3-D multibody model: spinning hub + film, optional flywheel, panelled SRP.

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

Frames (see :mod:`sail_core.frames`): inertial I, body B, despun N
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

Integration and switching
-------------------------
:mod:`.multibody_integrator` integrates these equations (exact torque-free drift,
torque kick, Yoshida composition); :mod:`.switching` maps the pattern onto the panels
once per substep for the film's mid-substep phase and owns the substep schedule. The
switched area a step books is the time-mean of the areas the integrator mapped.

Single-sail and batch steps run the same arithmetic, bit for bit: one sail on floats, or
N sails in vectorized loops (:mod:`.multibody_integrator`).
"""

from __future__ import annotations

import math

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern

from . import film, switching
from .multibody_integrator import IntegratorConstants, integrate
from .multibody_state import MultibodyState, PatternBatch
from .plant import Step
from .srp import Optics, PanelGeometry

__all__ = ["MultibodyState", "PatternBatch", "MultibodyModel"]

_new_step = tuple.__new__


class MultibodyModel:
    """The 3-D model of one sail or of a batch of sails; no ROS, no clock. Implements
    :class:`.plant.Plant` (one sail) and steps batches with :meth:`step_batch`.

    Parameters
    ----------
    params : the sail.
    with_flywheel : add the compensating flywheel (see the module docstring).
    sun_direction_inertial : (3,) unit vector from the sail to the sun in I, fixed.
    srp_enabled : False switches solar pressure off (torque-free and analytic tests).

    Examples
    --------
    >>> model = MultibodyModel(SailParameters(), with_flywheel=True)
    >>> state = model.initial_state()
    >>> pattern = ReflectivityPattern(1.77, math.pi, 0.1, 0.8)
    >>> state, area_m2 = model.step(state, pattern, 1.0)      # 20 integration steps
    """

    name = "multibody"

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
        self.has_flywheel = bool(with_flywheel)
        self.sun_direction_inertial = sun / np.linalg.norm(sun)
        self.geometry = PanelGeometry.from_params(params)
        self._model = IntegratorConstants(
            inertia_transverse=(params.sail_inertia_kg_m2 if self.has_flywheel
                                else params.inertia_transverse_kg_m2),
            inertia_spin=params.inertia_spin_kg_m2,
            inertia_flywheel=params.flywheel_inertia_spin_kg_m2 if self.has_flywheel else 0.0,
            flywheel_flag=1.0 if self.has_flywheel else 0.0,
            sun=tuple(self.sun_direction_inertial.tolist()),
            optics=Optics.from_params(params) if srp_enabled else None,
            panel_count=self.geometry.panel_count,
            radial_moment_m3=self.geometry.radial_moment_m3)
        self._kernel = self._model.kernel_constants()
        self._schedule = (math.nan, 0, 0.0)   # (dt_s, n, h) of the last step's length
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
        if self.has_flywheel:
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
             external_torque_inertial_n_m=None) -> Step:
        """Advance one sail by ``dt_s`` s; return the new state and the step's time-mean
        switched area, m^2.

        ``dt_s`` is cut into the substeps of :func:`.switching.substep_schedule`
        (``ceil(dt_s / integration_step_s)`` equal steps). The pattern is held over
        ``dt_s`` and re-mapped onto the panels at each substep; the area is the mean of
        the areas so mapped. ``external_torque_inertial_n_m`` (3,) is an extra torque
        fixed in I, N*m (for tests and disturbance studies).
        """
        if not isinstance(state, MultibodyState) or state.batch_size is not None:
            raise ValueError("state must be a single-sail MultibodyState (use step_batch)")
        if not isinstance(pattern, ReflectivityPattern):
            raise ValueError(f"pattern must be a ReflectivityPattern, got {pattern!r}")
        schedule = self._schedule
        if type(dt_s) is not float or dt_s != schedule[0]:
            # A new step length (or not a float: substep_schedule checks it each time).
            schedule = self._schedule = (
                dt_s, *switching.substep_schedule(dt_s, self.params.integration_step_s))
        _, n, h = schedule
        x, inside = integrate(state._components(),
                              (pattern.center_azimuth_rad, pattern.width_rad,
                               pattern.reflectivity_inside, pattern.reflectivity_outside),
                              self._torque(external_torque_inertial_n_m, None), n, h,
                              self._model, constants=self._kernel)
        # tuple.__new__: Step's own __new__ is Python code, this is the stepping path.
        return _new_step(Step, (MultibodyState._from_components(x), switching.mean_switched_area_m2(
            inside, n, pattern.reflectivity_inside, pattern.reflectivity_outside,
            self._model.panel_count, self.geometry.panel_area_m2,
            self.params.reflectivity_high)))

    def step_batch(self, states: MultibodyState, patterns, dt_s: float,
                   external_torque_inertial_n_m=None) -> Step:
        """Advance N sails by ``dt_s`` s, vectorised over N; as :meth:`step` (the
        switched areas have shape (N,)).

        ``patterns`` is one :class:`ReflectivityPattern` for all sails or a
        :class:`PatternBatch` of N; the torque is (3,) or (N, 3).
        """
        if not isinstance(states, MultibodyState) or states.batch_size is None:
            raise ValueError("states must be a batch MultibodyState (see initial_state)")
        nb = states.batch_size
        if isinstance(patterns, ReflectivityPattern):
            # One pattern for all: its floats broadcast against the states' arrays.
            pat = (patterns.center_azimuth_rad, patterns.width_rad,
                   patterns.reflectivity_inside, patterns.reflectivity_outside)
        elif isinstance(patterns, PatternBatch):
            pat = patterns._components()
            if any(np.shape(a) != (nb,) for a in pat):
                raise ValueError(f"patterns must hold arrays of shape ({nb},)")
        else:
            raise ValueError("patterns must be a ReflectivityPattern or a PatternBatch")
        n, h = switching.substep_schedule(dt_s, self.params.integration_step_s)
        x, inside = integrate(states._components(), pat,
                              self._torque(external_torque_inertial_n_m, nb), n, h,
                              self._model, batch=True, constants=self._kernel)
        return Step(MultibodyState._from_components(x), switching.mean_switched_area_m2(
            inside, n, pat[2], pat[3], self._model.panel_count, self.geometry.panel_area_m2,
            self.params.reflectivity_high))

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

    def turned_angle_rad(self, state: MultibodyState) -> np.ndarray:
        """Angle z_B has turned from its initial direction, rad, () or (N,)."""
        return attitude.angle_between(self.spin_axis_inertial(state),
                                      self.spin_axis_inertial(self.initial_state()))

    def panel_reflectivities(self, state: MultibodyState,
                             pattern: ReflectivityPattern) -> np.ndarray:
        """Reflectivity of each panel (K,) of one sail for ``pattern`` at its spin phase."""
        return switching.panel_reflectivities(pattern, float(state.spin_phase_rad),
                                              self.geometry.panel_count)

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
            self.geometry.panel_count)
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
            model="multibody", has_flywheel=self.has_flywheel)
