"""This file is long because one goal's life is one state machine: its start, its
periods, its silences, its contested inputs and its end share the goal's state.

The controller's goal supervisor: one Reorient goal at a time, from its first state to
its result. No ROS: the controller node turns messages into the calls below and
publishes the :class:`Actions` they return.

Time: simulated time travels as integer ns (the states' stamps); the wall clock, which
only measures silence (a stalled plant, a dead estimator or power monitor), is passed in
as ``wall_ns`` (a steady clock), never read.

One goal's life
---------------
1. :meth:`GoalSupervisor.start_goal`: the goal waits for the next state; an unfinished
   goal before it ends ABORTED ("superseded"), reporting what it spent.
2. Its first state plans it (:func:`~sail_controller.core.goals.plan`): a refused goal
   ends at once with INVALID_GOAL or INFEASIBLE, turn time 0 and energy 0.
3. Every later state is one control period: the law decides, and the supervisor
   commands its pattern (stamped with the state's time, as lockstep requires), with
   feedback every ``feedback_every`` periods. A state of an instant already answered
   (a waiting lockstep plant re-publishing it) gets the last command again. A law that
   knows how long its decision stands (``horizon_s``) is commanded a schedule of
   that many periods (at most ``max_schedule_s``, and at most the plant's, announced
   on its ``sail_description``: none announced, every period): the plant steps through
   it without waiting, and the states inside it are telemetry, not decided on; one
   a period after the last instant heard in the schedule gets its command again (the
   hold policy's: a plant that lost it).
   With ``use_estimate``, a state is paired with the newest estimate stamped within
   ``estimate_tolerance_s`` of it (:class:`~sail_controller.core.estimate.EstimateBuffer`),
   and waits for one if none has come.
4. The goal ends when the law is done (NONE), the time allowance or
   ``max_goal_duration_s`` of simulated time runs out (TIMEOUT; a goal whose planned
   turn outlasts either is INFEASIBLE at its first state), or
   the client cancels (CANCELLED, at the next state, or after ``cancel_wait_s`` of wall
   time without one): the film is commanded uniform with no time limit (a lockstep plant
   then waits idle), and the result waits up to ``energy_wait_s`` of wall time for the
   power monitor's report of the goal's last period (then NaN energy, and a message).
5. It ends at once when an input it needs stops, with a message naming it and the film
   commanded uniform: no state for ``state_timeout_s`` of wall time (from the end of the
   last one's :meth:`~GoalSupervisor.state_handled`), or a state waiting
   ``estimate_timeout_s`` for its estimate (NO_STATE); no energy report for
   ``energy_timeout_s`` (NO_ENERGY); the plant's simulated time going back (ABORTED: a
   restarted plant). Once the plant has announced its session
   (:meth:`GoalSupervisor.on_plant_session`, its latched ``sail_description``, believed
   as the power monitor believes it: one that would change the run or the model is
   refused while the topic has a second writer, and read again once it has one,
   :attr:`GoalSupervisor.announcement`), time goes back only with a new session: a
   state stamped behind within the same one is refused (``stamp_past``) and the goal
   goes on. A state whose attitude moved more
   than its rates allow since the last state believed
   (:class:`~sail_core.plausibility.AttitudeContinuity`) is refused (``implausible``)
   and the goal goes on: whoever wrote it, it was not the dynamics.
6. It ends CONTESTED when a topic with one owner has a second writer
   (:meth:`GoalSupervisor.on_writers`: ``sail_state``, ``sail_description``, ``energy``,
   ``reflectivity_cmd``, ``/clock``, the estimate's topic; an estimate heard beside a
   second writer is refused and those kept dropped, :meth:`GoalSupervisor.on_estimate`),
   with the film commanded uniform; while it lasts every new goal ends so at once, and
   the status is ERROR naming the topic and its writers. A goal that ended before and
   waits for its energy report ends CONTESTED too (its report could be the second
   writer's). A result is never NONE without its energy: a goal that arrived but whose
   last report never came ends NO_ENERGY.
7. Its energy is believed only from the books session the power monitor announced
   (:meth:`GoalSupervisor.on_books_session`); a report of another is refused
   (``unannounced``). A report of the goal's periods that says the books are contested
   (a second writer of the plant's reports), or a second, different report of one
   period, ends it CONTESTED; books with a gap in its periods end it NO_ENERGY.

Every ended goal reports what it spent up to its end: the turn time, the energy the books
hold for its periods, the error and rate of the last observation it used (NaN: unknown).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Hashable, Optional

import numpy as np

from sail_core import attitude
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.plausibility import AttitudeContinuity
from sail_core.refusals import RefusalCounts, Refused
from sail_core.status import Level
from sail_core.units import NS_PER_S as NS

from ..core.energy import ReportedEnergy
from ..core.estimate import AttitudeEstimate, EstimateBuffer, observation_with_estimate
from ..core.goals import Goal, plan
from ..core.laws import ControlLaw, Decision
from ..core.reorient_action import ErrorCode, GoalError
from ..core.schedule import schedule_periods
from .announcement import Announcement
from .goal_io import Actions, Command, Feedback, GoalResult, SupervisorSettings

NO_ENERGY_REPORT = "no energy report from the power monitor for the goal's periods"
SUPERSEDED = "superseded by a newer goal"
CONTESTED = "contested"
"""The key of :attr:`GoalSupervisor.conditions` while a topic has more than one writer."""
BOOKS_CONTESTED = "books_contested"
"""The key of :attr:`GoalSupervisor.conditions` while the monitor's books are contested."""
SESSIONS_KEPT = 4
"""Books sessions whose reports are kept before one is announced."""
ESTIMATE_HANDOVER_S = 1.0
"""Wall seconds estimates are still refused after their topic was last seen with a second
writer: a writer that has just left discovery can have samples in the reader's queue,
taken after the count says it is gone."""


@dataclass
class _Goal:
    key: Hashable
    goal: Goal
    accepted_wall_ns: int
    law: Optional[ControlLaw] = None
    sector_angle_rad: float = 0.0
    start_ns: Optional[int] = None
    last_obs: Optional[SailObservation] = None
    last_feedback: tuple = (0, 0.0)      # (stamp ns, energy J) at the previous feedback
    periods: int = 0                     # states of the goal: decided, or a schedule's
    decision: Optional[Decision] = None  # the last decision commanded
    cancel_wall_ns: Optional[int] = None
    energy_wall_ns: int = 0              # when the last energy report came
    result: Optional[GoalResult] = None
    energy_window: tuple = (0, 0)        # [start, end) ns of the periods it spent
    plant_run: Optional[str] = None      # the plant run those periods are of
    energy_deadline_wall_ns: int = 0


class GoalSupervisor:
    """Serves Reorient goals on the controller's model of the sail ``params``."""

    def __init__(self, params: SailParameters, settings: SupervisorSettings):
        self.params, self.settings = params, settings
        self.period_ns = round(settings.control_period_s * NS)
        self.refusals = RefusalCounts()
        self.estimates_late = 0               # estimates too old for any state to come
        self.books_session: Optional[str] = None    # the monitor's announced books
        self._reports: dict = {}             # books session -> ReportedEnergy, oldest first
        self.estimates = EstimateBuffer(round(settings.estimate_tolerance_s * NS))
        self._estimates_contested_wall_ns: Optional[int] = None   # last seen, wall ns
        self.conditions: dict = {}           # name -> message of a present ERROR condition
        self._active: Optional[_Goal] = None
        self._ending: list = []              # ended goals whose energy report is awaited
        self._waiting_state = None           # (stamp ns, observation, since wall ns)
        self._processed_ns = -1              # the last instant a command was sent for
        self._scheduled_to_ns = -1           # the end of the last command's schedule
        self._heard_ns = -1                  # the last instant heard inside it
        self.plant_max_schedule_s = 0.0      # the plant's longest schedule (none announced)
        self.plant_session: Optional[str] = None     # the plant's announced run id
        self.announcement = Announcement()           # the plant's, on sail_description
        self.continuity = AttitudeContinuity()       # states believed move as rates allow
        self._processed_session: Optional[str] = None  # the session _processed_ns is of
        self._last_command: Optional[Command] = None
        self._last_state_wall_ns: Optional[int] = None
        self._refused_wall_ns: Optional[int] = None

    def update(self, **values) -> None:
        """Change tolerances or timeouts (names of :class:`SupervisorSettings`)."""
        self.settings = dataclasses.replace(self.settings, **values)
        self.estimates.tolerance_ns = round(self.settings.estimate_tolerance_s * NS)

    def _new_reports(self) -> ReportedEnergy:
        return ReportedEnergy(self.period_ns)

    # -- what the node reports ----------------------------------------------------
    @property
    def goal_status(self) -> str:
        """"active" (a goal in hand), "ended" (the last one ended) or "none"."""
        if self._active is not None:
            return "active"
        return "none" if self._last_command is None else "ended"

    @property
    def processed_ns(self) -> int:
        """The last instant answered with a command, ns (-1: none yet)."""
        return self._processed_ns

    @property
    def awaiting_energy(self) -> bool:
        """A goal has ended and its result waits for the power monitor's report."""
        return bool(self._ending)

    def refuse(self, exc: Refused, what: str, wall_ns: int) -> str:
        """Count a refused input; the line to log."""
        self._refused_wall_ns = wall_ns
        return self.refusals.count(exc, what)

    def status(self, wall_ns: int) -> "tuple[Level, str]":
        """ERROR while a condition of :attr:`conditions` holds; WARN while an input was
        refused less than ``refusal_warn_s`` ago; OK otherwise (the counts keep the
        history)."""
        if self.conditions:
            return Level.ERROR, "; ".join(self.conditions.values())
        if self._refused_wall_ns is not None \
                and wall_ns - self._refused_wall_ns < self.settings.refusal_warn_s * NS:
            return Level.WARN, self.refusals.last
        return Level.OK, "ok"

    @property
    def energy(self) -> ReportedEnergy:
        """The reports of the announced books session (none before the announcement)."""
        reports = self._reports.get(self.books_session)
        return self._new_reports() if reports is None else reports

    def energy_between_j(self, start_ns: int, end_ns: int) -> "float | None":
        """Energy booked by the power monitor over [start_ns, end_ns), J (None while a
        report is missing)."""
        return self.energy.between_j(start_ns, end_ns)

    # -- inputs -------------------------------------------------------------------
    def start_goal(self, key: Hashable, goal: Goal, wall_ns: int) -> Actions:
        """Take ``goal`` (``key``: the node's handle of it); it is planned on the next
        state. A goal in hand before it ends ABORTED (superseded)."""
        out = Actions()
        old = self._active
        if old is not None:
            # No command: the new goal answers the next state itself.
            self._end_between_states(old, ErrorCode.ABORTED, SUPERSEDED, wall_ns, out,
                                     wait=True, command=False)
        self._active = _Goal(key, goal, wall_ns)
        self._waiting_state = None
        return out

    def on_plant_description(self, run_id: str, control_period_s: float,
                             plant_params: SailParameters, configured: SailParameters,
                             compared, use_plant: bool, max_schedule_s: float = 0.0,
                             lockstep: bool = True) -> list:
        """The plant's (believed) ``sail_description``: its run, control period and sail
        ``plant_params``, planned with if ``use_plant`` (the node's ``model_source:
        plant``); the parameters named in ``compared`` are compared with the controller's
        ``configured`` ones. A period or a model that differs is an ERROR condition while
        it lasts; returns its lines to log. No schedule commanded is longer than the
        plant's ``max_schedule_s`` (0, as before any description: every period), and a
        plant not in ``lockstep`` gets none: it does not wait for commands, so a schedule
        saves no rendezvous there, and a closed loop must see each state it steps."""
        self.on_plant_session(run_id)
        self.plant_max_schedule_s = max_schedule_s if lockstep else 0.0
        conditions = self.conditions
        conditions.pop("control_period", None)
        if control_period_s != self.settings.control_period_s:
            conditions["control_period"] = (
                f"the plant's control period is {control_period_s!r} s, the controller's "
                f"control_period_s {self.settings.control_period_s!r} s")
        if use_plant:
            self.params = plant_params
        differ = [f"{n} = {getattr(configured, n)!r} here, {getattr(plant_params, n)!r} "
                  "at the plant" for n in compared
                  if getattr(configured, n) != getattr(plant_params, n)]
        conditions.pop("model", None)
        if differ:
            conditions["model"] = ("the controller's model of the sail differs from the "
                                   "plant's: " + "; ".join(differ)
                                   + (" (the plant's is used)" if use_plant else ""))
        return [m for m in (conditions.get("control_period"), conditions.get("model")) if m]

    def on_plant_session(self, run_id: str) -> None:
        """The plant announced its simulation ``run_id`` (new at every plant start)."""
        if run_id != self.plant_session:
            self.continuity.reset()
        self.plant_session = run_id

    def on_writers(self, writers: dict, wall_ns: int, announced_on: str = "") -> Actions:
        """The writers endpoint discovery reports now on each topic that has one owner
        (``{topic: [node names]}``). More than one node on any: the goal in hand ends
        CONTESTED, and ERROR holds until each has one writer (or none) again. Writers of
        one name are one owner: a node killed and restarted leaves its old endpoint in
        discovery until its lease runs out (a restarted power monitor keeps its books).
        On ``announced_on`` (the plant's announcement's topic), the announcement is
        believed again only once the topic is read again (:meth:`Announcement.saw_contest`)."""
        out = Actions()
        contested = {t: sorted(set(names)) for t, names in writers.items()
                     if len(set(names)) > 1}
        self.announcement.on_writers(contested, announced_on)
        if not contested:
            self.conditions.pop(CONTESTED, None)
            return out
        message = "; ".join(f"{len(names)} writers on {topic}: {', '.join(names)}"
                            for topic, names in sorted(contested.items())) \
            + " (each has one owner: its inputs cannot be trusted)"
        if self.conditions.get(CONTESTED) != message:
            out.errors.append(message)
        self.conditions[CONTESTED] = message
        for g in self._ending:
            if g.result.error_code == ErrorCode.NONE:
                g.result.error_code, g.result.error_msg = ErrorCode.CONTESTED, message
        if self._active is not None:
            g = self._active
            self._end_between_states(g, ErrorCode.CONTESTED, message, wall_ns, out,
                                     command=g.law is not None)
        return out

    def request_cancel(self, key: Hashable, wall_ns: int) -> None:
        """The client asked to cancel goal ``key``: it ends CANCELLED at the next state,
        or after ``cancel_wait_s`` of wall time if none comes."""
        g = self._active
        if g is not None and g.key == key and g.cancel_wall_ns is None:
            g.cancel_wall_ns = wall_ns

    def on_books_session(self, session: str) -> None:
        """The power monitor announced its books ``session`` (its latched
        ``energy_session``): energy is taken from its reports alone, and totals of
        another session (a monitor restarted without its checkpoint) are dropped."""
        self.books_session = session
        reports = self._reports.get(session)
        self._reports = {session: self._new_reports() if reports is None else reports}

    def on_energy(self, stamp_ns: int, energy_j: float, power_w: float, wall_ns: int,
                  session: str = "", contested: bool = False, plant_run: str = "",
                  period_ns: int = 0) -> Actions:
        """A (validated) EnergyReport of books ``session``: the total ``energy_j``
        booked up to ``stamp_ns`` of plant run ``plant_run``, closing an applied period
        of ``period_ns`` (0: one control period); ``contested``: booked while the
        plant's reports had a second writer. Raises
        :class:`~sail_core.refusals.Refused` (``unannounced``) for a session other than
        the announced one."""
        if self.books_session is not None and session != self.books_session:
            raise Refused("unannounced", (
                f"books_session = {session!r}: the power monitor announced "
                f"{self.books_session!r} on energy_session"))
        reports = self._reports.get(session)
        if reports is None:
            while len(self._reports) >= SESSIONS_KEPT:
                del self._reports[next(iter(self._reports))]
            reports = self._reports[session] = self._new_reports()
        out = Actions()
        reports.watch(self._windows_needed())
        added = reports.add(stamp_ns, energy_j, power_w, plant_run, period_ns)
        if not added:
            contested, why = True, (f"two different energy reports for {stamp_ns / NS:.3f} s "
                                    f"in books session {session!r}: a second writer on energy")
        else:
            why = (f"the power monitor's books are contested at {stamp_ns / NS:.3f} s: a "
                   "second writer on reflectivity_applied or sail_description (its "
                   "/diagnostics, sail/power_monitor, names them)")
        if session != self.books_session:
            return out                         # kept until the announcement
        if self._active is not None:
            self._active.energy_wall_ns = wall_ns
        if contested:
            self._books_contested(why, stamp_ns, wall_ns, out)
        else:
            self.conditions.pop(BOOKS_CONTESTED, None)
        self._finish_ready(wall_ns, out)
        return out

    def _windows_needed(self) -> dict:
        """The energy windows goals still need, start ns -> end ns: the active goal's
        (end None: to come) and each ended one's awaiting its energy."""
        windows = {g.energy_window[0]: g.energy_window[1] for g in self._ending}
        if self._active is not None and self._active.start_ns is not None:
            windows[self._active.start_ns] = None
        return windows

    def _books_contested(self, message: str, stamp_ns: int, wall_ns: int,
                         out: Actions) -> None:
        """A report that closes the period ending at ``stamp_ns`` cannot be trusted: a
        goal whose periods it closes ends CONTESTED (an active one at once)."""
        if self.conditions.get(BOOKS_CONTESTED) != message:
            out.errors.append(message)
        self.conditions[BOOKS_CONTESTED] = message
        for g in self._ending:
            start_ns, end_ns = g.energy_window
            if g.result.error_code == ErrorCode.NONE and start_ns < stamp_ns <= end_ns:
                g.result.error_code, g.result.error_msg = ErrorCode.CONTESTED, message
        g = self._active
        if g is not None and g.start_ns is not None and stamp_ns > g.start_ns:
            self._end_between_states(g, ErrorCode.CONTESTED, message, wall_ns, out,
                                     command=g.law is not None)

    def on_estimate(self, estimate: AttitudeEstimate, wall_ns: int,
                    writers=()) -> Actions:
        """A (validated) external estimate; releases a state waiting for it. One too old
        to pair with any state to come is dropped and counted in :attr:`estimates_late`:
        not a bad input but a late one (at speed, an estimator's latency makes it miss
        its state, which then pairs with the next estimate).

        ``writers``: the nodes writing the estimate's topic while it has more than one
        (else empty). The topic has one owner, and no sample names its writer (rclpy's
        message info carries none): while a second writes, and for
        :data:`ESTIMATE_HANDOVER_S` after it was last seen, every estimate is refused
        (``second_source``), and those kept are dropped when it is seen, so that none of
        its pairs with a state (a raw-CDR fuzz of the topic between goals left mutated
        estimates stamped 0 s in the buffer, a spin rate of 1.5e-5 rad/s among them; the
        next goal planned on one and turned for 14 000 s instead of 718 s)."""
        names = sorted(set(writers))
        if len(names) > 1:
            self._estimates_contested_wall_ns = wall_ns
            self.estimates.clear()
            raise Refused("second_source", (
                f"{len(names)} writers on the attitude estimate's topic: {', '.join(names)} "
                "(it has one owner: no estimate is believed while it has more)"))
        since = self._estimates_contested_wall_ns
        if since is not None and wall_ns - since < ESTIMATE_HANDOVER_S * NS:
            raise Refused("second_source", (
                f"the attitude estimate's topic had a second writer {(wall_ns - since) / NS:.3f}"
                f" s ago: estimates are believed {ESTIMATE_HANDOVER_S:g} s after it left"))
        kept = self.estimates.add(estimate)
        if kept is None:
            return Actions()
        if not kept:
            self.estimates_late += 1
            return Actions()
        waiting = self._waiting_state
        if waiting is not None and self.estimates.pair(waiting[0]) is not None:
            self._waiting_state = None
            return self.on_state(waiting[0], waiting[1], wall_ns)
        return Actions()

    def tick(self, wall_ns: int) -> Actions:
        """Called on a wall-clock timer: ends a goal whose inputs stopped or whose cancel
        found no state; sends results whose energy report is in or overdue."""
        out = Actions()
        g = self._active
        if g is not None:
            reason = self._silence(g, wall_ns)
            if reason is not None:
                code, message = reason
                out.errors.append(message)
                self._end_between_states(g, code, message, wall_ns, out)
        self._finish_ready(wall_ns, out)
        return out

    def behind_window_ns(self, now_ns: int, skew_ns: int) -> int:
        """How far behind simulated time ``now_ns`` an input's stamp may lie: the skew,
        and while a goal is active back to the last instant decided. Inside a schedule
        the plant's /clock runs ahead of the telemetry states still queued for this node
        (a fresh-clone CI refused one stamped 620 s at 622.5 s, 2 s skew); a state
        before that instant is :meth:`on_state`'s to refuse."""
        if self._active is None or self._processed_ns < 0:
            return skew_ns
        return max(skew_ns, now_ns - self._processed_ns)

    def state_handled(self, wall_ns: int) -> None:
        """A state's handling ended at ``wall_ns`` (planning: seconds, not the plant's)."""
        self._last_state_wall_ns = max(self._last_state_wall_ns or wall_ns, wall_ns)

    def on_state(self, stamp_ns: int, obs: SailObservation, wall_ns: int) -> Actions:
        """A (validated) SailState stamped ``stamp_ns``: one control period. Raises
        :class:`~sail_core.refusals.Refused` (``stamp_past``) for a state stamped before
        the last instant answered within one announced plant session, and
        (``implausible``) for one whose attitude moved more than its rates allow."""
        if stamp_ns < self._processed_ns and self.plant_session is not None \
                and self.plant_session == self._processed_session:
            raise Refused("stamp_past", (
                f"header.stamp = {stamp_ns / NS:.9f} s is before the instant already "
                f"answered, {self._processed_ns / NS:.9f} s, and the plant announced no new "
                f"session (plant_run_id {self.plant_session!r}): not a restart"))
        self.continuity.check(stamp_ns, obs.q_despun_to_inertial, obs.omega_despun_rad_s)
        out = Actions()
        self._last_state_wall_ns = wall_ns
        if stamp_ns < self._processed_ns:
            message = (f"the plant's simulated time went back from "
                       f"{self._processed_ns / NS:.3f} s to {stamp_ns / NS:.3f} s: the plant "
                       "was restarted")
            out.errors.append(message)
            g = self._active
            if g is not None and g.start_ns is not None:
                # The new plant waits for its first command: the uniform film.
                self._end_between_states(g, ErrorCode.ABORTED, message, wall_ns, out,
                                         command_ns=stamp_ns)
            self._processed_ns = self._scheduled_to_ns = self._heard_ns = -1
        if stamp_ns <= self._processed_ns:
            # A lockstep plant still waiting for this instant did not get the command
            # (lost before the topics had matched): send it again.
            if stamp_ns == self._processed_ns and self._last_command is not None:
                out.commands.append(self._last_command)
            return out
        g = self._active
        if g is None:
            return out
        if stamp_ns < self._scheduled_to_ns and self.plant_session == self._processed_session:
            # Inside the schedule last commanded: the plant steps on without waiting and
            # this state is telemetry; the law decides again at the schedule's end. It
            # counts for the feedback (a law with a horizon decides the same inside it,
            # so asking it gives the remaining error now; a closed loop, which predicted
            # it, answers with its held decision, :func:`_telemetry`). The command is sent
            # again for a state one period after the last instant heard in the schedule:
            # the plant did not have it (lost, or later than its lockstep timeout), its
            # hold policy is stepping its periods one rendezvous at a time, and it takes
            # the copy for the rest of them. A plant that has it steps on without
            # waiting and publishes a state only every schedule_state_period_s: those
            # states get no copy (each cost the controller a publish and the plant a
            # take, at the plant's next rendezvous; 257 in the demo's 641 schedules).
            after_heard = stamp_ns - self.period_ns == self._heard_ns
            self._heard_ns = max(self._heard_ns, stamp_ns)
            if after_heard and self._last_command is not None and self._last_command.next_ns:
                out.commands.append(self._last_command)
            if g.law is None:
                # A goal that came inside the schedule of the one it superseded is
                # planned at the schedule's end, where the plant waits: the periods
                # before it are the old goal's (its energy window ends there).
                return out
            g.last_obs = obs
            g.periods += 1
            if g.periods % self.settings.feedback_every == 0:
                out.feedback.append((g.key, self._feedback(g, stamp_ns,
                                                           _telemetry(g, obs))))
            return out
        if self.settings.use_estimate:
            estimate = self.estimates.pair(stamp_ns)
            if estimate is None:
                # The newest state waits; the wait is timed from the first one unpaired
                # (a lockstep plant's hold policy brings new states all the same).
                since_ns = wall_ns if self._waiting_state is None else self._waiting_state[2]
                self._waiting_state = (stamp_ns, obs, since_ns)
                return out
            obs = observation_with_estimate(obs, estimate, self.params)
        if g.law is None and CONTESTED in self.conditions:
            g.start_ns = stamp_ns
            self._end_at_state(g, ErrorCode.CONTESTED, self.conditions[CONTESTED], obs,
                               stamp_ns, wall_ns, out)
            return out
        if g.law is None:
            try:
                g.law, g.sector_angle_rad = plan(
                    g.goal, obs, self.params, self.settings.control_period_s,
                    self.settings.arrive_tol_rad, self.settings.rate_tol_rad_s,
                    self.settings.max_goal_duration_s)
            except GoalError as exc:
                g.start_ns = stamp_ns
                self._end_at_state(g, exc.code, str(exc), obs, stamp_ns, wall_ns, out)
                return out
            g.start_ns = stamp_ns
            g.last_feedback = (stamp_ns, 0.0)
            g.energy_wall_ns = wall_ns
        self._processed_ns = stamp_ns
        self._processed_session = self.plant_session
        g.last_obs = obs
        elapsed_s = (stamp_ns - g.start_ns) / NS
        decision = g.law.decide(obs)
        allowance_s, limit = g.goal.time_allowance_s, "time allowance"
        if not 0.0 < allowance_s <= self.settings.max_goal_duration_s:
            allowance_s, limit = self.settings.max_goal_duration_s, "max_goal_duration_s"
        if g.cancel_wall_ns is not None:
            self._end_at_state(g, ErrorCode.CANCELLED, "cancelled by the client", obs,
                               stamp_ns, wall_ns, out)
        elif decision.done:
            self._end_at_state(g, ErrorCode.NONE, "", obs, stamp_ns, wall_ns, out)
        elif allowance_s <= elapsed_s:
            self._end_at_state(g, ErrorCode.TIMEOUT,
                               f"{limit} of {allowance_s} s ran out "
                               f"{decision.remaining_error_rad:.4g} rad from the target", obs,
                               stamp_ns, wall_ns, out)
        else:
            limit_s = min(self.settings.max_schedule_s, self.plant_max_schedule_s)
            if getattr(g.law, "horizon_periods", None) is not None \
                    and not self.settings.closed_loop_schedules:
                limit_s = 0.0               # a predicted horizon: only when asked for
            periods = schedule_periods(g.law, obs, decision, self.period_ns, limit_s,
                                       stamp_ns - g.start_ns, round(allowance_s * NS))
            self._scheduled_to_ns = stamp_ns + periods * self.period_ns
            self._heard_ns = stamp_ns
            g.decision = decision
            self._command(Command(decision.pattern, stamp_ns, next_ns=self._scheduled_to_ns
                                  if periods > 1 else 0), out)
            g.periods += 1
            if g.periods % self.settings.feedback_every == 0:
                out.feedback.append((g.key, self._feedback(g, stamp_ns, decision)))
        return out

    # -- inside -------------------------------------------------------------------
    def _silence(self, g: _Goal, wall_ns: int) -> "tuple[ErrorCode, str] | None":
        """Why goal ``g`` must end now without a state, or None."""
        s = self.settings
        since_ns = g.accepted_wall_ns if self._last_state_wall_ns is None else \
            max(self._last_state_wall_ns, g.accepted_wall_ns)
        if g.cancel_wall_ns is not None and wall_ns - g.cancel_wall_ns > s.cancel_wait_s * NS:
            return ErrorCode.CANCELLED, ("cancelled by the client (no sail state came within "
                                         f"cancel_wait_s = {s.cancel_wait_s} s to end it on)")
        if wall_ns - since_ns > s.state_timeout_s * NS:
            return ErrorCode.NO_STATE, (
                f"no sail state for {(wall_ns - since_ns) / NS:.1f} s of wall time "
                f"(state_timeout_s = {s.state_timeout_s} s): the plant or its clock stalled "
                f"at {max(self._processed_ns, 0) / NS:.3f} s")
        waiting = self._waiting_state
        if waiting is not None and wall_ns - waiting[2] > s.estimate_timeout_s * NS:
            return ErrorCode.NO_STATE, (
                f"no attitude estimate within {s.estimate_tolerance_s} s of the state at "
                f"{waiting[0] / NS:.3f} s for {(wall_ns - waiting[2]) / NS:.1f} s of wall "
                f"time (estimate_timeout_s = {s.estimate_timeout_s} s)")
        if g.start_ns is not None and wall_ns - g.energy_wall_ns > s.energy_timeout_s * NS:
            return ErrorCode.NO_ENERGY, (
                f"no energy report from the power monitor for "
                f"{(wall_ns - g.energy_wall_ns) / NS:.1f} s of wall time (energy_timeout_s = "
                f"{s.energy_timeout_s} s): the goal's books are unknown")
        return None

    def _booked_to(self, g: _Goal) -> "int | None":
        """The end of the goal's periods the books hold, ns (None: none booked)."""
        if g.start_ns is None:
            return None
        return self.energy.booked_end_ns(g.start_ns, self._processed_ns + self.period_ns)

    def _command(self, command: Command, out: Actions) -> None:
        self._last_command = command
        out.commands.append(command)

    def _feedback(self, g: _Goal, stamp_ns: int, decision: Decision) -> Feedback:
        latest_ns = self.energy.latest_ns(g.start_ns)
        energy_j = self.energy.between_j(g.start_ns, latest_ns) or 0.0
        previous_ns, previous_j = g.last_feedback
        power_w = (energy_j - previous_j) / ((latest_ns - previous_ns) / NS) \
            if latest_ns > previous_ns else 0.0
        g.last_feedback = (latest_ns, energy_j)
        return Feedback(float(decision.remaining_error_rad), stamp_ns - g.start_ns, energy_j,
                        power_w, decision.phase)

    def _end(self, g: _Goal, code: ErrorCode, message: str, wall_ns: int, out: Actions, *,
             obs: Optional[SailObservation], turn_end_ns: Optional[int],
             window_end_ns: Optional[int], command_ns: Optional[int], wait: bool) -> None:
        """End goal ``g``: command the uniform film with no time limit at ``command_ns``
        (None: no command), and report what it spent: the turn time to ``turn_end_ns``,
        the energy of its periods [start, ``window_end_ns``) (``wait``: for the power
        monitor's report of the last one, else what the books hold now), the error and
        rate of ``obs``."""
        if command_ns is not None:
            self._command(Command(ReflectivityPattern.uniform(self.params.reflectivity_high),
                                  command_ns, hold=True), out)
        result = GoalResult(ErrorCode(code), message, sector_angle_rad=float(g.sector_angle_rad))
        if g.start_ns is not None and turn_end_ns is not None:
            result.turn_time_s = (turn_end_ns - g.start_ns) / NS
        if obs is not None and g.law is not None:
            result.final_error_rad = float(attitude.angle_between(obs.spin_axis,
                                                                  g.law.target_axis_inertial))
            result.final_rate_rad_s = float(np.linalg.norm(obs.omega_inertial_rad_s))
        g.result = result
        if g is self._active:
            self._active = None
            self._waiting_state = None
        if g.start_ns is None or window_end_ns is None:
            self._finish(g, out)
            return
        g.energy_window = (g.start_ns, window_end_ns)
        g.plant_run = self._processed_session
        g.energy_deadline_wall_ns = wall_ns + (round(self.settings.energy_wait_s * NS)
                                               if wait else 0)
        self._ending.append(g)
        self._finish_ready(wall_ns, out)

    def _end_at_state(self, g: _Goal, code: ErrorCode, message: str, obs: SailObservation,
                      stamp_ns: int, wall_ns: int, out: Actions) -> None:
        """End ``g`` on the state of ``stamp_ns``: its periods up to that instant."""
        self._end(g, code, message, wall_ns, out, obs=obs, turn_end_ns=stamp_ns,
                  window_end_ns=stamp_ns, command_ns=stamp_ns, wait=True)

    def _end_between_states(self, g: _Goal, code: ErrorCode, message: str, wall_ns: int,
                            out: Actions, wait: bool = False, command: bool = True,
                            command_ns: Optional[int] = None) -> None:
        """End ``g`` with no state to end on: at the last instant answered, with the
        periods the books hold (``wait``: for the report of the periods that instant's
        command started, to its schedule's end); the uniform film is commanded for the
        instant after them (or ``command_ns``) if the goal commanded anything
        (``command``)."""
        started = g.start_ns is not None
        # The instant after the periods the last command covers (a schedule's end).
        next_ns = max(self._processed_ns + self.period_ns, self._scheduled_to_ns)
        self._end(g, code, message, wall_ns, out, obs=g.last_obs,
                  turn_end_ns=self._processed_ns if started else None,
                  window_end_ns=(next_ns if wait else self._booked_to(g)) if started else None,
                  command_ns=(next_ns if command_ns is None else command_ns)
                  if started and command else None, wait=wait)

    def _finish_ready(self, wall_ns: int, out: Actions) -> None:
        for g in list(self._ending):
            energy_j = self._energy_of(g)
            if energy_j is None and wall_ns < g.energy_deadline_wall_ns:
                continue
            if g.result.error_code == ErrorCode.NO_ENERGY:
                # What the books hold stops short of what the goal spent.
                g.result.error_msg += (f" (booked {energy_j:.6g} J up to "
                                       f"{g.energy_window[1] / NS:.3f} s)" if energy_j else "")
            elif energy_j is not None:
                g.result.energy_j = energy_j
                missing = self.energy.missing_periods(*g.energy_window)
                if missing and g.result.error_code == ErrorCode.NONE:
                    g.result.error_code = ErrorCode.NO_ENERGY
                    g.result.error_msg = (
                        f"the books have a gap: {missing} of the goal's periods were never "
                        "booked (sail/power_monitor, gap_s), so energy_j is short")
            else:
                if g.result.error_code == ErrorCode.NONE:
                    g.result.error_code = ErrorCode.NO_ENERGY
                g.result.error_msg = _joined(g.result.error_msg, NO_ENERGY_REPORT)
            self._ending.remove(g)
            self._finish(g, out)

    def _energy_of(self, g: _Goal) -> "float | None":
        """What the books hold of ``g``'s energy window, J; None while a report is
        missing, and while the reports are of another plant run than the goal's: each
        run's time line starts again at 0, so another run's totals at the same stamps
        are not the goal's (they were its result when the power monitor had not booked
        the new run)."""
        if g.plant_run is not None and self.energy.plant_run != g.plant_run:
            return None
        return self.energy.between_j(*g.energy_window)

    @staticmethod
    def _finish(g: _Goal, out: Actions) -> None:
        out.results.append((g.key, g.result))


def _joined(message: str, more: str) -> str:
    return f"{message}; {more}" if message else more


def _telemetry(g: _Goal, obs: SailObservation) -> Decision:
    """Goal ``g``'s law on a telemetry state inside its schedule: its ``telemetry``
    answer for the decision commanded, else a decision (a law with a horizon decides
    the same inside it)."""
    telemetry = getattr(g.law, "telemetry", None)
    if telemetry is not None and g.decision is not None:
        return telemetry(obs, g.decision)
    return g.law.decide(obs)
