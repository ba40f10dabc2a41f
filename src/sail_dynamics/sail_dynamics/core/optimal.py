"""Optimal references: the best turns a sector can make, found on the model itself.
ROS-free; any :class:`.plant.Plant` (the paper's model or the 3-D one).

A reference flies a fixed profile on the plant, period by period as the plant node
would (the pattern re-aimed each ``period_s`` from the attitude, held in N between),
with the switch instants found by shooting, not quantised to the period:

- :func:`minimum_time_turn`: bang-bang about the fixed axis of the turn, the torque
  along +axis until the switch, then along -axis until the rate about the axis is
  zero; the switch is shot so that the sail stops on the target. This is the
  minimum-time turn of a free body (the paper's eq (7), or the 3-D sail with its
  flywheel) for one sector angle, with the fall-off of the torque with the sun angle.
- :func:`coast_turn`: bang-coast-bang: accelerate for ``accelerate_s``, coast with the
  film uniform (no power), brake from the instant shot so that it stops on the target:
  the least-energy turn of the free body for its time (energy = eq (21) power times
  the time the sector is held).
- :func:`least_energy_within`, :func:`least_time_within`: the coast turn whose time,
  or whose energy, is given (the accelerate time shot in turn).
- :mod:`.optimal_precession`: a spinning sail without flywheel precesses at M/h; its
  reference is the full sector steered along the great circle to the target all the
  way (no coast can help: the axis stops when the torque does).
- :func:`front`: the Pareto front of time against energy over sector angles and coasts.

Energy is what the plant books: eq (21) ``w_s`` times the switched area it reports
(:attr:`.plant.Step.switched_area_m2`) times the time.

Given ``tolerances`` (an error in rad and a rate in rad/s, a closed loop's "arrived and
stopped"), a reference also says when it arrives (:attr:`ReferenceTurn.arrival_s`): the
first instant from which its axis stays within both of the target until it stops, and
the energy booked by then. A closed loop that ends within those tolerances is compared
with that: the reference's last stretch, braking the rate from the tolerance to zero
where the torque is weakest (cos^2 or cos^3 of the target's sun angle), is time and energy
no such loop spends. The paper's with-flywheel model has its own: :mod:`.optimal_flywheel`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sail_core import attitude, optics
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth

SHOOT_ITERATIONS = 30
"""Bisection steps of a shot switch instant: 2^-30 of its bracket (~1e-6 s)."""
PERIOD_S = 10.0
"""How often a reference re-aims its sector, s. The pattern is held in N between; the
switch instants are exact, not on this grid. Against the closed-form profile of the same
turn (sail_tools' test_optimal_references) the time errs by ~1e-4 at 10 s, ~2e-6 at 2 s."""
MAX_TURN_S = 5.0e6
"""A profile that has not stopped after this long counts as an overshoot, s."""
AIM_TOL_RAD = 1e-5
"""A profile whose stop lies further than this off the great circle from the start to the
target is aimed (:func:`_aim`), rad: the 3-D sail's axis drifts across the circle of
its fixed turn axis (1.7e-2 rad off at the stop of the flywheel sail's 1 rad turn)."""
AIM_ITERATIONS = 8
"""Secant steps of the aim at most."""


@dataclass(frozen=True)
class ReferenceTurn:
    """One reference turn, s and J.

    Attributes
    ----------
    sector_angle_rad : lambda.
    accelerate_s, coast_s, brake_s : the phases' durations (coast 0: bang-bang).
    time_s : from rest to rest on the target.
    energy_j : eq (21) energy booked over the turn.
    final_error_rad : angle from the target where the profile stops (the shootings'
        residual).
    aim_rad : the tilt of the turn's axis about the start axis that puts the stop on
        the target (0 on the paper's model; the 3-D sail's axis drifts across the
        great circle of the untilted axis).
    arrival_s, arrival_energy_j : with tolerances, the first instant from which the
        axis stays within them of the target until the stop, and the energy booked by
        then (interpolated within the reference's period); nan without.
    switches_s : the shot switch instants, s (:mod:`.optimal_flywheel`).
    """

    sector_angle_rad: float
    accelerate_s: float
    coast_s: float
    brake_s: float
    energy_j: float
    final_error_rad: float
    arrival_s: float = math.nan
    arrival_energy_j: float = math.nan
    aim_rad: float = 0.0
    switches_s: tuple = ()

    @property
    def time_s(self) -> float:
        return self.accelerate_s + self.coast_s + self.brake_s


class _Flight:
    """Flies profiles of one sector on one plant from its initial state."""

    def __init__(self, plant, target_axis_inertial, sector_angle_rad: float, period_s: float):
        self.plant, self.params = plant, plant.params
        self.sector, self.period = sector_angle_rad, period_s
        self.state0 = plant.initial_state()
        self.film = plant.film_shape(self.state0, self._uniform())[1]
        obs0 = plant.observe(self.state0, 0.0, self.film)
        self.target = np.asarray(target_axis_inertial, float)
        self.target = self.target / np.linalg.norm(self.target)
        axis = np.cross(obs0.spin_axis, self.target)
        if np.linalg.norm(axis) < 1e-12:
            raise ValueError("target_axis_inertial: the target is the present axis (or its "
                             "opposite): no axis to turn about")
        self.axis = axis / np.linalg.norm(axis)
        self.start_axis = obs0.spin_axis
        self.stop_axis = obs0.spin_axis        # where the last flight stopped

    def _uniform(self) -> ReflectivityPattern:
        return ReflectivityPattern.uniform(self.params.reflectivity_high)

    def _pattern(self, obs, torque_inertial) -> ReflectivityPattern:
        t = obs.rotation.T @ torque_inertial
        return ReflectivityPattern(sector_center_for_torque_azimuth(math.atan2(t[1], t[0])),
                                   self.sector, self.params.reflectivity_low,
                                   self.params.reflectivity_high)

    def _signed_error(self, obs) -> float:
        z = obs.spin_axis
        e = attitude.angle_between(z, self.target)
        return e if np.dot(np.cross(z, self.target), self.axis) >= 0.0 else -e

    def fly(self, accelerate_s: float, brake_from_s: float) -> "tuple[float, float, float]":
        """+axis torque until ``accelerate_s``, uniform until ``brake_from_s``, -axis
        until the rate about the axis is zero: ``(stop time s, energy J, signed error
        rad at the stop; > 0 short of the target)``; the error is -inf for a flight
        that passes the target still moving (an overshoot: it is not flown further)."""
        plant, state, t, energy = self.plant, self.state0, 0.0, 0.0
        w_s = self.params.switching_power_w_m2
        edges = (accelerate_s, brake_from_s)
        obs = plant.observe(state, t, self.film)
        # After the brake begins: (t s, |omega| rad/s, error rad, energy J) at each
        # period's end and at the stop, for the arrival (:meth:`arrival`).
        self.approach = []
        while t < MAX_TURN_S:
            end = t + self.period
            cuts = [t] + sorted({c for c in edges if t < c < end}) + [end]
            rate0, error0 = float(obs.omega_inertial_rad_s @ self.axis), self._signed_error(obs)
            for a, b in zip(cuts, cuts[1:]):
                mid = 0.5 * (a + b)
                if mid < accelerate_s:
                    pattern = self._pattern(obs, self.axis)
                elif mid < brake_from_s:
                    pattern = self._uniform()
                else:
                    pattern = self._pattern(obs, -self.axis)
                state, area = plant.step(state, pattern, b - a)
                energy += w_s * area * (b - a)
            omega0, z0 = obs.omega_inertial_rad_s, obs.spin_axis
            t = end
            obs = plant.observe(state, t, self.film)
            rate1 = float(obs.omega_inertial_rad_s @ self.axis)
            if t > brake_from_s and rate1 <= 0.0 < rate0:
                # The stop inside this period: the rate falls linearly under the brake.
                f = rate0 / (rate0 - rate1)
                error1 = self._signed_error(obs)
                stop = t - self.period + f * self.period
                stop_energy = energy - (1.0 - f) * self.period * w_s * area
                stop_error = error0 + f * (error1 - error0)
                omega = omega0 + f * (obs.omega_inertial_rad_s - omega0)
                self.approach.append((stop, float(np.linalg.norm(omega)), abs(stop_error),
                                     stop_energy))
                z = z0 + f * (obs.spin_axis - z0)
                self.stop_axis = z / np.linalg.norm(z)
                return stop, stop_energy, stop_error
            if t > brake_from_s:
                self.approach.append((t, float(np.linalg.norm(obs.omega_inertial_rad_s)),
                                     attitude.angle_between(obs.spin_axis, self.target),
                                     energy))
            if t > brake_from_s and rate1 <= 0.0:
                self.stop_axis = obs.spin_axis
                return t, energy, self._signed_error(obs)
            if rate1 > 0.0 and self._signed_error(obs) < 0.0:
                return t, energy, -math.inf      # past the target, still moving on
        return t, energy, -math.inf

    def arrival(self, arrive_tol_rad: float, rate_tol_rad_s: float) -> "tuple[float, float]":
        """After :meth:`fly` (or :func:`.optimal_precession.precession_turn`):
        ``(instant s, energy J)`` from which the axis stays within ``arrive_tol_rad`` of
        the target and its rate within ``rate_tol_rad_s`` until the stop, interpolated
        between the period ends around it (the rate falls linearly under the brake); nan
        if the stop itself is outside them."""
        return arrival_of(self.approach, arrive_tol_rad, rate_tol_rad_s)


def arrival_of(samples, arrive_tol_rad: float, rate_tol_rad_s: float) -> "tuple[float, float]":
    """``(instant s, energy J)`` from which every later sample ``(t s, rate rad/s, error
    rad, energy J)`` is within both tolerances, interpolated between the samples around
    it; nan if the last is not."""
    inside = [rate <= rate_tol_rad_s and error <= arrive_tol_rad
              for _, rate, error, _ in samples]
    if not samples or not inside[-1]:
        return math.nan, math.nan
    k = len(inside) - 1
    while k > 0 and inside[k - 1]:
        k -= 1
    if k == 0:
        return samples[0][0], samples[0][3]
    (t0, r0, e0, j0), (t1, r1, e1, j1) = samples[k - 1], samples[k]
    f = max(_crossing(r0, r1, rate_tol_rad_s), _crossing(e0, e1, arrive_tol_rad))
    return t0 + f * (t1 - t0), j0 + f * (j1 - j0)


def _crossing(before: float, after: float, bound: float) -> float:
    """Where (0..1) a quantity falling linearly from ``before`` to ``after`` (<= bound)
    between two samples reaches ``bound``; 0 if it was within already."""
    return 0.0 if before <= bound else (before - bound) / (before - after)


def _shoot(residual, lo: float, hi: float) -> float:
    """The last instant in [lo, hi] (to 2^-SHOOT_ITERATIONS of it) before ``residual``
    (> 0 early, <= 0 late) changes sign: the latest that still stops."""
    for _ in range(SHOOT_ITERATIONS):
        mid = 0.5 * (lo + hi)
        if residual(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def _late_bound(residual, guess: float) -> float:
    """An instant at or after the sign change of ``residual``, from ``guess`` up."""
    hi = guess
    while residual(hi) > 0.0:
        hi *= 1.5
        if hi > MAX_TURN_S:
            raise RuntimeError("no switch instant stops the turn on its target")
    return hi


def _accelerate_guess_s(plant, sector_angle_rad: float, angle_rad: float) -> float:
    """sqrt(angle / a) at normal incidence: the scale of an accelerate phase, s."""
    p: SailParameters = plant.params
    torque = optics.normal_torque_n_m(p, sector_angle_rad, p.reflectivity_high
                                      - p.reflectivity_low)
    inertia = p.sail_inertia_kg_m2 if plant.has_flywheel else p.inertia_transverse_kg_m2
    return math.sqrt(angle_rad * inertia / torque)


def _aim(flight: _Flight, shoot) -> "tuple[float, tuple]":
    """Tilt ``flight``'s turn axis about the start axis until the stop lies on the great
    circle from the start to the target (its offset from that circle's plane within
    :data:`AIM_TOL_RAD`): a secant on the offset, ``shoot()`` shooting the switch of each
    tilt and returning the phases to fly. Returns (the tilt rad, the phases, their flight's
    (stop s, energy J, signed error rad)); the flight keeps the tilted axis and that
    flight's approach samples."""
    base, start = flight.axis, flight.start_axis

    def offset(tilt: float) -> "tuple[float, tuple, tuple]":
        c, s = math.cos(tilt), math.sin(tilt)
        flight.axis = base * c + np.cross(start, base) * s + start * np.dot(start, base) * (1 - c)
        phases = shoot()
        flown = flight.fly(*phases)
        return float(np.dot(flight.stop_axis, base)), phases, flown

    t0, (m0, phases, flown) = 0.0, offset(0.0)
    if abs(m0) <= AIM_TOL_RAD:
        return 0.0, phases, flown
    # The stop moves across the circle by about sin(angle) per radian of tilt.
    t1 = -m0 / max(math.sin(attitude.angle_between(start, flight.target)), 0.1)
    m1, phases, flown = offset(t1)
    for _ in range(AIM_ITERATIONS):
        if abs(m1) <= AIM_TOL_RAD or m1 == m0:
            break
        t0, m0, t1 = t1, m1, t1 - m1 * (t1 - t0) / (m1 - m0)
        m1, phases, flown = offset(t1)
    return t1, phases, flown


def _turn(flight: _Flight, shoot, tolerances=None) -> ReferenceTurn:
    aim, (accelerate_s, brake_from_s), (stop, energy, error) = _aim(flight, shoot)
    arrival = flight.arrival(*tolerances) if tolerances else (math.nan, math.nan)
    return ReferenceTurn(flight.sector, accelerate_s, brake_from_s - accelerate_s,
                         stop - brake_from_s, energy, abs(error), *arrival, aim)


def minimum_time_turn(plant, target_axis_inertial, sector_angle_rad: float,
                      period_s: float = PERIOD_S, tolerances=None) -> ReferenceTurn:
    """The bang-bang turn from the plant's initial state onto ``target_axis_inertial``
    (unit, I): the switch shot so that the sail stops on the target; with
    ``tolerances`` ``(rad, rad/s)``, its arrival within them too."""
    flight = _Flight(plant, target_axis_inertial, sector_angle_rad, period_s)
    angle = attitude.angle_between(flight.plant.observe(flight.state0, 0.0, flight.film)
                                   .spin_axis, flight.target)

    def residual(switch_s: float) -> float:
        return flight.fly(switch_s, switch_s)[2]

    def shoot():
        hi = _late_bound(residual, _accelerate_guess_s(plant, sector_angle_rad, angle))
        switch = _shoot(residual, 0.0, hi)
        return switch, switch
    return _turn(flight, shoot, tolerances)


def coast_turn(plant, target_axis_inertial, sector_angle_rad: float, accelerate_s: float,
               period_s: float = PERIOD_S, tolerances=None) -> ReferenceTurn:
    """The bang-coast-bang turn that accelerates for ``accelerate_s`` (at most the
    minimum-time switch), coasts and brakes onto the target (brake instant shot); with
    ``tolerances`` ``(rad, rad/s)``, its arrival within them too."""
    flight = _Flight(plant, target_axis_inertial, sector_angle_rad, period_s)

    def residual(brake_s: float) -> float:
        return flight.fly(accelerate_s, brake_s)[2]

    def shoot():
        if residual(accelerate_s) <= 0.0:
            raise ValueError(f"accelerate_s = {accelerate_s!r}: beyond the minimum-time "
                             "switch (the turn overshoots without a coast)")
        hi = _late_bound(residual, 2.0 * accelerate_s + period_s)
        return accelerate_s, _shoot(residual, accelerate_s, hi)
    return _turn(flight, shoot, tolerances)


def least_energy_within(plant, target_axis_inertial, sector_angle_rad: float,
                        time_s: float, period_s: float = PERIOD_S) -> ReferenceTurn:
    """The coast turn that takes ``time_s`` (at least the minimum time): the least energy
    of the sector for that time."""
    fastest = minimum_time_turn(plant, target_axis_inertial, sector_angle_rad, period_s)
    if time_s <= fastest.time_s:
        return fastest
    lo, hi = 0.0, fastest.accelerate_s
    for _ in range(SHOOT_ITERATIONS // 2):
        mid = 0.5 * (lo + hi)
        if coast_turn(plant, target_axis_inertial, sector_angle_rad, mid,
                      period_s).time_s > time_s:
            lo = mid
        else:
            hi = mid
    return coast_turn(plant, target_axis_inertial, sector_angle_rad, hi, period_s)


def least_time_within(plant, target_axis_inertial, sector_angle_rad: float,
                      energy_j: float, period_s: float = PERIOD_S) -> ReferenceTurn:
    """The coast turn that spends ``energy_j``: the least time of the sector for it."""
    fastest = minimum_time_turn(plant, target_axis_inertial, sector_angle_rad, period_s)
    if energy_j >= fastest.energy_j:
        return fastest
    lo, hi = 0.0, fastest.accelerate_s
    for _ in range(SHOOT_ITERATIONS // 2):
        mid = 0.5 * (lo + hi)
        if coast_turn(plant, target_axis_inertial, sector_angle_rad, mid,
                      period_s).energy_j < energy_j:
            lo = mid
        else:
            hi = mid
    return coast_turn(plant, target_axis_inertial, sector_angle_rad, lo, period_s)


def front(plant, target_axis_inertial, sector_angles_rad, coast_fractions=(0.25, 0.5, 0.75),
          period_s: float = PERIOD_S) -> list:
    """Reference turns over ``sector_angles_rad`` and, for each, the minimum-time turn and
    the coast turns accelerating for ``coast_fractions`` of its switch; the points that
    no other beats in both time and energy are marked ``pareto``. Returns a list of
    ``(ReferenceTurn, pareto)``."""
    turns = []
    for lam in sector_angles_rad:
        fastest = minimum_time_turn(plant, target_axis_inertial, lam, period_s)
        turns.append(fastest)
        turns += [coast_turn(plant, target_axis_inertial, lam, f * fastest.accelerate_s,
                             period_s) for f in coast_fractions]
    return list(zip(turns, pareto_marks(turns)))


def pareto_marks(turns) -> "list[bool]":
    """For each turn, whether no other is at least as fast and as cheap, and better in
    one of the two."""
    return [not any(b.time_s <= a.time_s and b.energy_j < a.energy_j
                    or b.time_s < a.time_s and b.energy_j <= a.energy_j for b in turns)
            for a in turns]
