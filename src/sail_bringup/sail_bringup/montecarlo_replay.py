"""Cases of a Monte Carlo campaign flown again through the real node graph: the check that
the campaign's law is the flight law (``./sail montecarlo SCENARIO --replay K``).

Each case replayed is the campaign's case as the graph can fly it
(:func:`sail_tools.campaign.graph_dispersions`: the dispersed inertias, film levels and
command latency, given to the plant in its scenario section,
:func:`sail_tools.campaign.graph_plant`, while the controller keeps the model's sail,
``model_source: parameters``; not the rate bias and noise), flown twice: by a fresh
graph (plant, controller and power monitor processes over DDS, lockstep) and by the
campaign's ROS-free loop
(:func:`sail_tools.campaign.run_case`). The graph's controller decides every period
(``max_schedule_s`` 0), as the batch core does: its schedules, the default, hold a
closed-loop decision for as long as the law predicts it stands, which moves a turn's
end by up to a period (src/sail_tools/test/test_closed_loop_horizon.py). They agree
when the turn ends in the same period and the energies differ by at most
:data:`ENERGY_REL` (the power monitor's
compensated sum against the loop's plain one: ``test/test_graph_turns.py``'s bound).
The loop flies each case as the batch core does (``src/sail_tools/test/test_montecarlo.py``), so a
case that agrees ties the batch to the graph.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path

from sail_controller.core.model import MODEL_PARAMETER_NAMES
from sail_tools.campaign import (
    GRAPH_SAIL,
    Campaign,
    dispersed_case,
    graph_dispersions,
    graph_plant,
    run_case,
)

from .run_scenario import Progress, run
from .scenario import Scenario, scenario_from_mapping

ENERGY_REL = 1e-9
"""Largest relative difference of a replayed case's energy, graph against loop."""
COLUMNS = ("case", "agrees", "graph_error", "graph_time_s", "loop_time_s", "graph_energy_j",
           "loop_energy_j", "energy_rel", "graph_final_error_rad", "loop_final_error_rad",
           *GRAPH_SAIL, "latency_periods")


def sample(cases: int, replays: int) -> list:
    """``replays`` case indices spread evenly over ``range(cases)``, first and last
    included."""
    if replays <= 1:
        return [0][:replays]
    return sorted({round(i * (cases - 1) / (replays - 1)) for i in range(replays)})


def case_scenario(scenario: Scenario, campaign: Campaign, index: int, d: dict) -> Scenario:
    """``scenario`` with case ``index``'s sail (dispersions ``d``) in the plant only; the
    controller's model is the campaign's nominal sail."""
    return scenario_from_mapping({
        "name": f"{scenario.name}-case{index}", "model": campaign.model,
        "with_flywheel": campaign.with_flywheel, "mode": "lockstep",
        "control_period_s": campaign.control_period_s,
        "parameters": dict(campaign.parameters), "goal": dict(scenario.goal),
        "plant": {**scenario.plant, **graph_plant(d)},
        "controller": {**{k: v for k, v in campaign.parameters.items()
                          if k in MODEL_PARAMETER_NAMES},
                       **scenario.controller, "model_source": "parameters",
                       "max_schedule_s": 0.0},
        "power_monitor": dict(scenario.power_monitor),
        "max_wall_time_s": scenario.max_wall_time_s}, where=f"case {index}")


def replay_case(scenario: Scenario, campaign: Campaign, index: int, run_dir: Path) -> dict:
    """Case ``index`` through a fresh graph and through the loop: one row of
    :data:`COLUMNS`."""
    d = graph_dispersions(dispersed_case(campaign, index))
    graph = run(case_scenario(scenario, campaign, index, d), run_dir / f"case{index}",
                Progress(enabled=False))
    loop = run_case(campaign, index, d)
    rel = abs(graph["energy_j"] - loop["energy_j"]) / max(abs(loop["energy_j"]), 1e-300)
    # The same period: the loop sums its periods in float (494.00000000000006 s), the
    # graph counts nanoseconds (494.0 s).
    period_s = campaign.control_period_s
    agrees = (graph["error"] == "NONE" and bool(loop["done"]) and rel <= ENERGY_REL
              and round(graph["turn_time_s"] / period_s) == round(loop["time_s"] / period_s))
    return {"case": index, "agrees": agrees, "graph_error": graph["error"],
            "graph_time_s": graph["turn_time_s"], "loop_time_s": loop["time_s"],
            "graph_energy_j": graph["energy_j"], "loop_energy_j": loop["energy_j"],
            "energy_rel": rel if math.isfinite(rel) else math.inf,
            "graph_final_error_rad": graph["final_error_rad"],
            "loop_final_error_rad": loop["final_error_rad"],
            **{k: float(d[k]) for k in GRAPH_SAIL}, "latency_periods": d["latency_periods"]}


def replay(scenario: Scenario, campaign: Campaign, indices, directory) -> dict:
    """Replay the cases ``indices``; write ``replay.csv`` in ``directory``; return the
    summary (``cases``, ``agree``, ``max_energy_rel``, ``table``)."""
    directory = Path(directory)
    rows = [replay_case(scenario, campaign, i, directory / "replay") for i in indices]
    table = os.path.join(directory, "replay.csv")
    with open(table, "w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return {"cases": [r["case"] for r in rows], "agree": sum(r["agrees"] for r in rows),
            "max_energy_rel": max((r["energy_rel"] for r in rows), default=0.0),
            "disagree": [r for r in rows if not r["agrees"]], "table": table}
