"""``./sail bench``: throughput of the cores, as medians of several repeats.

Run as ``bench (console script of sail_bringup) [--json] [--repeats N] [--only NAME ...]``.
Without ``--json`` it prints one line per figure; with ``--json`` one JSON object whose
keys are the figures' names.

Each benchmark is a function ``(repeats) -> dict[str, float]`` registered in
:data:`BENCHMARKS` under its name; other benchmarks (e.g. the ROS graph's) add
themselves there with :func:`register`.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from typing import Callable, Dict

from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern, sector_center_for_torque_azimuth
from sail_core.registry import Registry
from sail_dynamics.core.multibody import MultibodyModel, PatternBatch

Benchmark = Callable[[int], Dict[str, float]]
BENCHMARKS = Registry("benchmark")

BATCH_SIZE = 10_000
SINGLE_STEPS_PER_REPEAT = 5_000
BATCH_STEPS_PER_REPEAT = 20


def register(name: str) -> Callable[[Benchmark], Benchmark]:
    """Decorator: add a benchmark under ``name``."""
    return BENCHMARKS.register(name)


def _median_rate(run: Callable[[], int], repeats: int) -> float:
    """Median over ``repeats`` of (work units done by ``run``) / wall time."""
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        units = run()
        rates.append(units / (time.perf_counter() - start))
    return statistics.median(rates)


def _paper_plant_and_pattern():
    params = SailParameters()
    pattern = ReflectivityPattern(sector_center_for_torque_azimuth(params.turn_axis_angle_rad),
                                  params.sector_angle_rad, params.reflectivity_low,
                                  params.reflectivity_high)
    return params, MultibodyModel(params, with_flywheel=True), pattern


@register("multibody")
def multibody_benchmark(repeats: int) -> Dict[str, float]:
    """One integration step (4 torque evaluations, 1 pattern mapping) per call: a
    single sail through ``MultibodyModel.step``, and N sails through ``step_batch``."""
    params, plant, pattern = _paper_plant_and_pattern()
    dt = params.integration_step_s
    state = [plant.initial_state()]

    def single() -> int:
        s = state[0]
        for _ in range(SINGLE_STEPS_PER_REPEAT):
            s = plant.step(s, pattern, dt).state
        state[0] = s
        return SINGLE_STEPS_PER_REPEAT

    batch_state = [plant.initial_state(batch_size=BATCH_SIZE)]
    patterns = PatternBatch.repeat(pattern, BATCH_SIZE)

    def batch() -> int:
        s = batch_state[0]
        for _ in range(BATCH_STEPS_PER_REPEAT):
            s = plant.step_batch(s, patterns, dt).state
        batch_state[0] = s
        return BATCH_STEPS_PER_REPEAT * BATCH_SIZE

    single()  # warm-up
    batch()
    return {"core_steps_per_s": _median_rate(single, repeats),
            "batch_sail_steps_per_s": _median_rate(batch, repeats),
            "batch_size": float(BATCH_SIZE),
            "panel_count": float(params.panel_count)}


@register("planner")
def planner_benchmark(repeats: int) -> Dict[str, float]:
    """Wall time of a goal's plan, which the controller makes on the goal's first state
    (its executor answers nothing meanwhile): the deadline scenario's goal (0.5 rad, 3-D
    film with flywheel, least energy within 3000 s, the sector chosen among 16), and
    the same turn with the sector given (pi, minimum time). Median seconds."""
    from sail_controller.core.goals import Goal, plan
    from sail_controller.core.reorient_action import Strategy, Target
    from sail_dynamics.core.models import make_plant

    from .closed_loop import starting_observation

    params = SailParameters()
    start = starting_observation(make_plant("multibody", params, True))
    goals = {
        "plan_auto_sector_s": Goal(Target.TURN_ANGLE, Strategy.MINIMUM_ENERGY,
                                   target_turn_angle_rad=0.5, time_allowance_s=3000.0),
        "plan_pi_sector_s": Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME,
                                 target_turn_angle_rad=0.5, sector_angle_rad=math.pi),
    }
    figures = {}
    for name, goal in goals.items():
        plan(goal, start, params, 1.0, 1e-3, 1e-5)                     # warm-up
        figures[name] = 1.0 / _median_rate(
            lambda goal=goal: plan(goal, start, params, 1.0, 1e-3, 1e-5) and 1, repeats)
    return figures


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Throughput of the sail cores.")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeats", type=int, default=7, help="repeats per figure (median)")
    parser.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS),
                        help="run only these benchmarks")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats = {args.repeats}: must be at least 1")
    results: Dict[str, float] = {}
    for name in args.only or BENCHMARKS:
        results.update(BENCHMARKS[name](args.repeats))
    if args.json:
        print(json.dumps(results))
    else:
        for key, value in results.items():
            shown = f"{value:16,.0f}" if abs(value) >= 1000.0 else f"{value:16.4g}"
            print(f"{key:28s} {shown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
