"""`./sail run SCENARIO.yaml` and `./sail demo`: run one scenario through the node graph.

Starts the plant, the controller and the power monitor as separate processes with
parameter files written for the run, waits for the graph, sends the Reorient goal,
shows progress, and prints the result. Turn time and energy come from the graph: the
controller's result, whose energy is the power monitor's books over DDS.
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from pathlib import Path

import rclpy
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.action import ActionClient
from rclpy.signals import SignalHandlerOptions
from visualization_msgs.msg import MarkerArray

from sail_core.units import seconds_to_ns
from sail_msgs.action import Reorient
from sail_ros_common import qos
from sail_ros_common.conversions import PHASE_NAMES
from sail_ros_common.diagnostics import status_name
from sail_tools.cdr import FIRST_ELEMENT, cdr_stamp_ns
from sail_tools.cli import ArgumentParser, CliError, fail, output_dir

from .launch import (
    Graph,
    GraphTimeout,
    NodeDied,
    wait_for_last_markers,
    wait_for_statuses,
    wait_for_subscriber,
    wait_until_wired,
)
from .paths import find_scenario, scenarios_dir
from .reorient_client import GoalUnanswered, ResultTimeout, send_goal, wait_for_result
from .run_graph import (  # noqa: F401  (re-exported: the graph tests build runs with them)
    RECORDER,
    RECORDING_FILE,
    graph_edges,
    graph_specs,
    write_parameter_files,
)
from .scenario import Scenario, ScenarioError, load_scenario

DEMO_SCENARIO = "closed_loop_flywheel.yaml"
LEVEL_NAMES = {int.from_bytes(v, "little"): k for k, v in vars(DiagnosticStatus).items()
               if k in ("OK", "WARN", "ERROR", "STALE")}
ERROR_NAMES = {v: k for k, v in vars(Reorient.Result).items()
               if k.isupper() and isinstance(v, int)}

LIVE_PORT = 8765
"""The Foxglove app's default port for a WebSocket connection."""


def make_goal(sc: Scenario) -> Reorient.Goal:
    f = sc.goal_fields()
    goal = Reorient.Goal()
    goal.target_type = f["target_type"]
    goal.strategy = f["strategy"]
    goal.target_turn_angle_rad = float(f["target_turn_angle_rad"])
    goal.target_sun_angle_rad = float(f["target_sun_angle_rad"])
    goal.target_spin_axis.x, goal.target_spin_axis.y, goal.target_spin_axis.z = \
        (float(v) for v in f["target_spin_axis"])
    goal.sector_angle_rad = float(f["sector_angle_rad"])
    allowance_ns = round(f["time_allowance_s"] * 1e9)
    goal.time_allowance = Duration(sec=allowance_ns // 10**9, nanosec=allowance_ns % 10**9)
    goal.energy_budget_j = float(f["energy_budget_j"])
    return goal


class Progress:
    """A one-line progress display: redrawn in place on a terminal; in a log, one line
    whenever another tenth of the way is done, by the error still to go or (when known)
    by the simulated time against the expected turn time, so a turn whose error falls
    slowly at first still shows a line at least every 10 % of its simulated time."""

    def __init__(self, enabled: bool, stream=sys.stderr, expected_time_s: "float | None" = None):
        self.enabled, self.stream = enabled, stream
        self.tty = stream.isatty()
        self.expected_time_s = expected_time_s
        self.last_tenth = (-1, -1)

    def update(self, fb: Reorient.Feedback, start_error_rad: "float | None"):
        if not self.enabled:
            return
        t = fb.time_elapsed.sec + fb.time_elapsed.nanosec * 1e-9
        done = 0.0 if not start_error_rad else max(0.0, 1.0 - fb.remaining_error_rad
                                                   / start_error_rad)
        bar = "#" * int(20 * done) + "." * (20 - int(20 * done))
        line = (f"[{bar}] {100 * done:3.0f} %  t={t:9.1f} s  "
                f"error={fb.remaining_error_rad:8.5f} rad  "
                f"P={fb.power_w:7.1f} W  E={fb.energy_j / 1e3:9.2f} kJ  "
                f"{PHASE_NAMES.get(fb.phase, fb.phase)}")
        tenths = (int(10 * done), int(10 * t / self.expected_time_s)
                  if self.expected_time_s else -1)
        if self.tty:
            self.stream.write("\r" + line)
            self.stream.flush()
        elif any(now > before for now, before in zip(tenths, self.last_tenth)):
            self.stream.write(line + "\n")
            self.stream.flush()
        self.last_tenth = tuple(max(a, b) for a, b in zip(tenths, self.last_tenth))

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")


def expected_turn_time_s(sc: Scenario) -> "float | None":
    """For the progress display: the paper core's turn time for an open-loop scenario;
    for a closed-loop one its time allowance, or None (only the run tells its length)."""
    if sc.goal.get("strategy") != "paper_open_loop":
        return sc.goal.get("time_allowance_s") or None
    from sail_core.params import SailParameters
    from sail_dynamics.core.turns import turn_with_flywheel, turn_without_flywheel
    from sail_tools.paper_cli import MAX_PAPER_TURN_TIME_S

    params = SailParameters.from_mapping(sc.parameters)
    if sc.goal.get("target") == "turn_angle":
        params = params.replace(turn_angle_rad=sc.goal["turn_angle_rad"])
    if sc.goal.get("sector_angle_rad"):
        params = params.replace(sector_angle_rad=sc.goal["sector_angle_rad"])
    try:
        turn = turn_with_flywheel if sc.with_flywheel else turn_without_flywheel
        return turn(params, max_time_s=MAX_PAPER_TURN_TIME_S).turn_time_s
    except (ValueError, ArithmeticError):
        return None


def run(sc: Scenario, run_dir: Path, progress: Progress, record: bool = False,
        live_port: "int | None" = None) -> dict:
    """Run ``sc`` through a fresh graph; return the summary (see README).

    ``record``: a recorder process writes every topic to ``run_dir/recording.mcap`` and
    ``run_dir/metadata.yaml`` (a bag directory, see :mod:`sail_tools.recorder`);
    ``live_port``: it serves them over the Foxglove WebSocket protocol on that port. With
    either, the markers node draws the sail in 3-D, and the goals are sent once the
    recorder listens on every topic. Several sails: every sail's goal goes out at once
    (a lockstep plant starts when every controller has spoken), and the summary has one
    entry per sail under ``sails``.
    """
    files = write_parameter_files(sc, run_dir)
    wall0 = time.monotonic()
    context = rclpy.Context()
    # Our own handlers (main()), not rclpy's: a signal must unwind through the finally
    # below, which stops the node processes.
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("sail_run", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    vehicles = sc.vehicles()
    statuses = {}                        # /diagnostics: name -> (wall time heard, status)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: statuses.update(
        {st.name: (time.monotonic(), st) for st in m.status}), 100)
    clients = {ns: ActionClient(node, Reorient, f"/{ns}/reorient" if ns else "reorient")
               for ns in vehicles}
    recorder_args = (["--output", str(run_dir / RECORDING_FILE)] if record else []) + \
        (["--live-port", str(live_port)] if live_port is not None else [])
    specs = graph_specs(sc, files, recorder_args or None)
    graph = Graph(specs, log_dir=run_dir / "logs").start()
    start_error, results, turn_wall_s, process_cpu_s = {}, {}, {}, {}
    try:
        graph.wait_until_up(30.0, probe_node=node)
        for ns, client in clients.items():
            if not client.wait_for_server(timeout_sec=30.0):
                raise GraphTimeout(f"the {ns + '/' if ns else ''}reorient server did not appear")
        wait_until_wired(node, graph, graph_edges(sc, recorded=bool(recorder_args)))
        if recorder_args:
            wait_for_subscriber(node, graph, RECORDER)
            drawn_ns = []   # raw: deserialized, the film's mesh cost the plant's CPU (profile)
            node.create_subscription(MarkerArray, "sail_markers", lambda data: drawn_ns.append(
                cdr_stamp_ns(data, FIRST_ELEMENT)), qos.BOOKS_READER, raw=True)

        def on_feedback(msg):
            start_error.setdefault("rad", msg.feedback.remaining_error_rad)
            progress.update(msg.feedback, start_error.get("rad"))

        turn_wall0 = time.monotonic()
        cpu0_s = graph.cpu_seconds()
        deadline = wall0 + sc.max_wall_time_s
        try:
            handles = {ns: send_goal(
                executor, clients[ns], make_goal(sail), during=graph.check,
                timeout_s=deadline - time.monotonic(),
                feedback_callback=on_feedback if not sc.sails else None)
                for ns, sail in vehicles.items()}
        except GoalUnanswered as exc:
            raise GraphTimeout(f"goal unanswered after max_wall_time_s {sc.max_wall_time_s} s"
                               f" ({exc})") from None
        for ns, handle in handles.items():
            if not handle.accepted:
                raise RuntimeError(f"the {ns + '/' if ns else ''}controller rejected the goal")
        # Every result asked for at once: one that ends first is not waited for first.
        asked = {ns: handle.get_result_async() for ns, handle in handles.items()}
        done_at = {}
        for ns, future in asked.items():
            future.add_done_callback(lambda _f, ns=ns: done_at.setdefault(ns, time.monotonic()))
        for ns, handle in handles.items():
            try:
                # A node that dies raises NodeDied (graph.check); a controller that leaves
                # the graph otherwise ends the goal ABORTED (reorient_client).
                results[ns] = wait_for_result(
                    executor, clients[ns], handle, got=asked[ns],
                    timeout_s=max(deadline - time.monotonic(), 0.0), during=graph.check)
            except ResultTimeout:
                handle.cancel_goal_async()
                raise GraphTimeout(
                    f"no result after max_wall_time_s = {sc.max_wall_time_s} s") from None
            turn_wall_s[ns] = done_at.get(ns, time.monotonic()) - turn_wall0
        process_cpu_s = {k: t - cpu0_s.get(k, 0.0) for k, t in graph.cpu_seconds().items()}
        if recorder_args and not sc.sails:
            markers_period_s = sc.markers_parameters()["markers_period_s"]
            if not wait_for_last_markers(executor, graph, drawn_ns,
                                         seconds_to_ns(results[""].turn_time_s),
                                         seconds_to_ns(markers_period_s)):
                print("run: the markers node had not drawn the end of the turn within 30 s;"
                      " the recording's 3-D view stops early", file=sys.stderr)
        diagnostics = {n: {"level": LEVEL_NAMES.get(st.level[0], str(st.level[0])),
                           "message": st.message}
                       for n, st in wait_for_statuses(executor, graph, statuses, [
                           status_name(ns, task) for ns in vehicles
                           for task in ("plant", "controller", "power_monitor")]).items()}
    finally:
        progress.close()
        codes = graph.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    turns = {ns: _turn_summary(vehicles[ns], results[ns], turn_wall_s[ns]) for ns in vehicles}
    summary = {"scenario": sc.name, **(turns[""] if not sc.sails else {
        "sails": turns, "error_code": max(t["error_code"] for t in turns.values()),
        "error": ", ".join(f"{ns}: {t['error']}" for ns, t in turns.items()),
        "turn_time_s": max(t["turn_time_s"] for t in turns.values())})}
    return {**summary,
            "diagnostics": diagnostics,
            "wall_time_s": time.monotonic() - wall0,
            "process_cpu_s": process_cpu_s,
            "node_exit_codes": codes,
            "run_dir": str(run_dir),
            "recording": str(run_dir / RECORDING_FILE) if record and codes.get(RECORDER) == 0
            else None}


def _turn_summary(sc: Scenario, result: Reorient.Result, turn_wall_s: float) -> dict:
    """One sail's turn: the Reorient result, with its wall time."""
    return {
        "model": sc.model,
        "with_flywheel": sc.with_flywheel,
        "error_code": result.error_code,
        "error": ERROR_NAMES.get(result.error_code, str(result.error_code)),
        "error_msg": result.error_msg,
        "turn_time_s": result.turn_time_s,
        "energy_j": result.energy_j,
        "final_error_rad": result.final_error_rad,
        "final_rate_rad_s": result.final_rate_rad_s,
        "sector_angle_rad": result.sector_angle_rad,
        "turn_wall_time_s": turn_wall_s,
        "real_time_factor": result.turn_time_s / max(turn_wall_s, 1e-9),
    }


def _turn_rows(turn: dict, prefix: str = "") -> list:
    return [
        (prefix + "model", f"{turn['model']}{' + flywheel' if turn['with_flywheel'] else ''}"),
        (prefix + "result", turn["error"] + (f" ({turn['error_msg']})" if turn["error_msg"]
                                             else "")),
        (prefix + "turn time", f"{turn['turn_time_s']:.2f} s"),
        (prefix + "energy", f"{turn['energy_j'] / 1e3:.3f} kJ"),
        (prefix + "final error", f"{turn['final_error_rad']:.3e} rad"),
        (prefix + "final rate", f"{turn['final_rate_rad_s']:.3e} rad/s"),
        (prefix + "sector angle", f"{turn['sector_angle_rad']:.4f} rad"
                                  f" ({turn['sector_angle_rad'] / math.pi:.3f} pi)"),
        (prefix + "real-time factor",
         f"{turn['real_time_factor']:.0f} (simulated / wall, the turn)")]


def print_summary(summary: dict, stream=sys.stdout):
    if "sails" in summary:
        turns = [row for ns, t in summary["sails"].items() for row in _turn_rows(t, ns + ": ")]
    else:
        turns = _turn_rows(summary) + [
            ("turn wall time", f"{summary['turn_wall_time_s']:.2f} s")]
    rows = [
        ("scenario", summary["scenario"]), *turns,
        ("wall time", f"{summary['wall_time_s']:.2f} s"),
        ("run folder", summary["run_dir"]),
    ]
    if summary.get("recording"):
        rows.append(("recording", f"{summary['recording']}  (./sail replay FILE)"))
    if summary.get("report"):
        rows.append(("report", f"{summary['report']}  (opens in any browser, offline)"))
    if summary.get("plots"):
        folder = Path(summary["plots"][0]).parent
        rows.append(("plots", f"{folder}/: " + ", ".join(Path(p).name
                                                         for p in summary["plots"])))
    width = max(len(k) for k, _ in rows)
    for key, value in rows:
        print(f"  {key:<{width}}  {value}", file=stream)


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived: the run unwinds and stops its node processes."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_interrupted(signum, _frame):
    raise Interrupted(signum)


def main(argv=None) -> int:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _raise_interrupted)
    parser = ArgumentParser(prog="./sail run", description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", help="SCENARIO.yaml (a path, or a name in "
                        "scenarios/)")
    parser.add_argument("--demo", action="store_true",
                        help=f"run the default demo (scenarios/{DEMO_SCENARIO})")
    parser.add_argument("--json", action="store_true", help="print one JSON object only")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument("--output", default=None, help="run folder (default: runs/NAME-TIME)")
    parser.add_argument("--no-record", action="store_true",
                        help=f"no {RECORDING_FILE} (and so no plots)")
    parser.add_argument("--no-plots", action="store_true", help="record, but draw no plots "
                        "and no report")
    parser.add_argument("--live", action="store_true", help="serve the running graph over "
                        "the Foxglove WebSocket protocol (open ws://127.0.0.1:PORT in "
                        "Foxglove; layout docs/foxglove/sail.json)")
    parser.add_argument("--live-port", type=int, default=LIVE_PORT,
                        help=f"the port of --live (1-65535, default {LIVE_PORT})")
    args = parser.parse_args(argv)
    if not 1 <= args.live_port <= 65535:
        parser.error(f"--live-port = {args.live_port}: must be a port, 1-65535")
    if args.demo:
        path = scenarios_dir() / DEMO_SCENARIO
    elif args.scenario:
        path = find_scenario(args.scenario)
    else:
        parser.error("give a SCENARIO.yaml (or --demo)")
    try:
        sc = load_scenario(path)
        # The scenario's name is one folder name (scenario.RUN_NAME), so the default run
        # folder stays inside runs/; --output is the user's own choice of folder.
        run_dir = output_dir(args.output) if args.output else output_dir(
            Path("runs") / f"{sc.name}-{time.strftime('%Y%m%d-%H%M%S')}", "the run folder")
    except (ScenarioError, CliError) as exc:
        fail("run", exc)
    progress = Progress(enabled=not (args.quiet or args.json),
                        expected_time_s=None if (args.quiet or args.json)
                        else expected_turn_time_s(sc))
    if not args.json:
        print(f"running {sc.name}: {sc.description}".rstrip(": "), file=sys.stderr)
    try:
        if args.live and not args.json:
            print(f"live: Foxglove WebSocket on ws://127.0.0.1:{args.live_port}",
                  file=sys.stderr)
        summary = run(sc, run_dir.resolve(), progress, record=not args.no_record,
                      live_port=args.live_port if args.live else None)
    except (GraphTimeout, NodeDied, RuntimeError) as exc:
        print(f"run: {exc}", file=sys.stderr)
        return 1
    except Interrupted as exc:
        print(f"run: stopped by {signal.Signals(exc.signum).name}; the nodes were stopped",
              file=sys.stderr)
        return 128 + exc.signum
    summary["plots"] = []
    if not args.no_record and summary["recording"] is None:
        print(f"run: the recorder failed (exit code {summary['node_exit_codes'].get(RECORDER)}"
              f"; see {run_dir / 'logs' / (RECORDER + '.log')})", file=sys.stderr)
    elif summary["recording"] and not args.no_plots and not sc.sails:
        from sail_tools.plots import make_plots

        plots_wall0 = time.monotonic()
        summary["plots"] = [str(p) for p in make_plots(
            summary["recording"], run_dir.resolve() / "plots", title=sc.name,
            end_s=summary["turn_time_s"])]
        from sail_tools.report import write_report

        summary["report"] = str(write_report(summary["recording"], run_dir.resolve(), summary))
        summary["plots_wall_time_s"] = time.monotonic() - plots_wall0
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if args.json:
        print(json.dumps(summary))
    else:
        print_summary(summary)
    return 0 if summary["error_code"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
