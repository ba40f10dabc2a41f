"""The table of docs/control.md: each closed-loop strategy flown on a plant core
(:mod:`.closed_loop`) beside the optimal reference shot on the same plant
(:mod:`sail_dynamics.core.optimal`): where the reference stops on the target, and where
it arrives within the law's tolerances (:data:`TOLERANCES`), which is what the law is
compared with.

Run as ``python -m sail_tools.control_table [--quick]``; prints a Markdown table.
"""

from __future__ import annotations

import argparse
import math
import sys

from sail_controller.core import goals, sectors
from sail_controller.core.reorient_action import Strategy, Target
from sail_core.params import SailParameters
from sail_dynamics.core import optimal, optimal_flywheel, optimal_precession
from sail_dynamics.core.models import make_plant

from .closed_loop import fly_goal, starting_observation

CASES = (
    ("paper", False, (0.1, 0.5, 1.0, 1.2), (0.1, 0.5, 1.0, 1.2)),
    ("paper", True, (0.1, 0.5, 1.0, 1.2), ()),
    ("multibody", True, (0.1, 0.5, 1.0, 1.2), (0.1, 0.5, 1.0, 1.2)),
    ("multibody", False, (0.1,), ()),
)
"""(model, flywheel, turns in rad, the turns also flown MINIMUM_ENERGY); the demo is the
3-D model with flywheel, 1 rad. The paper's model with the flywheel has its own
reference (:func:`sail_dynamics.core.optimal_flywheel.minimum_time_tilt_turn`: the
sail stops only where the hub's tilt is back at rest at 0, eqs 7 and 25) and no
MINIMUM_ENERGY law yet."""
ALLOWANCE_FACTOR = 1.5
"""MINIMUM_ENERGY rows: the allowance is this times the minimum time."""
CONTROL_PERIOD_S = 1.0
TOLERANCES = (1e-3, 1e-5)
"""The laws' arrive and stop tolerances (rad, rad/s): fly_goal's defaults."""


def turn_target_axis(plant, turn_rad: float):
    """The inertial target of z_B for a turn of ``turn_rad`` about the paper's OM (eq 9)
    from the plant's initial state (as a TURN_ANGLE goal plans it), shape (3,)."""
    obs = starting_observation(plant)
    goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME, target_turn_angle_rad=turn_rad,
                      sector_angle_rad=math.pi)
    return goals.TARGETS[Target.TURN_ANGLE](goal, obs, plant.params).axis_inertial


def rows(cases=CASES, with_energy: bool = True):
    """One dict per (case, strategy): the reference's and the law's time and energy."""
    params = SailParameters()
    for model, flywheel, turns, energy_turns in cases:
        plant = make_plant(model, params, flywheel)
        for turn in turns:
            target = turn_target_axis(plant, turn)
            sector = math.pi
            gyroscopic = model == "multibody" and not flywheel
            if gyroscopic:
                ref, kind = optimal_precession.precession_turn(
                    plant, target, sector, tolerances=TOLERANCES), "precession"
            elif model == "paper" and flywheel:
                ref, kind = optimal_flywheel.minimum_time_tilt_turn(
                    plant, turn, sector, tolerances=TOLERANCES), "tilt bang-bang"
            else:
                ref, kind = optimal.minimum_time_turn(plant, target, sector,
                                                      tolerances=TOLERANCES), "bang-bang"
            goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_TIME,
                              target_turn_angle_rad=turn, sector_angle_rad=sector)
            yield _row(model, flywheel, turn, "MINIMUM_TIME", kind, ref,
                       fly_goal(plant, goal, CONTROL_PERIOD_S))
            if with_energy and turn in energy_turns:
                allowance = ALLOWANCE_FACTOR * ref.time_s
                goal = goals.Goal(Target.TURN_ANGLE, Strategy.MINIMUM_ENERGY,
                                  target_turn_angle_rad=turn, sector_angle_rad=sector,
                                  time_allowance_s=allowance)
                yield _row(model, flywheel, turn, f"MINIMUM_ENERGY ({allowance:.0f} s)",
                           "bang-coast-bang", _least_energy(plant, target, sector, allowance),
                           fly_goal(plant, goal, CONTROL_PERIOD_S))


def _least_energy(plant, target, sector, allowance_s):
    """The bang-coast-bang reference for ``allowance_s``: the accelerate time of the
    closed-form plan (:meth:`.profile.TurnModel.within_time`), the brake instant shot on
    the plant (its time is the allowance to the profile's 1e-4, the test's bound); a
    full :func:`.optimal.least_energy_within` nests that shooting in a second one, which
    takes minutes a turn on the 3-D film."""
    plan = sectors.turn_model(plant.params, starting_observation(plant), target,
                              sector).within_time(allowance_s)
    return optimal.coast_turn(plant, target, sector, float(plan.accelerate_s),
                              tolerances=TOLERANCES)


def _row(model, flywheel, turn, strategy, kind, ref, law):
    return {"model": model, "flywheel": flywheel, "turn_rad": turn, "strategy": strategy,
            "reference": kind, "ref_time_s": ref.time_s, "ref_energy_j": ref.energy_j,
            "arrival_s": ref.arrival_s, "arrival_energy_j": ref.arrival_energy_j,
            "law_time_s": law.time_s, "law_energy_j": law.energy_j, "done": law.done,
            "final_error_rad": law.final_error_rad, "final_rate_rad_s": law.final_rate_rad_s}


def markdown(table) -> str:
    """The rows as docs/control.md's table: the law against the reference's arrival
    within the tolerances (its stop on the target where it has none)."""
    lines = ["| model | flywheel | turn, rad | strategy | reference | ref. stop, s | "
             "ref. stop, MJ | ref. arrival, s | ref. arrival, MJ | law time, s | "
             "law energy, MJ | time vs arrival | energy vs arrival | final error, rad | "
             "final rate, rad/s |",
             "|" + "---|" * 15]
    for r in table:
        arrived = not math.isnan(r["arrival_s"])
        time_s = r["arrival_s"] if arrived else r["ref_time_s"]
        energy_j = r["arrival_energy_j"] if arrived else r["ref_energy_j"]
        lines.append(
            f"| {r['model']} | {'yes' if r['flywheel'] else 'no'} | {r['turn_rad']:g} | "
            f"{r['strategy']} | {r['reference']} | {r['ref_time_s']:.0f} | "
            f"{r['ref_energy_j'] / 1e6:.3f} | "
            + (f"{r['arrival_s']:.0f} | {r['arrival_energy_j'] / 1e6:.3f} | " if arrived
               else "- | - | ")
            + f"{r['law_time_s']:.0f} | {r['law_energy_j'] / 1e6:.3f} | "
            f"{100.0 * (r['law_time_s'] / time_s - 1.0):+.1f} % | "
            f"{100.0 * (r['law_energy_j'] / energy_j - 1.0):+.1f} % | "
            f"{r['final_error_rad']:.1e} | {r['final_rate_rad_s']:.1e} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-energy", action="store_true",
                        help="only the MINIMUM_TIME rows (the nested shooting of the "
                        "MINIMUM_ENERGY references is the slow part)")
    args = parser.parse_args(argv)
    table = []
    for r in rows(with_energy=not args.no_energy):
        table.append(r)
        print(r, file=sys.stderr, flush=True)
    print(markdown(table))
    return 0


if __name__ == "__main__":
    sys.exit(main())
