"""Graph tier: fixtures that start real node processes and a probe node over DDS.

Each test process (the session, or each of its pytest-xdist workers: ``./sail test``
runs two) takes a DDS domain no other test process on this machine holds, so that two
suites running at once (two CI jobs on one runner, or two checkouts) cannot hear each
other: a domain is held by an exclusive ``flock`` on its file in
``$TMPDIR/sail-test-domains``, which the kernel releases when the process ends, however
it ends. The domains were once a base from the session's process id (``pid % 50``):
two suites of that machine met on one domain, and a graph of each heard the other's
(a controller of 2 s periods beside a plant of 0.5 s: "the forgery did not land during
the turn").
"""

import fcntl
import os
import tempfile

import pytest

DOMAINS = range(10, 230)
"""The domains tests take (Fast DDS's limit on Linux is 232; 0-9 left to users)."""
_held = []                       # the lock file of this process's domain, kept open


def _domain_id() -> int:
    """The first domain of :data:`DOMAINS`, from one that depends on the process id (so
    that processes started together seldom try the same ones first), that no other test
    process holds."""
    lock_dir = os.path.join(tempfile.gettempdir(), "sail-test-domains")
    os.makedirs(lock_dir, exist_ok=True)
    start = os.getpid() % len(DOMAINS)
    for k in range(len(DOMAINS)):
        domain = DOMAINS[(start + k) % len(DOMAINS)]
        f = open(os.path.join(lock_dir, f"{domain}.lock"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held.append(f)
        return domain
    raise pytest.UsageError(f"every DDS domain of {DOMAINS} is held by another test "
                            f"process ({lock_dir})")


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
