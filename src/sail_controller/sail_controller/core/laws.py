"""The control laws, and the registry from strategy to law. Plain numpy, no ROS.

Every law follows :class:`ControlLaw`: it is built once per goal, from the planned goal
(:class:`LawRequest`), and answers each control period's
:class:`~sail_core.observation.SailObservation` with a :class:`Decision`: the
reflectivity pattern in the despun frame N, the phase, the angle still to go, and
whether the goal is reached. A new law is a class with ``decide`` and a factory
registered for its :class:`~.reorient_action.Strategy` with :func:`register_law`.

The laws
--------
- :class:`OpenLoopTurn`: the paper's profile for Table 1 (eqs 7-21): hold the sector so
  that its torque points along the turn axis OM (eq 9) until the spin axis has turned
  by the commanded angle. It never brakes, as in the paper.
- :class:`OpenLoopFlywheelTurn`: the paper's profile for Table 2 (eqs 22-40): hold the
  sector until the sail's rate about the total momentum reaches ``max_sail_rate_rad_s``
  (eq 25 and the limit of eq 29), then let it turn freely until the attitude has turned
  by the commanded angle.
- :class:`ClosedLoopTurn`: a momentum-error law that arrives at the target and stops
  there (the paper never stops), flying a minimum-time (bang-bang) or minimum-energy
  (bang-coast-bang) profile onto a braking curve that knows the sun angle's fall-off.

- :class:`.tilt_law.HubTiltTurn`: the closed loop of the paper's with-flywheel model,
  where the torque moves the sail's rate through the hub's tilt (eqs 7, 25).

``Strategy.PAPER_OPEN_LOOP`` takes the first or the second by whether the flywheel is on
board; ``CLOSED_LOOP``, ``MINIMUM_TIME``, ``MINIMUM_ENERGY`` and
``LEAST_TIME_IN_BUDGET`` the third, with the plan of their aim, and on the paper's
with-flywheel model the fourth (MINIMUM_TIME only).

This file is long because the closed loop decides for one goal (``decide``) and for a
campaign's N cases (``decide_batch``) with the same operations, and the two must be read
side by side (src/sail_tools/test/test_batch_law.py holds them equal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Protocol, runtime_checkable

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.registry import Registry

from . import horizon, tilt_law
from .decision import Decision
from .geometry import paper_turn_axis, pattern_for_torque
from .model import SUN_EXPONENT, torque_at_normal_n_m, transverse_inertia_kg_m2
from .profile import COS_FLOOR, Arc, braking_speed_rad_s
from .reorient_action import ErrorCode, GoalError, Phase, Strategy
from .sectors import spin_momentum_n_m_s, turn_model
from .torque_estimate import HOLD_PERIODS, RATIO_BOUNDS, OneRatioEstimate, TorqueRatioEstimate

AXIS_MIN_NORM = 1e-12
"""|z x z_target| below this: the target is the present axis or its opposite."""

BRAKING_MARGIN = 0.97
"""The closed loop brakes as if the sector gave this fraction of the torque it estimates
(:mod:`.torque_estimate`): the 3-D film's torque ripples with the panels, the estimate
has noise, and a command may reach the film a few periods late."""

CRUISE_SCALES = np.concatenate([np.linspace(math.sqrt(RATIO_BOUNDS[0]), 1.0, 33)[:-1],
                                np.linspace(1.0, math.sqrt(RATIO_BOUNDS[1]), 33)])
"""The allowances, in multiples of the goal's, at which a closed loop within a time
allowance plans the model's cruise (:meth:`ClosedLoopTurn.cruise_rad_s`): the square
roots of the torque ratios the estimate may take, 1 among them."""

COAST_BAND_PERIODS = float(HOLD_PERIODS)
"""A closed loop coasting at its cruise rate starts the sector again only when the
momentum error exceeds this many periods' impulses; while it holds the sector, and
once the braking curve is within this many impulses' speed of the cruise rate, one
impulse. A command reaches the film up to 3 periods late in the campaigns: the ones
still on their way when the law stops asking land after it and throw the error past
a one-impulse band, and the law chattered between accelerating and braking through
the coast (the deadline's 0.5 rad turn at 3 periods of latency: 8.67 MJ against
2.63 MJ on time). On the braking curve a wider band would let the speed ride above
the curve into the final approach (+7 % on the paper model's 0.3 rad turn)."""


@dataclass(frozen=True)
class DecisionBatch:
    """:class:`Decision` for N cases at once (a Monte Carlo campaign), arrays (N,).

    Attributes
    ----------
    center_azimuth_rad : centre of the law's sector in N, rad (where not ``uniform``).
    uniform : the film is left uniform (coast, or arrived).
    phase : :class:`~.reorient_action.Phase` values.
    remaining_error_rad : angle still to go, rad.
    done : the goal is reached.
    """

    center_azimuth_rad: np.ndarray
    uniform: np.ndarray
    phase: np.ndarray
    remaining_error_rad: np.ndarray
    done: np.ndarray


@runtime_checkable
class ControlLaw(Protocol):
    """A law serving one goal. ``target_axis_inertial`` is the unit target of z_B in I,
    (3,): the result's ``final_error_rad`` is measured from it."""

    target_axis_inertial: np.ndarray

    def decide(self, obs: SailObservation) -> Decision:
        """The decision for the period that starts at ``obs``."""
        ...


@dataclass(frozen=True)
class LawRequest:
    """A planned goal: what a law is built from (:func:`~.goals.plan` makes it).

    Attributes
    ----------
    params : the controller's model of the sail (:mod:`.model`).
    start : the observation the goal started from.
    target_axis_inertial : (3,) unit target of z_B in I.
    turn_angle_rad : the commanded turn, rad: the angle from z_B at the start to the target.
    turn_axis_inertial : (3,) the paper's OM (eq 9) for a turn-angle goal, else None.
    sector_angle_rad : lambda, rad, in (0, 2 pi].
    control_period_s : the control period, s.
    arrive_tol_rad, rate_tol_rad_s : the closed loop's "arrived" (rad) and "stopped"
        (rad/s) tolerances.
    aim : MINIMUM_TIME, MINIMUM_ENERGY or LEAST_TIME_IN_BUDGET: what the closed loop's
        plan serves (:func:`.sectors.planned_turn`).
    time_allowance_s, energy_budget_j : the goal's limits, s and J (0 = none).
    cruise_rate_rad_s : the planned cruise rate of the closed loop, rad/s.
    """

    params: SailParameters
    start: SailObservation
    target_axis_inertial: np.ndarray
    turn_angle_rad: float
    turn_axis_inertial: Optional[np.ndarray]
    sector_angle_rad: float
    control_period_s: float
    arrive_tol_rad: float = 1e-3
    rate_tol_rad_s: float = 1e-5
    aim: Strategy = Strategy.MINIMUM_TIME
    time_allowance_s: float = 0.0
    energy_budget_j: float = 0.0
    cruise_rate_rad_s: float = math.inf


LawFactory = Callable[[LawRequest], ControlLaw]

LAWS = Registry("law")
"""The registry: the factory of the law that serves each strategy."""


def register_law(strategy: Strategy):
    """Decorator: register the decorated factory as the law of ``strategy``."""
    return LAWS.register(Strategy(strategy))


HORIZON_SAFETY = 2.0
"""An open-loop law's horizon (:meth:`OpenLoopTurn.horizon_s`) assumes the sail may
turn this many times faster than its model's torque over inertia: a dispersed sail
(inertias +-10 %, levels +-0.05) is at most ~1.3 times its model."""


BOUNDED_MODELS = {("paper", False), ("multibody", True)}
"""(model, flywheel) where an open-loop profile knows its horizon: the axis' rate grows
by at most the torque over the inertia it turns (measured over Table 1's and the 3-D
flywheel sail's 1 rad turns: 0.49 of :data:`HORIZON_SAFETY` times it) and the angle
turned at most at that rate. Not the paper's with-flywheel model, whose sail rate
follows the hub's tilt (eq 25: 38 times faster), nor the 3-D sail without the
flywheel, whose axis precesses (88 times N's rate): there the profile decides every
period."""


def time_to_cover_s(distance: float, rate: float, accel: float) -> float:
    """The least time in which a quantity at ``rate`` (>= 0) whose rate grows by at most
    ``accel`` (> 0) a second can change by ``distance`` (>= 0): the root of
    rate t + accel t^2 / 2 = distance, s."""
    return 2.0 * distance / (rate + math.sqrt(rate * rate + 2.0 * accel * distance))


# --------------------------------------------------------------------------------
class OpenLoopTurn:
    """The paper's Table 1 profile: the torque along a fixed axis (the paper's OM) until
    the spin axis has turned by ``turn_angle_rad`` (the commanded turn, rad) from where
    it was at the start.

    ``turn_axis_inertial``: the turn axis in I, (3,), any length; None takes the paper's
    OM (eq 9).
    """

    def __init__(self, params: SailParameters, start: SailObservation, turn_angle_rad: float,
                 sector_angle_rad: float, turn_axis_inertial=None):
        self.params, self.sector_angle_rad = params, sector_angle_rad
        self.turn_axis_inertial = paper_turn_axis(start, params) \
            if turn_axis_inertial is None \
            else np.asarray(turn_axis_inertial, float) / np.linalg.norm(turn_axis_inertial)
        self.start_spin_axis_inertial = start.spin_axis
        self.turn_angle_rad = turn_angle_rad
        self.target_axis_inertial = np.array(attitude.rotate_vector(
            self.turn_axis_inertial, turn_angle_rad, self.start_spin_axis_inertial))
        self.accel_bound_rad_s2 = HORIZON_SAFETY * torque_at_normal_n_m(
            params, sector_angle_rad, start.model) \
            / transverse_inertia_kg_m2(params, start.has_flywheel)
        """The fastest the axis' rate can grow, rad/s^2 (the torque at normal incidence
        over the inertia it turns, times :data:`HORIZON_SAFETY`)."""
        self.bounded = (start.model, start.has_flywheel) in BOUNDED_MODELS

    def turned_angle_rad(self, obs: SailObservation) -> float:
        """The angle z_B has turned since the start, rad."""
        return attitude.angle_between(self.start_spin_axis_inertial, obs.spin_axis)

    def horizon_s(self, obs: SailObservation, decision: Decision) -> float:
        """How long ``decision`` (of ``obs``) stands, s: the profile holds one sector
        until the angle turned reaches the commanded one, and the angle cannot grow
        faster than the axis' rate, whose own growth is bounded (eq 7: torque over
        inertia, :attr:`accel_bound_rad_s2`); 0 (decide every period) where that does
        not hold (:data:`BOUNDED_MODELS`). The sector follows the state only through the
        frame N, which the paper's model holds fixed; the 3-D one turns it slowly, and
        a schedule holds the sector of its start (src/sail_tools/test/test_schedules.py
        checks the horizon against every period's decision)."""
        if decision.done or not self.bounded:
            return 0.0
        return time_to_cover_s(decision.remaining_error_rad,
                               float(np.linalg.norm(obs.omega_inertial_rad_s)),
                               self.accel_bound_rad_s2)

    def decide(self, obs: SailObservation) -> Decision:
        remaining_rad = self.turn_angle_rad - self.turned_angle_rad(obs)
        if remaining_rad <= 0.0:
            return Decision(ReflectivityPattern.uniform(self.params.reflectivity_high),
                            Phase.HOLD, 0.0, True)
        return Decision(pattern_for_torque(self.turn_axis_inertial, obs, self.sector_angle_rad,
                                           self.params), Phase.ACCELERATE, remaining_rad)


class OpenLoopFlywheelTurn(OpenLoopTurn):
    """The paper's Table 2 profile: the torque along OM while the sail's rate is below
    ``max_sail_rate_rad_s`` (eq 25, with the limit that keeps eq 29 small), then a free
    turn until the attitude has turned by ``turn_angle_rad``."""

    def horizon_s(self, obs: SailObservation, decision: Decision) -> float:
        """:meth:`OpenLoopTurn.horizon_s`, and while the sector is held, no later than
        the rate could reach ``max_sail_rate_rad_s`` (the end of the torque)."""
        horizon_s = super().horizon_s(obs, decision)
        if decision.phase != Phase.CONTROL:
            return horizon_s
        rate_rad_s = float(np.linalg.norm(obs.omega_inertial_rad_s))
        return min(horizon_s, (self.params.max_sail_rate_rad_s - rate_rad_s)
                   / self.accel_bound_rad_s2)

    def __init__(self, params: SailParameters, start: SailObservation, *args, **kwargs):
        super().__init__(params, start, *args, **kwargs)
        self.start_rotation = start.rotation
        self.controlling = True

    def turned_angle_rad(self, obs: SailObservation) -> float:
        """With the flywheel the sail turns about its total momentum, not about OM: the
        angle turned is that of the rotation from the start attitude to this one (the
        paper's vartheta, eqs 36-38), rad."""
        return attitude.rotation_angle_rad(self.start_rotation.T @ obs.rotation)

    def decide(self, obs: SailObservation) -> Decision:
        remaining_rad = self.turn_angle_rad - self.turned_angle_rad(obs)
        if remaining_rad <= 0.0:
            return Decision(ReflectivityPattern.uniform(self.params.reflectivity_high),
                            Phase.HOLD, 0.0, True)
        rate_rad_s = float(np.linalg.norm(obs.omega_inertial_rad_s))
        if self.controlling and rate_rad_s >= self.params.max_sail_rate_rad_s:
            self.controlling = False
        if self.controlling:
            return Decision(pattern_for_torque(self.turn_axis_inertial, obs,
                                               self.sector_angle_rad, self.params),
                            Phase.CONTROL, remaining_rad)
        return Decision(ReflectivityPattern.uniform(self.params.reflectivity_high),
                        Phase.FREE_TURN, remaining_rad)


class ClosedLoopTurn:
    """A momentum-error law that brings the spin axis onto ``target_axis_inertial`` and
    stops there, flying the profile of :mod:`.profile` that serves its aim.

    Let z be the spin axis, omega_t the rate of N (the axis' angular velocity) and I_t
    the transverse inertia the torque turns. The part of the momentum the law steers is

        H = h z + I_t omega_t,   h = H_total . z  (0 for the paper model, whose eq (7)
                                                   ignores the spin's gyroscopic stiffness)

    and it asks for  H_d = h z_T + I_t v e_hat,  where e is the angle to the target,
    e_hat the axis that turns z onto z_T, and v the rate it wants now:

        v = min(cruise rate, braking speed of the arc still to go a period from now)

    The braking speed is the energy integral of the torque along the arc to the target
    (:func:`.profile.braking_speed_rad_s`: its cos^n fall-off with the sun angle
    included), at ``braking_margin`` of the torque the sail is seen to give: the
    model's times the ratio rho that :class:`.torque_estimate.TorqueRatioEstimate`
    takes from the rate changes of the periods the sector was held (1 until it has
    seen any; bounded), so that a sail weaker than its model still stops on the
    target instead of passing it. The cruise rate is the
    plan's (:func:`.sectors.planned_turn`): the peak rate (unlimited but for
    ``max_sail_rate_rad_s``) for MINIMUM_TIME, the slowest that meets the allowance for
    MINIMUM_ENERGY, the fastest the budget pays for for LEAST_TIME_IN_BUDGET. The
    torque, which can only lie in the film plane, is commanded along the film-plane part
    of H_d - H at full sector while that part exceeds one period's impulse (rho times
    the model's) at the present sun angle; else the film is left uniform (coast, no
    power); coasting at the cruise rate, it starts again only when the part exceeds
    ``coast_band_periods`` impulses (a band that the commands still on their way when
    the coast began do not cross). For a free body
    this flies bang-coast-bang onto the braking curve; for the spinning body without
    flywheel (h >> I_t omega_t) it steers the momentum and the axis precesses after it.
    Done when e <= ``arrive_tol_rad`` and |omega_t| <= ``rate_tol_rad_s``.

    The law keeps the estimate between periods: :meth:`decide` must see each period's
    observation once, in order (the controller calls it once per new state), or the
    one that ends a schedule (:meth:`horizon_periods`, :meth:`hold`), and
    :meth:`decide_batch` the same N cases every period.
    """

    def __init__(self, params: SailParameters, target_axis_inertial, sector_angle_rad: float,
                 control_period_s: float, arrive_tol_rad: float = 1e-3,
                 rate_tol_rad_s: float = 1e-5, cruise_rate_rad_s: float = math.inf,
                 model: str = "multibody", has_flywheel: bool = False,
                 braking_margin: float = BRAKING_MARGIN,
                 estimate_hold_periods: int = HOLD_PERIODS,
                 coast_band_periods: float = COAST_BAND_PERIODS,
                 cruise_table: Optional[tuple] = None):
        t = np.asarray(target_axis_inertial, dtype=float)
        n = float(np.linalg.norm(t))
        if not (math.isfinite(n) and n > 0.0):
            raise ValueError(f"target_axis_inertial = {list(t)!r}: must be a finite non-zero "
                             "vector")
        if not 0.0 < braking_margin <= 1.0:
            raise ValueError(f"braking_margin = {braking_margin!r}: must lie in (0, 1]")
        if not coast_band_periods >= 1.0:
            raise ValueError(f"coast_band_periods = {coast_band_periods!r}: must be >= 1")
        self.params, self.sector_angle_rad = params, sector_angle_rad
        self.control_period_s = control_period_s
        self.target_axis_inertial = t / n
        self.arrive_tol_rad, self.rate_tol_rad_s = arrive_tol_rad, rate_tol_rad_s
        self.cruise_rate_rad_s = min(cruise_rate_rad_s, params.max_sail_rate_rad_s)
        self.inertia_kg_m2 = transverse_inertia_kg_m2(params, has_flywheel)
        self.torque_n_m = torque_at_normal_n_m(params, sector_angle_rad, model)
        self.exponent = SUN_EXPONENT[model]
        self.braking_gain_rad_s2 = braking_margin * self.torque_n_m / self.inertia_kg_m2
        """The braking gain of the model's sail, rad/s^2; the law brakes on rho times it."""
        self.uniform = ReflectivityPattern.uniform(params.reflectivity_high)
        self.estimate_hold_periods = estimate_hold_periods
        self.estimate = OneRatioEstimate(self.torque_n_m, control_period_s,
                                         estimate_hold_periods)
        self.coast_band_periods = float(coast_band_periods)
        self.cruise_table = cruise_table
        """None, or (s, v): the model's cruise rates v (rad/s) of the allowance times
        each s (ascending, over the square roots of RATIO_BOUNDS): see :meth:`cruise_rad_s`."""
        self._coasting = False
        self._impulses: list = []        # the last rollout's model impulses, summed
        self._batch_estimate: Optional[TorqueRatioEstimate] = None
        self._batch_coasting: Optional[np.ndarray] = None

    def cruise_rad_s(self, ratio):
        """The cruise rate for a sail ``ratio`` (scalar or (N,)) times the model's torque
        over inertia, rad/s. A plan's cruise is the model's; with a table (a goal within
        a time allowance T) it is the ratio's sail's own plan: a sail of gain rho g flies
        the model's motion with time scaled by 1/sqrt(rho) (v dv/ds = rho g f(s); t =
        tau / sqrt(rho), v = sqrt(rho) u), so its slowest cruise within T is sqrt(rho)
        times the model's within sqrt(rho) T (linear in the table's 65 allowances). A
        sail weaker than the model otherwise overran the deadline (the campaign's 28 %
        failures, up to 2.4 % late)."""
        if self.cruise_table is None:
            return self.cruise_rate_rad_s
        scales, rates = self.cruise_table
        root = np.sqrt(ratio)
        return np.minimum(root * np.interp(root, scales, rates), self.params.max_sail_rate_rad_s)

    def decide(self, obs: SailObservation) -> Decision:
        z, target = obs.spin_axis, self.target_axis_inertial
        error_rad = attitude.angle_between(z, target)
        omega_t_rad_s = obs.omega_inertial_rad_s
        inertia_kg_m2 = self.inertia_kg_m2
        h_n_m_s = spin_momentum_n_m_s(obs)
        uniform = self.uniform
        momentum_n_m_s = h_n_m_s * z + inertia_kg_m2 * omega_t_rad_s
        cos_n = max(obs.cos_sun_angle, COS_FLOOR) ** self.exponent
        ratio = self.estimate.observe_one(obs.time_s, momentum_n_m_s.tolist(), cos_n)

        if error_rad <= self.arrive_tol_rad \
                and attitude.norm3(omega_t_rad_s) <= self.rate_tol_rad_s:
            self.estimate.commanded_one(None)
            return Decision(uniform, Phase.HOLD, error_rad, True)

        axis = attitude.cross3(z, target)
        axis_norm = attitude.norm3(axis)
        e_hat = axis / axis_norm if axis_norm > AXIS_MIN_NORM else np.zeros(3)
        closing_rad_s = float(np.dot(omega_t_rad_s, e_hat))
        to_go = Arc.from_end(target, z, obs.sun_direction_inertial, self.exponent)
        ahead_rad = max(error_rad - max(closing_rad_s, 0.0) * self.control_period_s, 0.0)
        braking_rad_s = float(braking_speed_rad_s(to_go, ratio * self.braking_gain_rad_s2,
                                                  ahead_rad))
        cruise_rad_s = float(self.cruise_rad_s(ratio))
        speed_rad_s = min(cruise_rad_s, braking_rad_s)

        wanted_n_m_s = h_n_m_s * target + inertia_kg_m2 * speed_rad_s * e_hat
        error_n_m_s = wanted_n_m_s - momentum_n_m_s
        in_plane_n_m_s = error_n_m_s - np.dot(error_n_m_s, z) * z
        impulse_n_m_s = ratio * self.torque_n_m * cos_n * self.control_period_s
        in_plane_norm = attitude.norm3(in_plane_n_m_s)
        # Cruising: a band's overspeed above the cruise stays below the braking curve.
        cruising = cruise_rad_s + self.coast_band_periods * impulse_n_m_s \
            / inertia_kg_m2 < braking_rad_s
        band = self.coast_band_periods if self._coasting and cruising else 1.0
        self._coasting = in_plane_norm <= band * impulse_n_m_s
        if self._coasting:
            self.estimate.commanded_one(None)
            return Decision(uniform, Phase.COAST, error_rad)
        phase = Phase.ACCELERATE if np.dot(in_plane_n_m_s, e_hat) >= 0.0 else Phase.BRAKE
        pattern = pattern_for_torque(in_plane_n_m_s, obs, self.sector_angle_rad, self.params)
        self.estimate.commanded_one(None if pattern.is_uniform
                                    else (in_plane_n_m_s / in_plane_norm).tolist())
        return Decision(pattern, phase, error_rad)

    def horizon_periods(self, obs: SailObservation, decision: Decision,
                        max_periods: int) -> int:
        """How many periods, 1 to ``max_periods``, ``decision`` (just decided at ``obs``)
        stands on the law's own model (:func:`.horizon.rollout_periods`; 1 for the 3-D
        sail without flywheel)."""
        periods, self._impulses = horizon.rollout_periods(
            self, obs, decision, min(max_periods, horizon.HORIZON_MAX_PERIODS))
        return periods

    def hold(self, periods: int) -> None:
        """The last decision is commanded for ``periods`` periods: the observation that
        ends them is one interval for the torque estimate, whose model impulse the
        rollout of :meth:`horizon_periods` predicted."""
        if periods > 1:
            self.estimate.held(periods, self._impulses[periods - 1])

    def telemetry(self, obs: SailObservation, decision: Decision) -> Decision:
        """What the law reports of a state inside the schedule of ``decision``, without
        deciding (its estimate and band see only the state that ends the schedule):
        the held decision, at this state's error."""
        return Decision(decision.pattern, decision.phase,
                        attitude.angle_between(obs.spin_axis, self.target_axis_inertial))

    def decide_batch(self, rotation, omega_despun_rad_s, spin_momentum_n_m_s,
                     sun_direction_inertial, time_s) -> DecisionBatch:
        """:meth:`decide` for N cases of one campaign at once, the same operations on
        arrays: ``rotation`` (N, 3, 3) N -> I, ``omega_despun_rad_s`` (N, 3),
        ``spin_momentum_n_m_s`` (N,) (h, :func:`.sectors.spin_momentum_n_m_s`), the sun
        (3,) in I, ``time_s`` the time of the observations, s (scalar or (N,)). Each
        case has its own torque estimate, kept by this law between calls: the same N
        cases, in the same order, every period (a different N raises ValueError).
        Row sums stand for the single case's BLAS dots, so a value may differ in its
        last bits (src/sail_tools/test/test_batch_law.py: equal to 1e-12 over flown
        turns)."""
        z = rotation[:, :, 2]
        n = z.shape[0]
        if self._batch_estimate is None:
            self._batch_estimate = TorqueRatioEstimate(n, self.torque_n_m,
                                                       self.control_period_s,
                                                       self.estimate_hold_periods)
            self._batch_coasting = np.zeros(n, bool)
        elif self._batch_estimate.cases != n:
            raise ValueError(f"rotation holds {n} cases: this law's batch has "
                             f"{self._batch_estimate.cases}")
        target = self.target_axis_inertial
        error_rad = attitude.angle_between(z, np.broadcast_to(target, z.shape))
        omega_t = np.einsum("nij,nj->ni", rotation, omega_despun_rad_s)
        h = np.asarray(spin_momentum_n_m_s, dtype=float)[:, None]
        momentum_n_m_s = h * z + self.inertia_kg_m2 * omega_t
        cos_n = np.maximum(z @ np.asarray(sun_direction_inertial, float),
                           COS_FLOOR) ** self.exponent
        ratio = self._batch_estimate.observe(time_s, momentum_n_m_s, cos_n)
        done = (error_rad <= self.arrive_tol_rad) \
            & (np.linalg.norm(omega_t, axis=1) <= self.rate_tol_rad_s)
        axis = np.cross(z, target)
        axis_norm = np.linalg.norm(axis, axis=1)
        turnable = axis_norm > AXIS_MIN_NORM
        e_hat = np.where(turnable[:, None], axis / np.where(turnable, axis_norm, 1.0)[:, None],
                         0.0)
        closing = np.sum(omega_t * e_hat, axis=1)
        to_go = Arc.from_end(np.broadcast_to(target, z.shape), z, sun_direction_inertial,
                             self.exponent)
        ahead = np.maximum(error_rad - np.maximum(closing, 0.0) * self.control_period_s, 0.0)
        braking = braking_speed_rad_s(to_go, ratio * self.braking_gain_rad_s2, ahead)
        cruise = self.cruise_rad_s(ratio)
        speed = np.minimum(cruise, braking)
        error_n_m_s = (h * target + self.inertia_kg_m2 * speed[:, None] * e_hat
                       - momentum_n_m_s)
        in_plane = error_n_m_s - np.sum(error_n_m_s * z, axis=1)[:, None] * z
        impulse = ratio * self.torque_n_m * cos_n * self.control_period_s
        despun = np.einsum("nji,nj->ni", rotation, in_plane)
        flat = np.hypot(despun[:, 0], despun[:, 1]) == 0.0
        in_plane_norm = np.linalg.norm(in_plane, axis=1)
        cruising = cruise + self.coast_band_periods * impulse \
            / self.inertia_kg_m2 < braking
        coast = in_plane_norm <= np.where(self._batch_coasting & cruising,
                                          self.coast_band_periods, 1.0) * impulse
        self._batch_coasting = coast
        uniform = done | coast | flat
        self._batch_estimate.commanded(np.where(
            uniform[:, None], 0.0, in_plane / np.where(uniform, 1.0, in_plane_norm)[:, None]))
        # sector_center_for_torque_azimuth, on arrays: remainder(azimuth + pi/2, 2 pi).
        shifted = np.arctan2(despun[:, 1], despun[:, 0]) + 0.5 * math.pi
        center = shifted - 2.0 * math.pi * np.round(shifted / (2.0 * math.pi))
        phase = np.where(done, Phase.HOLD, np.where(
            coast, Phase.COAST,
            np.where(np.sum(in_plane * e_hat, axis=1) >= 0.0, Phase.ACCELERATE,
                     Phase.BRAKE)))
        return DecisionBatch(center, uniform, phase, error_rad, done)


# --------------------------------------------------------------------------------
@register_law(Strategy.PAPER_OPEN_LOOP)
def paper_open_loop(request: LawRequest) -> ControlLaw:
    """The paper's profile: Table 2's with the flywheel on board, Table 1's without.
    The turn is about OM for a turn-angle goal, else about z x z_target."""
    axis = request.turn_axis_inertial
    if axis is None:
        axis = np.cross(request.start.spin_axis, request.target_axis_inertial)
        if np.linalg.norm(axis) < AXIS_MIN_NORM:
            raise GoalError(ErrorCode.INVALID_GOAL, "the target is the present axis (or its "
                            "opposite): no turn axis for the open-loop profile")
    law_type = OpenLoopFlywheelTurn if request.start.has_flywheel else OpenLoopTurn
    return law_type(request.params, request.start, request.turn_angle_rad,
                    request.sector_angle_rad, axis)


@register_law(Strategy.CLOSED_LOOP)
@register_law(Strategy.MINIMUM_TIME)
@register_law(Strategy.MINIMUM_ENERGY)
@register_law(Strategy.LEAST_TIME_IN_BUDGET)
def closed_loop(request: LawRequest) -> ControlLaw:
    """:class:`ClosedLoopTurn` onto the target, at the planned sector and cruise rate.

    On the paper's with-flywheel model the sail turns at omega_sail(theta1) of the
    momentum triangle (eq 25), a function of the hub's tilt, which the torque moves
    through its second derivative (eq 7): a law that steers momentum at I_sail turns it
    the wrong way, and :func:`.tilt_law.hub_tilt_turn` flies it instead."""
    if request.start.model == "paper" and request.start.has_flywheel:
        return tilt_law.hub_tilt_turn(request)
    table = None
    if request.aim == Strategy.MINIMUM_ENERGY and request.time_allowance_s > 0.0 \
            and math.isfinite(request.cruise_rate_rad_s):
        model = turn_model(request.params, request.start, request.target_axis_inertial,
                           request.sector_angle_rad)
        table = (CRUISE_SCALES, model.within_time(
            request.time_allowance_s * CRUISE_SCALES).cruise_rate_rad_s)
    return ClosedLoopTurn(request.params, request.target_axis_inertial,
                          request.sector_angle_rad, request.control_period_s,
                          request.arrive_tol_rad, request.rate_tol_rad_s,
                          request.cruise_rate_rad_s, request.start.model,
                          request.start.has_flywheel, cruise_table=table)
