"""One case of a Monte Carlo campaign (:mod:`.montecarlo`): the dispersions, the
dispersed plant, and the case flown alone by :func:`.closed_loop.fly_goal`
(:func:`run_case`), which the batch core (:mod:`.montecarlo_batch`) flies the same."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sail_controller.core.goals import Goal, plan
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_dynamics.core.film_actuator import two_state
from sail_dynamics.core.models import make_plant

from .closed_loop import MAX_TURN_S, Flown, fly_goal, starting_observation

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
    max_turn_s: float = MAX_TURN_S
    """A case not done after this long of simulated time is stopped there (done False,
    not a success): the controller's ``max_goal_duration_s``, after which the graph
    ends the goal TIMEOUT (a law that never arrives flew 1e6 s a case before: a
    campaign of the paper's with-flywheel model did not end)."""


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
    """A plant whose film's two levels are not the controller's: a two-state film
    (:func:`sail_dynamics.core.film_actuator.two_state`, the graph's plant with
    ``film_levels: two_state``): a commanded level of the nominal sail is the plant's
    own level of that state (the film is switched or not; what it reflects then is the
    plant's). Raises ValueError for a case whose levels would take a nominal level for
    the other state."""

    def __init__(self, plant, nominal: SailParameters):
        self._plant, self.params = plant, plant.params
        self.name, self.has_flywheel = plant.name, plant.has_flywheel
        own = plant.params
        self._own = lambda pattern: two_state(pattern, own.reflectivity_high,
                                              own.reflectivity_low)
        both = self._own(ReflectivityPattern(0.0, 1.0, nominal.reflectivity_low,
                                             nominal.reflectivity_high))
        if (both.reflectivity_inside, both.reflectivity_outside) \
                != (own.reflectivity_low, own.reflectivity_high):
            raise ValueError(
                f"the film's levels {own.reflectivity_high!r}/{own.reflectivity_low!r} put "
                f"a nominal level ({nominal.reflectivity_high!r}/{nominal.reflectivity_low!r})"
                " on the other side of their midpoint: a switched cell and an unswitched one "
                "cannot be told apart")

    def initial_state(self):
        return self._plant.initial_state()

    def observe(self, state, time_s, film_now):
        return self._plant.observe(state, time_s, film_now)

    def film_shape(self, state, pattern):
        return self._plant.film_shape(state, self._own(pattern))

    def step(self, state, pattern, dt_s):
        return self._plant.step(state, self._own(pattern), dt_s)


def check_goal(campaign: Campaign) -> None:
    """Plan the campaign's goal on the nominal sail at its initial state, as the first
    period of every case does: a goal no case could fly (INVALID_GOAL, INFEASIBLE)
    raises :class:`~sail_controller.core.reorient_action.GoalError` before any starts."""
    nominal = SailParameters.from_mapping(campaign.parameters)
    plant = make_plant(campaign.model, nominal, campaign.with_flywheel)
    plan(Goal(**campaign.goal), starting_observation(plant), nominal,
         campaign.control_period_s, campaign.arrive_tol_rad, campaign.rate_tol_rad_s)


def case_sail(d: dict, nominal: SailParameters) -> SailParameters:
    """The sail of a case whose dispersions are ``d`` (:func:`dispersed_case`)."""
    return SailParameters.from_mapping({k: d[k] for k in (
        "inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2",
        "reflectivity_high", "reflectivity_low")}, base=nominal)


def case_row(campaign: Campaign, index: int, d: dict, flown: Flown) -> dict:
    """Case ``index``'s row of :data:`COLUMNS`, from its dispersions and its flight."""
    allowance_s = campaign.goal.get("time_allowance_s", 0.0)
    in_time = allowance_s <= 0.0 or flown.time_s <= allowance_s
    success = (flown.done and in_time
               and flown.final_error_rad <= SUCCESS_SLACK * campaign.arrive_tol_rad
               and flown.final_rate_rad_s <= SUCCESS_SLACK * campaign.rate_tol_rad_s)
    return {"case": index, "done": flown.done, "success": bool(success),
            "time_s": flown.time_s, "energy_j": flown.energy_j,
            "final_error_rad": flown.final_error_rad,
            "final_rate_rad_s": flown.final_rate_rad_s,
            "sector_angle_rad": flown.sector_angle_rad,
            **{k: d[k] for k in COLUMNS if k in d}}


GRAPH_SAIL = ("inertia_spin_kg_m2", "inertia_transverse_kg_m2", "sail_inertia_kg_m2",
              "reflectivity_high", "reflectivity_low")
"""The dispersions of a case's sail that the node graph flies as the campaign does: the
plant's inertias and film levels (a scenario's ``plant:`` section; the controller keeps
the model's)."""


def graph_plant(d: dict) -> dict:
    """The plant parameters that fly case ``d`` (:func:`graph_dispersions`) in the graph."""
    return {**{k: float(d[k]) for k in GRAPH_SAIL}, "film_levels": "two_state",
            "command_latency_periods": int(d["latency_periods"])}


def graph_dispersions(d: dict) -> dict:
    """Case ``d`` as the node graph can fly it: its inertias, film levels and command
    latency (the plant's ``film_levels: two_state`` and ``command_latency_periods``), no
    rate bias or noise (the graph's controller steers on the plant's true state)."""
    return {**d, "rate_bias_rad_s": [0.0, 0.0], "rate_noise_rad_s": 0.0}


def run_case(campaign: Campaign, index: int, d: "dict | None" = None) -> dict:
    """Fly case ``index`` (its dispersions ``d``, by default :func:`dispersed_case`'s):
    one row of :data:`COLUMNS`."""
    d = dispersed_case(campaign, index) if d is None else d
    nominal = SailParameters.from_mapping(campaign.parameters)
    plant = _DispersedPlant(make_plant(campaign.model, case_sail(d, nominal),
                                       campaign.with_flywheel), nominal)
    noise = np.random.default_rng(d["noise_seed"])
    bias = np.array(d["rate_bias_rad_s"] + [0.0])

    def sense(obs):
        rate = np.asarray(obs.omega_despun_rad_s, float) + bias
        rate[:2] += noise.normal(0.0, d.get("rate_noise_rad_s", RATE_NOISE_SIGMA_RAD_S), 2)
        return dataclasses.replace(obs, omega_despun_rad_s=rate)

    flown = fly_goal(plant, Goal(**campaign.goal), campaign.control_period_s,
                     campaign.arrive_tol_rad, campaign.rate_tol_rad_s, campaign.max_turn_s,
                     controller_params=nominal, latency_periods=d["latency_periods"],
                     sense=sense)
    return case_row(campaign, index, d, flown)
