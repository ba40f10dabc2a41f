"""The closed loop of the paper's with-flywheel model (eqs 7, 22-40). Plain numpy, no ROS.

In that model the sector's torque along OM tilts the hub by theta1 as a double
integrator (eq 7, with the cos^3 of the sun angle), and the sail turns about its total
momentum at omega_sail(theta1), eq (25), which the momentum triangle (eqs 23-34) makes
nearly proportional to the tilt. The sail angle is a triple integral of the torque, and
the sail stops only where the hub is back at rest at theta1 = 0. :class:`HubTiltTurn`
flies it in terms of what the controller observes:

- the sail rate w = |H_total| / I_sail (eq 25; the flywheel cancels the spin, so the
  total momentum is the triangle's L_sail, eq 24);
- its rate of change v = dw/dt, from successive w and the commanded sector:
  ``v_k = (w_k - w_(k-1)) / dt + G s_(k-1) dt / 2``, exact while d2w/dt2 is constant
  over a period;
- G, d2w/dt2 per unit of the sector's torque at normal incidence, estimated by least
  squares from the second differences of w (``w_k - 2 w_(k-1) + w_(k-2) = G dt^2
  (s_(k-2) + s_(k-1)) / 2``, s = the sector's sign times cos^3 of the observed sun
  angle), so the law needs no copy of the triangle;
- the sail angle turned, from the spin axis projected on the plane normal to the turn
  axis -y_N (:func:`.geometry.flywheel_paper_turn_axis`), and the angle still to go;
- k, the scale of the sail's turn to w (the controller's I_sail over the sail's, eq
  25), by least squares of the measured turn per period on the integral of w: the law
  flies its stop at the rate k w and caps k w (a sail 4.6 % lighter than the model
  braked late on w and passed its target by 0.021 rad);
- the film's latency, 0 to 3 periods, from the same second differences: the law
  decides from the state its command will start from (one period late, the brake began
  late and the sail passed by 1.1e-3 rad).

Each period it takes the largest sector u in [-1, 1] (+1: the whole sector along +OM,
which raises w; 0: the uniform film, no power by eq 21; a fraction: a sector |u| lambda
wide, whose torque and power are that fraction, eqs 1 and 21) after which, a period from
now, the sail could still (i) stop at or before the target (the fastest stop: -OM until
the last instant from which +OM lands w at rest, then +OM to rest, flown on the law's
model with the gain G cos^3 at each point of the arc ahead), (ii) keep w below the cap
``max_sail_rate_rad_s`` (eq 29's film limit) and (iii) come to rest without w passing 0
(theta1 < 0 flips ON, eq 31, and the turn already made with it). That is the bang-bang
of :func:`sail_dynamics.core.optimal_flywheel.minimum_time_tilt_turn` (MINIMUM_TIME),
the fraction standing in for a switch inside a period: with whole sectors only, the
landing could not follow its curve and the 1.2 rad turn passed its target by 1.4e-3 rad.
Done when the spin axis is within ``arrive_tol_rad`` of the target and its rate within
``rate_tol_rad_s``. Past it, no command turns the sail back on this model
(omega_sail >= 0, eq 25; a tilt theta1 < 0 reads the sail angle mirrored, -vartheta,
eq 31's ON flipped, and vartheta grows on): the law keeps w near rest there.
"""

from __future__ import annotations

import math

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth

from .decision import Decision
from .geometry import flywheel_paper_turn_axis
from .model import sector_torque_n_m
from .profile import COS_FLOOR
from .reorient_action import ErrorCode, GoalError, Phase, Strategy

CAP_BAND = 1e-3
"""Coasting may let w drift this fraction above ``max_sail_rate_rad_s`` (the period's
residual dw/dt once the tilt tops out onto the cap): without it the law pulsed the
sector through the cruise to keep below it (+9 % energy on the 1 rad turn)."""
BRAKE_STEPS = 16
"""Steps of the -OM part of the law's flight of the fastest stop (gain at midpoints)."""
FRACTION_STEPS = 8
"""Bisection steps of the sector's fraction (1/256 of it)."""
MIN_FRACTION = 1.0 / 256.0
"""A fraction of the sector below this is the uniform film."""
SWITCH_ITERATIONS = 4
"""Regula falsi steps on the instant of the stop's switch to +OM inside its step."""
LAND_STEPS = 24
"""Steps of the law's flight of a landing (+OM to rest), each at the gain of its midpoint."""
GAIN_BAND = (0.1, 10.0)
"""G is kept within these multiples of the rigid triangle's (the nominal's, film lag and
all, is near 0.4-0.5 of it): a film a period late left w at rest after the first
sector, G = 0 and a division by zero (a campaign's case 9 of seed 1)."""
RATE_SCALE_BAND, RATE_SCALE_FLOOR = (0.5, 2.0), 0.05
"""A period counts towards k (the sail turns at k w) where its measured turn over the
law's is within the band (the spin axis reads a half-turn off now and then near
|H_total| = 0) and w is above the floor's fraction of the cap at both ends; k is kept
within the band."""
MAX_LATENCY_PERIODS, LATENCY_EVIDENCE = 3, 0.25
"""The law finds a film that holds its commands up to this many periods late, a latency
taken where its residual is below the evidence's fraction of no latency's."""
HISTORY = MAX_LATENCY_PERIODS + 2
LANDING_MARGIN = 0.98
"""The law plans its landings (+OM until w is at rest) as if the sector gave this
fraction of the torque its model gives: w comes to rest before it passes 0 through the
steps of the law's flight and the estimate's error."""


class HubTiltTurn:
    """The closed loop of the paper's with-flywheel model: see the module docstring.

    ``start``: the observation the goal starts from (the hub at rest at theta1 = 0);
    ``turn_angle_rad``: the sail angle to turn about -y_N of the start, rad, in (0, pi].
    """

    def __init__(self, params: SailParameters, start: SailObservation, turn_angle_rad: float,
                 sector_angle_rad: float, control_period_s: float,
                 arrive_tol_rad: float = 1e-3, rate_tol_rad_s: float = 1e-5):
        if not 0.0 < turn_angle_rad <= math.pi:
            raise ValueError(f"turn_angle_rad = {turn_angle_rad!r}: must lie in (0, pi] rad")
        self.params, self.sector_angle_rad = params, sector_angle_rad
        self.period_s = control_period_s
        self.arrive_tol_rad, self.rate_tol_rad_s = arrive_tol_rad, rate_tol_rad_s
        self.turn_angle_rad = turn_angle_rad
        self.axis = flywheel_paper_turn_axis(start)
        z0 = start.spin_axis
        self.start_axis = z0
        self.target_axis_inertial = np.array(attitude.rotate_vector(self.axis, turn_angle_rad,
                                                                    z0))
        # cos(theta) along the arc: z(phi) = z0 cos phi + (n x z0) sin phi (z0 _|_ n).
        sun = start.sun_direction_inertial
        self._cos_a = float(np.dot(z0, sun))
        self._cos_b = float(np.dot(np.cross(self.axis, z0), sun))
        self.cap_rad_s = params.max_sail_rate_rad_s
        self.patterns = {
            1: self._pattern(0.0), -1: self._pattern(math.pi),
            0: ReflectivityPattern.uniform(params.reflectivity_high)}
        # d2w/dt2 per unit cos^3 before any is measured: the rigid triangle, L_sail =
        # I_z omega_s theta1 (no film lag), over I_sail, times eq (7)'s M / I_x.
        self.model_gain = (params.inertia_spin_kg_m2 * params.spin_rate_rad_s
                           / params.sail_inertia_kg_m2
                           * sector_torque_n_m(params, sector_angle_rad)
                           / params.inertia_transverse_kg_m2)
        self.gain_rad_s3 = self.model_gain
        lags = MAX_LATENCY_PERIODS + 1
        self._num, self._den = [0.0] * lags, [0.0] * lags       # per latency, periods
        self._sse, self.latency_periods = 0.0, 0
        self._sent: list = []               # the last u commanded, oldest first
        self.rate_scale = 1.0               # k: the sail turns at k w (1: the model's)
        self._k_num, self._k_den, self._turned = 0.0, 0.0, None      # _turned: (t, w, v, phi)
        self._history: list = []        # (t s, w rad/s, s = u cos^3 commanded after it)
        self._last: "tuple[float, Decision] | None" = None

    def _pattern(self, torque_azimuth_rad: float) -> ReflectivityPattern:
        p = self.params
        return ReflectivityPattern(sector_center_for_torque_azimuth(torque_azimuth_rad),
                                   self.sector_angle_rad, p.reflectivity_low,
                                   p.reflectivity_high)

    # -- the law's model ---------------------------------------------------------------
    def cos3(self, phi_rad: float) -> float:
        """cos^3 of the sun angle where the arc has turned by ``phi_rad`` (eq 7's factor)."""
        c = self._cos_a * math.cos(phi_rad) + self._cos_b * math.sin(phi_rad)
        return max(c, COS_FLOOR) ** 3

    def progress_rad(self, z) -> float:
        """The angle turned about the turn axis from the start axis, rad (signed)."""
        n = self.axis
        zp = np.asarray(z, float) - np.dot(z, n) * n
        z0 = self.start_axis
        return math.atan2(float(np.dot(np.cross(z0, zp), n)), float(np.dot(z0, zp)))

    def land(self, w: float, v: float, phi: float) -> "tuple[float, float]":
        """+OM from (``w`` rad/s, ``v`` rad/s^2, ``phi`` rad) until v = 0, at
        LANDING_MARGIN times the gain G cos^3 along the arc: (the arc angle there, rad;
        w there, rad/s: < 0 if it passed 0 on the way)."""
        if v >= 0.0:
            return phi, w
        m, gain, k = LANDING_MARGIN, self.gain_rad_s3, self.rate_scale
        h = -v / (m * gain * self.cos3(phi)) / LAND_STEPS
        for _ in range(8 * LAND_STEPS):
            g = m * gain * self.cos3(phi + 0.5 * k * w * h)
            if v + g * h >= 0.0:
                h = -v / g
            phi += k * (w * h + 0.5 * v * h * h + g * h ** 3 / 6.0)
            w += v * h + 0.5 * g * h * h
            v += g * h
            if v >= 0.0:
                break
        return phi, w

    def below_landing_curve(self, w: float, v: float, phi: float) -> bool:
        """Whether +OM from now on can no longer bring w to rest before it passes 0."""
        return v < 0.0 and self.land(w, v, phi)[1] < 0.0

    def stop_angle_rad(self, w: float, v: float, phi: float) -> "tuple[float, float]":
        """The fastest stop from sail rate ``w`` (rad/s), its rate ``v`` (rad/s^2) at arc
        angle ``phi`` (rad), flown on the law's model: -OM (gain G cos^3 along the arc)
        until the last instant from which :meth:`land` still brings w to rest at or
        above 0, then :meth:`land`. Returns (the arc angle at rest, rad; w at rest,
        rad/s: < 0 where the state is past landing already)."""
        end = self.land(w, v, phi)
        if end[1] <= 0.0:
            return end
        gain, k = self.gain_rad_s3, self.rate_scale
        g0 = gain * self.cos3(phi)
        energy = w + v * v / (2.0 * g0)                   # keeps under -g
        h = (max(v, 0.0) + math.sqrt(g0 * energy)) / g0 / BRAKE_STEPS
        for _ in range(8 * BRAKE_STEPS):
            g = gain * self.cos3(phi + 0.5 * k * w * h)
            w1, v1 = w + v * h - 0.5 * g * h * h, v - g * h
            phi1 = phi + k * (w * h + 0.5 * v * h * h - g * h ** 3 / 6.0)
            end1 = self.land(w1, v1, phi1)
            if end1[1] <= 0.0:
                # The switch inside this step: regula falsi on w at rest (Illinois).
                lo, hi, r_lo, r_hi = 0.0, h, end[1], end1[1]
                for _ in range(SWITCH_ITERATIONS):
                    t = lo + (hi - lo) * r_lo / (r_lo - r_hi)
                    end1 = self.land(w + v * t - 0.5 * g * t * t, v - g * t,
                                     phi + k * (w * t + 0.5 * v * t * t - g * t ** 3 / 6.0))
                    if end1[1] > 0.0:
                        lo, r_lo, r_hi = t, end1[1], 0.5 * r_hi
                    else:
                        hi, r_hi, r_lo = t, end1[1], 0.5 * r_lo
                return end1
            w, v, phi, end = w1, v1, phi1, end1
        return end

    # -- the estimate --------------------------------------------------------------
    def _estimate(self, t_s: float, w: float) -> float:
        """Update G and the latency with this period's w; return v = dw/dt, rad/s^2. Each
        latency has its least squares of w's second differences on the commands sent
        that many periods earlier (none before the start: the film uniform)."""
        hist = self._history
        if not hist:
            return 0.0                     # the start: the hub at rest
        t1, w1 = hist[-1][:2]
        dt = t_s - t1

        def sent(back: int) -> float:
            return hist[-back][2] if back <= len(hist) else 0.0

        if len(hist) == 1:
            regular, delta = True, w - w1                  # from rest: w = G s dt^2 / 2
        else:
            t2, w2 = hist[-2][:2]
            regular = abs((t1 - t2) - dt) <= 1e-9 * dt
            delta = w - 2.0 * w1 + w2
        if regular:
            self._sse += delta * delta
            for lag in range(MAX_LATENCY_PERIODS + 1):
                s1, s2 = sent(1 + lag), sent(2 + lag)
                basis = s1 * dt * dt / 2.0 if len(hist) == 1 else dt * dt * (s1 + s2) / 2.0
                self._num[lag] += delta * basis
                self._den[lag] += basis * basis
            res = [self._sse - n * n / d if d > 0.0 else self._sse
                   for n, d in zip(self._num, self._den)]
            best = min(range(len(res)), key=res.__getitem__)
            self.latency_periods = best if res[best] < LATENCY_EVIDENCE * res[0] else 0
            num, den = self._num[self.latency_periods], self._den[self.latency_periods]
            if den > 0.0:
                self.gain_rad_s3 = min(max(num / den, GAIN_BAND[0] * self.model_gain),
                                       GAIN_BAND[1] * self.model_gain)
        return (w - w1) / dt + self.gain_rad_s3 * sent(1 + self.latency_periods) * dt / 2.0

    def _rate_scale(self, t_s: float, w: float, v: float, phi: float) -> None:
        """Update k: least squares of the turn ``phi_k - phi_(k-1)`` on the integral of w
        over the period (the trapezoid and its end correction ``(v_(k-1) - v_k) dt^2 /
        12``, exact for a cubic w), over the periods that RATE_SCALE_* count."""
        last, self._turned = self._turned, (t_s, w, v, phi)
        if last is None or min(w, last[1]) < RATE_SCALE_FLOOR * self.cap_rad_s:
            return
        dt = t_s - last[0]
        basis = (w + last[1]) * dt / 2.0 + (last[2] - v) * dt * dt / 12.0
        turned = phi - last[3]
        lo, hi = RATE_SCALE_BAND
        if not lo * basis <= turned <= hi * basis:
            return
        self._k_num += turned * basis
        self._k_den += basis * basis
        self.rate_scale = min(max(self._k_num / self._k_den, lo), hi)

    # -- the decision ----------------------------------------------------------------
    def _outlook(self, u: float, w: float, v: float, phi: float) -> "tuple[bool, float]":
        """The sector at ``u`` (-1 to 1: its sign along OM, its width |u| lambda) for a
        period from (w, v, phi): (whether the sail can still come to rest after it
        without w passing 0 or passing the cap, the arc angle of the fastest stop from
        there, rad)."""
        dt, k = self.period_s, self.rate_scale
        j = u * self.gain_rad_s3 * self.cos3(phi + 0.5 * k * w * dt)
        w1, v1, phi1 = self.ahead(w, v, phi, [u])
        passes_zero = w1 < 0.0 or (v < 0.0 < j and -v / j < dt and w - v * v / (2.0 * j) < 0.0)
        g1 = self.gain_rad_s3 * self.cos3(phi1)
        cap = self.cap_rad_s / k * ((1.0 + CAP_BAND) if u <= 0.0 else 1.0)
        over_cap = v1 > 0.0 and w1 + v1 * v1 / (2.0 * g1) > cap
        safe = not (passes_zero or over_cap or self.below_landing_curve(w1, v1, phi1))
        return safe, self.stop_angle_rad(w1, v1, phi1)[0]

    def ahead(self, w: float, v: float, phi: float, commands) -> "tuple[float, float, float]":
        """(w, v, phi) after ``commands`` (u, a period each), flown on the law's model:
        where the film is late, the state its next command will start from."""
        dt, k = self.period_s, self.rate_scale
        for u in commands:
            j = u * self.gain_rad_s3 * self.cos3(phi + 0.5 * k * w * dt)
            w, v, phi = (w + v * dt + 0.5 * j * dt * dt, v + j * dt,
                         phi + k * (w * dt + 0.5 * v * dt * dt + j * dt ** 3 / 6.0))
        return w, v, phi

    def choose(self, w: float, v: float, phi: float) -> float:
        """The sector for this period, u in [-1, 1] (sign along OM, width |u| lambda):
        the largest after which the sail can still stop safely at or before the target
        (bisected between the whole sector's signs and the uniform film); if none can,
        the smallest that is safe (the overshoot as small as it can be); if none is
        safe, +OM while w falls (it brakes the fall), else -OM."""
        def feasible(u: float) -> bool:
            safe, end = self._outlook(u, w, v, phi)
            return safe and end <= self.turn_angle_rad

        def safe(u: float) -> bool:
            return self._outlook(u, w, v, phi)[0]

        if feasible(1.0):
            return 1.0
        if feasible(0.0):
            return self._boundary(feasible, 0.0, 1.0)
        if feasible(-1.0):
            return self._boundary(feasible, -1.0, 0.0)
        if safe(-1.0):
            return -1.0
        if not safe(1.0):
            return 1.0 if v < 0.0 else -1.0
        return self._boundary(lambda u: not safe(u), -1.0, 1.0, keep_high=True)

    @staticmethod
    def _boundary(test, lo: float, hi: float, keep_high: bool = False) -> float:
        """Bisect ``test`` (true at ``lo``, false at ``hi``) to :data:`FRACTION_STEPS`;
        the side where it is true (``keep_high``: the side where it is false)."""
        for _ in range(FRACTION_STEPS):
            mid = 0.5 * (lo + hi)
            if test(mid):
                lo = mid
            else:
                hi = mid
        return hi if keep_high else lo

    def pattern(self, u: float) -> ReflectivityPattern:
        """The pattern of sector ``u``: width |u| lambda along +OM (u > 0) or -OM; the
        uniform film below :data:`MIN_FRACTION`."""
        if abs(u) < MIN_FRACTION:
            return self.patterns[0]
        if abs(u) == 1.0:
            return self.patterns[int(u)]
        p = self.params
        return ReflectivityPattern(sector_center_for_torque_azimuth(0.0 if u > 0 else math.pi),
                                   abs(u) * self.sector_angle_rad, p.reflectivity_low,
                                   p.reflectivity_high)

    def decide(self, obs: SailObservation) -> Decision:
        if self._last is not None and obs.time_s <= self._last[0]:
            return self._last[1]           # the same state again: the same decision
        w = float(np.linalg.norm(obs.momentum_total_n_m_s)) / self.params.sail_inertia_kg_m2
        v = self._estimate(obs.time_s, w)
        z = obs.spin_axis
        error_rad = attitude.angle_between(z, self.target_axis_inertial)
        phi = self.progress_rad(z)
        self._rate_scale(obs.time_s, w, v, phi)
        cos3 = max(obs.cos_sun_angle, COS_FLOOR) ** 3
        if error_rad <= self.arrive_tol_rad \
                and np.linalg.norm(obs.omega_inertial_rad_s) <= self.rate_tol_rad_s:
            u, decision = 0.0, Decision(self.patterns[0], Phase.HOLD, error_rad, True)
        else:
            lag = self.latency_periods
            u = self.choose(*self.ahead(w, v, phi, self._sent[-lag:] if lag else []))
            if abs(u) < MIN_FRACTION:
                u = 0.0
            phase = Phase.COAST if u == 0.0 else (
                Phase.ACCELERATE if (u > 0) == (v >= 0.0) else Phase.BRAKE)
            decision = Decision(self.pattern(u), phase, error_rad)
        self._history = (self._history + [(obs.time_s, w, u * cos3)])[-HISTORY:]
        self._sent = (self._sent + [u])[-MAX_LATENCY_PERIODS:]
        self._last = (obs.time_s, decision)
        return decision


def hub_tilt_turn(request) -> HubTiltTurn:
    """The law of a closed-loop goal (a :class:`.laws.LawRequest`) on the paper's
    with-flywheel model: :class:`HubTiltTurn` at the goal's sector, MINIMUM_TIME only.
    GoalError INVALID_GOAL for another aim (its least energy has no reference yet) and
    for ``flywheel_momentum_ratio`` != 1 (L_sail of eq 24 is then not 0 at rest)."""
    if request.aim != Strategy.MINIMUM_TIME:
        raise GoalError(ErrorCode.INVALID_GOAL, (
            f"{request.aim.name} is not built on the paper's with-flywheel model (eqs "
            "22-40): use STRATEGY_MINIMUM_TIME, or STRATEGY_CLOSED_LOOP without a time "
            "allowance or an energy budget"))
    ratio = request.params.flywheel_momentum_ratio
    if ratio != 1.0:
        raise GoalError(ErrorCode.INVALID_GOAL, (
            f"flywheel_momentum_ratio = {ratio!r}: the closed loop of the paper's "
            "with-flywheel model needs 1 (the sail turns at L_sail / I_sail, eqs 24-25, "
            "which is 0 at rest only if the flywheel cancels the spin)"))
    return HubTiltTurn(request.params, request.start, request.turn_angle_rad,
                       request.sector_angle_rad, request.control_period_s,
                       request.arrive_tol_rad, request.rate_tol_rad_s)
