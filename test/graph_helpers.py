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

