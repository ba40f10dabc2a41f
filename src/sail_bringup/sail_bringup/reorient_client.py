"""Sending a Reorient goal and waiting for its result the way flight software should:
never for ever.

A goal request is a volatile DDS sample: it reaches the action servers the client has
matched when it is written, and no other. A controller that died (or hung) and was
started again leaves its endpoints in the graph until its participant lease runs out
(3 s with the project's Fast DDS profile, 20 s with Fast DDS's defaults), so
``wait_for_server`` says yes and a goal written then may reach the dead server alone and
never be answered. :func:`send_goal` therefore writes the goal again, under the same goal
id, until a server answers; a server that has the goal already rejects the copy
(rclpy's ``goal_exists``), so at most one goal runs.

An action client cannot get a result from a controller that died, and ROS 2 does not
end such a goal by itself. :func:`wait_for_result` ends it on the client side with
``ABORTED`` and a message saying why, once the action server has been gone from the
graph for ``server_lost_s`` (a clean exit is seen at once, a killed process when its
lease runs out).
"""

from __future__ import annotations

import time
import uuid

from unique_identifier_msgs.msg import UUID

from sail_msgs.action import Reorient

RESEND_EVERY_S = 2.0
"""Wall time between copies of an unanswered goal request, s: a controller answers in
milliseconds, and a restarted one is matched within a lease or two."""


class GoalUnanswered(RuntimeError):
    """No action server answered the goal request within the wall-time allowance."""


def send_goal(executor, client, goal, *, timeout_s: float, feedback_callback=None,
              during=None, resend_every_s: float = RESEND_EVERY_S):
    """Send ``goal`` on ``client`` and spin ``executor`` until a server answers; return
    its goal handle, accepted or rejected. ``during()`` is called between spins.

    Unanswered, the request is written again every ``resend_every_s`` under the same goal
    id (a copy to a server that has the goal is rejected as a duplicate, after the
    original's answer); the first acceptance is returned, or else the first rejection
    (the server judged the goal). Raises :class:`GoalUnanswered` after ``timeout_s`` of
    wall time. Copies never answered stay pending in ``client`` (a few bytes each).
    """
    goal_id = UUID(uuid=list(uuid.uuid4().bytes))
    copies = []
    end = time.monotonic() + timeout_s
    next_copy = time.monotonic()
    while True:
        answered = [f.result() for f in copies if f.done()]
        if answered:
            return next((h for h in answered if h.accepted), answered[0])
        now = time.monotonic()
        if now > end:
            raise GoalUnanswered(f"no action server answered the goal request in {timeout_s} "
                                 f"s of wall time ({len(copies)} copies sent)")
        if now >= next_copy:
            copies.append(client.send_goal_async(goal, feedback_callback=feedback_callback,
                                                 goal_uuid=goal_id))
            next_copy = now + resend_every_s
        executor.spin_once(timeout_sec=0.02)
        if during is not None:
            during()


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
