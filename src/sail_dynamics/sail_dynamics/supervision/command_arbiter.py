"""The plant's command arbiter: which reflectivity pattern is held over each control
period, ROS-free (no rclpy, no messages; the plant node is its adapter).

Time is passed in (simulated ns); the arbiter never reads a clock.

Modes
-----
- ``lockstep``: the plant advances one period when the command stamped with the
  period's start arrives (:meth:`CommandArbiter.command` says so). If it does not come
  in time (the node's wall-clock timer calls :meth:`CommandArbiter.late`), the hold
  policy decides: ``hold_last`` repeats the last pattern, ``safe`` holds the uniform
  film; each such period is counted (``periods_by_hold_policy``). Before the very first
  command the plant waits and re-publishes its state instead.
- ``realtime``: the node advances on its own timer; the newest command is in force.

A command may be a schedule (``next_ns``, the message's ``next_command_at``): its
pattern holds from its stamp until ``next_ns``, a whole number of control periods and
at most ``max_schedule_ns`` later. A lockstep plant steps through the periods it covers
(:meth:`CommandArbiter.covers`) without waiting, and waits at its end for the next
command; the watchdog counts its silence from the schedule's last period. A schedule
that starts where the last command's periods end but came late (lost once and sent
again, or slower than ``lockstep_timeout_s``: the hold policy stepped its first periods)
is taken for the rest of its periods (:meth:`CommandArbiter.late_schedule_behind_ns`).

Each mode has its stamp window (:meth:`CommandArbiter.stamp_window_ns`): lockstep
accepts only the current period's stamp, realtime up to one period ahead and
``command_max_age_ns`` behind, both widened by ``latency_ns``: the simulated time that
passes during the wall-time latency a command may have (it grows with the speed factor:
at 100x, 10 ms of latency is 1 s of simulated time).

Safety
------
- Lapse: a command past its ``valid_until`` gives way to the safe pattern.
- Watchdog: when no command has been accepted for ``command_timeout_ns`` of simulated
  time, the safe pattern is held, said once; when commands return the plant resumes
  from them and says so.
- Sources: the arbiter follows one command source; a command from another is refused
  (``second_source``) while the followed one is still among the command topic's
  publishers, unless ``accept_multiple_sources``; when it has left, the arbiter
  switches to the new source with a warning.
- Contested: while the command topic has writers of more than one name
  (:meth:`CommandArbiter.writers`, from discovery: a restarted controller and its dead
  predecessor's lingering endpoint are one name), the safe pattern is held and the
  status is ERROR naming the topic and the writers, unless ``accept_multiple_sources``
  (then WARN); the commands accepted meanwhile are held again once one writer is left.
  A sample cannot be tied to its writer (no publisher GID in Jazzy), so while two
  write, no command is known to be the owner's.
- The applied report names the source of the pattern held, or "" for the safe pattern
  (before any command, lapsed, watchdog, contested, or the ``safe`` hold policy).

Idle
----
A uniform pattern commanded with no time limit (``valid_until`` 0) and no schedule is the
controller saying "nothing to do until the next goal": the plant holds it, its watchdog is not armed
(there is no torque to guard against), and a lockstep plant waits for the next command
without counting the wait as late (the hold policy is for a command that should have
come). So the graph is OK between goals, and its simulated time stands still while idle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from sail_core.pattern import ReflectivityPattern
from sail_core.refusals import RefusalCounts, Refused
from sail_core.status import Level

MODES = ("lockstep", "realtime")
HOLD_POLICIES = ("hold_last", "safe")


@dataclass(frozen=True)
class Notice:
    """A line for the node's log: ``level`` is "info" or "warn"."""

    level: str
    text: str


@dataclass(frozen=True)
class Period:
    """What to hold over the period that starts now.

    Attributes
    ----------
    pattern : ReflectivityPattern
        The pattern the plant holds over the period.
    source : str
        The command source it came from; "" for the safe pattern.
    notices : tuple of Notice
        What to log (the watchdog tripping); when not empty, the diagnostics changed.
    """

    pattern: ReflectivityPattern
    source: str
    notices: tuple = ()


@dataclass(frozen=True)
class Accepted:
    """An accepted command.

    Attributes
    ----------
    advance : bool
        Whether the plant steps now (lockstep).
    notices : tuple of Notice
        What to log: a change of source, the watchdog clearing.
    status_changed : bool
        The watchdog cleared: the diagnostics changed.
    """

    advance: bool
    notices: tuple = ()
    status_changed: bool = False


@dataclass(frozen=True)
class Diagnostic:
    """The plant's status for ``/diagnostics``: level, message and key-values."""

    level: Level
    message: str
    values: tuple


class CommandArbiter:
    """Decides the pattern of each period from the commands accepted (see the module
    docstring).

    Parameters
    ----------
    mode : "lockstep" or "realtime".
    control_period_ns : int
        Simulated time per period, ns (> 0).
    safe_pattern : ReflectivityPattern
        The uniform film at the unpowered reflectivity (no torque, no power).
    command_timeout_ns : int
        Watchdog: simulated time without an accepted command before the safe pattern, ns.
    hold_policy : "hold_last" or "safe"
        lockstep: what a period whose command is late holds.
    command_max_age_ns : int
        realtime: the oldest stamp accepted, ns before now.
    accept_multiple_sources : bool
        Accept commands from any source, not only the one followed.
    """

    def __init__(self, mode: str, control_period_ns: int, safe_pattern: ReflectivityPattern,
                 command_timeout_ns: int, hold_policy: str = "hold_last",
                 command_max_age_ns: int = 0, accept_multiple_sources: bool = False):
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r}: must be one of {', '.join(MODES)}")
        if hold_policy not in HOLD_POLICIES:
            raise ValueError(f"hold_policy = {hold_policy!r}: must be one of "
                             f"{', '.join(HOLD_POLICIES)}")
        for name, value in (("control_period_ns", control_period_ns),
                            ("command_timeout_ns", command_timeout_ns),
                            ("command_max_age_ns", command_max_age_ns)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0 \
                    or (value == 0 and name == "control_period_ns"):
                raise ValueError(f"{name} = {value!r}: must be an integer number of ns "
                                 f"{'> 0' if name == 'control_period_ns' else '>= 0'}")
        if not isinstance(safe_pattern, ReflectivityPattern) or not safe_pattern.is_uniform:
            raise ValueError(f"safe_pattern = {safe_pattern!r}: must be a uniform "
                             "ReflectivityPattern")
        self.mode = mode
        self.control_period_ns = control_period_ns
        self.safe = safe_pattern
        self.command_timeout_ns = command_timeout_ns
        self.hold_policy = hold_policy
        self.command_max_age_ns = command_max_age_ns
        self.accept_multiple_sources = bool(accept_multiple_sources)
        self.pattern = safe_pattern           # the last pattern in force (lapse aside)
        self.pattern_until_ns = 0             # its valid_until, 0 = none
        self._pending = None                  # lockstep: the command for the current period
        self.commanded = False                # lockstep: no hold policy before the first
        self.periods = 0
        self.periods_by_hold_policy = 0
        self.refusals = RefusalCounts()
        self.last_command_ns = None           # stamp of the last accepted command
        self.watchdog_tripped = False
        self.source = None                    # the command source followed
        self.publishers: tuple = ()           # the command topic's publishers, last seen
        self.contested: tuple = ()            # the writers' names while more than one
        self.command_topic = "reflectivity_cmd"   # named in the contested messages
        self.idle = False                     # the last command: uniform, no time limit
        self._refused_wall_ns = None          # when a command was last refused
        self.refusal_warn_ns = 10_000_000_000  # WARN while a refusal is this recent
        self.latency_ns = 0                   # realtime: a command's latency, simulated ns
        self.max_schedule_ns = 1_000_000_000_000   # the longest schedule accepted (1000 s)
        self.covered_to_ns = 0                # the end of the last command's periods

    # -- commands --------------------------------------------------------------------
    def stamp_window_ns(self) -> "tuple[int, int]":
        """``(ahead_ns, behind_ns)``: how far from now a command's stamp may lie."""
        if self.mode == "realtime":
            return (self.control_period_ns + self.latency_ns,
                    self.command_max_age_ns + self.latency_ns)
        return 0, 0                           # lockstep: only the current period's command

    def late_schedule_behind_ns(self, stamp_ns: int, next_ns: int, now_ns: int) -> int:
        """lockstep: how far behind ``now_ns`` the stamp of a late schedule may lie (0
        for any other command): one that starts where the last command's periods end
        (:attr:`covered_to_ns`, the instant the plant waited for) and still covers the
        period starting now. Its periods before now were held by the hold policy."""
        if self.mode == "lockstep" and self.commanded and not self.idle \
                and stamp_ns == self.covered_to_ns and stamp_ns < now_ns < next_ns:
            return now_ns - stamp_ns
        return 0

    def refuse(self, exc: Refused, wall_ns: int = 0) -> str:
        """Count a refused command (at wall time ``wall_ns``); return the line to log."""
        self._refused_wall_ns = wall_ns
        return self.refusals.count(exc, "reflectivity command")

    def command(self, pattern: ReflectivityPattern, stamp_ns: int, valid_until_ns: int,
                source: str, publishers: Callable[[], Sequence[str]],
                next_ns: int = 0) -> Accepted:
        """A validated command (its stamp within :meth:`stamp_window_ns`), a schedule
        until ``next_ns`` if not 0 (after the stamp).

        ``publishers()`` names the nodes publishing on the command topic; it is asked
        only when the source differs from the one followed. Raises
        :class:`~sail_core.refusals.Refused` (``out_of_range``: a schedule too long, off
        the period grid or lapsing before its end; ``second_source``); the caller passes
        it to :meth:`refuse`.
        """
        if next_ns:
            self._check_schedule(stamp_ns, valid_until_ns, next_ns)
        notices = self._follow(source, publishers)
        self.last_command_ns = stamp_ns
        self.covered_to_ns = next_ns or stamp_ns + self.control_period_ns
        self.idle = pattern.is_uniform and valid_until_ns == 0 and not next_ns
        cleared = self.watchdog_tripped
        if cleared:
            self.watchdog_tripped = False
            notices += (Notice("info", f"commands are back (from {source or '(unnamed)'} at "
                                       f"{stamp_ns * 1e-9:.3f} s): resuming from them"),)
        if self.mode == "realtime":
            self.pattern, self.pattern_until_ns = pattern, valid_until_ns
            return Accepted(False, notices, cleared)
        self.commanded = True
        self._pending = (pattern, valid_until_ns)
        return Accepted(True, notices, cleared)

    def _check_schedule(self, stamp_ns: int, valid_until_ns: int, next_ns: int) -> None:
        length_ns = next_ns - stamp_ns
        what = f"next_command_at = {next_ns * 1e-9:.9f} s, {length_ns * 1e-9:.9g} s after the stamp"
        if length_ns > self.max_schedule_ns:
            raise Refused("out_of_range", f"{what}: longer than max_schedule_s = "
                          f"{self.max_schedule_ns * 1e-9:g} s")
        if self.mode == "lockstep" and length_ns % self.control_period_ns:
            raise Refused("out_of_range", f"{what}: not a whole number of control periods "
                          f"({self.control_period_ns * 1e-9:g} s)")
        if valid_until_ns and next_ns - self.control_period_ns >= valid_until_ns:
            raise Refused("out_of_range", f"{what}: its last period starts after valid_until "
                          f"= {valid_until_ns * 1e-9:.9f} s")

    def covers(self, now_ns: int) -> bool:
        """lockstep: the last command's schedule holds the period starting at ``now_ns``
        (step it without waiting)."""
        return self.mode == "lockstep" and not self.idle and now_ns < self.covered_to_ns

    def _follow(self, source: str, publishers: Callable[[], Sequence[str]]) -> tuple:
        """Follow one source; the notice of a change of source, or Refused."""
        if source == self.source or self.accept_multiple_sources:
            self.source = source
            return ()
        notices = ()
        if self.source is not None:
            self.publishers = tuple(publishers())
            if self.source in self.publishers:
                raise Refused(
                    "second_source", f"source {source!r} is not {self.source!r}, the command "
                    f"source followed (publishers on the topic: {', '.join(self.publishers)})")
            notices = (Notice("warn", f"command source changed from {self.source!r} (gone "
                                      f"from the graph) to {source!r}"),)
        self.source = source
        return notices

    def writers(self, topic: str, names: Sequence[str]) -> tuple:
        """The command ``topic``'s writers now (node names; ``[]`` when the count of
        writers is known to be at most one). More than one name: contested, the safe
        pattern held from the next period (not with ``accept_multiple_sources``).
        Returns the notices of a change (begun, or over)."""
        self.command_topic = topic
        distinct = tuple(sorted(set(names)))
        contested = distinct if len(distinct) > 1 and not self.accept_multiple_sources \
            else ()
        if contested == self.contested:
            return ()
        was, self.contested = self.contested, contested
        if contested:
            return (Notice("warn", f"{self._contested_words()}: holding the safe pattern "
                                   "until one is left"),)
        return (Notice("info", f"{topic} has one writer again (was {', '.join(was)}): "
                               "resuming the commands"),)

    def _contested_words(self) -> str:
        return (f"{len(self.contested)} writers on {self.command_topic}: "
                f"{', '.join(self.contested)}")

    def late(self) -> bool:
        """lockstep: the period's command did not come in time. True: advance, the hold
        policy deciding the pattern (counted); False: no command has come yet (a run
        starts when its controller does), or the last one said idle: wait and re-publish
        the state."""
        if not self.commanded or self.idle:
            return False
        self.periods_by_hold_policy += 1
        if self.hold_policy == "safe":
            self._pending = (self.safe, 0)
        return True

    # -- periods ---------------------------------------------------------------------
    def period(self, now_ns: int) -> Period:
        """The pattern held over the period starting at ``now_ns`` (then counted)."""
        if self._pending is not None:
            self.pattern, self.pattern_until_ns = self._pending
            self._pending = None
        pattern = self.pattern
        source = "" if pattern is self.safe else (self.source or "")
        if self.pattern_until_ns and now_ns >= self.pattern_until_ns:
            pattern, source = self.safe, ""   # lapsed
        notices = self._watchdog(now_ns)
        if self.watchdog_tripped or self.contested:
            pattern, source = self.safe, ""
        self.periods += 1
        return Period(pattern, source, notices)

    def _watchdog(self, now_ns: int) -> tuple:
        if self.last_command_ns is None or self.idle:
            return ()                         # never commanded, or idle: no torque to guard
        last_ns = max(self.last_command_ns, self.covered_to_ns - self.control_period_ns)
        if now_ns - last_ns <= self.command_timeout_ns:
            return ()
        if self.watchdog_tripped:
            return ()
        self.watchdog_tripped = True
        return (Notice("warn", f"no command since {self.last_command_ns * 1e-9:.3f} s "
                               f"(> command_timeout_s = {self.command_timeout_ns * 1e-9:g} s): "
                               "holding the safe pattern"),)

    # -- health ----------------------------------------------------------------------
    def diagnostic(self, publishers: Sequence[str], wall_ns: int = 0) -> Diagnostic:
        """ERROR while the topic is contested (:meth:`writers`); WARN while two command
        publishers are on it and multiple sources are accepted, while the watchdog holds
        the safe pattern, or while a refusal is less than :attr:`refusal_warn_ns` old
        (wall time); OK otherwise, idle included. ``publishers``: the command topic's
        publishers now. The counts keep the history."""
        self.publishers = tuple(publishers)
        if self.contested:
            level = Level.ERROR
            message = f"{self._contested_words()}; holding the safe pattern"
        elif len(set(self.publishers)) > 1:
            level = Level.WARN if self.accept_multiple_sources else Level.ERROR
            message = (f"{len(self.publishers)} publishers on the command topic: "
                       + ", ".join(self.publishers))
        elif self.watchdog_tripped:
            level, message = Level.WARN, "command watchdog: holding the safe pattern"
        elif self._refused_wall_ns is not None \
                and wall_ns - self._refused_wall_ns < self.refusal_warn_ns:
            level, message = Level.WARN, self.refusals.last
        else:
            level, message = Level.OK, "ok"
        return Diagnostic(level, message, (
            ("periods", self.periods),
            ("mode", self.mode),
            ("command_source", self.source if self.source is not None else "(none)"),
            ("command_publishers", ", ".join(self.publishers)),
            ("watchdog", "safe pattern" if self.watchdog_tripped else "ok"),
            ("contested", "safe pattern" if self.contested else "no"),
            ("idle", self.idle),
            ("commanded_to_s", f"{self.covered_to_ns * 1e-9:.9f}"),
            ("periods_by_hold_policy", self.periods_by_hold_policy),
            *self.refusals.key_values()))
