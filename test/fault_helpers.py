"""Fault injection: a scenario's graph with a client, a /diagnostics listener and a
recorder of what the plant applied, so that a test can kill, restart, stall and feed
nodes and then check what the graph did."""

from __future__ import annotations

import contextlib
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from sail_bringup.launch import Graph
from sail_bringup.reorient_client import send_goal, wait_for_result
from sail_bringup.run_scenario import graph_specs, make_goal, write_parameter_files
from sail_bringup.scenario import scenario_from_mapping
from sail_msgs.action import Reorient
from sail_msgs.msg import AppliedReflectivity, EnergyReport, ReflectivityCommand

HISTORY = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class FaultGraph:
    """The three nodes of a scenario (a mapping, see tools/scenario.py) and a probe."""

    def __init__(self, scenario: dict, run_dir, nodes=("plant", "power_monitor", "controller"),
                 recorder_args=None):
        """``recorder_args``: also start the recorder with these arguments."""
        self.sc = scenario_from_mapping(scenario)
        files = write_parameter_files(self.sc, run_dir)
        if recorder_args is not None:
            nodes = (*nodes, "recorder")
        specs = [s for s in graph_specs(self.sc, files, recorder_args) if s.name in nodes]
        self.graph = Graph(specs, log_dir=run_dir / "logs")
        self.run_dir = run_dir
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("fault_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.client = ActionClient(self.node, Reorient, "reorient")
        self.diagnostics = {}      # status name -> last DiagnosticStatus
        self.applied = {}          # (plant_run_id, start ns) -> AppliedReflectivity
        self.reports = []          # the power monitor's EnergyReports, in arrival order
        self.node.create_subscription(EnergyReport, "energy", self.reports.append,
                                      QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                                 reliability=ReliabilityPolicy.RELIABLE))
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 100)
        self.node.create_subscription(AppliedReflectivity, "reflectivity_applied",
                                      self._on_applied, HISTORY)

    def _on_diag(self, msg):
        for status in msg.status:
            self.diagnostics[status.name] = status

    def _on_applied(self, msg):
        t = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        self.applied[(msg.plant_run_id, t)] = msg

    # -- lifecycle ------------------------------------------------------------------
    def __enter__(self):
        self.graph.start()
        try:
            self.graph.wait_until_up(30.0, probe_node=self.node)
            self.wait_plant_announced()
        except BaseException:
            # A node that died at start-up must not leave the others running on the
            # domain: the next graph on it would hear two plants.
            self.__exit__(None, None, None)
            raise
        return self

    ANNOUNCED_KEYS = {"controller": ("sail/controller", "plant_run_id"),
                      "power_monitor": ("sail/power_monitor", "plant_announced")}

    def wait_plant_announced(self, timeout_s: float = 30.0) -> None:
        """With the plant in the graph: wait until the controller and the power monitor
        (those in it) say they believe the plant's run. A node's name is seen before its
        endpoints are matched: a goal sent then waited for the plant's sail_description
        past its state timeout under load (NO_STATE 'stalled at 0.000 s'), and a hostile
        writer made before it came had the monitor refuse the plant's announcement."""
        names = {spec.name for spec in self.graph.specs if not spec.namespace}
        if "plant" not in names:
            return
        wanted = [self.ANNOUNCED_KEYS[n] for n in sorted(names) if n in self.ANNOUNCED_KEYS]
        self.spin_until(lambda: all(self.value(*key) for key in wanted), timeout_s,
                        "the controller and the power monitor to hear the plant's run")

    @contextlib.contextmanager
    def apart(self, name: str, remap=None):
        """The scenario's node ``name`` started on its own, beside the graph (its files
        and ``logs`` in ``run_dir/name``, shown for a failed test), its topics remapped
        by ``remap``; yields its Graph once it is up, checks it has not died, stops it."""
        files = write_parameter_files(self.sc, self.run_dir / name)
        spec = next(s for s in graph_specs(self.sc, files) if s.name == name)
        spec.remap = dict(spec.remap or {}, **(remap or {}))
        graph = Graph([spec], log_dir=self.run_dir / name / "logs").start()
        try:
            graph.wait_until_up(30.0, probe_node=self.node)
            yield graph
            graph.check()
        finally:
            graph.stop()

    @contextlib.contextmanager
    def controller_through_relay(self, passes):
        """The scenario's controller started apart (:meth:`apart`), its commands on
        ``reflectivity_cmd_lossy`` and relayed by this probe to the plant's
        ``reflectivity_cmd`` when ``passes(msg, k)`` (``k``: the commands seen before
        it); yields the list of commands seen."""
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        out = self.node.create_publisher(ReflectivityCommand, "reflectivity_cmd", qos)
        seen = []

        def relay(msg):
            if passes(msg, len(seen)):
                out.publish(msg)
            seen.append(msg)
        self.node.create_subscription(ReflectivityCommand, "reflectivity_cmd_lossy", relay, qos)
        with self.apart("controller", {"reflectivity_cmd": "reflectivity_cmd_lossy"}):
            yield seen

    def __exit__(self, *exc):
        self._write_last_statuses()
        self.graph.stop()
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
        return False

    def _write_last_statuses(self) -> None:
        """The last /diagnostics status of each node, as this probe heard it, into
        ``logs/probe_statuses.log`` (test/conftest.py shows the logs of a failed test:
        a node's counts say what its log does not, a held period or a refusal)."""
        lines = []
        for name, status in sorted(self.diagnostics.items()):
            lines.append(f"{name}: level {int.from_bytes(status.level, 'little')} "
                         f"{status.message!r}")
            lines += [f"    {kv.key} = {kv.value[:200]}" for kv in status.values
                      if kv.value not in ("0", "", "no")]
        path = self.run_dir / "logs" / "probe_statuses.log"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("\n".join(lines) + "\n")

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def spin_until(self, predicate, timeout_s: float, what: str):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            value = predicate()
            if value:
                return value
            self.executor.spin_once(timeout_sec=0.02)
        raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")

    def value(self, status_name: str, key: str) -> str:
        status = self.diagnostics.get(status_name)
        values = {kv.key: kv.value for kv in status.values} if status else {}
        return values.get(key)

    # -- goals ----------------------------------------------------------------------
    def send_goal(self, goal=None, timeout_s: float = 30.0):
        """Send the scenario's goal (or ``goal``); return the goal handle."""
        assert self.client.wait_for_server(timeout_sec=timeout_s), "no reorient server"
        handle = send_goal(self.executor, self.client, goal or make_goal(self.sc),
                           timeout_s=timeout_s)
        assert handle.accepted
        return handle

    def result(self, handle, timeout_s: float = 120.0, during=None):
        """Wait for ``handle``'s result as the shipped client does (ABORTED if the
        controller leaves the graph); ``during()`` is called while waiting."""
        return wait_for_result(self.executor, self.client, handle, timeout_s=timeout_s,
                               during=during)

    def wait_books_settled(self, result, timeout_s: float = 20.0) -> None:
        """Wait until this probe's applied reports reach the end of the goal whose
        ``result`` came (the graph's first goal: a lockstep plant steps only for a goal,
        so the goal starts with the first period reported and lasts ``turn_time_s``), and
        the power monitor's books end there too, of the run the monitor books. A
        reference summed from the probe's reports before that is short of the monitor's
        (the probe lags: one period short of a goal's energy in a fresh-clone CI; and
        in another, the probe's reports and the monitor's last status both stopped 33 s
        short of a 718 s goal, equal and stale), and the monitor's total taken before it
        is short of the probe's."""
        turn_ns = round(result.turn_time_s * 1e9)

        def settled():
            booked_s, run = (self.value("sail/power_monitor", k)
                             for k in ("booked_to_s", "plant_run_id"))
            periods = [(t, t + round(m.period_s * 1e9)) for (r, t), m in self.applied.items()
                       if r == run]
            if booked_s is None or not periods:
                return False
            end = max(e for _, e in periods)
            return end - min(t for t, _ in periods) >= turn_ns \
                and round(float(booked_s) * 1e9) == end
        self.spin_until(settled, timeout_s,
                        "the monitor's books and the probe's applied reports to end together")

    def applied_energy_j(self, switching_power_w_m2: float, run_id=None,
                         before_ns=None) -> float:
        """Eq (21) summed over what the plant reported applying (of one plant run, and
        before a time, if given): the reference books."""
        return sum(switching_power_w_m2 * m.switched_area_m2 * m.period_s
                   for (run, t), m in self.applied.items()
                   if run_id in (None, run) and (before_ns is None or t < before_ns))

