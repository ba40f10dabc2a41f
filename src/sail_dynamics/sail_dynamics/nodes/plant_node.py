"""Plant node: owns simulated time and publishes the sail's state.

First slice (issue 2): publishes ``/clock`` and ``sail_state`` for the sail at rest,
advancing simulated time by ``publish_period_s`` per tick. The dynamics are added by
the node-graph issue.
"""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sail_msgs.msg import SailState

from ..conversions import sail_state_msg, time_msg
from ..core.observation import initial_observation
from ..core.params import ParameterError
from ..ros_params import declare_sail_parameters


class PlantNode(Node):
    def __init__(self):
        super().__init__("plant")
        period_s = self.declare_parameter(
            "publish_period_s", 0.1, ParameterDescriptor(
                description="Wall-clock period of the state publication, s.",
                floating_point_range=[FloatingPointRange(from_value=0.001, to_value=10.0)],
            )).value
        params = declare_sail_parameters(self)
        self._obs = initial_observation(params)
        self._time_s = 0.0
        self._period_s = period_s
        self._clock_pub = self.create_publisher(Clock, "/clock", 10)
        self._state_pub = self.create_publisher(SailState, "sail_state", 10)
        self.create_timer(period_s, self._tick)

    def _tick(self):
        self._time_s += self._period_s
        stamp = time_msg(self._time_s)
        self._clock_pub.publish(Clock(clock=stamp))
        msg = sail_state_msg(self._obs, model="paper", has_flywheel=False)
        msg.header.stamp = stamp
        self._state_pub.publish(msg)


def main(args=None):
    rclpy.init(args=args)
    try:
        node = PlantNode()
    except ParameterError as exc:
        print(f"plant: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
