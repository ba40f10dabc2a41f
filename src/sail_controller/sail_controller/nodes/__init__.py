"""The controller package's nodes: one per file, each with a ``main()``."""

import sys

import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def run(node_type, name: str, args=None) -> int:
    """The uniform ``main()``: make the node, spin it until shutdown; a parameter
    refused at start-up exits 2 with its message."""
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
