"""What the goal supervisor (:mod:`.goal_supervisor`) is set with and what it answers:
plain data, so the controller node turns each into its message."""

from __future__ import annotations

from dataclasses import dataclass, field

from sail_core.pattern import ReflectivityPattern

from ..core.reorient_action import ErrorCode, Phase

NAN = float("nan")


@dataclass(frozen=True)
class SupervisorSettings:
    """The controller node's parameters that the supervisor uses (their descriptions
    are the node's ``NODE_PARAMETERS``). The tolerances and timeouts may change while
    goals run (:meth:`GoalSupervisor.update`)."""

    control_period_s: float = 0.1
    use_estimate: bool = False
    arrive_tol_rad: float = 2e-3
    rate_tol_rad_s: float = 2e-5
    feedback_every: int = 10
    energy_wait_s: float = 30.0
    state_timeout_s: float = 10.0
    estimate_timeout_s: float = 10.0
    energy_timeout_s: float = 30.0
    estimate_tolerance_s: float = 0.05
    cancel_wait_s: float = 1.0
    refusal_warn_s: float = 10.0
    max_goal_duration_s: float = 86400.0
    max_schedule_s: float = 0.0
    closed_loop_schedules: bool = False


@dataclass(frozen=True)
class Command:
    """Hold ``pattern`` (in N) from simulated time ``stamp_ns``; ``hold``: with no time
    limit (the goal has ended: the uniform film until the next goal); until ``next_ns``
    if a schedule."""

    pattern: ReflectivityPattern
    stamp_ns: int
    hold: bool = False
    next_ns: int = 0
    """A schedule: the pattern holds until this simulated time, ns, when the next
    command comes (0: one period)."""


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
