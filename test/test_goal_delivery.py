"""A goal request reaches a controller that can answer it, once (the shipped client,
``reorient_client.send_goal``).

The CI flake "timed out waiting for the goal to be accepted" (fresh-clone CIs on work37,
work39, work42, and the project's CI on 294dc9a): a controller killed by an earlier test
on the same domain left its endpoints in the graph until its participant lease ran out,
``wait_for_server`` said yes on them, and the goal request, a volatile sample, reached
the dead server alone and was never answered (measured before: 5 of 5 goals sent at once
after a kill -9 and a restart). A controller that hangs and is restarted by its
supervisor does the same to a client's goal. Here the hang is a SIGSTOP, so the request
surely reaches the dead process alone: no race decides it.
"""

import os
import signal

from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.action import ActionClient

from foreign_nodes import turn_goal
from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
from sail_bringup.reorient_client import send_goal
from sail_msgs.action import Reorient

CONTROLLER = NodeSpec("sail_controller", "controller", "controller")


def copies_of(client):
    """The futures of every goal request ``client`` writes, in order."""
    written, send = [], client.send_goal_async

    def counting(*args, **kwargs):
        written.append(send(*args, **kwargs))
        return written[-1]
    client.send_goal_async = counting
    return written


def controller_and_client(probe, launch):
    """A controller alone (no plant: a goal it accepts waits for a state) and a client of
    its action that has seen it."""
    graph = launch(CONTROLLER, probe_node=probe)
    client = ActionClient(probe, Reorient, "reorient")
    assert client.wait_for_server(timeout_sec=20.0)
    return graph, client


def goal_requests(probe, timeout_s=20.0):
    """The controller's ``goal_requests`` (goals its callback judged) from /diagnostics."""
    heard = {}
    sub = probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: heard.update(
        {kv.key: kv.value for st in m.status if st.name == "sail/controller"
         for kv in st.values}), 10)
    assert spin_until(probe, lambda: "goal_requests" in heard, timeout_s)
    probe.destroy_subscription(sub)
    return int(heard["goal_requests"])


def test_a_goal_sent_to_a_hung_controller_reaches_the_one_restarted_after_it(probe, launch):
    graph, client = controller_and_client(probe, launch)
    os.kill(graph.procs["controller"].pid, signal.SIGSTOP)     # hung: its endpoints stay
    written, hung = copies_of(client), graph.procs["controller"]

    def supervisor():                  # once the first copy is out: kill -9, start again
        if graph.procs["controller"] is hung:
            graph.kill("controller")
            graph.restart("controller")
    # The first copy goes to the hung process alone; a later one (every RESEND_EVERY_S)
    # reaches the restarted controller, up a few seconds after.
    handle = send_goal(probe.executor_for_test, client, turn_goal(), timeout_s=30.0,
                       during=supervisor)
    # The first copy, all a plain send_goal_async client sends (the runner and the test
    # helpers before), was never answered: without the copies the goal was lost.
    assert handle.accepted
    assert len(written) >= 2 and not written[0].done(), \
        "the first request was answered: the test did not put it out of any server's reach"
    assert goal_requests(probe) == 1


def test_copies_of_a_goal_that_pile_up_run_one_goal(probe, launch):
    """A controller slower to answer than the resend period (stopped while five copies
    are written, as load stops one) takes every copy; it accepts the first and rejects the
    rest as duplicates (rclpy's goal_exists), so none supersedes the goal (a new goal
    would: test_goal_burst)."""
    graph, client = controller_and_client(probe, launch)
    pid = graph.procs["controller"].pid
    os.kill(pid, signal.SIGSTOP)
    written = copies_of(client)

    def load():                        # resumed once five copies wait in its reader
        if len(written) == 5:
            os.kill(pid, signal.SIGCONT)
    try:
        handle = send_goal(probe.executor_for_test, client, turn_goal(), timeout_s=30.0,
                           during=load, resend_every_s=0.3)
    finally:
        os.kill(pid, signal.SIGCONT)
    assert handle.accepted and len(written) >= 5
    assert spin_until(probe, lambda: all(f.done() for f in written), 10.0), \
        "a copy was not answered"
    assert [f.result().accepted for f in written].count(True) == 1
    assert goal_requests(probe) == 1
    # No plant: the goal waits for a state, not superseded (ABORTED) by a copy.
    spin_until(probe, lambda: False, 1.0)
    assert handle.status in (GoalStatus.STATUS_ACCEPTED, GoalStatus.STATUS_EXECUTING)
