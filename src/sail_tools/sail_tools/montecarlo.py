"""Monte Carlo campaigns: a closed-loop goal flown on dispersed sails, on local processes
or on a Dask distributed cluster.

Each case is the goal's law flown by :func:`.closed_loop.fly_goal` on a plant whose
sail is not the controller's model:

- the plant's inertias scaled by uniform factors in ``1 +- INERTIA_SPREAD``: one
  factor for hub + film (``inertia_spin_kg_m2`` and ``inertia_transverse_kg_m2``
  together: a flat film sits at the limit I_spin = 2 I_transverse of a rigid body,
  which independent factors would break), one for the whole sail
  (``sail_inertia_kg_m2``);
- its reflectivities (``reflectivity_high``, ``reflectivity_low``) moved by uniform
  offsets in ``+- REFLECTIVITY_SPREAD`` (the low level kept below the high);
- the controller's rates seen through a gyro with a constant bias (normal,
  ``RATE_BIAS_SIGMA_RAD_S`` per axis) and white noise (normal,
  ``RATE_NOISE_SIGMA_RAD_S`` per axis and period) on N's x and y rates;
- every command delayed by 1 to ``MAX_LATENCY_PERIODS`` control periods (uniform).

The controller keeps the nominal sail (the scenario's parameters). A case's random
numbers come from ``numpy.random.default_rng((seed, index))`` only, so a campaign
repeats exactly for one seed, whichever worker runs which case, locally or on Dask.

A case succeeds when the law finished within the goal's time allowance (if any) with
the true final error within ``arrive_tol_rad`` and the true rate within
``rate_tol_rad_s`` (the campaign's tolerances, the controller's by default).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from sail_controller.core.goals import Goal, plan
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.models import make_plant

from .closed_loop import fly_goal

INERTIA_SPREAD = 0.10
REFLECTIVITY_SPREAD = 0.05
RATE_BIAS_SIGMA_RAD_S = 1e-7
RATE_NOISE_SIGMA_RAD_S = 1e-7
MAX_LATENCY_PERIODS = 3
MIN_REFLECTIVITY_GAP = 0.05
"""A dispersed low reflectivity stays at least this below the high one."""
SUCCESS_SLACK = 2.0
"""A case succeeds within this many times the campaign's tolerances: the law decides on
what it sees (bias, noise, a stale command), the truth ends within this much of it."""
COLUMNS = ("case", "done", "success", "time_s", "energy_j", "final_error_rad",
           "final_rate_rad_s", "sector_angle_rad", "latency_periods",
           "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2",
           "reflectivity_high", "reflectivity_low")


@dataclass(frozen=True)
class Campaign:
    """What every case flies: the scenario's plant model, sail, goal and controller."""

    model: str
    with_flywheel: bool
    goal: dict
    control_period_s: float
    parameters: dict = field(default_factory=dict)
    arrive_tol_rad: float = 1e-3
    rate_tol_rad_s: float = 1e-5
    seed: int = 0


def dispersed_case(campaign: Campaign, index: int) -> dict:
    """The dispersions of case ``index`` (plain numbers, from (seed, index) only)."""
    rng = np.random.default_rng((campaign.seed, index))
    nominal = SailParameters.from_mapping(campaign.parameters)
    scale = 1.0 + rng.uniform(-INERTIA_SPREAD, INERTIA_SPREAD, 2)
    high = min(nominal.reflectivity_high + rng.uniform(-REFLECTIVITY_SPREAD,
                                                       REFLECTIVITY_SPREAD), 1.0)
    low = min(max(nominal.reflectivity_low + rng.uniform(-REFLECTIVITY_SPREAD,
                                                         REFLECTIVITY_SPREAD), 0.0),
              high - MIN_REFLECTIVITY_GAP)
    return {"inertia_spin_kg_m2": nominal.inertia_spin_kg_m2 * scale[0],
            "inertia_transverse_kg_m2": nominal.inertia_transverse_kg_m2 * scale[0],
            "sail_inertia_kg_m2": nominal.sail_inertia_kg_m2 * scale[1],
            "reflectivity_high": high, "reflectivity_low": low,
            "latency_periods": int(rng.integers(1, MAX_LATENCY_PERIODS + 1)),
            "rate_bias_rad_s": rng.normal(0.0, RATE_BIAS_SIGMA_RAD_S, 2).tolist(),
            "noise_seed": int(rng.integers(2 ** 63))}


class _DispersedPlant:
    """A plant whose film's two levels are not the controller's: a commanded level of
    the nominal sail (its high or low reflectivity) is the plant's own level of that
    state (the film is switched or not; what it reflects then is the plant's)."""

    def __init__(self, plant, nominal: SailParameters):
        self._plant, self.params = plant, plant.params
        self.name, self.has_flywheel = plant.name, plant.has_flywheel
        self._levels = {nominal.reflectivity_high: plant.params.reflectivity_high,
                        nominal.reflectivity_low: plant.params.reflectivity_low}

    def initial_state(self):
        return self._plant.initial_state()

    def observe(self, state, time_s, film_now):
        return self._plant.observe(state, time_s, film_now)

    def film_shape(self, state, pattern):
        return self._plant.film_shape(state, self._own(pattern))

    def step(self, state, pattern, dt_s):
        return self._plant.step(state, self._own(pattern), dt_s)

    def _own(self, pattern):
        return dataclasses.replace(
            pattern,
            reflectivity_inside=self._levels.get(pattern.reflectivity_inside,
                                                 pattern.reflectivity_inside),
            reflectivity_outside=self._levels.get(pattern.reflectivity_outside,
                                                  pattern.reflectivity_outside))


def check_goal(campaign: Campaign) -> None:
    """Plan the campaign's goal on the nominal sail at its initial state, as the first
    period of every case does: a goal no case could fly (INVALID_GOAL, INFEASIBLE)
    raises :class:`~sail_controller.core.reorient_action.GoalError` before any starts."""
    nominal = SailParameters.from_mapping(campaign.parameters)
    plant = make_plant(campaign.model, nominal, campaign.with_flywheel)
    state = plant.initial_state()
    safe = ReflectivityPattern.uniform(nominal.reflectivity_high)
    plan(Goal(**campaign.goal), plant.observe(state, 0.0, plant.film_shape(state, safe)[1]),
         nominal, campaign.control_period_s, campaign.arrive_tol_rad, campaign.rate_tol_rad_s)


def run_case(campaign: Campaign, index: int) -> dict:
    """Fly case ``index``: one row of :data:`COLUMNS`."""
    d = dispersed_case(campaign, index)
    nominal = SailParameters.from_mapping(campaign.parameters)
    sail = SailParameters.from_mapping({k: d[k] for k in (
        "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2",
        "reflectivity_high", "reflectivity_low")}, base=nominal)
    plant = _DispersedPlant(make_plant(campaign.model, sail, campaign.with_flywheel), nominal)
    noise = np.random.default_rng(d["noise_seed"])
    bias = np.array(d["rate_bias_rad_s"] + [0.0])

    def sense(obs):
        rate = np.asarray(obs.omega_despun_rad_s, float) + bias
        rate[:2] += noise.normal(0.0, RATE_NOISE_SIGMA_RAD_S, 2)
        return dataclasses.replace(obs, omega_despun_rad_s=rate)

    goal = Goal(**campaign.goal)
    flown = fly_goal(plant, goal, campaign.control_period_s, campaign.arrive_tol_rad,
                     campaign.rate_tol_rad_s, controller_params=nominal,
                     latency_periods=d["latency_periods"], sense=sense)
    in_time = goal.time_allowance_s <= 0.0 or flown.time_s <= goal.time_allowance_s
    success = (flown.done and in_time
               and flown.final_error_rad <= SUCCESS_SLACK * campaign.arrive_tol_rad
               and flown.final_rate_rad_s <= SUCCESS_SLACK * campaign.rate_tol_rad_s)
    return {"case": index, "done": flown.done, "success": bool(success),
            "time_s": flown.time_s, "energy_j": flown.energy_j,
            "final_error_rad": flown.final_error_rad,
            "final_rate_rad_s": flown.final_rate_rad_s,
            "sector_angle_rad": flown.sector_angle_rad,
            **{k: d[k] for k in COLUMNS if k in d}}


def _run_cases(campaign: Campaign, indices) -> list:
    return [run_case(campaign, i) for i in indices]


def _chunks(cases: int, size: int) -> list:
    return [range(a, min(a + size, cases)) for a in range(0, cases, size)]


def run_local(campaign: Campaign, cases: int, workers: "int | None" = None) -> list:
    """All cases on local processes (``workers``, default all cores); rows by case."""
    workers = workers or os.cpu_count() or 1
    chunks = _chunks(cases, max(1, math.ceil(cases / (4 * workers))))
    if workers == 1 or len(chunks) == 1:
        return _run_cases(campaign, range(cases))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        parts = pool.map(_run_cases, [campaign] * len(chunks), chunks)
        return [row for part in parts for row in part]


def run_dask(campaign: Campaign, cases: int, scheduler) -> list:
    """All cases on a Dask distributed cluster: ``scheduler`` is its address
    (``tcp://host:8786``) or a ``distributed.Client``; rows by case."""
    from distributed import Client

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        chunks = _chunks(cases, max(1, math.ceil(cases / (4 * workers))))
        futures = client.map(_run_cases, [campaign] * len(chunks), chunks, pure=False)
        return [row for part in client.gather(futures) for row in part]
    finally:
        if client is not scheduler:
            client.close()


def summary(rows: list) -> dict:
    """Success rate and percentiles (5, 50, 95, 99) of time, energy and final error."""
    out = {"cases": len(rows), "success_rate": float(np.mean([r["success"] for r in rows]))
           if rows else math.nan}
    for key in ("time_s", "energy_j", "final_error_rad", "final_rate_rad_s"):
        values = np.array([r[key] for r in rows], float)
        out[key] = {f"p{q}": float(np.percentile(values, q)) for q in (5, 50, 95, 99)} \
            if rows else {}
    return out


def write(rows: list, directory, title: str) -> dict:
    """``cases.csv``, ``summary.json`` and the plots (histograms of time and energy,
    time against energy) in ``directory``; returns the paths."""
    os.makedirs(directory, exist_ok=True)
    paths = {"table": os.path.join(directory, "cases.csv"),
             "summary": os.path.join(directory, "summary.json"),
             "plots": os.path.join(directory, "campaign.png")}
    with open(paths["table"], "w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        writer.writeheader()
        writer.writerows({k: r[k] for k in COLUMNS} for r in rows)
    with open(paths["summary"], "w") as f:
        json.dump(summary(rows), f, indent=1)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.8))
    times = np.array([r["time_s"] for r in rows])
    energies = np.array([r["energy_j"] for r in rows]) / 1e6
    ok = np.array([r["success"] for r in rows], bool)
    ax[0].hist(times, bins=30)
    ax[0].set_xlabel("turn time, s")
    ax[1].hist(energies, bins=30)
    ax[1].set_xlabel("switching energy, MJ")
    ax[2].scatter(times[ok], energies[ok], s=4, label="success")
    ax[2].scatter(times[~ok], energies[~ok], s=8, c="r", label="failure")
    ax[2].set_xlabel("turn time, s")
    ax[2].set_ylabel("switching energy, MJ")
    ax[2].legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(paths["plots"], dpi=110)
    plt.close(fig)
    return paths
