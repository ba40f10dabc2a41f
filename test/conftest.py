"""Graph tier: fixtures that start real node processes and a probe node over DDS.

Each test session takes a DDS domain of its own, so that two suites running on one
machine cannot hear each other, and so does each of its pytest-xdist workers (``./sail
test`` runs two): a base from the session's process id (the workers' parent), plus the
worker's number.
"""

import os

import pytest


def _domain_id() -> int:
    """The session's domain base (10, 14, ..., 206: four workers each, all below Fast
    DDS's limit of 232 on Linux), plus the xdist worker's number ("gw1" -> 1)."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    session_pid = os.getppid() if worker else os.getpid()
    base = int(os.environ.setdefault("SAIL_TEST_DOMAIN_BASE",
                                     str(10 + (session_pid % 50) * 4)))
    index = int(worker[2:]) if worker.startswith("gw") else 0
    if index > 3:
        raise pytest.UsageError("at most 4 xdist workers (-n 4): each takes a DDS domain "
                                "of the session's four")
    return base + index


os.environ["ROS_DOMAIN_ID"] = str(_domain_id())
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


LOG_TAIL_LINES = 40


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A failed graph test shows the last lines of each node's log (its ``tmp_path``'s
    ``**/logs/*.log``): the CI output is all there is of a failure on a clean machine,
    and the nodes' own words (an ERROR, a refusal, a traceback) say what the probe could
    not see."""
    outcome = yield
    report = outcome.get_result()
    tmp_path = getattr(item, "funcargs", {}).get("tmp_path")
    if not report.failed or tmp_path is None:
        return
    for log in sorted(tmp_path.glob("**/logs/*.log")):
        lines = log.read_text(errors="replace").splitlines()[-LOG_TAIL_LINES:]
        report.sections.append((f"node log {log.relative_to(tmp_path)} "
                                f"(last {len(lines)} lines)", "\n".join(lines)))
