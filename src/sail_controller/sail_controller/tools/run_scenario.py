"""`./sail run SCENARIO.yaml` and `./sail demo`: drive the node graph and report.

First slice (issue 2): `--demo` starts the plant as its own process, waits for the
graph, receives the sail state over DDS and prints it. The scenario runner and the
closed-loop demo arrive with the node-graph issue.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import rclpy
from sail_msgs.msg import SailState

from .launch import Graph, GraphTimeout, NodeDied, NodeSpec


def demo() -> int:
    rclpy.init()
    node = rclpy.create_node("sail_demo")
    states = []
    node.create_subscription(SailState, "/sail_state", states.append, 10)
    t0 = time.monotonic()
    with Graph([NodeSpec("sail_dynamics", "plant", "plant")]) as graph:
        try:
            graph.wait_until_up(20.0, probe_node=node)
            deadline = time.monotonic() + 10.0
            while not states and time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.1)
                graph.check()
        except (GraphTimeout, NodeDied) as exc:
            print(f"demo: {exc}", file=sys.stderr)
            return 1
    node.destroy_node()
    rclpy.shutdown()
    if not states:
        print("demo: no sail_state received in 10 s", file=sys.stderr)
        return 1
    s = states[-1]
    m = s.momentum_total_n_m_s
    print("sail state received over DDS from the plant process")
    print(f"  model            {s.model}")
    print(f"  sim time         {s.header.stamp.sec + s.header.stamp.nanosec * 1e-9:.3f} s")
    print(f"  sun angle        {s.sun_angle_rad:.6f} rad")
    print(f"  spin rate        {s.spin_rate_rad_s:.6f} rad/s")
    print(f"  |L_total|        {math.sqrt(m.x**2 + m.y**2 + m.z**2):.3f} N*m*s")
    print(f"  wall time        {time.monotonic() - t0:.2f} s")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="./sail run", description=__doc__.split("\n\n")[0])
    parser.add_argument("--demo", action="store_true", help="run the default demo")
    parser.add_argument("scenario", nargs="?", help="SCENARIO.yaml")
    args = parser.parse_args(argv)
    if args.demo:
        return demo()
    parser.error("scenarios are not runnable yet: only --demo")
    return 2


if __name__ == "__main__":
    sys.exit(main())
