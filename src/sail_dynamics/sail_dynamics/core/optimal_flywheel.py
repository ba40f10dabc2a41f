"""The minimum-time reference of the paper's with-flywheel model (eqs 7, 22-40), shot on
the plant itself (:class:`.paper_models.PaperFlywheelModel`). ROS-free.

In that model the sector's torque along OM drives the hub's tilt theta1 as a double
integrator, eq (7) (with the cos^3 of the sun angle of J, eq 39), and the sail turns
about its total momentum at omega_sail(theta1), eq (25) (the momentum triangle, eqs
23-34). So the sail angle vartheta is a triple integral of the torque, and the sail
stops only where the hub is back at theta1 = 0 at rest (omega_sail(0) = 0 with the
flywheel cancelling the spin, ``flywheel_momentum_ratio`` 1). The rate is capped by
``max_sail_rate_rad_s`` (the film deflection of eq 29), i.e. theta1 <= theta1*
(:func:`.momentum_triangle.tilt_for_sail_rate_rad`).

The minimum-time turn for a bounded torque is bang-bang:

- short turns: +OM until ``t1``, -OM until ``t4``, +OM until dtheta1/dt = 0, the
  landing: theta1 rises and falls back to rest at 0 (t4 shot so that it lands at 0,
  t1 shot so that vartheta lands on the target);
- turns whose bang-bang would pass the cap: +OM, -OM onto theta1* at rest (Table 2's
  control phase, :func:`.turns.turn_with_flywheel`), the film uniform (no power, eq 21)
  while the sail turns at the cap, then -OM from ``t3`` and the landing from ``t4``
  (t4 shot as above, t3 so that vartheta lands on the target).

theta1 never goes below 0 on the way: there the triangle's ON flips (the mirror image
of :func:`.momentum_triangle.momentum_triangle`) and the attitude J (38) of the turn
already made with it.

Energy is eq (21): the sector's power times the time it is held (everything but the
cruise at the cap).
"""

from __future__ import annotations

import math

import numpy as np

from sail_core import attitude
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth

from .integrate import SWITCH_XTOL_S, find_root
from .momentum_triangle import tilt_for_sail_rate_rad
from .optimal import ReferenceTurn, arrival_of

STEP_S = 1.0
"""The reference's step, s: each is one :meth:`.paper_models.PaperFlywheelModel.step`
(RK4 of at most 1 s); the switch instants and the stops are not on this grid."""
MAX_TURN_S = 1.0e6
"""A phase that has not ended after this long counts as never ending, s."""


def turn_axis_inertial(plant) -> np.ndarray:
    """The axis the sail of ``plant`` turns about when its hub is back at rest at theta1
    = 0, in I, (3,): -y_N of the initial state (ON of eq 36 at zeta = pi/2, the limit of
    eq 31 for a vanishing tilt, is +y_N; the sail turns by -vartheta about it, eq 37)."""
    return -plant.despun_to_inertial(plant.initial_state())[:, 1]


def target_axis_inertial(plant, turn_rad: float) -> np.ndarray:
    """Where the spin axis of ``plant`` is when its sail has turned by ``turn_rad`` (rad)
    and its hub is back at rest at theta1 = 0: the initial z_B turned about
    :func:`turn_axis_inertial`, (3,)."""
    z0 = plant.despun_to_inertial(plant.initial_state())[:, 2]
    return np.array(attitude.rotate_vector(turn_axis_inertial(plant), turn_rad, z0))


class _TiltFlight:
    """Flies bang-bang profiles of the hub's tilt on one plant from its initial state."""

    def __init__(self, plant, turn_rad: float, sector_angle_rad: float):
        p = plant.params
        self.plant, self.turn, self.sector = plant, turn_rad, sector_angle_rad
        self.power_w = p.switching_power_w_m2
        self.plus = self._pattern(0.0)          # torque along x_N (= OM): +theta1
        self.minus = self._pattern(math.pi)
        self.uniform = ReflectivityPattern.uniform(p.reflectivity_high)
        self.cap_rad = tilt_for_sail_rate_rad(p.max_sail_rate_rad_s, p)
        self.landing_guess_s = STEP_S     # the last landing's descent, s: the next's guess

    def _pattern(self, torque_azimuth_rad: float) -> ReflectivityPattern:
        p = self.plant.params
        return ReflectivityPattern(sector_center_for_torque_azimuth(torque_azimuth_rad),
                                   self.sector, p.reflectivity_low, p.reflectivity_high)

    def _step(self, state, pattern, dt_s: float):
        """One step: (state, energy J of it)."""
        step = self.plant.step(state, pattern, dt_s)
        return step.state, self.power_w * step.switched_area_m2 * dt_s

    def hold(self, state, pattern, duration_s: float):
        """``pattern`` for ``duration_s`` (s): (state, energy J)."""
        energy = 0.0
        left = duration_s
        while left > 1e-12:
            dt = min(STEP_S, left)
            state, e = self._step(state, pattern, dt)
            energy, left = energy + e, left - dt
        return state, energy

    def until_rest(self, state, pattern, rising: bool):
        """``pattern`` until dtheta1/dt crosses 0 (from above if not ``rising``, from
        below if ``rising``): (state at the crossing, energy J). The crossing is found in
        its step by a secant on the sub-step (the rate is nearly linear under a held
        sector)."""
        sign = 1.0 if rising else -1.0
        energy, t0 = 0.0, state.time_s
        if sign * state.hub_tilt_rate_rad_s >= 0.0:
            return state, 0.0
        while state.time_s - t0 < MAX_TURN_S:
            new, e = self._step(state, pattern, STEP_S)
            if sign * new.hub_tilt_rate_rad_s >= 0.0:
                lo, hi = 0.0, STEP_S
                r_lo, r_hi = state.hub_tilt_rate_rad_s, new.hub_tilt_rate_rad_s
                for _ in range(4):
                    dt = lo + (hi - lo) * r_lo / (r_lo - r_hi)
                    trial, e = self._step(state, pattern, dt)
                    r = trial.hub_tilt_rate_rad_s
                    if abs(r) < 1e-15 or dt in (lo, hi):
                        break
                    if sign * r >= 0.0:
                        hi, r_hi = dt, r
                    else:
                        lo, r_lo = dt, r
                return trial, energy + e
            state, energy = new, energy + e
        raise RuntimeError("the hub's tilt rate never came back to zero")

    def rise(self, t1_s: float):
        """+OM for ``t1_s`` from the initial state: (state, energy J)."""
        return self.hold(self.plant.initial_state(), self.plus, t1_s)

    def land(self, state, energy: float, t4_s: float):
        """From ``state`` (inside the -OM descent), -OM until ``t4_s``, then +OM until
        the tilt rate is back at 0: (state at rest, energy J, theta1 at rest rad). A
        landing that would pass theta1 = 0 is not flown on (the attitude J flips there):
        its theta1 at rest is extrapolated at the step's tilt acceleration, < 0."""
        state, e = self.hold(state, self.minus, t4_s - state.time_s)
        energy += e
        accel = math.nan          # of the last step flown at theta1 >= 0, rad/s^2
        while state.hub_tilt_rate_rad_s < 0.0:
            new, e = self._step(state, self.plus, STEP_S)
            if new.hub_tilt_rate_rad_s >= 0.0:
                break
            if new.hub_tilt_rad < 0.0:
                # The step that crosses sees the flipped J's sun angle: the one before's
                # acceleration (the step's own for a first step).
                if math.isnan(accel):
                    accel = (new.hub_tilt_rate_rad_s - state.hub_tilt_rate_rad_s) / STEP_S
                rest = state.hub_tilt_rad - state.hub_tilt_rate_rad_s ** 2 / (2.0 * accel) \
                    if accel > 0.0 else -math.pi
                return new, energy + e, min(rest, 0.0)
            accel = (new.hub_tilt_rate_rad_s - state.hub_tilt_rate_rad_s) / STEP_S
            state, energy = new, energy + e
        state, e = self.until_rest(state, self.plus, rising=True)
        return state, energy + e, state.hub_tilt_rad

    def shoot_landing(self, state, energy: float):
        """The -OM descent from ``state`` (the instant it begins), the switch to +OM shot
        so that theta1 comes to rest at 0: (t4 s, state at rest, energy J)."""
        cache = [(state, energy)]           # the descent at each whole step from its start

        def at(t4_s: float):
            while cache[-1][0].time_s + STEP_S <= t4_s:
                s, e = self._step(cache[-1][0], self.minus, STEP_S)
                cache.append((s, cache[-1][1] + e))
            k = min(int((t4_s - state.time_s) / STEP_S), len(cache) - 1)
            while k > 0 and cache[k][0].time_s > t4_s:
                k -= 1
            s0, e0 = cache[k]
            return self.land(s0, e0, t4_s)

        def residual(t4_s: float) -> float:
            return at(t4_s)[2]      # > 0 early: rests above theta1 = 0

        start = state.time_s
        lo, hi = _bracket(residual, start, start + self.landing_guess_s, STEP_S)
        t4 = find_root(lambda t: -residual(t), lo, hi, -residual(lo), -residual(hi),
                       SWITCH_XTOL_S)
        step = SWITCH_XTOL_S
        while residual(t4) < 0.0:        # the root's side that rests at theta1 >= 0
            t4, step = max(t4 - step, start), 2.0 * step
        self.landing_guess_s = t4 - start
        rest, e, _ = at(t4)
        return t4, rest, e

    def capped_rise(self):
        """+OM, then -OM onto theta1* at rest (the cap, eq 25 with max_sail_rate_rad_s),
        t1 shot: (t1 s, state at rest on the cap, energy J)."""
        def peak(t1_s: float):
            state, e = self.rise(t1_s)
            rest, e2 = self.until_rest(state, self.minus, rising=False)
            return rest, e + e2

        def residual(t1_s: float) -> float:
            return peak(t1_s)[0].hub_tilt_rad - self.cap_rad

        lo, g_lo, hi = 0.0, -self.cap_rad, STEP_S
        while (g_hi := residual(hi)) < 0.0:
            lo, g_lo, hi = hi, g_hi, 2.0 * hi
        t1 = find_root(residual, lo, hi, g_lo, g_hi, SWITCH_XTOL_S)
        rest, e = peak(t1)
        return t1, rest, e


def _bracket(residual, lo_s: float, guess_s: float, width_s: float):
    """(lo, hi) around ``guess_s`` (>= ``lo_s``) with ``residual(lo) > 0 >= residual(hi)``
    for a ``residual`` that falls through 0 once after ``lo_s``, where it is > 0."""
    lo, hi = max(guess_s - width_s, lo_s), guess_s + width_s
    while residual(lo) <= 0.0:
        lo, hi, width_s = max(lo - 2.0 * width_s, lo_s), lo, 2.0 * width_s
    while residual(hi) > 0.0:
        lo, hi, width_s = hi, hi + 2.0 * width_s, 2.0 * width_s
        if hi - lo_s > MAX_TURN_S:
            raise RuntimeError("no switch instant found: the residual never changes sign")
    return lo, hi


def _sampled_landing(flight: _TiltFlight, state, energy: float, t4_s: float, target):
    """Fly the descent from ``state`` and the landing again, sampling (t s, |omega|
    rad/s, error rad, energy J) at each step of the landing and at its rest."""
    plant = flight.plant
    film = plant.film_shape(state, flight.uniform)[1]
    state, e = flight.hold(state, flight.minus, t4_s - state.time_s)
    energy += e
    samples = []

    def sample(s, energy_j):
        obs = plant.observe(s, s.time_s, film)
        samples.append((s.time_s, float(np.linalg.norm(obs.omega_inertial_rad_s)),
                        attitude.angle_between(obs.spin_axis, target), energy_j))
    sample(state, energy)
    while True:
        new, e = flight._step(state, flight.plus, STEP_S)
        if new.hub_tilt_rate_rad_s >= 0.0:
            rest, e = flight.until_rest(state, flight.plus, rising=True)
            sample(rest, energy + e)
            return samples
        state, energy = new, energy + e
        sample(state, energy)


def minimum_time_tilt_turn(plant, turn_rad: float, sector_angle_rad: float,
                           tolerances=None) -> ReferenceTurn:
    """The minimum-time turn of the paper's with-flywheel model by ``turn_rad`` (rad,
    the sail angle vartheta of eq 25, from rest to rest at theta1 = 0) with the sector
    ``sector_angle_rad``, its switches shot on ``plant``
    (:class:`.paper_models.PaperFlywheelModel`); see the module docstring.

    Returns a :class:`.optimal.ReferenceTurn`: ``accelerate_s`` the rise (to theta1's
    peak: to rest on the cap, or to the switch t1 and on to the peak), ``coast_s`` the
    cruise at the cap (0 for a short turn), ``brake_s`` the rest; ``switches_s`` (t1,
    t4) for a short turn (+OM until t1, -OM until t4, +OM to rest), (t1, t2, t3, t4)
    for a capped one (+OM until t1, -OM until t2, the rest on the cap, uniform until
    t3, -OM until t4, +OM to rest). With ``tolerances``
    ``(rad, rad/s)``, the arrival within them of :func:`target_axis_inertial`.
    """
    if not 0.0 < turn_rad <= math.pi:
        raise ValueError(f"turn_rad = {turn_rad!r}: must lie in (0, pi] rad")
    if not getattr(plant, "has_flywheel", False) or plant.name != "paper":
        raise ValueError(f"plant = {plant!r}: must be the paper's with-flywheel model")
    flight = _TiltFlight(plant, turn_rad, sector_angle_rad)
    target = target_axis_inertial(plant, turn_rad)
    t1c, on_cap, e_cap = flight.capped_rise()
    t4, rest, energy = flight.shoot_landing(on_cap, e_cap)
    if rest.sail_angle_rad >= turn_rad:
        # Short: no cruise. t1 <= t1c (its peak at most the cap), the descent from t1.
        def fly(t1_s: float):
            state, e = flight.rise(t1_s)
            return state, e, flight.shoot_landing(state, e)

        def short(t1_s: float) -> float:
            return fly(t1_s)[2][1].sail_angle_rad - turn_rad
        t1 = find_root(short, 0.0, t1c, -turn_rad, short(t1c), SWITCH_XTOL_S)
        start, start_e, (t4, rest, energy) = fly(t1)
        t_peak = flight.until_rest(start, flight.minus, rising=False)[0].time_s
        rise_s, cruise_s, switches = t_peak, 0.0, (t1, t4)
    else:
        def fly(t3_s: float):
            state, e = flight.hold(on_cap, flight.uniform, t3_s - on_cap.time_s)
            return state, e_cap + e, flight.shoot_landing(state, e_cap + e)

        def capped(t3_s: float) -> float:
            return fly(t3_s)[2][1].sail_angle_rad - turn_rad
        # The cruise covers the rest at the cap's rate (the landing's angle changes a
        # little with the sun angle it lands at): the guess to bracket about.
        guess = on_cap.time_s + (turn_rad - rest.sail_angle_rad) \
            / plant.params.max_sail_rate_rad_s
        lo, g_lo = on_cap.time_s, rest.sail_angle_rad - turn_rad
        hi, g_hi = guess, capped(guess)
        while g_hi < 0.0:                 # short still: on along the secant
            lo, g_lo, hi = hi, g_hi, hi + 1.5 * (hi - lo) * (-g_hi) / (g_hi - g_lo) + STEP_S
            g_hi = capped(hi)
        t3 = find_root(capped, lo, hi, g_lo, g_hi, SWITCH_XTOL_S)
        start, start_e, (t4, rest, energy) = fly(t3)
        rise_s, cruise_s, switches = on_cap.time_s, t3 - on_cap.time_s, (t1c, on_cap.time_s,
                                                                         t3, t4)
    final_error = abs(rest.sail_angle_rad - turn_rad)
    arrival = (math.nan, math.nan)
    if tolerances:
        arrival = arrival_of(_sampled_landing(flight, start, start_e, t4, target), *tolerances)
    return ReferenceTurn(sector_angle_rad, rise_s, cruise_s, rest.time_s - rise_s - cruise_s,
                         energy, final_error, *arrival, switches_s=switches)
