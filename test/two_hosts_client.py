"""The ground side of test_two_hosts.py: run inside host B's network namespace.

    python two_hosts_client.py SCENARIO_JSON NODE[,NODE...]

Waits until every named node is in the ROS graph (the plant is on the other host, so
this is discovery across the link) and SETTLE_S more (0 s), then sends the scenario's Reorient
goal to the controller and prints one JSON object: the result fields as ``./sail run --json`` names
them, plus ``discovery_s`` (wall time until every node was seen). Exit 0 when a result
came; 3 when discovery or the action server timed out (the JSON then says what was seen).
"""

import json
import sys
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor

from sail_bringup.run_scenario import ERROR_NAMES, make_goal
from sail_bringup.scenario import scenario_from_mapping
from sail_msgs.action import Reorient

DISCOVERY_TIMEOUT_S = 20.0
# After discovery, before the goal: nothing. Seeing a node's name does not mean every
# reader has matched its writers (a discovery message lost at start-up is repaired on
# the next 3 s heartbeat), but the books do not depend on it: reflectivity_applied and
# energy are transient-local, and the controller re-sends a command the waiting plant
# did not get (with volatile books, 5 of 16 runs here came back with NaN energy).
SETTLE_S = 0.0


def main(argv) -> int:
    sc = scenario_from_mapping(json.loads(argv[1]))
    wanted = set(argv[2].split(","))
    rclpy.init()
    node = rclpy.create_node("two_hosts_client")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    client = ActionClient(node, Reorient, "reorient")
    t0 = time.monotonic()
    try:
        while not wanted <= set(node.get_node_names()):
            if time.monotonic() - t0 > DISCOVERY_TIMEOUT_S:
                print(json.dumps({"error": "DISCOVERY_TIMEOUT",
                                  "seen": sorted(node.get_node_names())}))
                return 3
            time.sleep(0.05)
        discovery_s = time.monotonic() - t0
        if not client.wait_for_server(timeout_sec=DISCOVERY_TIMEOUT_S):
            print(json.dumps({"error": "NO_ACTION_SERVER", "discovery_s": discovery_s}))
            return 3
        time.sleep(SETTLE_S)
        turn0 = time.monotonic()
        sent = client.send_goal_async(make_goal(sc))
        executor.spin_until_future_complete(sent, timeout_sec=10.0)
        handle = sent.result()
        if handle is None or not handle.accepted:
            print(json.dumps({"error": "GOAL_NOT_ACCEPTED", "discovery_s": discovery_s}))
            return 3
        got = handle.get_result_async()
        executor.spin_until_future_complete(got, timeout_sec=sc.max_wall_time_s)
        if not got.done():
            handle.cancel_goal_async()
            print(json.dumps({"error": "NO_RESULT", "discovery_s": discovery_s}))
            return 3
        r = got.result().result
        print(json.dumps({
            "error": ERROR_NAMES.get(r.error_code, str(r.error_code)),
            "error_msg": r.error_msg, "turn_time_s": r.turn_time_s, "energy_j": r.energy_j,
            "final_error_rad": r.final_error_rad, "final_rate_rad_s": r.final_rate_rad_s,
            "discovery_s": discovery_s, "turn_wall_time_s": time.monotonic() - turn0}))
        return 0
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main(sys.argv))
