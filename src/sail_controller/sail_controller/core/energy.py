"""The energy books of the power monitor: eq (21) integrated exactly. Plain python.

The plant reports, for each control period it ran, the film area it held switched
(away from ``reflectivity_high``) and the period's length. The power over a period is
constant, P = w_s * A (eq 21), so the energy is the exact sum of w_s * A * dt over the
periods, independent of how often anything is published. Sums are compensated
(Neumaier), so a million periods lose nothing to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sail_core import optics
from sail_core.units import NS_PER_S


@dataclass
class _Sum:
    """Neumaier-compensated running sum."""

    total: float = 0.0
    carry: float = 0.0

    def add(self, x: float) -> None:
        t = self.total + x
        if abs(self.total) >= abs(x):
            self.carry += (self.total - t) + x
        else:
            self.carry += (x - t) + self.total
        self.total = t

    @property
    def value(self) -> float:
        return self.total + self.carry


class EnergyLedger:
    """Cumulative and per-turn switching energy.

    A turn's books open at its start in simulated time (:meth:`start_turn`), whenever
    the monitor hears of it: the periods booked since are counted in (the last
    :attr:`RECENT_PERIODS` are kept), so the turn's energy does not depend on how late the
    goal's status arrived.

    Parameters
    ----------
    switching_power_w_m2 : w_s of eq (21), W/m^2, >= 0.
    """

    RECENT_PERIODS = 5000

    def __init__(self, switching_power_w_m2: float):
        if not (math.isfinite(switching_power_w_m2) and switching_power_w_m2 >= 0.0):
            raise ValueError(f"switching_power_w_m2 = {switching_power_w_m2!r}: must be a "
                             "finite number >= 0 W/m^2")
        self.w_s = switching_power_w_m2
        self._total = _Sum()
        self._turn = _Sum()
        self.turn_start_ns: "int | None" = None
        self.turn_active = False
        self.power_w = 0.0
        self.switched_area_m2 = 0.0
        self.integrated_to_ns = 0
        self.periods = 0
        self.duplicates = 0          # periods seen again (history replayed) and skipped
        self.gap_s = 0.0             # simulated time never reported to the books, s
        self.plant_run_id = ""       # the plant simulation booked; time restarts with a new one
        self.plant_runs = 0          # how many plant simulations the books span
        # The recent periods booked, start ns -> J, oldest first (booked periods start
        # where the books end, so each start once): a turn heard of after its first
        # periods were booked opens its books from its start all the same, and a second
        # report of one of them that says otherwise is a conflict (not a replay).
        self._recent: dict = {}
        self.conflicts = 0           # second reports of a booked period that said otherwise

    @property
    def energy_j(self) -> float:
        return self._total.value

    @property
    def turn_energy_j(self) -> float:
        return self._turn.value

    def add_period(self, start_ns: int, period_s: float, switched_area_m2: float) -> str:
        """Book one period that started at ``start_ns`` (simulated, ns) and lasted
        ``period_s`` with ``switched_area_m2`` held switched.

        Returns ``"booked"``; ``"duplicate"`` for a period wholly within what is already
        booked (a replay of the plant's history after a restart: not booked twice);
        ``"conflict"`` for a second report of a recent booked period (same start) whose
        energy differs from the first's (not booked: one of the two is not the plant's,
        and the books cannot tell which); or ``"gap"`` when it starts after the end of
        the books, so that simulated time in between was never reported (booked, and the
        gap is added to ``gap_s``). Raises ValueError for bad numbers or a period that
        straddles the end of the books.
        """
        for name, v in (("period_s", period_s), ("switched_area_m2", switched_area_m2)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} = {v!r}: must be a finite number >= 0")
        end_ns = start_ns + round(period_s * 1e9)
        if end_ns <= self.integrated_to_ns:
            booked_j = self._recent.get(start_ns)
            if booked_j is not None and booked_j != self._energy_j(switched_area_m2, period_s):
                self.conflicts += 1
                return "conflict"
            self.duplicates += 1
            return "duplicate"
        if start_ns < self.integrated_to_ns:
            raise ValueError(f"period [{start_ns}, {end_ns}) ns straddles the end of the "
                             f"books at {self.integrated_to_ns} ns")
        energy = self._energy_j(switched_area_m2, period_s)
        if not math.isfinite(self._total.total + energy):
            raise ValueError(f"switched_area_m2 = {switched_area_m2!r} over {period_s!r} s: "
                             "the energy would overflow the books")
        outcome = "booked"
        if start_ns > self.integrated_to_ns:
            self.gap_s += (start_ns - self.integrated_to_ns) * 1e-9
            outcome = "gap"
        self._total.add(energy)
        self._recent[start_ns] = energy
        if len(self._recent) > self.RECENT_PERIODS:
            del self._recent[next(iter(self._recent))]
        if self.turn_active and self.turn_start_ns is not None and start_ns >= self.turn_start_ns:
            self._turn.add(energy)
        self.power_w = optics.switching_power_w(self.w_s, switched_area_m2)
        self.switched_area_m2 = switched_area_m2
        self.integrated_to_ns = end_ns
        self.periods += 1
        return outcome

    def _energy_j(self, switched_area_m2: float, period_s: float) -> float:
        """Eq (21) over one period: w_s * A * dt, J."""
        return optics.switching_power_w(self.w_s, switched_area_m2) * period_s

    def new_plant_run(self, run_id: str) -> bool:
        """Follow the plant simulation ``run_id``; True if it is a new one after another
        (simulated time restarted: the totals go on, the time line starts again)."""
        if run_id == self.plant_run_id:
            return False
        restarted = bool(self.plant_run_id)
        self.plant_run_id = run_id
        self.plant_runs += 1
        if restarted:
            self._recent.clear()
            self.integrated_to_ns = 0
            self.turn_start_ns = 0 if self.turn_active else self.turn_start_ns
        return restarted

    def start_turn(self, start_ns: int) -> None:
        """Open the books of a new turn from simulated time ``start_ns``: the periods
        already booked that start there or later are the turn's."""
        self._turn = _Sum()
        for period_start_ns, energy in self._recent.items():
            if period_start_ns >= start_ns:
                self._turn.add(energy)
        self.turn_start_ns = start_ns
        self.turn_active = True

    def end_turn(self) -> None:
        """Close the present turn's books (its energy stays readable)."""
        self.turn_active = False

    # -- checkpoint ------------------------------------------------------------------
    _FIELDS = ("turn_start_ns", "turn_active", "power_w", "switched_area_m2",
               "integrated_to_ns", "periods", "duplicates", "gap_s", "plant_run_id",
               "plant_runs", "conflicts")

    def to_dict(self) -> dict:
        """Everything needed to resume the books exactly (JSON-serialisable)."""
        d = {name: getattr(self, name) for name in self._FIELDS}
        d.update(w_s=self.w_s, total=[self._total.total, self._total.carry],
                 turn=[self._turn.total, self._turn.carry])
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "EnergyLedger":
        """The books saved by :meth:`to_dict`; ValueError naming a bad or missing entry."""
        try:
            ledger = cls(float(d["w_s"]))
            start = d["turn_start_ns"]
            ledger.turn_start_ns = None if start is None else int(start)
            ledger.turn_active = bool(d["turn_active"])
            for name in ("power_w", "switched_area_m2", "gap_s"):
                setattr(ledger, name, float(d[name]))
            for name in ("integrated_to_ns", "periods", "duplicates", "plant_runs"):
                setattr(ledger, name, int(d[name]))
            ledger.conflicts = int(d.get("conflicts", 0))   # checkpoints before it: none
            ledger.plant_run_id = str(d["plant_run_id"])
            ledger._total = _Sum(*map(float, d["total"]))
            ledger._turn = _Sum(*map(float, d["turn"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"energy checkpoint is invalid: {exc!r}") from None
        for name in ("power_w", "switched_area_m2", "gap_s", "energy_j", "turn_energy_j"):
            v = getattr(ledger, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"energy checkpoint is invalid: {name} = {v!r}")
        if ledger.integrated_to_ns < 0 or ledger.periods < 0:
            raise ValueError("energy checkpoint is invalid: negative time or period count")
        return ledger


class _Window:
    """What :class:`ReportedEnergy` folds into a goal's window [start, end) of the reports
    it no longer keeps: how many control periods they closed, the first period's, and
    the newest (the end's, if the end's went)."""

    __slots__ = ("end_ns", "first", "newest", "evicted", "newest_ns")

    def __init__(self, end_ns: "int | None"):
        self.end_ns = end_ns                  # None: the goal is still active
        self.first = self.newest = None       # (energy J, power W, length ns) of those
        self.evicted = 0                      # periods of the window's reports no longer kept
        self.newest_ns: "int | None" = None

    def fold(self, stamp_ns: int, report: tuple, start_ns: int, period_ns: int) -> None:
        if stamp_ns <= start_ns or (self.end_ns is not None and stamp_ns > self.end_ns):
            return
        self.evicted += report[2] // period_ns
        if self.newest_ns is None or stamp_ns > self.newest_ns:
            self.newest_ns, self.newest = stamp_ns, report
        if stamp_ns - report[2] == start_ns:
            self.first = report


class ReportedEnergy:
    """The power monitor's reports as a reader of ``energy`` keeps them: the total booked
    up to each report's stamp, and the power of the period that report closed.

    A report is stamped at the end of the period it books (one control period, or an
    interval of a schedule: its length is the report's), so the energy over
    [start, end) is the report at ``end`` less the total at ``start``; that total is the
    report of the first period (the one that starts at ``start``) less that period's
    energy (its power is constant, eq 21).
    Only the newest ``recent`` reports are kept (the first to come go first). A goal's
    window is watched (:meth:`watch`): what it needs of a report no longer kept (its
    first and last period's, and how many of its periods were booked) is folded into
    the window as the report goes, so memory stays flat however long a goal runs.
    """

    RECENT = 5000
    """Reports kept whatever their stamps (a replay of the monitor's kept history, 5000
    periods, is still told from a second writer's): ~0.8 MB. Kept beyond them before
    this: every report of the longest goal, ~16 MB over the 10^5-period soak's one."""

    def __init__(self, period_ns: int, recent: int = RECENT):
        self.period_ns = int(period_ns)
        self.recent = int(recent)
        self._by_stamp: dict = {}            # stamp ns -> (energy J, power W, length ns)
        self._newest_ns: "int | None" = None  # the largest stamp kept (not the last come)
        self._windows: dict = {}             # start ns -> _Window of a goal watched
        self._forgotten_ns: "int | None" = None   # the newest stamp no longer kept
        self.plant_run = ""                  # the plant run whose time line the stamps are

    def watch(self, windows: dict) -> None:
        """The windows goals still need, start ns -> end ns (None: the goal is active);
        the others are forgotten. A window watched from its start (the goal's first
        state, before any report of its periods) misses nothing."""
        kept = self._windows
        self._windows = {}
        for start_ns, end_ns in windows.items():
            w = kept.get(start_ns) or _Window(end_ns)
            w.end_ns = end_ns
            self._windows[start_ns] = w

    def add(self, stamp_ns: int, energy_j: float, power_w: float, plant_run: str = "",
            length_ns: int = 0) -> bool:
        """Keep a report of plant run ``plant_run`` closing a period of ``length_ns`` (0:
        one control period) (a new run restarts the time line:
        the reports of the last are dropped); False (and the first kept) if another
        report of this stamp said otherwise: one session's books close each period of a
        run once, so two different reports of one stamp mean a second writer. The same
        report again is the monitor's replay after a restart (True). A report stamped at
        or before one no longer kept is not kept (True): it cannot be told from a replay
        of one already folded into a window (a period lost and told ``recent`` reports
        late stays a gap in the books)."""
        if plant_run != self.plant_run:
            self._by_stamp.clear()
            self._newest_ns = self._forgotten_ns = None
            self._windows = {start: _Window(w.end_ns) for start, w in self._windows.items()}
            self.plant_run = plant_run
        report = (energy_j, power_w, int(length_ns) or self.period_ns)
        kept = self._by_stamp.get(stamp_ns)
        if kept is not None:
            return kept == report
        if self._forgotten_ns is not None and stamp_ns <= self._forgotten_ns:
            return True
        self._by_stamp[stamp_ns] = report
        if self._newest_ns is None or stamp_ns > self._newest_ns:
            self._newest_ns = stamp_ns
        while len(self._by_stamp) > self.recent:
            oldest = next(iter(self._by_stamp))
            report = self._by_stamp.pop(oldest)
            if self._forgotten_ns is None or oldest > self._forgotten_ns:
                self._forgotten_ns = oldest
            for start_ns, w in self._windows.items():
                w.fold(oldest, report, start_ns, self.period_ns)
        return True

    def __len__(self) -> int:
        return len(self._by_stamp)

    def latest_ns(self, default: int) -> int:
        """The newest report's stamp, ns, or ``default`` if there is none (kept as reports
        come: the feedback asks at every ``feedback_every`` periods, and a scan of all
        the reports each time made a long goal's cost grow with its square)."""
        if self._newest_ns is not None and self._newest_ns not in self._by_stamp:
            self._newest_ns = max(self._by_stamp, default=None)   # evicted (a long replay)
        return default if self._newest_ns is None else self._newest_ns

    def _folded(self, start_ns: int, end_ns: int) -> "_Window | None":
        """The watched window of [start_ns, end_ns), if what it folded is that window's:
        its end was this one, or not known yet and no report folded is past it (none
        legitimate comes a whole ``recent`` ahead)."""
        w = self._windows.get(start_ns)
        if w is None or w.end_ns not in (None, end_ns) \
                or (w.newest_ns is not None and w.newest_ns > end_ns):
            return None
        return w

    def between_j(self, start_ns: int, end_ns: int) -> "float | None":
        """Energy booked over [start_ns, end_ns), J; None while a report is missing."""
        if end_ns <= start_ns:
            return 0.0
        first = self._first(start_ns, end_ns)
        last = self._by_stamp.get(end_ns)
        w = self._folded(start_ns, end_ns)
        if w is not None:
            first = first or w.first
            last = last or (w.newest if w.newest_ns == end_ns else None)
        if first is None or last is None:
            return None
        start_total = first[0] - first[1] * first[2] / NS_PER_S
        return last[0] - start_total

    def _first(self, start_ns: int, end_ns: int) -> "tuple | None":
        """The kept report of the period that starts at ``start_ns`` (a control period
        long, else the interval whose report is the first in (start, end])."""
        first = self._by_stamp.get(start_ns + self.period_ns)
        if first is not None and first[2] == self.period_ns:
            return first
        stamp = min((t for t in self._by_stamp if start_ns < t <= end_ns), default=None)
        if stamp is None or stamp - self._by_stamp[stamp][2] != start_ns:
            return None
        return self._by_stamp[stamp]

    def missing_periods(self, start_ns: int, end_ns: int) -> int:
        """How many periods of [start_ns, end_ns) have no report: a gap in the books
        (the totals at the ends then hold none of its energy)."""
        expected = (end_ns - start_ns) // self.period_ns
        w = self._folded(start_ns, end_ns)
        folded = 0 if w is None else w.evicted
        return max(0, expected - folded - sum(
            report[2] // self.period_ns for t, report in self._by_stamp.items()
            if start_ns < t <= end_ns))

    def booked_end_ns(self, start_ns: int, limit_ns: int) -> "int | None":
        """The last report stamp in (start_ns, limit_ns], ns: how far the books of a
        window that starts at ``start_ns`` reach; None if none has come."""
        stamps = [t for t in self._by_stamp if start_ns < t <= limit_ns]
        if stamps:
            return max(stamps)
        w = self._windows.get(start_ns)
        folded = None if w is None else w.newest_ns
        return folded if folded is not None and folded <= limit_ns else None
