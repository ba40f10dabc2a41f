"""How many control periods one decision of a law holds: the command schedules of the
lockstep graph (``ReflectivityCommand.next_command_at``). Plain Python, no ROS.

A law that knows how long its decision stands has ``horizon_s(obs, decision)`` (the
paper's open-loop profiles, :mod:`.laws`: a bound, inside which it decides the same on
any state) or ``horizon_periods(obs, decision, max_periods)`` (the closed loop: a
prediction on its own model, :mod:`.horizon`); one without either decides every
period. A law with ``hold(periods)`` is told how long its decision is commanded, and
one with ``telemetry(obs, decision)`` answers the schedule's telemetry states with it
(the feedback's remaining error) instead of deciding on them.
"""

from __future__ import annotations

from sail_core.units import NS_PER_S as NS


def schedule_periods(law, obs, decision, period_ns: int, max_schedule_s: float,
                     elapsed_ns: int, allowance_ns: int) -> int:
    """The periods, >= 1, that ``decision`` (of ``law`` at ``obs``, ``elapsed_ns`` into a
    goal whose time allowance is ``allowance_ns``) is commanded for: the law's horizon in
    whole periods, at most ``max_schedule_s``, and ending by the first period at or past
    the allowance (which ends the goal), so that the goal ends where the every-period
    rendezvous would end it. Tells a law with ``hold`` the periods."""
    horizon_s = getattr(law, "horizon_s", None)
    horizon_periods = getattr(law, "horizon_periods", None)
    limit = round(max_schedule_s * NS) // period_ns
    if (horizon_s is None and horizon_periods is None) or limit <= 1:
        return 1
    to_allowance = -(-(allowance_ns - elapsed_ns) // period_ns)
    if horizon_periods is not None:
        stands = horizon_periods(obs, decision, max(1, min(limit, to_allowance)))
    else:
        stands = int(horizon_s(obs, decision) * NS) // period_ns
    periods = max(1, min(stands, limit, to_allowance))
    hold = getattr(law, "hold", None)
    if hold is not None:
        hold(periods)
    return periods
