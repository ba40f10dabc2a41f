"""Reorientation laws of the sail controller: plain numpy, no ROS.

The controller sees the sail only through what the plant (or a user's estimator)
reports: the attitude of the non-spinning frame N, its angular velocity, and the
momentum. It answers every control period with a reflectivity pattern in N, which
the plant maps onto the spinning film.

Frames and conventions are those of the messages (``sail_msgs``): inertial I, body B
(z_B = spin axis = film normal), non-spinning N with z_N = z_B. A *low*-reflectivity
sector centred at azimuth psi in N gives a torque along the in-plane direction at
azimuth psi - pi/2 (ReflectivityCommand.msg); :func:`pattern_for_torque` inverts that.

Strategies
----------
- :class:`OpenLoopTurn`: the paper's profile for Table 1 (eqs 7-21): hold the sector
  so that its torque points along the turn axis OM (eq 9) until the spin axis has
  turned by the target angle. It never brakes, as in the paper.
- :class:`OpenLoopFlywheelTurn`: the paper's profile for Table 2 (eqs 22-40): hold the
  sector until the sail's rate about the total momentum reaches
  ``max_sail_rate_rad_s`` (eq 25 and the limit of eq 29), then let it turn freely
  until the spin axis has turned by the target angle.
- :class:`ClosedLoopTurn`: a momentum-error law that arrives at the target and stops
  there (the paper never stops). See its docstring.

Sector selection: :func:`choose_sector_angle` takes the least energy that meets a time
allowance, from the controller's model of the torque (eq 1) and power (eq 21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

SPEED_OF_LIGHT_M_S = 299_792_458.0
TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class SailModel:
    """What the controller assumes about the sail (SI units; the paper's defaults).

    Names are those of the plant's parameter set, so one YAML file can serve both.
    This is the controller's *model*; it need not equal the plant's truth.
    """

    solar_flux_w_m2: float = 1353.0
    film_radius_m: float = 25.0
    hub_radius_m: float = 5.0
    reflectivity_high: float = 0.8
    reflectivity_low: float = 0.1
    inertia_spin_kg_m2: float = 20000.0
    inertia_transverse_kg_m2: float = 10000.0
    sail_inertia_kg_m2: float = 40000.0
    flywheel_momentum_ratio: float = 1.0
    switching_power_w_m2: float = 7.0
    turn_axis_angle_rad: float = 0.2
    max_sail_rate_rad_s: float = 3.5e-3

    def __post_init__(self):
        for name, value in self.__dict__.items():
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"SailModel.{name} = {value!r}: must be a finite number")
        if not 0.0 < self.hub_radius_m < self.film_radius_m:
            raise ValueError(f"SailModel.hub_radius_m = {self.hub_radius_m!r}: must lie in "
                             f"(0, film_radius_m = {self.film_radius_m!r})")
        if not 0.0 <= self.reflectivity_low < self.reflectivity_high <= 1.0:
            raise ValueError(f"SailModel.reflectivity_low = {self.reflectivity_low!r}: must "
                             f"lie in [0, reflectivity_high = {self.reflectivity_high!r})")
        for name in ("solar_flux_w_m2", "inertia_spin_kg_m2", "inertia_transverse_kg_m2",
                     "sail_inertia_kg_m2", "max_sail_rate_rad_s"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"SailModel.{name} = {getattr(self, name)!r}: must be > 0")
        if self.flywheel_momentum_ratio < 0.0:
            raise ValueError("SailModel.flywheel_momentum_ratio = "
                             f"{self.flywheel_momentum_ratio!r}: must be >= 0")
        if self.switching_power_w_m2 < 0.0:
            raise ValueError(f"SailModel.switching_power_w_m2 = {self.switching_power_w_m2!r}:"
                             " must be >= 0")

    def torque_n_m(self, sector_angle_rad: float) -> float:
        """Eq (1) at theta = 0: |dM_n| = S (N1 - N2)(R_f^3 - R_h^3) lambda / (3 c), N*m."""
        return (self.solar_flux_w_m2 * (self.reflectivity_high - self.reflectivity_low)
                * (self.film_radius_m ** 3 - self.hub_radius_m ** 3) * sector_angle_rad
                / (3.0 * SPEED_OF_LIGHT_M_S))

    def power_w(self, sector_angle_rad: float) -> float:
        """Eq (21): w_s * lambda/2 * (R_f^2 - R_h^2), W."""
        return (self.switching_power_w_m2 * 0.5 * sector_angle_rad
                * (self.film_radius_m ** 2 - self.hub_radius_m ** 2))

    def transverse_inertia_kg_m2(self, has_flywheel: bool) -> float:
        """Inertia the torque turns: the whole sail with the flywheel, hub + film without."""
        return self.sail_inertia_kg_m2 if has_flywheel else self.inertia_transverse_kg_m2


@dataclass(frozen=True)
class Measurement:
    """One control period's view of the sail.

    Attributes
    ----------
    time_s : simulated time, s.
    q_despun_to_inertial : (4,) unit quaternion [x, y, z, w] of N in I.
    omega_despun_rad_s : (3,) angular velocity of N in N, rad/s (z is 0).
    momentum_total_n_m_s : (3,) total angular momentum in I, N*m*s.
    sun_direction_inertial : (3,) unit vector from the sail to the sun, in I.
    model : "paper" or "multibody": what the plant says its dynamics are.
    has_flywheel : whether the flywheel is on board.
    """

    time_s: float
    q_despun_to_inertial: np.ndarray
    omega_despun_rad_s: np.ndarray
    momentum_total_n_m_s: np.ndarray
    sun_direction_inertial: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    model: str = "multibody"
    has_flywheel: bool = False

    @cached_property
    def rotation(self) -> np.ndarray:
        """N -> I rotation matrix, (3, 3)."""
        return rotation_matrix(self.q_despun_to_inertial)

    @property
    def spin_axis(self) -> np.ndarray:
        """z_B in I, (3,)."""
        return self.rotation[:, 2]

    @property
    def omega_inertial_rad_s(self) -> np.ndarray:
        """Angular velocity of N in I, (3,), rad/s: the rate of the spin axis."""
        return self.rotation @ np.asarray(self.omega_despun_rad_s, dtype=float)

    @property
    def cos_sun_angle(self) -> float:
        return float(np.dot(self.spin_axis, self.sun_direction_inertial))


@dataclass(frozen=True)
class Pattern:
    """The commanded pattern in N (the fields of sail_msgs/ReflectivityCommand)."""

    center_azimuth_rad: float
    width_rad: float
    reflectivity_inside: float
    reflectivity_outside: float

    @classmethod
    def uniform(cls, reflectivity: float) -> "Pattern":
        return cls(0.0, 0.0, reflectivity, reflectivity)


@dataclass(frozen=True)
class Decision:
    """What a law decides for one period."""

    pattern: Pattern
    phase: str               # "accelerate", "coast", "brake", "hold", "control", "free_turn"
    error_rad: float         # angle still to go, rad
    done: bool = False


def rotation_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion [x, y, z, w] (scalar last), (3, 3)."""
    x, y, z, w = (float(c) for c in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(n) and n > 0.5):
        raise ValueError(f"quaternion {list(q)!r}: must be finite and of unit norm")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def angle_between(a, b) -> float:
    """Angle between two vectors, rad, in [0, pi] (robust near 0 and pi)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def pattern_for_torque(torque_inertial, meas: Measurement, width_rad: float,
                       model: SailModel) -> Pattern:
    """A low sector of ``width_rad`` whose torque points along the film-plane part of
    ``torque_inertial`` (a direction in I). Uniform if that part vanishes."""
    t_n = meas.rotation.T @ np.asarray(torque_inertial, dtype=float)
    if math.hypot(t_n[0], t_n[1]) == 0.0:
        return Pattern.uniform(model.reflectivity_high)
    torque_azimuth = math.atan2(t_n[1], t_n[0])
    center = math.remainder(torque_azimuth + math.pi / 2.0, TWO_PI)
    return Pattern(center, width_rad, model.reflectivity_low, model.reflectivity_high)


def paper_turn_axis(meas: Measurement, model: SailModel) -> np.ndarray:
    """The paper's turn axis OM (eq 9) in I, (3,): in the film plane at angle alpha from
    the film-plane direction of x_I (which is the paper's X1 for the attitude of eq 8)."""
    z = meas.spin_axis
    x_ref = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x_ref) < 1e-9:        # x_I along the spin axis: use y_I instead
        x_ref = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x_ref /= np.linalg.norm(x_ref)
    y_ref = np.cross(z, x_ref)
    a = model.turn_axis_angle_rad
    return math.cos(a) * x_ref + math.sin(a) * y_ref


def rotate(v, axis, angle: float) -> np.ndarray:
    """Rodrigues: ``v`` rotated by ``angle`` (rad) about the unit ``axis``."""
    v, k = np.asarray(v, float), np.asarray(axis, float)
    return (v * math.cos(angle) + np.cross(k, v) * math.sin(angle)
            + k * np.dot(k, v) * (1.0 - math.cos(angle)))


# --------------------------------------------------------------------------------
class OpenLoopTurn:
    """The paper's Table 1 profile: torque along a fixed axis (the paper's OM) until
    the spin axis has turned by ``turn_angle_rad`` from where it was at the start.

    ``axis``: the inertial turn axis, (3,); None takes the paper's OM (eq 9)."""

    def __init__(self, model: SailModel, start: Measurement, turn_angle_rad: float,
                 sector_angle_rad: float, axis=None):
        self.model, self.width = model, sector_angle_rad
        self.axis = paper_turn_axis(start, model) if axis is None else \
            np.asarray(axis, float) / np.linalg.norm(axis)
        self.start_axis = start.spin_axis
        self.turn_angle = turn_angle_rad
        self.target = rotate(self.start_axis, self.axis, turn_angle_rad)

    def turned_rad(self, meas: Measurement) -> float:
        return angle_between(self.start_axis, meas.spin_axis)

    def decide(self, meas: Measurement) -> Decision:
        remaining = self.turn_angle - self.turned_rad(meas)
        if remaining <= 0.0:
            return Decision(Pattern.uniform(self.model.reflectivity_high), "hold", 0.0, True)
        return Decision(pattern_for_torque(self.axis, meas, self.width, self.model),
                        "accelerate", remaining)


class OpenLoopFlywheelTurn(OpenLoopTurn):
    """The paper's Table 2 profile: torque along OM while the sail's rate is below
    ``max_sail_rate_rad_s`` (eq 25 with the limit that keeps eq 29 small), then free
    turn until the axis has turned by ``turn_angle_rad``."""

    def __init__(self, model: SailModel, start: Measurement, *args, **kwargs):
        super().__init__(model, start, *args, **kwargs)
        self.start_rotation = start.rotation
        self.controlling = True

    def turned_rad(self, meas: Measurement) -> float:
        """With the flywheel the sail turns about its total momentum, not about OM: the
        turn is the rotation angle of the attitude since the start (the paper's
        vartheta, measured as the angle of J relative to its start)."""
        relative = self.start_rotation.T @ meas.rotation
        return math.acos(min(1.0, max(-1.0, 0.5 * (np.trace(relative) - 1.0))))

    def decide(self, meas: Measurement) -> Decision:
        remaining = self.turn_angle - self.turned_rad(meas)
        if remaining <= 0.0:
            return Decision(Pattern.uniform(self.model.reflectivity_high), "hold", 0.0, True)
        rate = float(np.linalg.norm(meas.omega_inertial_rad_s))
        if self.controlling and rate >= self.model.max_sail_rate_rad_s:
            self.controlling = False        # eq (25): the rate limit is reached
        if self.controlling:
            return Decision(pattern_for_torque(self.axis, meas, self.width, self.model),
                            "control", remaining)
        return Decision(Pattern.uniform(self.model.reflectivity_high), "free_turn", remaining)


class ClosedLoopTurn:
    """A momentum-error law that brings the spin axis onto ``target_axis`` and stops.

    Let z be the spin axis, omega_t the rate of N (the axis' angular velocity) and I_t
    the transverse inertia the torque turns. The part of the momentum the law steers is

        H = h z + I_t omega_t,   h = H_total . z  (0 for the paper model, whose eq (7)
                                                   ignores the spin's gyroscopic stiffness)

    and it asks for  H_d = h z_T + I_t v(e) e_hat,  where e is the angle to the target,
    e_hat the axis that turns z onto z_T, and v(e) = min(v_max, sqrt(2 k a e)) the rate
    that can still be braked at the least acceleration a the sector gives between here
    and the target (eq 1 with cos^3 theta), with margin k < 1. The torque, which can only
    lie in the film plane, is commanded along the film-plane part of H_d - H, at full
    sector, while that part exceeds a dead band of a few periods' impulse; else the film
    is left uniform. For a free body (with the flywheel cancelling the momentum, or the
    paper's eq (7)) this is a bang-bang law on a braking curve; for the spinning body
    without flywheel (h >> I_t omega_t) it steers the momentum, and the axis precesses
    after it. Done when e <= ``arrive_tol_rad`` and |omega_t| <= ``rate_tol_rad_s``.
    """

    def __init__(self, model: SailModel, target_axis, sector_angle_rad: float,
                 control_period_s: float, arrive_tol_rad: float = 2e-3,
                 rate_tol_rad_s: float = 2e-5, margin: float = 0.5,
                 max_rate_rad_s: "float | None" = None):
        t = np.asarray(target_axis, dtype=float)
        n = float(np.linalg.norm(t))
        if not (math.isfinite(n) and n > 0.0):
            raise ValueError(f"target_axis = {list(t)!r}: must be a finite non-zero vector")
        if not 0.0 < margin < 1.0:
            raise ValueError(f"margin = {margin!r}: must lie in (0, 1)")
        self.model, self.width, self.period = model, sector_angle_rad, control_period_s
        self.target = t / n
        self.arrive_tol, self.rate_tol, self.margin = arrive_tol_rad, rate_tol_rad_s, margin
        self.max_rate = max_rate_rad_s if max_rate_rad_s is not None else model.max_sail_rate_rad_s

    def decide(self, meas: Measurement) -> Decision:
        z = meas.spin_axis
        error = angle_between(z, self.target)
        omega_t = meas.omega_inertial_rad_s
        inertia = self.model.transverse_inertia_kg_m2(meas.has_flywheel)
        h = 0.0 if meas.model == "paper" else float(np.dot(meas.momentum_total_n_m_s, z))
        torque = self.model.torque_n_m(self.width)

        if error <= self.arrive_tol and np.linalg.norm(omega_t) <= self.rate_tol:
            return Decision(Pattern.uniform(self.model.reflectivity_high), "hold", error, True)

        axis = np.cross(z, self.target)
        axis_norm = float(np.linalg.norm(axis))
        e_hat = axis / axis_norm if axis_norm > 1e-12 else np.zeros(3)
        # Least braking acceleration between here and the target: cos^3 of the worse
        # of the two sun angles (eq 1).
        cos_now = max(meas.cos_sun_angle, 0.0)
        cos_target = max(float(np.dot(self.target, meas.sun_direction_inertial)), 0.0)
        accel = torque * min(cos_now, cos_target) ** 3 / inertia
        speed = min(self.max_rate, math.sqrt(2.0 * self.margin * accel * error))

        h_now = h * z + inertia * omega_t
        h_want = h * self.target + inertia * speed * e_hat
        dh = h_want - h_now
        dh_plane = dh - np.dot(dh, z) * z
        dead_band = 2.0 * torque * max(cos_now, 1e-3) ** 3 * self.period
        if np.linalg.norm(dh_plane) <= dead_band:
            return Decision(Pattern.uniform(self.model.reflectivity_high), "coast", error)
        phase = "accelerate" if np.dot(dh_plane, e_hat) >= 0.0 else "brake"
        return Decision(pattern_for_torque(dh_plane, meas, self.width, self.model), phase, error)


# --------------------------------------------------------------------------------
SECTOR_CANDIDATES_RAD = tuple(TWO_PI * k / 16.0 for k in range(1, 17))
"""Sector angles the automatic choice considers: multiples of pi/8 up to 2 pi, rad."""


@dataclass(frozen=True)
class SectorChoice:
    sector_angle_rad: float
    estimated_time_s: float
    estimated_energy_j: float


def estimate_turn(model: SailModel, sector_angle_rad: float, angle_rad: float,
                  has_flywheel: bool, cos_sun: float = 1.0) -> SectorChoice:
    """Time and energy of a rest-to-rest bang-bang turn by ``angle_rad`` of a free body
    (eq 7 with cos^3 theta frozen at ``cos_sun``): t = 2 sqrt(angle / a), sector on
    all the time, energy = eq (21) power * t."""
    accel = model.torque_n_m(sector_angle_rad) * max(cos_sun, 1e-6) ** 3 \
        / model.transverse_inertia_kg_m2(has_flywheel)
    t = 2.0 * math.sqrt(angle_rad / accel)
    return SectorChoice(sector_angle_rad, t, model.power_w(sector_angle_rad) * t)


def choose_sector_angle(model: SailModel, angle_rad: float, allowance_s: float,
                        has_flywheel: bool, cos_sun: float = 1.0,
                        candidates=SECTOR_CANDIDATES_RAD) -> "SectorChoice | None":
    """The least-energy sector angle whose estimated time meets ``allowance_s`` (0 =
    no limit); None if none does. Energy grows as sqrt(lambda) and time falls as
    1/sqrt(lambda), so this is the smallest sector that is fast enough."""
    options = [estimate_turn(model, lam, angle_rad, has_flywheel, cos_sun) for lam in candidates]
    feasible = [o for o in options if allowance_s <= 0.0 or o.estimated_time_s <= allowance_s]
    return min(feasible, key=lambda o: o.estimated_energy_j) if feasible else None


# --------------------------------------------------------------------------------
TARGET_SUN_ANGLE, TARGET_SPIN_AXIS, TARGET_TURN_ANGLE = 0, 1, 2
STRATEGY_PAPER_OPEN_LOOP, STRATEGY_CLOSED_LOOP = 0, 1
"""The constants of sail_msgs/action/Reorient."""


class GoalError(ValueError):
    """A goal that cannot be served; ``code`` is a Reorient result error code."""

    INVALID_GOAL, INFEASIBLE = 1, 3

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class Goal:
    """The fields of a Reorient goal, in SI units (time allowance in s, 0 = none)."""

    target_type: int
    strategy: int
    target_sun_angle_rad: float = 0.0
    target_spin_axis: tuple = (0.0, 0.0, 1.0)
    target_turn_angle_rad: float = 0.0
    sector_angle_rad: float = 0.0
    time_allowance_s: float = 0.0


def _finite(name, value):
    values = np.atleast_1d(np.asarray(value, dtype=float))
    if not np.all(np.isfinite(values)):
        raise GoalError(GoalError.INVALID_GOAL, f"{name} = {value!r}: must be finite")


def plan(goal: Goal, start: Measurement, model: SailModel, control_period_s: float,
         arrive_tol_rad: float = 2e-3, rate_tol_rad_s: float = 2e-5):
    """The law that serves ``goal`` from ``start``, and the sector angle it uses.

    Returns ``(law, sector_angle_rad)``; the law's ``target`` is the target axis in I.
    Raises :class:`GoalError` (INVALID_GOAL or INFEASIBLE) with a message naming the field.
    """
    for name in ("target_sun_angle_rad", "target_spin_axis", "target_turn_angle_rad",
                 "sector_angle_rad", "time_allowance_s"):
        _finite(name, getattr(goal, name))
    if goal.strategy not in (STRATEGY_PAPER_OPEN_LOOP, STRATEGY_CLOSED_LOOP):
        raise GoalError(GoalError.INVALID_GOAL, f"strategy = {goal.strategy!r}: must be "
                        "STRATEGY_PAPER_OPEN_LOOP (0) or STRATEGY_CLOSED_LOOP (1)")
    if not 0.0 <= goal.sector_angle_rad <= TWO_PI:
        raise GoalError(GoalError.INVALID_GOAL, f"sector_angle_rad = {goal.sector_angle_rad!r}:"
                        " must lie in (0, 2*pi] rad, or be 0 for automatic")
    if goal.time_allowance_s < 0.0:
        raise GoalError(GoalError.INVALID_GOAL, f"time_allowance = {goal.time_allowance_s!r} s:"
                        " must be >= 0 (0 = no limit)")
    z0 = start.spin_axis
    turn_axis = None
    if goal.target_type == TARGET_TURN_ANGLE:
        if not 0.0 < goal.target_turn_angle_rad <= math.pi:
            raise GoalError(GoalError.INVALID_GOAL, "target_turn_angle_rad = "
                            f"{goal.target_turn_angle_rad!r}: must lie in (0, pi] rad")
        turn_axis = paper_turn_axis(start, model)
        target = rotate(z0, turn_axis, goal.target_turn_angle_rad)
    elif goal.target_type == TARGET_SPIN_AXIS:
        t = np.asarray(goal.target_spin_axis, dtype=float)
        t = t / max(np.max(np.abs(t)), 1e-300)    # scale first: (0, 0, 1e308) is a direction
        if np.linalg.norm(t) == 0.0:
            raise GoalError(GoalError.INVALID_GOAL, "target_spin_axis = (0, 0, 0): must be "
                            "a non-zero direction")
        target = t / np.linalg.norm(t)
    elif goal.target_type == TARGET_SUN_ANGLE:
        if not 0.0 <= goal.target_sun_angle_rad < math.pi / 2:
            raise GoalError(GoalError.INVALID_GOAL, "target_sun_angle_rad = "
                            f"{goal.target_sun_angle_rad!r}: must lie in [0, pi/2) rad")
        # The nearest axis at that sun angle: in the plane of the spin axis and the sun line.
        sun = start.sun_direction_inertial
        side = z0 - np.dot(z0, sun) * sun
        side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-12 else \
            paper_turn_axis(start, model)
        target = (math.cos(goal.target_sun_angle_rad) * sun
                  + math.sin(goal.target_sun_angle_rad) * side)
    else:
        raise GoalError(GoalError.INVALID_GOAL, f"target_type = {goal.target_type!r}: must be "
                        "TARGET_SUN_ANGLE (0), TARGET_SPIN_AXIS (1) or TARGET_TURN_ANGLE (2)")

    angle = angle_between(z0, target)
    if goal.sector_angle_rad > 0.0:
        sector = goal.sector_angle_rad
    else:
        cos_sun = min(start.cos_sun_angle, float(np.dot(target, start.sun_direction_inertial)))
        choice = choose_sector_angle(model, max(angle, 1e-9), goal.time_allowance_s,
                                     start.has_flywheel, cos_sun)
        if choice is None:
            raise GoalError(GoalError.INFEASIBLE, f"no sector angle up to 2*pi turns "
                            f"{angle:.4f} rad within the allowance of {goal.time_allowance_s} s")
        sector = choice.sector_angle_rad

    if goal.strategy == STRATEGY_CLOSED_LOOP:
        law = ClosedLoopTurn(model, target, sector, control_period_s, arrive_tol_rad,
                             rate_tol_rad_s)
    else:
        axis = turn_axis
        if axis is None:
            axis = np.cross(z0, target)
            if np.linalg.norm(axis) < 1e-12:
                raise GoalError(GoalError.INVALID_GOAL, "the target is the present axis (or "
                                "its opposite): no turn axis for the open-loop profile")
        law_type = OpenLoopFlywheelTurn if start.has_flywheel else OpenLoopTurn
        law = law_type(model, start, angle, sector, axis)
    return law, sector
