"""This file is long because what the books believe is one set of rules over one state
(the announced runs, the held periods, the contest, the conflicts, the checkpoint):
split, each part would need the others' state.

The power monitor's logic: the energy books of the film switching (eq 21), the turn
books opened and closed by the Reorient action's status, the checkpoint, the status.

No ROS: the power monitor node validates each message (stamps, ranges), hands the
numbers to :class:`PowerMonitor` and publishes what it answers. The arithmetic of the
books is :class:`~sail_controller.core.energy.EnergyLedger`'s.

The books believe only the plant (issue 15): a period is booked only from a plant run
the plant announced on its latched ``sail_description`` (:meth:`PowerMonitor.on_description`),
only if it lasts 1 to APPLIED_MAX_PERIODS of that run's control periods (a plant
reports a schedule's periods of one pattern as one interval) and switched at most the
film's area, and only where the run's last booked period ended. Periods of a run not
yet announced are held (at most :data:`HELD_PERIODS`), not booked and not refused: the
plant's history and its description come on two topics, in either order, and a monitor
that refused the history would lose real periods. While ``reflectivity_applied`` or
``sail_description`` has a second writer, the books are *contested*
(:meth:`PowerMonitor.on_writers`): ERROR, and every report booked meanwhile says so.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass, field
from typing import Iterable, Optional

from sail_core.protocol import APPLIED_MAX_PERIODS
from sail_core.refusals import RefusalCounts, Refused
from sail_core.status import Level
from sail_core.units import NS_PER_S

from ..core.energy import EnergyLedger
from .announcement import Announcement, writers_contest

CHECKPOINT_KIND = "sail_power_monitor"
APPLIED = "applied-command report"
HELD_PERIODS = 5000
"""Periods of unannounced plant runs held at most (a plant's whole replayed history,
``sail_ros_common.qos.MAX_HISTORY_DEPTH``); past it the newest are refused."""
SESSIONS_KEPT = 8
"""Announced plant runs remembered (a run is announced once, at its plant's start)."""
SESSION_CHARS = 64
"""Bound on a books session id (readers refuse longer: validation.MAX_SESSION_CHARS)."""
RESYNC_PERIODS = 10
"""Contiguous periods of the booked run past the end of the books (each refused
``not_contiguous``) after which the books go on from the first of them: a real period
was lost (a monitor stalled past the plant's kept history), and without this every later
period was refused until the monitor restarted. The time between is a gap, booked and
an ERROR. A forger could force one only with as many contiguous periods within the
monitor's stamp window, each refused first, the books contested while it is discovered."""
AREA_REL = 1e-9
"""Relative slack on the film's area: the plant's switched area is a time mean of
panel areas whose sum rounds (its 1e-16 relative error, with a margin)."""


@dataclass(frozen=True)
class PlantSession:
    """A plant run as its ``sail_description`` announced it.

    Attributes
    ----------
    run_id : the plant's ``plant_run_id``.
    period_ns : its control period, ns: every applied period lasts this long.
    film_area_m2 : the film's area, pi (R_f^2 - R_h^2), m^2: no period switches more.
    """

    run_id: str
    period_ns: int
    film_area_m2: float


@dataclass
class Booking:
    """What one applied period did to the books.

    Attributes
    ----------
    outcome : "booked", "gap" (booked after unreported time), "duplicate" (already
        booked: nothing to publish), "held" (its plant run is not announced yet: booked
        or refused when it is) or "refused" (not booked: ``warning`` says why).
    errors : lines to log as errors (a new plant run, a gap).
    warning : the refusal's line to log, if refused.
    contested : booked while the books were contested (a second writer).
    """

    outcome: str
    errors: list = field(default_factory=list)
    warning: str = ""
    contested: bool = False

    @property
    def report_due(self) -> bool:
        """The books moved: publish an EnergyReport (and the periodic diagnostics)."""
        return self.outcome in ("booked", "gap")


class PowerMonitor:
    """The books of one power monitor.

    Parameters
    ----------
    switching_power_w_m2 : w_s of eq (21), W/m^2, >= 0.
    power_budget_w : power above this is an ERROR, W.
    diagnostics_every : periodic status every this many booked periods.
    """

    def __init__(self, switching_power_w_m2: float, power_budget_w: float,
                 diagnostics_every: int = 10):
        self.ledger = EnergyLedger(switching_power_w_m2)
        self.power_budget_w = power_budget_w
        self.diagnostics_every = diagnostics_every
        self.turn_goal: Optional[bytes] = None      # id of the goal whose turn is booked
        self.refusals = RefusalCounts()
        self.resumed_from = ""
        self.dirty = False                          # changed since the last checkpoint
        self.warn_ns = 10_000_000_000               # a refusal or gap counts this long
        self._refused_wall_ns: Optional[int] = None
        self._gap_wall_ns: Optional[int] = None
        self._conflict_wall_ns: Optional[int] = None
        self._conflict = ""                         # the last conflict's line
        self._turn_gap_from_s = 0.0                 # the ledger's gap_s when the turn opened
        self.checkpoint_error = ""                  # why the last checkpoint write failed
        self.checkpoint_failures = 0
        # The books' session: the origin of energy_j, kept across restarts by the
        # checkpoint; a reader compares totals of one session only.
        self.books_session = uuid.uuid4().hex
        self.sessions: dict = {}                    # run id -> PlantSession, oldest first
        self.newest_run: Optional[str] = None       # the last plant run announced
        self.held: list = []        # (start ns, period s, area, run id, came while contested)
        self._following: Optional[str] = None       # the run whose periods this process books
        self.contested = ""                         # why the books are contested now, or ""
        self.announcement = Announcement()          # the plant's, on sail_description
        self._after_gap: list = []   # contiguous periods past the books' end (_after_a_loss)

    # -- the plant's announcement and the writers ----------------------------------
    def on_description(self, run_id: str, control_period_s: float,
                       film_area_m2: float, writers=()) -> list:
        """The plant announced its run ``run_id`` (its ``sail_description``): it is the
        run booked from now on. ``writers``: the names of ``sail_description``'s writers
        while discovery shows more than one, a writer whose node it has not named yet
        among them (a neighbour's, or a restarted plant's while its name is not known: its
        announcement is read again a second later). Returns the held periods to pass to
        :meth:`on_applied` again, oldest first.

        Raises
        ------
        Refused
            ``unannounced``, for a run not announced before, while the books are
            contested: a second writer's announcement would stop the plant's books (its
            periods then of an older run). The plant announces its run once, at its
            start, so a plant that starts during a contest is believed only from its
            next start (its periods are held meanwhile, WARN), or once the contest is
            over: :attr:`reread_due` then asks the node to read the latched topic again,
            whose one writer left is the plant. (A plant whose first announcement came
            just after a neighbour's writer was discovered was locked out of the books
            for good: every goal then ended NO_ENERGY.)
        """
        # Why not believed: the announcement's own topic in doubt, else the books'.
        contested = writers_contest("sail_description", writers) or self.contested
        # A change is another run than the present one: a known older run's too (a
        # forger's replay of a restarted plant's old description would otherwise be
        # believed while contested).
        self.announcement.check(f"plant run {run_id!r}", run_id != self.newest_run,
                                contested, (run_id, control_period_s, film_area_m2))
        if run_id not in self.sessions:
            self.sessions[run_id] = PlantSession(run_id, round(control_period_s * NS_PER_S),
                                                 film_area_m2)
            while len(self.sessions) > SESSIONS_KEPT:
                del self.sessions[next(iter(self.sessions))]
        self.newest_run = run_id
        released = [h for h in self.held if h[3] in self.sessions]
        self.held = [h for h in self.held if h[3] not in self.sessions]
        return sorted(released, key=lambda h: h[0])

    @property
    def reread_due(self) -> bool:
        """An announcement was refused during a contest that is now over: read the plant's
        latched ``sail_description`` again (``announcement.reread()``) to believe its run."""
        return self.announcement.reread_due(self.contested)

    def on_writers(self, writers: dict, announced_on: str = "") -> "str | None":
        """The nodes discovery shows writing each topic the books believe
        (``{topic: [names]}``). Two or more on one: the books are contested until one
        is left; on ``announced_on`` (the plant's announcement's topic), the
        announcement is believed again only once the topic is read again
        (:meth:`Announcement.saw_contest`). Returns the line to log when the condition
        starts or changes."""
        contested = {t: sorted(set(n)) for t, n in writers.items() if len(set(n)) > 1}
        self.announcement.on_writers(contested, announced_on)
        message = "; ".join(f"{len(names)} writers on {topic}: {', '.join(names)}"
                            for topic, names in sorted(contested.items()))
        if message:
            message = "books contested: " + message + " (one owner: the plant)"
        changed = message != self.contested
        self.contested = message
        return message if changed and message else None

    # -- inputs -------------------------------------------------------------------
    def on_applied(self, start_ns: int, period_s: float, switched_area_m2: float,
                   plant_run_id: str, wall_ns: int = 0, came_contested: bool = False
                   ) -> Booking:
        """Book one (validated) AppliedReflectivity period of the plant run
        ``plant_run_id`` (``wall_ns``: when it came, for the status), if it is plausible
        (:meth:`_implausible`); hold it while its run is not announced. A booking while
        the books are contested is marked so, and so is one that ``came_contested`` (a
        held period, released when its run is announced, that came during a contest:
        each held entry says so of itself). A refused report changed nothing, and a
        contest in which no report came marks nothing."""
        session = self.sessions.get(plant_run_id)
        if session is None:
            if len(self.held) >= HELD_PERIODS:
                return self._refused(Refused("unannounced", (
                    f"plant_run_id {plant_run_id!r} was never announced on sail_description "
                    f"and {HELD_PERIODS} periods wait already")), wall_ns)
            self.held.append((start_ns, period_s, switched_area_m2, plant_run_id,
                              came_contested or bool(self.contested)))
            return Booking("held")
        why = self._implausible(session, start_ns, period_s, switched_area_m2)
        if why is not None:
            refused = self._refused(why, wall_ns)
            if why.reason == "not_contiguous":
                return self._after_a_loss((start_ns, period_s, switched_area_m2,
                                           plant_run_id, came_contested), refused, wall_ns)
            return refused
        return self._book(start_ns, period_s, switched_area_m2, plant_run_id, wall_ns,
                          came_contested)

    def _after_a_loss(self, period: tuple, refused: Booking, wall_ns: int) -> Booking:
        """``period`` (start ns, period s, area, run, came contested), refused ``refused``
        as not contiguous, is kept with the contiguous ones before it; the
        :data:`RESYNC_PERIODS`-th in a row books them all, the first after a gap."""
        chain = self._after_gap
        last = chain[-1] if chain else None
        if last is None or last[0] + round(last[1] * NS_PER_S) != period[0] \
                or last[3] != period[3]:
            chain = self._after_gap = []
        chain.append(period)
        if len(chain) < RESYNC_PERIODS:
            return refused
        self._after_gap = []
        lost_s = (chain[0][0] - self.ledger.integrated_to_ns) / NS_PER_S
        bookings = [self._book(*p[:4], wall_ns, p[4]) for p in chain]
        # The first starts past the books' end: a gap, booked (nothing can refuse it).
        booking = Booking("gap", contested=any(b.contested for b in bookings),
                          warning="; ".join(b.warning for b in bookings if b.warning))
        booking.errors = [
            f"{RESYNC_PERIODS} contiguous periods of plant run {period[3]!r} from "
            f"{chain[0][0] / NS_PER_S:.3f} s, {lost_s:.3f} s past the end of the books: "
            "a lost period; the books go on from them (each refused not_contiguous "
            "first, now booked)"] + [e for b in bookings for e in b.errors]
        return booking

    def _book(self, start_ns: int, period_s: float, switched_area_m2: float,
              plant_run_id: str, wall_ns: int, came_contested: bool) -> Booking:
        """Book a plausible period (see :meth:`on_applied`)."""
        self._after_gap = []
        booking = Booking("booked", contested=bool(self.contested) or came_contested)
        if self.ledger.new_plant_run(plant_run_id):
            booking.errors.append(f"a new plant simulation ({plant_run_id}): the plant "
                                  f"restarted; the books go on from {self.ledger.energy_j:.9g} J")
        try:
            booking.outcome = self.ledger.add_period(start_ns, period_s, switched_area_m2)
        except ValueError as exc:        # straddles the books: cannot be booked exactly
            return self._refused(Refused("out_of_range", str(exc)), wall_ns)
        self._following = plant_run_id
        if booking.outcome == "conflict":
            return self._conflicting(start_ns, period_s, switched_area_m2, wall_ns)
        if booking.outcome == "duplicate":
            return booking
        self.dirty = True
        if booking.outcome == "gap":
            self._gap_wall_ns = wall_ns
            booking.errors.append(
                f"the books have a gap: no applied-command report before "
                f"{start_ns * 1e-9:.3f} s; {self.ledger.gap_s:.3f} s of simulated time "
                "unreported in all")
        return booking

    def _implausible(self, session: PlantSession, start_ns: int, period_s: float,
                     area_m2: float) -> "Refused | None":
        """Why a period of the announced run ``session`` cannot be the plant's, or None:
        a run neither booked now nor the newest announced (the books follow the newest
        once its periods come, so an announcement alone, a forger's, stops nothing),
        a length other than 1 to :data:`~sail_core.protocol.APPLIED_MAX_PERIODS` of its
        control periods (an interval of a schedule that held one pattern),
        more than the film's area switched, or a start other than the end of the books
        (once this process books the run: the first period after a start or a resume
        may follow a gap, which is booked and reported)."""
        run = session.run_id
        if run != self.newest_run and run != self.ledger.plant_run_id:
            return Refused("unannounced", f"plant_run_id {run!r} is not the plant's present "
                           f"run ({self.newest_run!r}, announced since)")
        length_ns = round(period_s * NS_PER_S)
        if length_ns % session.period_ns or length_ns > APPLIED_MAX_PERIODS * session.period_ns:
            return Refused("implausible", f"period_s = {period_s!r} s: not 1 to "
                           f"{APPLIED_MAX_PERIODS} of the plant's control periods of "
                           f"{session.period_ns / NS_PER_S!r} s")
        if area_m2 > session.film_area_m2 * (1.0 + AREA_REL):
            return Refused("implausible", f"switched_area_m2 = {area_m2!r} m^2: the film's "
                           f"area is {session.film_area_m2!r} m^2")
        ledger = self.ledger
        if self._books_run(run) and start_ns > ledger.integrated_to_ns:
            return Refused("not_contiguous", (
                f"header.stamp = {start_ns / NS_PER_S:.9f} s: the plant run's last period "
                f"ended at {ledger.integrated_to_ns / NS_PER_S:.9f} s"))
        return None

    def _conflicting(self, start_ns: int, period_s: float, area_m2: float,
                     wall_ns: int) -> Booking:
        """A second report of a booked period said otherwise: two writers, one not the
        plant, and no way to tell which (rclpy names no message's writer). The first
        stays booked, the second is refused ``conflicting`` and counted, and the status
        is an ERROR for ``warn_ns``: the books may hold a forger's period, and say so,
        even when discovery never named its writer. No later report is marked for it
        (the next may come much later, in another goal, which it would make CONTESTED:
        the goal after the raw-CDR fuzz did); the writer itself contests the books while
        discovery shows it (:meth:`on_writers`)."""
        self._conflict_wall_ns = wall_ns
        self._conflict = (f"two reports of the period at {start_ns / NS_PER_S:.9f} s "
                          "differ: the books may hold a second writer's")
        return self._refused(Refused("conflicting", (
            f"header.stamp = {start_ns / NS_PER_S:.9f} s, switched_area_m2 = {area_m2!r} "
            f"m^2 over {period_s!r} s: that period is booked already, and its first "
            "report said otherwise (kept)")), wall_ns)

    def continues_books(self, start_ns: int, plant_run_id: str) -> bool:
        """A period that starts exactly where this process's books of the run end: the
        plant's next, whatever this monitor's clock says. The stamp window (the node's
        ``max_stamp_skew_s``) guards the books against a period far ahead only where a
        gap may be booked, the first after a start or a resume; applied to the next
        period it lost the plant's own report of it whenever this monitor's /clock lagged
        (a plant killed and restarted: its old /clock endpoint lingered, the new run's
        clock was refused as a step back for a while), and with it every later period
        (not contiguous): the goal after ended NO_ENERGY (the project's CI)."""
        return self._books_run(plant_run_id) and start_ns == self.ledger.integrated_to_ns

    def _books_run(self, run_id: str) -> bool:
        """This process books the run ``run_id`` now: where its books end is known."""
        return self._following == run_id == self.ledger.plant_run_id

    def _refused(self, exc: Refused, wall_ns: int) -> Booking:
        return Booking("refused", warning=self.refuse(exc, APPLIED, wall_ns))

    def refuse(self, exc: Refused, what: str = APPLIED, wall_ns: int = 0) -> str:
        """Count a refused input (at wall time ``wall_ns``); return the line to log."""
        self._refused_wall_ns = wall_ns
        return self.refusals.count(exc, what)

    def on_status(self, executing: Iterable) -> None:
        """The Reorient goals accepted or executing, as ``(goal stamp ns, goal id)``: the
        newest opens a turn's books from its stamp (the periods booked since it count,
        however late its status came); with none left, the turn's books close."""
        executing = list(executing)
        if executing:
            stamp_ns, goal_id = max(executing, key=lambda entry: entry[0])
            if goal_id != self.turn_goal:
                self.turn_goal = goal_id
                self.ledger.start_turn(stamp_ns)
                self._turn_gap_from_s = self.ledger.gap_s
                self.dirty = True
        elif self.ledger.turn_active:
            self.ledger.end_turn()
            self.dirty = True

    # -- checkpoint -----------------------------------------------------------------
    def checkpoint_payload(self) -> dict:
        """Everything needed to resume the books exactly (JSON-serialisable)."""
        return {"ledger": self.ledger.to_dict(),
                "turn_goal": self.turn_goal.hex() if self.turn_goal else None,
                "books_session": self.books_session}

    def resume(self, payload: dict, source: str) -> None:
        """Resume from a checkpoint ``payload`` read from ``source`` (named in messages).

        Raises
        ------
        ValueError
            If the payload is invalid, or was booked at another ``switching_power_w_m2``.
        """
        ledger = EnergyLedger.from_dict(payload.get("ledger", {}))
        if ledger.w_s != self.ledger.w_s:
            raise ValueError(f"checkpoint {source} was booked at switching_power_w_m2 = "
                             f"{ledger.w_s!r} W/m^2, not the {self.ledger.w_s!r} W/m^2 "
                             "configured: remove it to start new books")
        goal = payload.get("turn_goal")
        try:
            turn_goal = bytes.fromhex(goal) if goal else None
        except (TypeError, ValueError):
            raise ValueError(f"checkpoint {source}: turn_goal = {goal!r}: must be a hex "
                             "goal id or null") from None
        session = payload.get("books_session", self.books_session)
        if not isinstance(session, str) or not 0 < len(session) <= SESSION_CHARS:
            raise ValueError(f"checkpoint {source}: books_session = {session!r}: must be "
                             f"the books' id, 1 to {SESSION_CHARS} characters")
        self.ledger, self.turn_goal, self.books_session = ledger, turn_goal, session
        self.resumed_from = (f"resumed from checkpoint {source}: {ledger.energy_j:.9g} J "
                             f"booked up to {ledger.integrated_to_ns * 1e-9:.3f} s")

    def checkpoint_failed(self, why: str) -> str:
        """A checkpoint write failed (``why``: the file and the error): the books go on in
        memory and the write is retried; return the line to log."""
        self.checkpoint_failures += 1
        self.checkpoint_error = why
        return (f"cannot write the checkpoint {why}; the books go on in memory "
                f"({self.ledger.energy_j:.9g} J) and the write is retried")

    def checkpoint_written(self) -> None:
        self.checkpoint_error = ""
        self.dirty = False

    # -- status ---------------------------------------------------------------------
    def status(self, wall_ns: int = 0) -> "tuple[Level, str]":
        """For a present condition only (the counts keep the history): ERROR while the
        books are contested, while the power is over budget, while the turn in progress
        has a gap in its books, or for ``warn_ns`` after a gap or a conflict (two reports
        of one period that differ), while the checkpoint
        cannot be written; WARN while periods are held, and for ``warn_ns`` after a
        refusal; OK otherwise."""
        ledger = self.ledger
        if self.contested:
            return Level.ERROR, self.contested
        if ledger.power_w > self.power_budget_w:
            return Level.ERROR, "power over budget"
        turn_gap_s = ledger.gap_s - self._turn_gap_from_s
        if ledger.turn_active and turn_gap_s > 0.0:
            return Level.ERROR, f"the turn's books have a gap of {turn_gap_s:.3f} s"
        if self._recent(self._gap_wall_ns, wall_ns):
            return Level.ERROR, f"books have a gap of {ledger.gap_s:.3f} s"
        if self._recent(self._conflict_wall_ns, wall_ns):
            return Level.ERROR, self._conflict
        if self.checkpoint_error:
            return Level.ERROR, f"cannot write the checkpoint {self.checkpoint_error}"
        if self.held:
            runs = sorted({h[3] for h in self.held})
            return Level.WARN, (f"holding {len(self.held)} applied periods of plant run "
                                f"{', '.join(runs)}: not announced on sail_description, "
                                "so their area and period cannot be judged")
        if self._recent(self._refused_wall_ns, wall_ns):
            return Level.WARN, self.refusals.last
        return Level.OK, "ok"

    def _recent(self, event_wall_ns: "int | None", wall_ns: int) -> bool:
        return event_wall_ns is not None and wall_ns - event_wall_ns < self.warn_ns

    def diagnostics_due(self, level: Level, published_level: "Level | None",
                        periodic: bool) -> bool:
        """Publish the status now? Always on an event (a refusal); a periodic one when
        the level changed or every ``diagnostics_every`` booked periods."""
        return not periodic or level != published_level \
            or self.ledger.periods % self.diagnostics_every == 0

    def key_values(self) -> list:
        """``[(key, value), ...]`` of the status."""
        ledger = self.ledger
        return [("power_w", f"{ledger.power_w:.6g}"),
                ("power_budget_w", f"{self.power_budget_w:.6g}"),
                # The books in full (repr: the shortest text that reads back the same
                # float; 9 digits of 3.3 MJ are 0.01 J, coarser than the books).
                ("energy_j", repr(ledger.energy_j)),
                ("turn_energy_j", repr(ledger.turn_energy_j)),
                ("booked_to_s", f"{ledger.integrated_to_ns * 1e-9:.9f}"),
                ("periods_booked", ledger.periods),
                ("periods_replayed", ledger.duplicates),
                ("periods_conflicting", ledger.conflicts),
                ("gap_s", f"{ledger.gap_s:.9g}"),
                ("resumed", self.resumed_from or "no"),
                ("checkpoint_failures", self.checkpoint_failures),
                ("plant_run_id", ledger.plant_run_id),
                ("plant_announced", self.newest_run or ""),
                ("plant_runs", ledger.plant_runs),
                ("periods_held", len(self.held)),
                ("books_session", self.books_session),
                ("contested", self.contested or "no"),
                *self.refusals.key_values()]
