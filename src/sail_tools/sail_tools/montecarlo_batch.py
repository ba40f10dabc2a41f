"""A Monte Carlo campaign's cases flown together on the batch core: the 3-D model's
dispersed sails stepped as one batch (:class:`sail_dynamics.core.multibody_batch.DispersedBatch`)
and the closed-loop law deciding for all of them at once
(``ClosedLoopTurn.decide_batch``, which keeps each case's torque estimate between
periods: one law object per group of cases, called with the same cases every period).

It flies what :func:`.campaign.run_case` flies, case by case: the same dispersions
(:func:`.campaign.dispersed_case`), the same gyro bias and noise (each case's own
generator, drawn in the same order), the same command latency, the plan made on each
case's first sensed observation, the energy of eq (21) over each case's switched
area; only the law's numbers are computed on arrays (row sums where one case uses BLAS
dots, equal to round-off). ``src/sail_tools/test/test_montecarlo.py`` compares the two.
Cases whose law is not the closed loop, and the paper's models, are flown one by one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sail_controller.core.goals import Goal, plan
from sail_controller.core.laws import ClosedLoopTurn
from sail_core import attitude
from sail_core.params import SailParameters
from sail_dynamics.core.multibody import MultibodyModel, PatternBatch
from sail_dynamics.core.multibody_batch import DispersedBatch

from .campaign import (
    MAX_LATENCY_PERIODS,
    RATE_NOISE_SIGMA_RAD_S,
    Campaign,
    case_row,
    case_sail,
    dispersed_case,
    run_case,
)
from .closed_loop import Flown, starting_observation

NOISE_BLOCK_PERIODS = 256
"""Each case's gyro noise is drawn this many periods at a time: one generator call per
case per block, the same numbers as one call per period (numpy's generators fill in
order)."""


class _Noise:
    """The gyro noise of N cases, each from its own generator, period by period."""

    def __init__(self, seeds):
        self._generators = [np.random.default_rng(s) for s in seeds]
        self._block = None
        self._next = NOISE_BLOCK_PERIODS

    def draw(self) -> np.ndarray:
        """The next period's noise on N's x and y rates, (N, 2), rad/s."""
        if self._next == NOISE_BLOCK_PERIODS:
            self._block = np.stack([g.normal(0.0, RATE_NOISE_SIGMA_RAD_S,
                                             (NOISE_BLOCK_PERIODS, 2))
                                    for g in self._generators], axis=1)
            self._next = 0
        self._next += 1
        return self._block[self._next - 1]


def run_batch(campaign: Campaign, indices) -> list:
    """Fly the cases ``indices`` of ``campaign``: rows of :data:`.campaign.COLUMNS`, in
    the order of ``indices``."""
    indices = list(indices)
    if campaign.model != "multibody" or not indices:
        return [run_case(campaign, i) for i in indices]
    nominal = SailParameters.from_mapping(campaign.parameters)
    goal = Goal(**campaign.goal)
    period_s = campaign.control_period_s
    cases = [dispersed_case(campaign, i) for i in indices]
    models = [MultibodyModel(case_sail(d, nominal), with_flywheel=campaign.with_flywheel)
              for d in cases]
    batch = DispersedBatch(models)
    states = batch.initial_state()
    bias = np.array([d["rate_bias_rad_s"] for d in cases])
    noise = _Noise([d["noise_seed"] for d in cases])
    sun = batch.sun_direction_inertial

    # The first period: each case's plan on what it sees, as fly_goal makes it.
    seen_w = _seen_rates(batch, states, bias, noise.draw())
    laws, sectors = [], []
    for i, model in enumerate(models):
        obs = _with_rates(starting_observation(model), seen_w[i])   # column i's start
        chosen = plan(goal, obs, nominal, period_s, campaign.arrive_tol_rad,
                      campaign.rate_tol_rad_s)
        laws.append(chosen.law)
        sectors.append(chosen.sector_angle_rad)
    flown_alone = [k for k, law in enumerate(laws) if not isinstance(law, ClosedLoopTurn)]
    groups = _groups(laws)
    sector_width = np.array(sectors)

    n = len(indices)
    latency = np.array([d["latency_periods"] for d in cases])
    history = np.zeros((MAX_LATENCY_PERIODS + 1, 2, n))      # (center, uniform) decided
    history[:, 1, :] = 1.0
    done = np.zeros(n, bool)
    done[flown_alone] = True
    results: dict = {}
    energy = np.zeros(n)
    t, k = 0.0, 0
    while not done.all():
        rotation = batch.rotation(states)
        if k > 0:
            seen_w = _seen_rates(batch, states, bias, noise.draw())
        h = batch.spin_momentum_n_m_s(states)
        center, uniform = np.zeros(n), np.ones(n, bool)
        finished = np.zeros(n, bool)
        for law, members in groups:
            d = law.decide_batch(rotation[members], seen_w[members], h[members], sun, t)
            center[members], uniform[members] = d.center_azimuth_rad, d.uniform
            finished[members] = d.done
        ending = ~done & (finished | (t >= campaign.max_turn_s))
        if ending.any():
            axis = rotation[:, :, 2]
            truth_rate = np.linalg.norm(np.einsum(
                "nij,nj->ni", rotation, batch.omega_despun_rad_s(states)), axis=1)
            for j in np.flatnonzero(ending):
                error = attitude.angle_between(axis[j], laws[j].target_axis_inertial)
                results[j] = Flown(bool(finished[j]), t, float(energy[j]), float(error),
                                   float(truth_rate[j]), sectors[j])
            done |= ending
            if done.all():
                break
        slot = k % (MAX_LATENCY_PERIODS + 1)
        history[slot, 0], history[slot, 1] = center, uniform
        # The command in force: the one decided latency periods ago (the safe film before).
        applied = history[(k - latency) % (MAX_LATENCY_PERIODS + 1), :, np.arange(n)]
        held_safe = (k - latency < 0) | (applied[:, 1] > 0.0)
        patterns = PatternBatch(np.where(held_safe, 0.0, applied[:, 0]),
                                np.where(held_safe, 0.0, sector_width),
                                np.where(held_safe, batch.reflectivity_high,
                                         batch.reflectivity_low),
                                batch.reflectivity_high.copy())
        states, area_m2 = batch.step(states, patterns, period_s)
        energy = np.where(done, energy, energy + nominal.switching_power_w_m2 * area_m2
                          * period_s)
        t = round((t + period_s) * 1e9) * 1e-9
        k += 1
    rows = []
    for j, (index, d) in enumerate(zip(indices, cases)):
        rows.append(run_case(campaign, index) if j in flown_alone
                    else case_row(campaign, index, d, results[j]))
    return rows


def _seen_rates(batch, states, bias, noise) -> np.ndarray:
    """The rates of N the controllers see, (N, 3): the truth plus bias and noise on x, y."""
    w = batch.omega_despun_rad_s(states)
    w[:, :2] += bias
    w[:, :2] += noise
    return w


def _with_rates(obs, rates):
    return dataclasses.replace(obs, omega_despun_rad_s=np.array(rates, float))


def _law_key(law: ClosedLoopTurn) -> tuple:
    return (tuple(law.target_axis_inertial), law.sector_angle_rad, law.control_period_s,
            law.arrive_tol_rad, law.rate_tol_rad_s, law.cruise_rate_rad_s,
            law.inertia_kg_m2, law.torque_n_m, law.exponent, law.braking_gain_rad_s2,
            None if law.cruise_table is None else law.cruise_table[1].tobytes())


def _groups(laws) -> list:
    """``[(law, indices)]``: the cases whose closed-loop laws have the same numbers, so
    that one :meth:`~ClosedLoopTurn.decide_batch` serves them."""
    found: dict = {}
    for k, law in enumerate(laws):
        if isinstance(law, ClosedLoopTurn):
            found.setdefault(_law_key(law), (law, []))[1].append(k)
    return [(law, np.array(members)) for law, members in found.values()]

