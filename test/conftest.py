"""Graph tier: fixtures that start real node processes and a probe node over DDS.

Each test session takes a DDS domain of its own (from its process id), so that two
suites running on one machine cannot hear each other.
"""

import os

import pytest

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 190))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import rclpy  # noqa: E402  (after the domain is chosen)
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from sail_bringup.launch import Graph  # noqa: E402

NOT_GRAPH = {"test_architecture.py", "test_cli_red_team.py"}   # test/ files that start no
# node (but for the tests they mark graph themselves)


def pytest_collection_modifyitems(items):
    for item in items:
        path = str(item.fspath).replace(os.sep, "/")
        if "test/" in path.split("src/")[-1] and path.rsplit("/", 1)[-1] not in NOT_GRAPH:
            item.add_marker(pytest.mark.graph)


@pytest.fixture
def probe():
    """An rclpy node in its own context, spun by the test, to talk to the graph."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_test = executor
    yield node
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.fixture
def launch(tmp_path):
    """Start node processes: ``launch(NodeSpec(...), ...)`` returns the running Graph."""
    graphs = []

    def _start(*specs, timeout_s=20.0, probe_node=None):
        graph = Graph(specs, log_dir=tmp_path / "logs").start()
        graphs.append(graph)
        graph.wait_until_up(timeout_s, probe_node=probe_node)
        return graph

    yield _start
    for graph in graphs:
        graph.stop()
