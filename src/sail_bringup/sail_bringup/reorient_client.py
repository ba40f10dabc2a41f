"""Waiting for a Reorient result the way flight software should: never for ever.

An action client cannot get a result from a controller that died, and ROS 2 does not
end such a goal by itself. :func:`wait_for_result` ends it on the client side with
``ABORTED`` and a message saying why, once the action server has been gone from the
graph for ``server_lost_s`` (DDS notices a killed process when its participant lease
runs out: about 20 s with Fast DDS's defaults; a clean exit is seen at once).
"""

from __future__ import annotations

import time

from sail_msgs.action import Reorient


class ResultTimeout(RuntimeError):
    """No result within the wall-time allowance."""


def wait_for_result(executor, client, handle, *, timeout_s: float, server_lost_s: float = 1.0,
                    during=None, got=None) -> Reorient.Result:
    """Spin ``executor`` until ``handle``'s result; ``during()`` is called between spins.

    ``got``: the future of ``handle.get_result_async()`` if it was asked for already (ask
    at once for goals that may end before the one waited for: a server keeps a result for
    a limited time only). Returns the controller's result, or an ``ABORTED`` result if
    the action server left the graph; raises :class:`ResultTimeout` after ``timeout_s``
    of wall time.
    """
    got = got if got is not None else handle.get_result_async()
    end = time.monotonic() + timeout_s
    gone_since = None
    while not got.done():
        now = time.monotonic()
        if now > end:
            raise ResultTimeout(f"no Reorient result after {timeout_s} s of wall time")
        executor.spin_once(timeout_sec=0.02)
        if during is not None:
            during()
        if client.server_is_ready():
            gone_since = None
        elif gone_since is None:
            gone_since = now
        elif now - gone_since > server_lost_s and not got.done():
            return Reorient.Result(
                error_code=Reorient.Result.ABORTED,
                error_msg=f"the action server left the graph (the controller died?) and "
                          f"did not come back within {server_lost_s} s; the goal is "
                          "abandoned",
                turn_time_s=float("nan"), energy_j=float("nan"),
                final_error_rad=float("nan"), final_rate_rad_s=float("nan"))
    return got.result().result
