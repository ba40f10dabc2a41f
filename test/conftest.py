"""Graph tier: fixtures that start real node processes and a probe node over DDS.

Each graph test takes a DDS domain that no test process on this machine holds (the
session, or each of its pytest-xdist workers: ``./sail test`` runs four), so that two
suites running at once (two CI jobs on one runner, or two checkouts) cannot hear each
other, and a test does not meet the nodes an earlier one killed (:data:`RECENT_KEPT`). A
domain is held by an exclusive ``flock`` on its file in ``$TMPDIR/sail-test-domains``,
which the kernel releases when the process ends, however it ends. The domains were once
a base from the session's process id (``pid % 50``): two suites of that machine met on
one domain, and a graph of each heard the other's (a controller of 2 s periods beside a
plant of 0.5 s: "the forgery did not land during the turn").
"""

import collections
import fcntl
import os
import tempfile

import pytest

DOMAINS = range(10, 230)
"""The domains tests take (Fast DDS's limit on Linux is 232; 0-9 left to users)."""
RECENT_KEPT = 4
"""Domains a test process goes on holding after its tests have left them. A node a test
killed (kill -9) stays in its domain's graph until its participant lease runs out (3 s
with the project's Fast DDS profile), and a test after it on that domain met it: a goal
request that reached the dead controller alone ("timed out waiting for the goal to be
accepted", fresh-clone CIs on work37, work39, work42 and the project's CI on 294dc9a).
So each graph test takes a domain of its own, none of this process's last RECENT_KEPT,
and no other process can take one of those meanwhile."""
_held = collections.deque()      # (domain, its lock file kept open), oldest first


def _take_domain(start: int) -> int:
    """The first domain of :data:`DOMAINS` from index ``start`` on (circularly) that no
    test process holds, this one included; held from now on, the oldest held beyond
    :data:`RECENT_KEPT` + 1 let go."""
    lock_dir = os.path.join(tempfile.gettempdir(), "sail-test-domains")
    os.makedirs(lock_dir, exist_ok=True)
    for k in range(len(DOMAINS)):
        domain = DOMAINS[(start + k) % len(DOMAINS)]
        f = open(os.path.join(lock_dir, f"{domain}.lock"), "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)   # this process's own locks too
        except OSError:
            f.close()
            continue
        _held.append((domain, f))
        while len(_held) > RECENT_KEPT + 1:
            _held.popleft()[1].close()
        return domain
    raise pytest.UsageError(f"every DDS domain of {DOMAINS} is held by a test process "
                            f"({lock_dir})")


# From one that depends on the process id, so that processes started together seldom
# try the same domains first.
os.environ["ROS_DOMAIN_ID"] = str(_take_domain(os.getpid() % len(DOMAINS)))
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


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    """A graph test's own domain (:data:`RECENT_KEPT`), taken before any of its fixtures
    (a module's too) starts a node; the nodes and contexts started after inherit it."""
    if item.get_closest_marker("graph") is not None:
        now = DOMAINS.index(int(os.environ["ROS_DOMAIN_ID"]))
        os.environ["ROS_DOMAIN_ID"] = str(_take_domain(now + 1))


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
