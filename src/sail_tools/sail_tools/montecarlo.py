"""Monte Carlo campaigns: a closed-loop goal flown on dispersed sails, on local processes
or on a Dask distributed cluster.

Each case is the goal's law flown by :func:`.closed_loop.fly_goal` on a plant whose
sail is not the controller's model (the 3-D model's cases of one process are flown
together on the batch core, :mod:`.montecarlo_batch`, to the same periods and books):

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
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .campaign import (  # noqa: F401  (the campaign's terms, re-exported)
    COLUMNS,
    INERTIA_SPREAD,
    MAX_LATENCY_PERIODS,
    MIN_REFLECTIVITY_GAP,
    RATE_BIAS_SIGMA_RAD_S,
    RATE_NOISE_SIGMA_RAD_S,
    REFLECTIVITY_SPREAD,
    SUCCESS_SLACK,
    Campaign,
    case_row,
    case_sail,
    check_goal,
    dispersed_case,
    run_case,
)


def _run_cases(campaign: Campaign, indices) -> list:
    """The rows of cases ``indices``: together on the batch core for the 3-D model
    (:func:`.montecarlo_batch.run_batch`, the flight of :func:`run_case`), one by one
    for the paper's."""
    # Imported here: the batch core's numba is for the cases, not for a command line
    # that refuses its arguments (test_cli_red_team runs it some fifty times).
    from .montecarlo_batch import run_batch
    return run_batch(campaign, indices)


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
    """Success rate, the cases the law did not finish (stopped at the campaign's
    ``max_turn_s``), and percentiles (5, 50, 95, 99) of time, energy and final error."""
    out = {"cases": len(rows), "success_rate": float(np.mean([r["success"] for r in rows]))
           if rows else math.nan, "not_done": sum(not r["done"] for r in rows)}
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
