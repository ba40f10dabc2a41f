"""Power monitor node: the energy books of the film switching (eq 21).

Subscribes to ``reflectivity_applied`` (what the plant held over each period, with the
switched area) and to the Reorient action's status (to open and close the books of a
turn). Publishes ``energy`` (sail_msgs/EnergyReport) once per booked period and
``/diagnostics`` (diagnostic_msgs/DiagnosticArray) every ``diagnostics_every`` periods
and whenever the level changes. The arithmetic is in :mod:`sail_controller.core.energy`.
"""

from __future__ import annotations

import sys

from action_msgs.msg import GoalStatus, GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sail_msgs.msg import EnergyReport, ReflectivityCommand

from .. import ros_params
from . import run
from ..core.energy import EnergyLedger

NS = 1_000_000_000

NODE_PARAMETERS = (
    ("switching_power_w_m2", 7.0, "w_s of eq (21): power per m^2 of switched film, W/m^2.",
     (0.0, 1e4)),
    ("power_budget_w", 10000.0, "Power above this raises an ERROR diagnostic, W.",
     (1e-6, 1e9)),
    ("diagnostics_every", 10, "Publish /diagnostics every this many periods.", (1, 1000000)),
    ("action_name", "reorient", "The Reorient action whose goals open a turn's books.", None),
)

_ACTIVE = (GoalStatus.STATUS_ACCEPTED, GoalStatus.STATUS_EXECUTING)


class PowerMonitorNode(Node):
    def __init__(self):
        super().__init__("power_monitor")
        self.cfg = ros_params.declare(self, NODE_PARAMETERS)
        self.ledger = EnergyLedger(self.cfg["switching_power_w_m2"])
        self.turn_goal = None
        self.refused = 0
        self.level = None
        # The books: every applied period and every report must arrive (no keep-last drops).
        books = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        status_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_energy = self.create_publisher(EnergyReport, "energy", books)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(ReflectivityCommand, "reflectivity_applied", self.on_applied,
                                 books)
        self.create_subscription(GoalStatusArray, f"{self.cfg['action_name']}/_action/status",
                                 self.on_status, status_qos)

    def on_status(self, msg: GoalStatusArray):
        executing = [s for s in msg.status_list if s.status in _ACTIVE]
        if executing:
            newest = max(executing, key=lambda s: (s.goal_info.stamp.sec,
                                                   s.goal_info.stamp.nanosec))
            goal_id = bytes(newest.goal_info.goal_id.uuid)
            if goal_id != self.turn_goal:
                self.turn_goal = goal_id
                # From the goal's first period on: everything booked from here.
                self.ledger.start_turn(self.ledger.integrated_to_ns)
        elif self.ledger.turn_active:
            self.ledger.end_turn()

    def on_applied(self, msg: ReflectivityCommand):
        start_ns = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        try:
            self.ledger.add_period(start_ns, msg.period_s, msg.switched_area_m2)
        except ValueError as exc:
            self.refused += 1
            self.get_logger().warn(f"refused applied-command report: {exc}")
            return
        end_ns = self.ledger.integrated_to_ns
        report = EnergyReport()
        report.header.stamp.sec, report.header.stamp.nanosec = divmod(end_ns, NS)
        report.power_w = self.ledger.power_w
        report.energy_j = self.ledger.energy_j
        report.turn_energy_j = self.ledger.turn_energy_j
        report.switched_area_m2 = self.ledger.switched_area_m2
        report.power_budget_w = self.cfg["power_budget_w"]
        self.pub_energy.publish(report)
        level = DiagnosticStatus.ERROR if self.ledger.power_w > self.cfg["power_budget_w"] \
            else DiagnosticStatus.OK
        if level != self.level or self.ledger.periods % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(report, level)

    def publish_diagnostics(self, report: EnergyReport, level: bytes):
        self.level = level
        status = DiagnosticStatus(
            level=level, name="sail/power_monitor", hardware_id="sail_film_switching",
            message=("power over budget" if level == DiagnosticStatus.ERROR else "ok"))
        status.values = [
            KeyValue(key="power_w", value=f"{report.power_w:.6g}"),
            KeyValue(key="power_budget_w", value=f"{report.power_budget_w:.6g}"),
            KeyValue(key="energy_j", value=f"{report.energy_j:.9g}"),
            KeyValue(key="turn_energy_j", value=f"{report.turn_energy_j:.9g}"),
            KeyValue(key="periods_booked", value=str(self.ledger.periods)),
            KeyValue(key="reports_refused", value=str(self.refused)),
        ]
        array = DiagnosticArray()
        array.header.stamp = report.header.stamp
        array.status = [status]
        self.pub_diag.publish(array)


def main(args=None):
    return run(PowerMonitorNode, "power_monitor", args)


if __name__ == "__main__":
    sys.exit(main())
