"""`./sail run SCENARIO.yaml` and `./sail demo`: run one scenario through the node graph.

Starts the plant, the controller and the power monitor as separate processes with
parameter files written for the run, waits for the graph, sends the Reorient goal,
shows progress, and prints the result. Turn time and energy come from the graph: the
controller's result, whose energy is the power monitor's books over DDS.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from pathlib import Path

import rclpy
import yaml
from builtin_interfaces.msg import Duration
from rclpy.action import ActionClient
from rclpy.signals import SignalHandlerOptions
from visualization_msgs.msg import MarkerArray

from sail_core.units import seconds_to_ns
from sail_msgs.action import Reorient
from sail_ros_common import qos
from sail_ros_common.conversions import PHASE_NAMES, stamp_ns

from .launch import Graph, GraphTimeout, NodeDied, wait_for_subscriber, wait_until_wired
from .launch_file import load_launch_file
from .paths import find_scenario, launch_file, scenarios_dir
from .reorient_client import ResultTimeout, wait_for_result
from .scenario import Scenario, ScenarioError, load_scenario

DEMO_SCENARIO = "closed_loop_flywheel.yaml"
ERROR_NAMES = {v: k for k, v in vars(Reorient.Result).items()
               if k.isupper() and isinstance(v, int)}


def write_parameter_files(sc: Scenario, run_dir: Path) -> dict:
    """One ROS parameter file per node; returns ``{node name: path}``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for node, values in (("plant", sc.plant_parameters()),
                         ("controller", sc.controller_parameters()),
                         ("power_monitor", sc.power_monitor_parameters()),
                         (MARKERS, sc.markers_parameters())):
        path = run_dir / f"{node}.yaml"
        path.write_text(yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=True))
        files[node] = path
    return files


RECORDER = "recorder"
MARKERS = "sail_markers"
RECORDING_FILE = "recording.mcap"
LIVE_PORT = 8765
"""The Foxglove app's default port for a WebSocket connection."""


def graph_specs(sc: Scenario, files: dict, recorder_args: "list | None" = None) -> list:
    """The nodes of ``sail_bringup/launch/sail.launch.yaml`` with the run's parameter
    files: plant, power monitor and controller; with ``recorder_args`` also the recorder
    (first, so that it stops last) and the markers node."""
    import shlex

    extra = recorder_args is not None
    return load_launch_file(launch_file(), {
        "plant_params": str(files["plant"]),
        "power_monitor_params": str(files["power_monitor"]),
        "controller_params": str(files["controller"]),
        "attitude_estimate": "imu" if sc.estimator else "attitude_estimate",
        "markers": str(extra).lower(), "markers_params": str(files[MARKERS]),
        "record": str(extra).lower(),
        "recorder_args": shlex.join(recorder_args or [])})


def graph_edges(sc: Scenario, with_markers: bool = False) -> list:
    """``(topic, publisher node, subscriber node)`` of the README's diagram."""
    markers = [("/sail_state", "plant", MARKERS), ("/reflectivity_applied", "plant", MARKERS)]
    edges = (markers if with_markers else []) + [("/reflectivity_cmd", "controller", "plant"),
             ("/sail_state", "plant", "controller"),
             ("/reflectivity_applied", "plant", "power_monitor"),
             ("/energy", "power_monitor", "controller"),
             ("/reorient/_action/status", "controller", "power_monitor")]
    if sc.estimator:
        edges.append(("/imu", "plant", "controller"))
    return edges


def wait_for_last_markers(executor, graph: Graph, drawn_ns: list, end_ns: int,
                          period_ns: int, timeout_s: float = 30.0) -> bool:
    """Spin until the markers node has drawn the last array of a turn that ended at
    ``end_ns`` (``drawn_ns``: the stamps heard so far); False after ``timeout_s``.

    Nothing in the lockstep loop waits for that node, so under load it lags the plant,
    and stopping the graph at the result would cut the recording's last arrays. It draws
    on the first pattern at or after its last array + ``period_ns``, and the plant reports
    the pattern held at the end instant too: the last stamp s has s >= end or s + period
    > end."""
    deadline = time.monotonic() + timeout_s
    while not drawn_ns or (drawn_ns[-1] < end_ns and drawn_ns[-1] + period_ns <= end_ns):
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
        graph.check()
    return True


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

    params = SailParameters.from_mapping(sc.parameters)
    if sc.goal.get("target") == "turn_angle":
        params = params.replace(turn_angle_rad=sc.goal["turn_angle_rad"])
    if sc.goal.get("sector_angle_rad"):
        params = params.replace(sector_angle_rad=sc.goal["sector_angle_rad"])
    try:
        turn = turn_with_flywheel if sc.with_flywheel else turn_without_flywheel
        return turn(params).turn_time_s
    except (ValueError, ArithmeticError):
        return None


def run(sc: Scenario, run_dir: Path, progress: Progress, record: bool = False,
        live_port: "int | None" = None) -> dict:
    """Run ``sc`` through a fresh graph; return the summary (see README).

    ``record``: a recorder process writes every topic to ``run_dir/recording.mcap`` and
    ``run_dir/metadata.yaml`` (a bag directory, see :mod:`sail_tools.recorder`);
    ``live_port``: it serves them over the Foxglove WebSocket protocol on that port. With
    either, the markers node draws the sail in 3-D, and the goal is sent once the
    recorder listens on every topic.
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
    client = ActionClient(node, Reorient, "reorient")
    recorder_args = (["--output", str(run_dir / RECORDING_FILE)] if record else []) + \
        (["--live-port", str(live_port)] if live_port is not None else [])
    specs = graph_specs(sc, files, recorder_args or None)
    graph = Graph(specs, log_dir=run_dir / "logs").start()
    start_error = {}
    try:
        graph.wait_until_up(30.0, probe_node=node)
        if not client.wait_for_server(timeout_sec=30.0):
            raise GraphTimeout("the controller's reorient action server did not appear")
        wait_until_wired(node, graph, graph_edges(sc, with_markers=bool(recorder_args)))
        if recorder_args:
            wait_for_subscriber(node, graph, RECORDER)
            drawn_ns = []
            node.create_subscription(MarkerArray, "sail_markers", lambda m: drawn_ns.append(
                stamp_ns(m.markers[0].header.stamp)), qos.BOOKS_READER)

        def on_feedback(msg):
            start_error.setdefault("rad", msg.feedback.remaining_error_rad)
            progress.update(msg.feedback, start_error.get("rad"))

        turn_wall0 = time.monotonic()
        sent = client.send_goal_async(make_goal(sc), feedback_callback=on_feedback)
        deadline = wall0 + sc.max_wall_time_s
        while not sent.done():
            executor.spin_once(timeout_sec=0.1)
            graph.check()
        handle = sent.result()
        if not handle.accepted:
            raise RuntimeError("the controller rejected the goal")
        try:
            # A node that dies raises NodeDied (graph.check); a controller that leaves
            # the graph otherwise ends the goal ABORTED (reorient_client).
            result = wait_for_result(executor, client, handle,
                                     timeout_s=max(deadline - time.monotonic(), 0.0),
                                     during=graph.check)
        except ResultTimeout:
            handle.cancel_goal_async()
            raise GraphTimeout(
                f"no result after max_wall_time_s = {sc.max_wall_time_s} s") from None
        turn_wall_s = time.monotonic() - turn_wall0
        if recorder_args:
            markers_period_s = yaml.safe_load(files[MARKERS].read_text())[MARKERS][
                "ros__parameters"]["markers_period_s"]
            if not wait_for_last_markers(executor, graph, drawn_ns,
                                         seconds_to_ns(result.turn_time_s),
                                         seconds_to_ns(markers_period_s)):
                print("run: the markers node had not drawn the end of the turn within 30 s;"
                      " the recording's 3-D view stops early", file=sys.stderr)
    finally:
        progress.close()
        codes = graph.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    return {
        "scenario": sc.name,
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
        "wall_time_s": time.monotonic() - wall0,
        "turn_wall_time_s": turn_wall_s,
        "real_time_factor": result.turn_time_s / max(turn_wall_s, 1e-9),
        "node_exit_codes": codes,
        "run_dir": str(run_dir),
        "recording": str(run_dir / RECORDING_FILE) if record and codes.get(RECORDER) == 0
        else None,
    }


def print_summary(summary: dict, stream=sys.stdout):
    rows = [
        ("scenario", summary["scenario"]),
        ("model", f"{summary['model']}{' + flywheel' if summary['with_flywheel'] else ''}"),
        ("result", summary["error"] + (f" ({summary['error_msg']})" if summary["error_msg"]
                                       else "")),
        ("turn time", f"{summary['turn_time_s']:.2f} s"),
        ("energy", f"{summary['energy_j'] / 1e3:.3f} kJ"),
        ("final error", f"{summary['final_error_rad']:.3e} rad"),
        ("final rate", f"{summary['final_rate_rad_s']:.3e} rad/s"),
        ("sector angle", f"{summary['sector_angle_rad']:.4f} rad"
                         f" ({summary['sector_angle_rad'] / math.pi:.3f} pi)"),
        ("wall time", f"{summary['wall_time_s']:.2f} s (the turn: "
                      f"{summary['turn_wall_time_s']:.2f} s)"),
        ("real-time factor", f"{summary['real_time_factor']:.0f} (simulated / wall, the turn)"),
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
    parser = argparse.ArgumentParser(prog="./sail run", description=__doc__.split("\n\n")[0])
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
                        help=f"the port of --live (default {LIVE_PORT})")
    args = parser.parse_args(argv)
    if args.demo:
        path = scenarios_dir() / DEMO_SCENARIO
    elif args.scenario:
        path = find_scenario(args.scenario)
    else:
        parser.error("give a SCENARIO.yaml (or --demo)")
    try:
        sc = load_scenario(path)
    except ScenarioError as exc:
        print(f"run: {exc}", file=sys.stderr)
        return 2
    run_dir = Path(args.output) if args.output else \
        Path("runs") / f"{sc.name}-{time.strftime('%Y%m%d-%H%M%S')}"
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
    elif summary["recording"] and not args.no_plots:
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
