"""``./sail bench``: the core benchmarks (:mod:`sail_tools.core_bench`) plus the graph's.

Adds to :data:`sail_tools.core_bench.BENCHMARKS`:

- ``graph_rtf``: simulated seconds per wall second of the Table 1 pi turn
  (scenarios/table1_pi.yaml: paper model, 10 Hz lockstep) through the three node
  processes, the recorder and the markers node (the run's ``record``: the recording is
  written to a temporary directory), from sending the goal to its result; median of
  the repeats. The controller commands schedules (its ``max_schedule_s``).
- ``graph_rtf_every_period``: the same turn with a rendezvous every period (the
  controller's ``max_schedule_s`` 0).
- ``graph_rtf_demo``: the closed-loop flywheel demo (scenarios/closed_loop_flywheel.yaml:
  the 3-D model, 1 s periods; its law decides every period), recorded too, as
  ``./sail demo`` runs it; ``graph_rtf_demo_unrecorded`` the same without the recorder
  and the markers node (``./sail run closed_loop_flywheel --no-record``).

Each graph figure comes with its ``_min`` and ``_max`` over the repeats.
- ``realtime_pacing_error``: the plant alone in realtime mode at speed 1 for
  ``PACING_WALL_S``: |simulated time elapsed / wall time elapsed - 1|, from /clock as a
  subscriber receives it; median of the repeats.

Graph runs are slow, so they take ``ceil(repeats / 3)`` repeats.
"""

from __future__ import annotations

import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from rosgraph_msgs.msg import Clock

from sail_tools import core_bench

from .launch import Graph, NodeSpec
from .paths import scenarios_dir
from .run_scenario import Progress, run
from .scenario import load_scenario

PACING_WALL_S = 10.0


def _graph_repeats(repeats: int) -> int:
    return max(1, math.ceil(repeats / 3))


GRAPH_RUNS = (("graph_rtf", "table1_pi", {}, True),
              ("graph_rtf_every_period", "table1_pi", {"max_schedule_s": 0.0}, True),
              ("graph_rtf_demo", "closed_loop_flywheel", {}, True),
              ("graph_rtf_demo_unrecorded", "closed_loop_flywheel", {}, False))
"""Each graph figure: its name, scenario, controller parameters over the scenario's, and
whether the run is recorded."""


@core_bench.register("graph")
def graph_benchmark(repeats: int) -> dict:
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario, controller, record in GRAPH_RUNS:
            sc = load_scenario(scenarios_dir() / f"{scenario}.yaml")
            sc.controller = {**sc.controller, **controller}
            rtf = []
            for i in range(_graph_repeats(repeats)):
                summary = run(sc, Path(tmp) / f"{name}{i}", Progress(enabled=False),
                              record=record)
                if summary["error"] != "NONE":
                    raise RuntimeError(f"{name} run failed: {summary['error_msg']}")
                rtf.append(summary["real_time_factor"])
            figures.update({name: statistics.median(rtf), f"{name}_min": min(rtf),
                            f"{name}_max": max(rtf)})
    pacing = [_pacing_error() for _ in range(_graph_repeats(repeats))]
    return {**figures, "realtime_pacing_error": statistics.median(pacing)}


def _pacing_error() -> float:
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_pacing", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stamps = []
    node.create_subscription(
        Clock, "/clock",
        lambda m: stamps.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), 100)
    spec = NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={"mode": "realtime", "speed_factor": 1.0,
                                "control_period_s": 0.1})
    try:
        with Graph([spec]) as graph:
            graph.wait_until_up(30.0, probe_node=node)
            end = time.monotonic() + PACING_WALL_S
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    if len(stamps) < 10:
        raise RuntimeError("pacing benchmark: too few /clock messages")
    (w0, s0), (w1, s1) = stamps[1], stamps[-1]
    return abs((s1 - s0) / (w1 - w0) - 1.0)


def main(argv=None) -> int:
    return core_bench.main(argv)


if __name__ == "__main__":
    sys.exit(main())
