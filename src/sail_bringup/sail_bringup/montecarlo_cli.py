"""``./sail montecarlo SCENARIO --cases N [--seed S] [--workers W | --scheduler ADDRESS]
[--replay K] [--output DIR]``: the scenario's closed-loop goal flown on N dispersed sails
(:mod:`sail_tools.montecarlo`), on local processes or a Dask cluster. Prints the
summary as JSON and writes ``cases.csv``, ``summary.json`` and ``campaign.png``;
``--replay K`` flies K of the cases again through the node graph
(:mod:`.montecarlo_replay`), writes ``replay.csv``, and exits 1 unless each agrees."""

from __future__ import annotations

import json
import os
import sys
import time

from sail_controller.core.reorient_action import GoalError
from sail_controller.supervision.goal_supervisor import SupervisorSettings
from sail_tools import montecarlo
from sail_tools.cli import ArgumentParser, CliError, output_dir

from .scenario import ScenarioError, load_scenario

MAX_CASES = 100_000
"""Most cases of one campaign: a case flies a whole turn (about a second of a core), so
this is a day of a 2-core machine; more is a typing slip, not a campaign."""


def campaign_of(scenario, seed: int, max_turn_s: "float | None" = None
                ) -> montecarlo.Campaign:
    """The campaign that flies ``scenario``'s goal (its controller's tolerances and
    ``max_goal_duration_s``, unless ``max_turn_s``)."""
    defaults = SupervisorSettings()
    setting = scenario.controller.get
    return montecarlo.Campaign(
        scenario.model, scenario.with_flywheel, scenario.goal_fields(),
        scenario.control_period_s, dict(scenario.parameters),
        float(setting("arrive_tol_rad", defaults.arrive_tol_rad)),
        float(setting("rate_tol_rad_s", defaults.rate_tol_rad_s)), seed,
        float(max_turn_s or setting("max_goal_duration_s", defaults.max_goal_duration_s)))


def main(argv=None) -> int:
    parser = ArgumentParser(prog="sail montecarlo", description=__doc__.splitlines()[0])
    parser.add_argument("scenario", help="a scenario file (scenarios/*.yaml)")
    parser.add_argument("--cases", type=int, default=100,
                        help=f"number of cases (100; at most {MAX_CASES})")
    parser.add_argument("--seed", type=int, default=0, help="campaign seed (0)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=0,
                       help="local processes (0 = all cores)")
    where.add_argument("--scheduler", help="a Dask scheduler's address, tcp://HOST:8786")
    parser.add_argument("--replay", type=int, default=0,
                        help="cases flown again through the node graph (0; each takes a "
                        "graph's run: seconds to minutes)")
    parser.add_argument("--max-turn-s", type=float, default=None,
                        help="simulated seconds after which a case that has not arrived is "
                        "stopped, a failure (the controller's max_goal_duration_s, 86400)")
    parser.add_argument("--output", default=None, help="directory (runs/montecarlo-NAME)")
    args = parser.parse_args(argv)
    if not 1 <= args.cases <= MAX_CASES:
        parser.error(f"--cases = {args.cases}: must be in [1, {MAX_CASES}]")
    if not 0 <= args.replay <= args.cases:
        parser.error(f"--replay = {args.replay}: must be in [0, --cases = {args.cases}]")
    if args.seed < 0:
        parser.error(f"--seed = {args.seed}: must be >= 0")
    if args.max_turn_s is not None and not 0.0 < args.max_turn_s <= 1e9:
        parser.error(f"--max-turn-s = {args.max_turn_s}: must be in (0, 1e9] s")
    if not 0 <= args.workers <= (os.cpu_count() or 1):
        # More local processes than cores only slow a campaign (and thousands of them
        # exhaust the machine); a Dask cluster is the way to more.
        parser.error(f"--workers = {args.workers}: must be in [0, {os.cpu_count() or 1}] "
                     "(the cores of this machine; 0 = all)")
    try:
        scenario = load_scenario(args.scenario)
        out = output_dir(args.output or f"runs/montecarlo-{scenario.name}")
    except (ScenarioError, CliError) as exc:
        parser.error(str(exc))
    campaign = campaign_of(scenario, args.seed, args.max_turn_s)
    try:
        montecarlo.check_goal(campaign)
    except GoalError as exc:
        parser.error(f"{args.scenario}: goal: {exc} ({exc.code.name})")
    start = time.perf_counter()
    if args.scheduler:
        rows = montecarlo.run_dask(campaign, args.cases, args.scheduler)
    else:
        rows = montecarlo.run_local(campaign, args.cases, args.workers or None)
    paths = montecarlo.write(rows, out, f"{scenario.name}: {args.cases} cases, seed {args.seed}")
    result = {"scenario": scenario.name, "seed": args.seed,
              "wall_time_s": time.perf_counter() - start, **montecarlo.summary(rows), **paths}
    if args.replay:
        from .montecarlo_replay import replay, sample

        result["replay"] = replay(scenario, campaign, sample(args.cases, args.replay), out)
    print(json.dumps(result))
    disagree = result.get("replay", {}).get("disagree")
    if disagree:
        print(f"sail montecarlo: {len(disagree)} of {args.replay} cases replayed through the "
              f"graph differ from the campaign's loop: {result['replay']['table']}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
