"""The controller's goal supervisor: one Reorient goal at a time, from its first state to
its result. No ROS: the controller node turns messages into the calls below and
publishes the :class:`Actions` they return.

Time: simulated time travels as integer ns (the states' stamps); the wall clock, which
only measures silence (a stalled plant, a late energy report), is passed in as
``wall_ns`` (a steady clock), never read.

One goal's life
---------------
1. :meth:`GoalSupervisor.start_goal`: the goal waits for the next state; an unfinished
   goal before it ends ABORTED ("superseded").
2. Its first state plans it (:func:`~sail_controller.core.goals.plan`): a refused goal
   ends at once with INVALID_GOAL or INFEASIBLE, turn time 0 and energy 0.
3. Every later state is one control period: the law decides, and the supervisor
   commands its pattern (stamped with the state's time, as lockstep requires), with
   feedback every ``feedback_every`` periods. A state of an instant already answered
   (a waiting lockstep plant re-publishing it) gets the last command again.
   With ``use_estimate``, a state waits for the external estimate of the same stamp.
4. The goal ends when the client cancels (CANCELLED), the law is done (NONE) or the
   time allowance runs out (TIMEOUT): the film is commanded uniform, and the result
   waits up to ``energy_wait_s`` of wall time for the power monitor's report of the
   goal's last period (then NaN energy, and a message saying so).
5. It ends ABORTED at once, with NaN for what is unknown, when the plant's simulated
   time goes back (a restarted plant) or no state comes for ``state_timeout_s`` of wall
   time (a stalled plant or clock).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Hashable, Optional

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.refusals import RefusalCounts
from sail_core.status import Level
from sail_core.units import NS_PER_S as NS

from ..core.estimate import AttitudeEstimate, observation_with_estimate
from ..core.goals import Goal, plan
from ..core.laws import ControlLaw, Decision
from ..core.reorient_action import ErrorCode, GoalError, Phase

NAN = float("nan")
NO_ENERGY_REPORT = "no energy report from the power monitor for the goal's periods"
SUPERSEDED = "superseded by a newer goal"


@dataclass(frozen=True)
class SupervisorSettings:
    """The controller node's parameters that the supervisor uses (their descriptions
    are the node's ``NODE_PARAMETERS``)."""

    control_period_s: float = 0.1
    use_estimate: bool = False
    arrive_tol_rad: float = 2e-3
    rate_tol_rad_s: float = 2e-5
    feedback_every: int = 10
    energy_wait_s: float = 30.0
    state_timeout_s: float = 10.0


@dataclass(frozen=True)
class Command:
    """Hold ``pattern`` (in N) from simulated time ``stamp_ns``."""

    pattern: ReflectivityPattern
    stamp_ns: int


@dataclass(frozen=True)
class Feedback:
    """The fields of Reorient feedback; ``power_w`` is the mean power booked since the
    previous feedback (a sector that pulses period by period would alias into 0 W or
    full power if sampled)."""

    remaining_error_rad: float
    elapsed_ns: int
    energy_j: float
    power_w: float
    phase: Phase


@dataclass
class GoalResult:
    """The fields of a Reorient result; NaN means unknown."""

    error_code: ErrorCode
    error_msg: str = ""
    turn_time_s: float = NAN
    energy_j: float = NAN
    final_error_rad: float = NAN
    final_rate_rad_s: float = NAN
    sector_angle_rad: float = 0.0


@dataclass
class Actions:
    """What the node must do after a call, in this order: publish ``commands``, the
    ``feedback`` of goal ``key``, end goals with their ``results``, log ``errors``."""

    commands: list = field(default_factory=list)      # [Command]
    feedback: list = field(default_factory=list)      # [(key, Feedback)]
    results: list = field(default_factory=list)       # [(key, GoalResult)]
    errors: list = field(default_factory=list)        # [str]


@dataclass
class _Goal:
    key: Hashable
    goal: Goal
    law: Optional[ControlLaw] = None
    sector_angle_rad: float = 0.0
    start_ns: Optional[int] = None
    end_ns: Optional[int] = None
    last_feedback: tuple = (0, 0.0)      # (stamp ns, energy J) at the previous feedback
    periods: int = 0
    cancel_requested: bool = False
    result: Optional[GoalResult] = None
    energy_deadline_wall_ns: int = 0
    finished: bool = False               # the result has been handed out


class GoalSupervisor:
    """Serves Reorient goals on the controller's model of the sail ``params``."""

    def __init__(self, params: SailParameters, settings: SupervisorSettings):
        self.params, self.settings = params, settings
        self.period_ns = round(settings.control_period_s * NS)
        self.refusals = RefusalCounts()
        self._goal: Optional[_Goal] = None
        self._estimate: Optional[AttitudeEstimate] = None
        self._waiting_state = None           # (stamp ns, observation) awaiting its estimate
        self._processed_ns = -1              # the last instant a command was sent for
        self._last_command: Optional[Command] = None
        self._energy_by_stamp: dict = {}     # report stamp ns -> (energy J, power W)
        self._last_state_wall_ns: Optional[int] = None

    # -- what the node reports ----------------------------------------------------
    @property
    def goal_status(self) -> str:
        """"none", "active" or "ended" (the goal in hand)."""
        g = self._goal
        return "none" if g is None else ("ended" if g.end_ns is not None else "active")

    @property
    def processed_ns(self) -> int:
        """The last instant answered with a command, ns (-1: none yet)."""
        return self._processed_ns

    @property
    def awaiting_energy(self) -> bool:
        """A goal has ended and its result waits for the power monitor's report."""
        g = self._goal
        return g is not None and g.result is not None and not g.finished

    def status(self) -> "tuple[Level, str]":
        """WARN once an input was refused, OK otherwise."""
        return (Level.WARN, self.refusals.last) if self.refusals.total else (Level.OK, "ok")

    def energy_between_j(self, start_ns: int, end_ns: int) -> "float | None":
        """Energy booked by the power monitor over [start_ns, end_ns), J; None if its
        reports of those periods have not come. A report is stamped at the end of the
        period it books, with the total up to there: the total at ``start_ns`` is the
        first period's report less that period's energy (its power is constant)."""
        if end_ns <= start_ns:
            return 0.0
        first = self._energy_by_stamp.get(start_ns + self.period_ns)
        last = self._energy_by_stamp.get(end_ns)
        if first is None or last is None:
            return None
        start_total = first[0] - first[1] * self.period_ns / NS
        return last[0] - start_total

    # -- inputs -------------------------------------------------------------------
    def start_goal(self, key: Hashable, goal: Goal, wall_ns: int) -> Actions:
        """Take ``goal`` (``key``: the node's handle of it); it is planned on the next
        state. The energy reports seen so far are dropped: they belong to the past."""
        out = Actions()
        old = self._goal
        if old is not None and not old.finished:
            self._supersede(old, out)
        self._goal = _Goal(key, goal)
        self._energy_by_stamp.clear()
        return out

    def request_cancel(self, key: Hashable) -> None:
        """The client asked to cancel goal ``key``: it ends CANCELLED at the next state."""
        if self._goal is not None and self._goal.key == key:
            self._goal.cancel_requested = True

    def on_energy(self, stamp_ns: int, energy_j: float, power_w: float,
                  wall_ns: int) -> Actions:
        """A (validated) EnergyReport: the total ``energy_j`` booked up to ``stamp_ns``."""
        self._energy_by_stamp[stamp_ns] = (energy_j, power_w)
        out = Actions()
        self._maybe_finish(wall_ns, out)
        return out

    def on_estimate(self, estimate: AttitudeEstimate, wall_ns: int) -> Actions:
        """A (validated) external estimate; releases the state of its stamp if it waits."""
        self._estimate = estimate
        waiting = self._waiting_state
        if waiting is not None and waiting[0] == estimate.stamp_ns:
            self._waiting_state = None
            return self.on_state(waiting[0], waiting[1], wall_ns)
        return Actions()

    def tick(self, wall_ns: int) -> Actions:
        """Called on a wall-clock timer: a goal whose plant has gone silent for more than
        ``state_timeout_s`` ends ABORTED; a result whose energy report is overdue goes out."""
        out = Actions()
        g = self._goal
        if g is not None and g.end_ns is None and g.start_ns is not None \
                and self._last_state_wall_ns is not None:
            silent_s = (wall_ns - self._last_state_wall_ns) / NS
            if silent_s > self.settings.state_timeout_s:
                message = (f"no sail state for {silent_s:.1f} s of wall time (state_timeout_s"
                           f" = {self.settings.state_timeout_s} s): the plant or its clock "
                           f"stalled at {self._processed_ns / NS:.3f} s")
                out.errors.append(message)
                self._abort(message, out)
        self._maybe_finish(wall_ns, out)
        return out

    def on_state(self, stamp_ns: int, obs: SailObservation, wall_ns: int) -> Actions:
        """A (validated) SailState stamped ``stamp_ns``: one control period."""
        out = Actions()
        self._last_state_wall_ns = wall_ns
        if stamp_ns < self._processed_ns:
            message = (f"the plant's simulated time went back from "
                       f"{self._processed_ns / NS:.3f} s to {stamp_ns / NS:.3f} s: the plant "
                       "was restarted")
            out.errors.append(message)
            self._abort(message, out)
            self._processed_ns = -1
        g = self._goal
        if g is None or g.end_ns is not None:
            return out
        if stamp_ns <= self._processed_ns:
            # A lockstep plant still waiting for this instant did not get the command
            # (lost before the topics had matched): send it again.
            if stamp_ns == self._processed_ns and self._last_command is not None:
                out.commands.append(self._last_command)
            return out
        if self.settings.use_estimate:
            # Topics are not ordered: pairing the state with an older estimate would
            # misplace the sector by the spin since.
            if self._estimate is None or self._estimate.stamp_ns != stamp_ns:
                self._waiting_state = (stamp_ns, obs)
                return out
            obs = observation_with_estimate(obs, self._estimate, self.params)
        if g.law is None:
            try:
                g.law, g.sector_angle_rad = plan(
                    g.goal, obs, self.params, self.settings.control_period_s,
                    self.settings.arrive_tol_rad, self.settings.rate_tol_rad_s)
            except GoalError as exc:
                self._end(g, stamp_ns, exc.code, str(exc), obs, 0.0, wall_ns, out)
                return out
            g.start_ns = stamp_ns
            g.last_feedback = (stamp_ns, 0.0)
        self._processed_ns = stamp_ns
        elapsed_s = (stamp_ns - g.start_ns) / NS
        decision = g.law.decide(obs)
        allowance_s = g.goal.time_allowance_s
        if g.cancel_requested:
            self._end(g, stamp_ns, ErrorCode.CANCELLED, "cancelled by the client", obs,
                      decision.remaining_error_rad, wall_ns, out)
        elif decision.done:
            self._end(g, stamp_ns, ErrorCode.NONE, "", obs, decision.remaining_error_rad,
                      wall_ns, out)
        elif 0.0 < allowance_s <= elapsed_s:
            self._end(g, stamp_ns, ErrorCode.TIMEOUT,
                      f"time allowance of {allowance_s} s ran out "
                      f"{decision.remaining_error_rad:.4g} rad from the target", obs,
                      decision.remaining_error_rad, wall_ns, out)
        else:
            self._command(decision.pattern, stamp_ns, out)
            g.periods += 1
            if g.periods % self.settings.feedback_every == 0:
                out.feedback.append((g.key, self._feedback(g, stamp_ns, decision)))
        return out

    # -- inside -------------------------------------------------------------------
    def _command(self, pattern: ReflectivityPattern, stamp_ns: int, out: Actions) -> None:
        self._last_command = Command(pattern, stamp_ns)
        out.commands.append(self._last_command)

    def _feedback(self, g: _Goal, stamp_ns: int, decision: Decision) -> Feedback:
        latest_ns = max(self._energy_by_stamp, default=g.start_ns)
        energy_j = self.energy_between_j(g.start_ns, latest_ns) or 0.0
        previous_ns, previous_j = g.last_feedback
        power_w = (energy_j - previous_j) / ((latest_ns - previous_ns) / NS) \
            if latest_ns > previous_ns else 0.0
        g.last_feedback = (latest_ns, energy_j)
        return Feedback(float(decision.remaining_error_rad), stamp_ns - g.start_ns, energy_j,
                        power_w, decision.phase)

    def _end(self, g: _Goal, stamp_ns: int, code: ErrorCode, message: str,
             obs: SailObservation, error_rad: float, wall_ns: int, out: Actions) -> None:
        """Stop commanding; the result goes out once the energy of the last period is in."""
        self._command(ReflectivityPattern.uniform(self.params.reflectivity_high), stamp_ns, out)
        g.end_ns = stamp_ns
        if g.start_ns is None:
            g.start_ns = stamp_ns
        final_error_rad = float(error_rad) if g.law is None else \
            float(attitude.angle_between(obs.spin_axis, g.law.target_axis_inertial))
        g.result = GoalResult(
            ErrorCode(code), message, turn_time_s=(stamp_ns - g.start_ns) / NS,
            final_error_rad=final_error_rad,
            final_rate_rad_s=float(np.linalg.norm(obs.omega_inertial_rad_s)),
            sector_angle_rad=float(g.sector_angle_rad))
        g.energy_deadline_wall_ns = wall_ns + round(self.settings.energy_wait_s * NS)
        self._maybe_finish(wall_ns, out)

    def _maybe_finish(self, wall_ns: int, out: Actions) -> None:
        g = self._goal
        if g is None or g.result is None or g.finished:
            return
        energy_j = self.energy_between_j(g.start_ns, g.end_ns)
        if energy_j is None and wall_ns < g.energy_deadline_wall_ns:
            return
        if energy_j is not None:
            g.result.energy_j = energy_j
        else:
            g.result.energy_j = NAN
            g.result.error_msg = _joined(g.result.error_msg, NO_ENERGY_REPORT)
        self._finish(g, out)

    def _abort(self, message: str, out: Actions) -> None:
        """End the goal in progress ABORTED at once, with the energy booked so far (NaN
        if its reports have not come); the attitude at the end is unknown."""
        g = self._goal
        if g is None or g.end_ns is not None or g.start_ns is None:
            return
        g.end_ns = self._processed_ns
        energy_j = self.energy_between_j(g.start_ns, g.end_ns)
        g.result = GoalResult(ErrorCode.ABORTED, message,
                              turn_time_s=(self._processed_ns - g.start_ns) / NS,
                              energy_j=NAN if energy_j is None else energy_j,
                              sector_angle_rad=g.sector_angle_rad)
        self._finish(g, out)

    def _supersede(self, old: _Goal, out: Actions) -> None:
        if old.result is not None:          # ended, its energy report still to come
            old.result.energy_j = NAN
            old.result.error_msg = _joined(old.result.error_msg, f"{SUPERSEDED} before "
                                           f"the power monitor's report of its periods")
            self._finish(old, out)
        elif old.start_ns is not None:      # under way
            self._abort(SUPERSEDED, out)
        else:                               # never planned
            old.result = GoalResult(ErrorCode.ABORTED, SUPERSEDED)
            self._finish(old, out)

    @staticmethod
    def _finish(g: _Goal, out: Actions) -> None:
        g.finished = True
        out.results.append((g.key, g.result))


def _joined(message: str, more: str) -> str:
    return f"{message}; {more}" if message else more

