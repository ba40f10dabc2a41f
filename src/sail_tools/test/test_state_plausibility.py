"""The continuity rule refuses no real state: whole turns flown on the plant cores (no
ROS, sail_tools.closed_loop), every state checked as the controller checks it
(sail_core.plausibility.AttitudeContinuity), and the largest motion per period measured
against the larger reported rate (the reference for RATE_MARGIN).

The turns are two scenarios' (scenarios/ikaros_like.yaml, the multibody model without
flywheel, and scenarios/table2_pi_4.yaml, the paper's flywheel model): the two whose
motion exceeded the larger rate times the period (1.106 and 1.072 times it); the other
scenarios' turns moved at most 1.000 times it."""

import math

import numpy as np
import pytest

from sail_controller.core.goals import Goal
from sail_controller.core.reorient_action import Strategy, Target
from sail_core import attitude
from sail_core.params import SailParameters
from sail_core.plausibility import RATE_MARGIN, AttitudeContinuity
from sail_dynamics.core.models import make_plant
from sail_tools.closed_loop import fly_goal

IKAROS = SailParameters().replace(
    film_radius_m=7.0, hub_radius_m=0.8, film_areal_density_kg_m2=0.012,
    spin_rate_rad_s=0.157, inertia_spin_kg_m2=700.0, inertia_transverse_kg_m2=400.0,
    sail_inertia_kg_m2=400.0)
CASES = {
    "ikaros_like": ("multibody", False, IKAROS, 10.0,
                    Goal(Target.TURN_ANGLE, Strategy.CLOSED_LOOP, target_turn_angle_rad=0.1,
                         sector_angle_rad=math.pi), 1.106),
    "table2_pi_4": ("paper", True, SailParameters().replace(sector_angle_rad=math.pi / 4), 0.1,
                    Goal(Target.TURN_ANGLE, Strategy.PAPER_OPEN_LOOP, target_turn_angle_rad=1.0,
                         sector_angle_rad=math.pi / 4), 1.072),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_no_real_state_of_a_whole_turn_is_implausible(name):
    model, flywheel, params, period_s, goal, measured = CASES[name]
    check, seen = AttitudeContinuity(), []

    def sense(obs):
        check.check(round(obs.time_s * 1e9), obs.q_despun_to_inertial, obs.omega_despun_rad_s)
        seen.append(obs)
        return obs

    flown = fly_goal(make_plant(model, params, flywheel), goal, period_s, sense=sense)
    assert flown.done
    ratios = [attitude.rotation_between_rad(a.q_despun_to_inertial, b.q_despun_to_inertial)
              / ((b.time_s - a.time_s) * max(np.linalg.norm(a.omega_despun_rad_s),
                                             np.linalg.norm(b.omega_despun_rad_s)))
              for a, b in zip(seen, seen[1:]) if np.linalg.norm(b.omega_despun_rad_s) > 0]
    # The worst period moved more than the larger rate allows (a margin is needed), and
    # well inside the margin; measured once at 3 decimals.
    assert max(ratios) == pytest.approx(measured, abs=1e-3)
    assert max(ratios) < 1.0 + RATE_MARGIN
