"""Memory soak (issue 15, "memory stays flat"): a long lockstep turn under hostile
traffic, with every node's resident memory sampled as it goes.

    ./sail exec python -m sail_bringup.soak --periods 100000 --json soak.json

The graph is the paper model's closed-loop 0.5 rad turn (the graph tests' turn), its
control period shortened so that the turn lasts about ``--periods`` control periods
(goals follow one another until that many are simulated). A flooder, a plain rclpy
process of its own, sends hostile messages all along, one every
:data:`FLOOD_EVERY_PERIODS` of the plant's states, each refused by the node that reads
it: a ``sail_description`` with 1e5 parameter names and one with a 256 kB run id
(controller, power monitor), ``reflectivity_applied`` reports from a forged writer with
a 256 kB source, a 256 kB frame id and an area of 1e12 m^2 (power monitor), ``/clock``
at -1 s and with 2e9 ns (every node; only with ``--topics``: :data:`NOT_BY_DEFAULT`),
and a goal status list of 100 finished goals
(power monitor). The flooder takes the plant's node name, so that the single-writer
rule (which counts writers by name) lets its messages through to the validators: the
worst case for memory, which only access control could prevent. ``sail_state``,
``energy`` and ``reflectivity_cmd`` are not flooded (their owners' messages would then
be refused as implausible or contested, and a lockstep graph without a goal does not
step).

RSS (``VmRSS`` of ``/proc/PID/status``) of the plant, the controller and the power
monitor is sampled ``--samples`` times; the report gives, per node, RSS at the start,
at the end of the warm-up, at the end, and the least-squares slope after the warm-up,
per 1e4 periods. The warm-up is :data:`sail_ros_common.qos.MAX_HISTORY_DEPTH` periods
(or half the run, if shorter): the books' writers keep that many samples for late
readers, so memory grows until their histories are full.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from action_msgs.msg import GoalInfo, GoalStatus, GoalStatusArray
from builtin_interfaces.msg import Time
from rclpy._rclpy_pybind11 import RCLError
from rclpy.action import ActionClient
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from sail_core.params import SailParameters
from sail_msgs.action import Reorient
from sail_msgs.msg import AppliedReflectivity, SailDescription, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos
from sail_tools.cli import ArgumentParser

from .launch import Graph
from .reorient_client import send_goal, wait_for_result
from .run_graph import graph_specs, write_parameter_files
from .run_scenario import make_goal
from .scenario import scenario_from_mapping

NODES = ("plant", "controller", "power_monitor")
TURN_S = 718.0
"""Simulated length of the 0.5 rad closed-loop turn of the paper model, s (the graph
tests' clean turn: 1436 periods of 0.5 s)."""
MIN_PERIOD_S = 1e-3              # the plant's lower bound on control_period_s
HUGE_CHARS = 256 * 1024          # a hostile string: the size of the 256 kB source of issue 15
HUGE_ITEMS = 100_000             # a hostile array
STATUS_ITEMS = 100
"""Finished goals in a hostile goal status list: 1e4 of them ten times a second took the
power monitor's whole core (rclpy builds every status as a Python object before any
callback) and a goal ended NO_ENERGY; the soak measures memory, not that."""
FLOOD_EVERY_PERIODS = 10        # plant states between two hostile messages
IMPERSONATED = "plant"
"""The flooder's node name: the owner's (see :func:`flood`)."""
NOT_BY_DEFAULT = ("/clock",)
"""Flooded only when named in ``--topics``: every node's ClockGuard counts /clock's
endpoints, not names, so a second writer there contests time whatever its name, and a
reader that lags more than 10 of the plant's steps behind then believes no tick until
the writer leaves (docs/threat-model.md); the rogue-clock tests of
test/test_node_faults.py cover /clock."""
GOAL_TIMEOUT_S = 7200.0          # wall seconds a goal of the soak may take


def turn_scenario(periods: int) -> dict:
    period_s = max(MIN_PERIOD_S, round(TURN_S / periods, 6))
    return {"name": "soak", "model": "paper", "with_flywheel": False,
            "control_period_s": period_s,
            "goal": {"target": "turn_angle", "turn_angle_rad": 0.5, "strategy": "closed_loop",
                     "sector_angle_rad": "pi"},
            # A rendezvous every period: the run is as long as its periods, and the
            # hostile traffic (one a FLOOD_EVERY_PERIODS states) spread over all of them
            # (with the closed loop's schedules, 1e4 periods took 3 s and the flood's
            # first huge messages landed after the warm-up sample: the controller +6.7 MB).
            "controller": {"max_schedule_s": 0.0}}


def rss_kb(pid: int) -> int:
    """Resident set size of process ``pid``, kB (VmRSS of /proc/PID/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for process {pid}")


# -- the flooder ----------------------------------------------------------------------
def hostile_messages() -> list:
    """``[(topic, message)]``: what the flooder sends in turn, each refused by its reader."""
    huge = "x" * HUGE_CHARS
    despun = Header(frame_id="despun")
    names = SailDescription(model="paper", mode="lockstep", control_period_s=0.5,
                            parameter_names=["film_radius_m"] * HUGE_ITEMS,
                            parameter_values=[40.0] * HUGE_ITEMS)
    run_id = cv.description_msg(SailParameters(), "paper", False, "lockstep", 0.5, 0.0, huge)
    statuses = GoalStatusArray(status_list=[
        GoalStatus(goal_info=GoalInfo(stamp=Time(sec=i)), status=GoalStatus.STATUS_SUCCEEDED)
        for i in range(STATUS_ITEMS)])
    return [
        ("sail_description", names),
        ("reflectivity_applied", AppliedReflectivity(header=despun, period_s=0.5,
                                                     source=huge, plant_run_id="forged")),
        ("/clock", Clock(clock=Time(sec=-1))),
        ("sail_description", run_id),
        ("reflectivity_applied", AppliedReflectivity(header=Header(frame_id=huge),
                                                     period_s=0.5)),
        ("/clock", Clock(clock=Time(sec=1, nanosec=2_000_000_000 - 1))),
        ("reorient/_action/status", statuses),
        ("reflectivity_applied", AppliedReflectivity(header=despun, period_s=0.5,
                                                     switched_area_m2=1e12,
                                                     plant_run_id="forged")),
    ]


def flood(topics: "list | None" = None) -> int:
    """The flooder's process: send :func:`hostile_messages` (those on ``topics``, if
    given) in turn, one every :data:`FLOOD_EVERY_PERIODS` states of the plant, until
    stopped (SIGTERM). Paced by the plant's periods, not by wall time, so that a run of
    N periods meets the same flood on a loaded machine as on an idle one."""
    rclpy.init()
    # Named as the plant, the owner of the topics it floods: the single-writer rule
    # counts writers by name (a restarted plant and its lingering endpoint are one), so
    # only access control could keep this writer out, and every hostile message reaches
    # the validators, the worst case for memory. A writer of another name would end the
    # goal CONTESTED at once (by design: test_forged_writers.py, test_forged_books.py).
    node = rclpy.create_node(IMPERSONATED)
    messages = [(t, m) for t, m in hostile_messages()
                if (t in topics if topics else t not in NOT_BY_DEFAULT)]
    # Transient local: the latched readers (sail_description) match it too; depth 1: the
    # flooder's own memory stays that of one message a topic.
    profile = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publishers = {topic: node.create_publisher(type(msg), topic, profile)
                  for topic, msg in messages}
    states = [0]

    def on_state(_msg):
        states[0] += 1
        if states[0] % FLOOD_EVERY_PERIODS == 0:
            topic, msg = messages[(states[0] // FLOOD_EVERY_PERIODS) % len(messages)]
            try:
                publishers[topic].publish(msg)
            except RCLError:
                if rclpy.ok():
                    raise
                # SIGTERM shut the context down between the take and this publish (the
                # soak's end): nothing is left to flood. It printed a traceback.
    node.create_subscription(SailState, "sail_state", on_state, qos.LATCHED)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# -- the soak -------------------------------------------------------------------------
def soak(periods: int, samples: int = 50, run_dir: "Path | None" = None,
         with_flood: bool = True, topics: "list | None" = None, log=print) -> dict:
    """Run the turn for at least ``periods`` control periods under the flood (of
    ``topics`` only, if given), sampling every node's RSS ``samples`` times; return the
    report (see :func:`figures`)."""
    sc = scenario_from_mapping(turn_scenario(periods))
    run_dir = Path(run_dir or tempfile.mkdtemp(prefix="sail_soak_"))
    files = write_parameter_files(sc, run_dir)
    specs = [s for s in graph_specs(sc, files) if s.name in NODES]
    period_ns = round(sc.control_period_s * 1e9)
    every = max(1, periods // samples)
    rows, results = [], []
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("soak_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stamps = [0]
    node.create_subscription(SailState, "sail_state",
                             lambda m: stamps.append(cv.stamp_ns(m.header.stamp)), qos.LATCHED)
    client = ActionClient(node, Reorient, "reorient")
    flooder = None
    with Graph(specs, log_dir=run_dir / "logs") as graph:
        graph.wait_until_up(30.0, probe_node=node)
        pids = {name: graph.procs[name].pid for name in NODES}
        cpu0 = graph.cpu_seconds()
        wall0 = time.monotonic()

        def sample(force=False):
            done = stamps[-1] // period_ns
            if rows and not force and done < rows[-1]["periods"] + every:
                return
            rows.append({"periods": int(done), "wall_s": time.monotonic() - wall0,
                         **{name: rss_kb(pid) for name, pid in pids.items()}})
            if len(rows) % 10 == 1:
                log(f"soak: {done} periods, RSS kB " + ", ".join(
                    f"{n} {rows[-1][n]}" for n in NODES))

        sample()
        if with_flood:
            flooder = subprocess.Popen([sys.executable, "-m", "sail_bringup.soak", "--flood",
                                        *(["--topics", ",".join(topics)] if topics else [])])
        try:
            assert client.wait_for_server(timeout_sec=30.0), "no reorient server"
            while stamps[-1] // period_ns < periods:
                handle = send_goal(executor, client, make_goal(sc), timeout_s=30.0)
                result = wait_for_result(executor, client, handle, timeout_s=GOAL_TIMEOUT_S,
                                         during=lambda: (graph.check(), sample()))
                results.append({"error_code": result.error_code,
                                "error_msg": result.error_msg, "energy_j": result.energy_j})
                if result.error_code != Reorient.Result.NONE:
                    break
            executor.spin_once(timeout_sec=0.5)        # the last state
            sample(force=True)
            cpu = {k: v - cpu0.get(k, 0.0) for k, v in graph.cpu_seconds().items()}
        finally:
            if flooder is not None:
                flooder.terminate()
                flooder.wait(10.0)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown(context=context)
    return {"periods": periods, "control_period_s": sc.control_period_s,
            "flood": (topics or sorted({t for t, _ in hostile_messages()
                                        if t not in NOT_BY_DEFAULT})) if with_flood
            else [], "goals": results, "samples": rows,
            "cpu_s": {k: round(v, 1) for k, v in cpu.items()},
            "wall_s": round(time.monotonic() - wall0, 1), "nodes": figures(rows, periods)}


def figures(rows: list, periods: int) -> dict:
    """Per node: RSS at the start, after the warm-up and at the end (kB), its growth
    after the warm-up, and the least-squares slope after it (kB per 1e4 periods)."""
    warmup = min(qos.MAX_HISTORY_DEPTH, periods // 2)
    after = [r for r in rows if r["periods"] >= warmup]
    if not after:
        # The turn ended before the warm-up (a goal that failed): no figure after it.
        # (This divided by zero, and hid the goal's own error from the caller.)
        return {name: {"rss_start_kb": rows[0][name] if rows else None,
                       "rss_end_kb": rows[-1][name] if rows else None,
                       "growth_after_warmup_kb": None, "slope_kb_per_1e4_periods": None,
                       "warmup_periods": warmup,
                       "no_sample_after_warmup": f"the turn ended at "
                       f"{rows[-1]['periods'] if rows else 0} periods"} for name in NODES}
    out = {}
    for name in NODES:
        xs = [r["periods"] for r in after]
        ys = [r[name] for r in after]
        n = len(xs)
        mx, my = sum(xs) / n, sum(ys) / n
        sxx = sum((x - mx) ** 2 for x in xs)
        slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0
        out[name] = {"rss_start_kb": rows[0][name], "rss_warm_kb": after[0][name],
                     "rss_end_kb": rows[-1][name], "growth_after_warmup_kb":
                     rows[-1][name] - after[0][name],
                     "slope_kb_per_1e4_periods": round(slope * 1e4, 1),
                     "warmup_periods": warmup}
    return out


def main(argv=None) -> int:
    parser = ArgumentParser(prog="soak", description=__doc__.split("\n\n")[0])
    parser.add_argument("--periods", type=int, default=100_000,
                        help="control periods to simulate (1000 to 1e6)")
    parser.add_argument("--samples", type=int, default=50, help="RSS samples (10 to 1000)")
    parser.add_argument("--no-flood", action="store_true", help="no hostile traffic")
    parser.add_argument("--topics", help="flood only these topics (comma-separated)")
    parser.add_argument("--json", type=Path, help="write the report here")
    parser.add_argument("--flood", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    topics = args.topics.split(",") if args.topics else None
    known = {t for t, _ in hostile_messages()}
    if topics and not set(topics) <= known:
        parser.error(f"--topics: {', '.join(sorted(set(topics) - known))} not flooded; "
                     f"the flooded topics are {', '.join(sorted(known))}")
    if args.flood:
        return flood(topics)
    if not 1000 <= args.periods <= 1_000_000:
        parser.error(f"--periods {args.periods}: must lie in [1000, 1000000]")
    if not 10 <= args.samples <= 1000:
        parser.error(f"--samples {args.samples}: must lie in [10, 1000]")
    report = soak(args.periods, args.samples, with_flood=not args.no_flood, topics=topics,
                  log=lambda line: print(line, file=sys.stderr, flush=True))
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    print(f"{'node':<14}{'start kB':>10}{'warm kB':>10}{'end kB':>10}{'kB/1e4 periods':>16}")
    for name, f in report["nodes"].items():
        print(f"{name:<14}{f['rss_start_kb']:>10}{f['rss_warm_kb']:>10}{f['rss_end_kb']:>10}"
              f"{f['slope_kb_per_1e4_periods']:>16}")
    print(f"{report['samples'][-1]['periods']} periods of {report['control_period_s']} s in "
          f"{report['wall_s']} s of wall time; goals: "
          + ", ".join(str(g["error_code"]) for g in report["goals"]))
    return 0 if all(g["error_code"] == Reorient.Result.NONE for g in report["goals"]) else 1


if __name__ == "__main__":
    sys.exit(main())
