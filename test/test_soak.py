"""Graph tier, issue 15: memory stays flat over a long turn under hostile traffic (the
short soak: 1e4 control periods, about a minute of CPU over the three nodes).

``sail_bringup.soak`` stretches the closed-loop turn over 1e4 periods while a plain
rclpy flooder process sends refused hostile messages (huge names and arrays, bad values,
a forged writer of applied reports), one every 10 of the plant's states (1000 in all,
whatever the machine's load), and samples each node's VmRSS. After the warm-up
(the first MAX_HISTORY_DEPTH = 5000 periods, in which the plant's books writer fills its
history for late readers: ~2 kB a period, ~10 MB) no node may grow more than
:data:`GROWTH_BOUND_KB`.

Why that bound: it is below what one leak would cost over the 5000 measured periods, a
kept hostile description (1e5 names: ~7 MB as Python objects) or one applied report kept
a period (~2 kB each, the plant's own figure: ~10 MB), and above what was measured
(plant +4 kB, controller +0.7 MB, monitor +1.3 MB: the controller's RSS swings by
~0.9 MB as each huge message is built and freed).

The monitor grew +51 MB here after the books rules (issue15-books), from one line: its
refusal of a sail_description kept the exception in a second name, so each refused
1e5-name description stayed in a reference cycle (the exception's traceback holds the
frame that holds it) until one of the collector's rare full passes; +1.3 MB once fixed
(``python -m sail_bringup.soak --periods 10000 --samples 40``: 102.2 -> 103.5 MB). In a
loaded fresh-clone CI the monitor's keep-all reader lags more and held +4.46 MB at the
end: the bound is 6 MB, still below one kept description (~7 MB) or one kept report a
period (~10 MB).
"""

import pytest

from sail_bringup import soak
from sail_msgs.action import Reorient

PERIODS = 10_000
GROWTH_BOUND_KB = 6144


@pytest.mark.slow
def test_memory_stays_flat_over_a_long_turn_under_hostile_traffic(tmp_path):
    report = soak.soak(PERIODS, samples=40, run_dir=tmp_path, log=lambda line: None)
    assert [g["error_code"] for g in report["goals"]] == [Reorient.Result.NONE], \
        report["goals"]
    assert report["samples"][-1]["periods"] >= PERIODS
    for name, f in report["nodes"].items():
        assert f["warmup_periods"] == 5000
        assert f["growth_after_warmup_kb"] < GROWTH_BOUND_KB, (name, f)


def test_a_turn_that_ended_before_the_warm_up_has_no_figures_and_says_why():
    """A burner round: the soak's goal failed at 190 s (its domain shared with another
    graph), no sample came after the 5000-period warm-up, and ``figures`` raised
    ZeroDivisionError, hiding the goal's own error from the test. It now gives no growth
    figure and says where the turn ended."""
    rows = [{"periods": p, "wall_s": 0.1 * k, **{n: 1000 + k for n in soak.NODES}}
            for k, p in enumerate((0, 500, 1900))]
    for f in soak.figures(rows, PERIODS).values():
        assert f["growth_after_warmup_kb"] is None and f["slope_kb_per_1e4_periods"] is None
        assert f["no_sample_after_warmup"] == "the turn ended at 1900 periods"
        assert f["warmup_periods"] == 5000
