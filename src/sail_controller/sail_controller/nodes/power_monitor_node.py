"""Power monitor node: the energy books of the film switching (eq 21).

Subscribes to ``reflectivity_applied`` (what the plant held over each period, with the
switched area; transient local, so a monitor that starts or restarts late receives the
plant's recent history) and to the Reorient action's status (to open and close the
books of a turn). Publishes ``energy`` (sail_msgs/EnergyReport) once per booked period
and ``/diagnostics`` every ``diagnostics_every`` periods and whenever the level changes.

Restarts lose nothing: with ``checkpoint_path`` set, the books are written atomically
(:mod:`sail_ros_common.checkpoint`) every ``checkpoint_every_s`` of wall time and at
shutdown; a restarted monitor resumes from the checkpoint and books what the plant's
history says happened since, skipping the periods it had already booked. Time that
neither covers is a gap: booked around, reported as an ERROR, never papered over.
The arithmetic is in :mod:`sail_controller.core.energy`.
"""

from __future__ import annotations

import sys

import rclpy
from action_msgs.msg import GoalStatus, GoalStatusArray
from rclpy.node import Node

from sail_core.refusals import RefusalCounts, Refused
from sail_core.units import NS_PER_S as NS
from sail_msgs.msg import AppliedReflectivity, EnergyReport
from sail_ros_common import checkpoint, qos, validation
from sail_ros_common import conversions as cv
from sail_ros_common.diagnostics import ERROR, OK, WARN, Diagnostics
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters

from ..core.energy import EnergyLedger

NODE_PARAMETERS = (
    ("switching_power_w_m2", 7.0, "w_s of eq (21): power per m^2 of switched film, W/m^2.",
     (0.0, 1e4)),
    ("power_budget_w", 10000.0, "Power above this raises an ERROR diagnostic, W.",
     (1e-6, 1e9)),
    ("diagnostics_every", 10, "Publish /diagnostics every this many periods.", (1, 1000000)),
    ("action_name", "reorient", "The Reorient action whose goals open a turn's books.", None),
    ("checkpoint_path", "", "File for the books, written atomically; resumed from at "
     "start-up if present ('' = no checkpoint).", None),
    ("checkpoint_every_s", 0.5, "Wall seconds between checkpoints, s.", (0.01, 3600.0)),
    ("max_stamp_skew_s", 2.0, "Applied periods stamped more than this after the monitor's "
     "simulated time are refused (once a clock has come), s.", (0.0, 1e6)),
)

CHECKPOINT_KIND = "sail_power_monitor"

_ACTIVE = (GoalStatus.STATUS_ACCEPTED, GoalStatus.STATUS_EXECUTING)


class PowerMonitorNode(Node):
    def __init__(self):
        super().__init__("power_monitor")
        self.cfg = declare_node_parameters(self, NODE_PARAMETERS)
        self.ledger = EnergyLedger(self.cfg["switching_power_w_m2"])
        self.turn_goal = None
        self.refusals = RefusalCounts()
        self.resumed_from = ""
        if self.cfg["checkpoint_path"]:
            self._resume(self.cfg["checkpoint_path"])
        # The books: every applied period and every report must arrive; the plant and
        # this monitor keep their recent history for late joiners (sail_ros_common.qos).
        self.pub_energy = self.create_publisher(EnergyReport, "energy", qos.books_writer())
        self.diagnostics = Diagnostics(self, "sail/power_monitor", "sail_film_switching")
        self.create_subscription(AppliedReflectivity, "reflectivity_applied", self.on_applied,
                                 qos.BOOKS_READER)
        self.create_subscription(GoalStatusArray, f"{self.cfg['action_name']}/_action/status",
                                 self.on_status, qos.LATCHED)
        self._dirty = False
        if self.cfg["checkpoint_path"]:
            steady = rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)
            self.create_timer(self.cfg["checkpoint_every_s"], self.save, clock=steady)
        self.get_logger().info("power monitor up" + (f"; {self.resumed_from}"
                                                     if self.resumed_from else ""))

    # -- checkpoint -------------------------------------------------------------------
    def _resume(self, path: str) -> None:
        """Resume the books from ``path`` if it exists; ValueError (the node does not
        start, and the file is left as it is) if it is unreadable or does not fit."""
        payload = checkpoint.read(path, CHECKPOINT_KIND)
        if payload is None:
            return
        ledger = EnergyLedger.from_dict(payload.get("ledger", {}))
        if ledger.w_s != self.ledger.w_s:
            raise ValueError(f"checkpoint {path} was booked at switching_power_w_m2 = "
                             f"{ledger.w_s!r} W/m^2, not the {self.ledger.w_s!r} W/m^2 "
                             "configured: remove it to start new books")
        self.ledger = ledger
        goal = payload.get("turn_goal")
        self.turn_goal = bytes.fromhex(goal) if goal else None
        self.resumed_from = (f"resumed from checkpoint {path}: {ledger.energy_j:.9g} J booked "
                             f"up to {ledger.integrated_to_ns * 1e-9:.3f} s")

    def save(self) -> None:
        """Write the books to the checkpoint file (atomic), if anything changed."""
        if not self._dirty or not self.cfg["checkpoint_path"]:
            return
        checkpoint.write(self.cfg["checkpoint_path"], CHECKPOINT_KIND, {
            "ledger": self.ledger.to_dict(),
            "turn_goal": self.turn_goal.hex() if self.turn_goal else None})
        self._dirty = False

    def destroy_node(self):
        self.save()
        return super().destroy_node()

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
                self._dirty = True
        elif self.ledger.turn_active:
            self.ledger.end_turn()
            self._dirty = True

    def on_applied(self, msg: AppliedReflectivity):
        try:
            start_ns, period_s, area = validation.applied_period(msg)
            now = self.get_clock().now().nanoseconds
            if now > 0:   # the history may arrive before the first /clock: not judged then
                validation.stamp_within("header.stamp", start_ns, now,
                                        round(self.cfg["max_stamp_skew_s"] * NS), None)
            if self.ledger.new_plant_run(msg.plant_run_id):
                self.get_logger().error(
                    f"a new plant simulation ({msg.plant_run_id}): the plant restarted; "
                    f"the books go on from {self.ledger.energy_j:.9g} J")
            outcome = self.ledger.add_period(start_ns, period_s, area)
        except Refused as exc:
            self.get_logger().warn(self.refusals.count(exc, "applied-command report"))
            self.publish_diagnostics()
            return
        except ValueError as exc:     # straddles the books: cannot be booked exactly
            self.get_logger().warn(self.refusals.count(
                Refused("out_of_range", str(exc)), "applied-command report"))
            self.publish_diagnostics()
            return
        if outcome == "duplicate":
            return
        self._dirty = True
        if outcome == "gap":
            self.get_logger().error(
                f"the books have a gap: no applied-command report before "
                f"{start_ns * 1e-9:.3f} s; {self.ledger.gap_s:.3f} s of simulated time "
                "unreported in all")
        ledger = self.ledger
        self.pub_energy.publish(cv.energy_report_msg(
            ledger.integrated_to_ns, ledger.power_w, ledger.energy_j, ledger.turn_energy_j,
            ledger.switched_area_m2, self.cfg["power_budget_w"]))
        self.publish_diagnostics(periodic=True)

    def publish_diagnostics(self, periodic: bool = False):
        """The books' status: ERROR if power is over budget or the books have a gap,
        WARN if an input was refused, OK otherwise. Published when the level changes,
        on a refusal, and every ``diagnostics_every`` booked periods."""
        ledger = self.ledger
        if ledger.power_w > self.cfg["power_budget_w"]:
            level, message = ERROR, "power over budget"
        elif ledger.gap_s > 0.0:
            level, message = ERROR, f"books have a gap of {ledger.gap_s:.3f} s"
        elif self.refusals.total:
            level, message = WARN, self.refusals.last
        else:
            level, message = OK, "ok"
        if periodic and level == self.diagnostics.level \
                and ledger.periods % self.cfg["diagnostics_every"]:
            return
        self.diagnostics.publish(cv.time_msg_ns(ledger.integrated_to_ns), level, message, [
            ("power_w", f"{ledger.power_w:.6g}"),
            ("power_budget_w", f"{self.cfg['power_budget_w']:.6g}"),
            ("energy_j", f"{ledger.energy_j:.9g}"),
            ("turn_energy_j", f"{ledger.turn_energy_j:.9g}"),
            ("booked_to_s", f"{ledger.integrated_to_ns * 1e-9:.9f}"),
            ("periods_booked", ledger.periods),
            ("periods_replayed", ledger.duplicates),
            ("gap_s", f"{ledger.gap_s:.9g}"),
            ("resumed", self.resumed_from or "no"),
            ("plant_run_id", ledger.plant_run_id),
            ("plant_runs", ledger.plant_runs),
            *self.refusals.key_values()], periodic)


def main(args=None):
    return run(PowerMonitorNode, "power_monitor", args)


if __name__ == "__main__":
    sys.exit(main())
