"""Every goal request is answered (issue 15): a burst of Reorient goals from a plain
rclpy client, sent without waiting, to a controller with no plant. Before, 411 of 500
requests were never answered: the action server's goal service kept the last 10 requests
(rclpy's default service QoS), so a burst overwrote the ones not yet taken."""

import time

from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from foreign_nodes import turn_goal
from sail_bringup.launch import NodeSpec
from sail_msgs.action import Reorient

BURST = 500
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=BURST,
                  reliability=ReliabilityPolicy.RELIABLE)


def test_a_burst_of_500_goals_gets_500_answers_and_every_accepted_goal_ends(probe, launch):
    launch(NodeSpec("sail_controller", "controller", "controller"), probe_node=probe)
    # The client keeps every answer too: a client of rclpy's default depth 10 would
    # drop answers of its own burst before it took them.
    client = ActionClient(probe, Reorient, "reorient", goal_service_qos_profile=DEEP,
                          result_service_qos_profile=DEEP)
    assert client.wait_for_server(timeout_sec=20.0)
    sent = [client.send_goal_async(turn_goal()) for _ in range(BURST)]
    ex = probe.executor_for_test
    end = time.monotonic() + 60.0
    while time.monotonic() < end and not all(f.done() for f in sent):
        ex.spin_once(timeout_sec=0.05)
    answered = [f.result() for f in sent if f.done()]
    assert len(answered) == BURST, f"{BURST - len(answered)} of {BURST} requests unanswered"
    accepted = [h for h in answered if h.accepted]
    # Each accepted goal supersedes the one before it (no plant: none has started), which
    # ends ABORTED at once; the newest is still waiting for a state.
    results = [h.get_result_async() for h in accepted[:-1]]
    end = time.monotonic() + 60.0
    while time.monotonic() < end and not all(f.done() for f in results):
        ex.spin_once(timeout_sec=0.05)
    statuses = [f.result().status for f in results if f.done()]
    assert len(statuses) == len(accepted) - 1
    assert set(statuses) <= {GoalStatus.STATUS_ABORTED}
