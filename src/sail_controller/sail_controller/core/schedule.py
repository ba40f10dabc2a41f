"""How many control periods one decision of a law holds: the command schedules of the
lockstep graph (``ReflectivityCommand.next_command_at``). Plain Python, no ROS.

A law that knows how long its decision stands has ``horizon_s(obs, decision)`` (the
paper's open-loop profiles, :mod:`.laws`); one without it decides every period. Inside
its horizon such a law decides the same on any state, and changes nothing by deciding
(the supervisor asks it on the schedule's telemetry states for the feedback's remaining
error).
"""

from __future__ import annotations

from sail_core.units import NS_PER_S as NS


def schedule_periods(law, obs, decision, period_ns: int, max_schedule_s: float,
                     elapsed_ns: int, allowance_ns: int) -> int:
    """The periods, >= 1, that ``decision`` (of ``law`` at ``obs``, ``elapsed_ns`` into a
    goal whose time allowance is ``allowance_ns``) is commanded for: the law's horizon in
    whole periods, at most ``max_schedule_s``, and ending by the first period at or past
    the allowance (which ends the goal), so that the goal ends where the every-period
    rendezvous would end it."""
    horizon = getattr(law, "horizon_s", None)
    limit = round(max_schedule_s * NS) // period_ns
    if horizon is None or limit <= 1:
        return 1
    to_allowance = -(-(allowance_ns - elapsed_ns) // period_ns)
    stands = int(horizon(obs, decision) * NS) // period_ns
    return max(1, min(stands, limit, to_allowance))
