"""Helpers for graph tests (importable: test/ is on the pytest pythonpath)."""

import time


def spin_until(node, predicate, timeout_s=10.0):
    """Spin ``node``'s executor until ``predicate()`` is true; return whether it became so."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        node.executor_for_test.spin_once(timeout_sec=0.05)
    return predicate()



def assert_every_status_ok(summary):
    """Issue 11, "Done when": after a scenario's goals every node's /diagnostics status is
    OK (the runner collects one heard after the goals ended from each node)."""
    statuses = summary["diagnostics"]
    assert statuses, "no /diagnostics heard"
    bad = {name: s for name, s in statuses.items() if s["level"] != "OK"}
    assert not bad, bad
