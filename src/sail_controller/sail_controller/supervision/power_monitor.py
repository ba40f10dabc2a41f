"""The power monitor's logic: the energy books of the film switching (eq 21), the turn
books opened and closed by the Reorient action's status, the checkpoint, the status.

No ROS: the power monitor node validates each message (stamps, ranges), hands the
numbers to :class:`PowerMonitor` and publishes what it answers. The arithmetic of the
books is :class:`~sail_controller.core.energy.EnergyLedger`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Optional

from sail_core.refusals import RefusalCounts, Refused
from sail_core.status import Level

from ..core.energy import EnergyLedger

CHECKPOINT_KIND = "sail_power_monitor"
APPLIED = "applied-command report"


@dataclass
class Booking:
    """What one applied period did to the books.

    Attributes
    ----------
    outcome : "booked", "gap" (booked after unreported time), "duplicate" (already
        booked: nothing to publish) or "refused" (not booked: ``warning`` says why).
    errors : lines to log as errors (a new plant run, a gap).
    warning : the refusal's line to log, if refused.
    """

    outcome: str
    errors: list = field(default_factory=list)
    warning: str = ""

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
        self._turn_gap_from_s = 0.0                 # the ledger's gap_s when the turn opened
        self.checkpoint_error = ""                  # why the last checkpoint write failed
        self.checkpoint_failures = 0

    # -- inputs -------------------------------------------------------------------
    def on_applied(self, start_ns: int, period_s: float, switched_area_m2: float,
                   plant_run_id: str, wall_ns: int = 0) -> Booking:
        """Book one (validated) AppliedReflectivity period of the plant run
        ``plant_run_id`` (``wall_ns``: when it came, for the status)."""
        booking = Booking("booked")
        if self.ledger.new_plant_run(plant_run_id):
            booking.errors.append(f"a new plant simulation ({plant_run_id}): the plant "
                                  f"restarted; the books go on from {self.ledger.energy_j:.9g} J")
        try:
            booking.outcome = self.ledger.add_period(start_ns, period_s, switched_area_m2)
        except ValueError as exc:        # straddles the books: cannot be booked exactly
            booking.outcome = "refused"
            booking.warning = self.refuse(Refused("out_of_range", str(exc)), APPLIED, wall_ns)
            return booking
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
                "turn_goal": self.turn_goal.hex() if self.turn_goal else None}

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
        self.ledger, self.turn_goal = ledger, turn_goal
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
        power is over budget, while the turn in progress has a gap in its books, or for
        ``warn_ns`` after a gap, while the checkpoint cannot be written; WARN for
        ``warn_ns`` after a refusal; OK otherwise."""
        ledger = self.ledger
        if ledger.power_w > self.power_budget_w:
            return Level.ERROR, "power over budget"
        turn_gap_s = ledger.gap_s - self._turn_gap_from_s
        if ledger.turn_active and turn_gap_s > 0.0:
            return Level.ERROR, f"the turn's books have a gap of {turn_gap_s:.3f} s"
        if self._recent(self._gap_wall_ns, wall_ns):
            return Level.ERROR, f"books have a gap of {ledger.gap_s:.3f} s"
        if self.checkpoint_error:
            return Level.ERROR, f"cannot write the checkpoint {self.checkpoint_error}"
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
                ("gap_s", f"{ledger.gap_s:.9g}"),
                ("resumed", self.resumed_from or "no"),
                ("checkpoint_failures", self.checkpoint_failures),
                ("plant_run_id", ledger.plant_run_id),
                ("plant_runs", ledger.plant_runs),
                *self.refusals.key_values()]
