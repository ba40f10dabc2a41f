"""``./sail profile SCENARIO``: where the wall time of one control period goes.

Runs the scenario through the graph with the recorder on (as ``./sail run`` does, with
no plots) and divides what the turn cost by its control periods:

- wall time per period, ms (the turn's wall time over its periods);
- CPU time per period of each node process, ms (user + system, from ``/proc``: see
  :meth:`sail_bringup.launch.Graph.cpu_seconds`), and of the runner (``run``: the
  goal's client), from sending the goal to its result, so that what is left of the wall
  time is waiting: DDS latency, lockstep rendezvous, the other processes' turn on the
  cores;
- messages per period on each topic, from the recording's own counts (the whole run:
  a few messages before and after the turn are in them).

These are the figures of ``docs/performance.md``. Command line::

    profile SCENARIO [--json] [--output DIR]   (console script of sail_bringup)
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from sail_tools.replay import summarize

from .paths import find_scenario
from .run_scenario import Progress, run
from .scenario import ScenarioError, load_scenario


def profile(sc, run_dir: Path) -> dict:
    """Run ``sc`` once, recorded, into ``run_dir``; its cost per control period."""
    summary = run(sc, run_dir, Progress(enabled=False), record=True)
    if summary["error"] != "NONE":
        raise RuntimeError(f"the run ended {summary['error']}: {summary['error_msg']}")
    periods = summary["turn_time_s"] / sc.control_period_s
    topics = summarize(summary["recording"])["topics"] if summary["recording"] else {}
    return {
        "scenario": sc.name,
        "control_period_s": sc.control_period_s,
        "periods": periods,
        "turn_wall_time_s": summary["turn_wall_time_s"],
        "real_time_factor": summary["real_time_factor"],
        "wall_ms_per_period": 1e3 * summary["turn_wall_time_s"] / periods,
        "cpu_ms_per_period": {k: 1e3 * v / periods for k, v in
                              sorted(summary["process_cpu_s"].items())},
        "messages_per_period": {t: v["messages"] / periods
                                for t, v in sorted(topics.items())},
    }


def print_profile(p: dict, stream=sys.stdout) -> None:
    print(f"{p['scenario']}: {p['periods']:.0f} periods of {p['control_period_s']} s, "
          f"{p['turn_wall_time_s']:.2f} s of wall time (real-time factor "
          f"{p['real_time_factor']:.0f})", file=stream)
    print(f"  wall time per period: {p['wall_ms_per_period']:.3f} ms", file=stream)
    print("  CPU time per period, ms:", file=stream)
    for key, ms in p["cpu_ms_per_period"].items():
        print(f"    {key:<40} {ms:8.3f}", file=stream)
    print(f"    {'(all processes)':<40} {sum(p['cpu_ms_per_period'].values()):8.3f}",
          file=stream)
    print("  messages per period (recorded):", file=stream)
    for topic, n in p["messages_per_period"].items():
        print(f"    {topic:<40} {n:8.2f}", file=stream)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="./sail profile",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", help="SCENARIO.yaml (a path, or a name in scenarios/)")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    parser.add_argument("--output", default=None,
                        help="run folder to keep (default: a temporary one)")
    args = parser.parse_args(argv)
    try:
        sc = load_scenario(find_scenario(args.scenario))
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"profile: {exc}", file=sys.stderr)
        return 2
    if sc.sails:
        print(f"profile: {args.scenario}: a scenario of several sails (sails:); profile "
              "one sail's", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        run_dir = Path(args.output or tmp).resolve()
        try:
            p = profile(sc, run_dir)
        except RuntimeError as exc:
            print(f"profile: {exc}", file=sys.stderr)
            return 1
    if args.json:
        print(json.dumps(p, indent=2))
    else:
        print_profile(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
