"""The uniform ``main()`` of every node of the graph (:func:`run`)."""

import os
import sys

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

DISCOVERY_DEFAULT = "LOCALHOST"


def run(node_type, name: str, args=None) -> int:
    """The uniform ``main()`` of every node: make the node, spin it until shutdown.

    - DDS discovery stays on this machine unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says
      otherwise (Jazzy's own default is the whole subnet); ``ROS_DOMAIN_ID`` picks the
      domain as usual.
    - A parameter or checkpoint refused at start-up exits 2 with its message.
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", DISCOVERY_DEFAULT)
    rclpy.init(args=args)
    try:
        node = node_type()
    except (ValueError, InvalidParameterValueException) as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
