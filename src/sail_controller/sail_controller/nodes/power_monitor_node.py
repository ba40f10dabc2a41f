"""Power monitor node: the energy books of the film switching (eq 21).

Subscribes to ``reflectivity_applied`` (what the plant held over each period, with the
switched area; transient local, so a monitor that starts or restarts late receives the
plant's recent history), to ``sail_description`` (the plant's announcement of its run,
its control period and its film, which judge each period) and to the Reorient action's
status (to open and close the books of a turn). Publishes ``energy``
(sail_msgs/EnergyReport) once per booked period, the books' session on
``energy_session`` (std_msgs/String, latched: readers believe only reports of it) and
``/diagnostics`` every ``diagnostics_every`` periods and whenever the level changes.
Discovery is asked for the writers of ``reflectivity_applied`` and ``sail_description``
at every period and every wall second: two or more, and the books are contested.

Restarts lose nothing: with ``checkpoint_path`` set, the books are written atomically
(:mod:`sail_ros_common.checkpoint`) every ``checkpoint_every_s`` of wall time and at
shutdown (a write that fails is an ERROR on ``/diagnostics``, retried; the books go on in
memory); a restarted monitor resumes from the checkpoint and books what the plant's
history says happened since, skipping the periods it had already booked. Time that
neither covers is a gap: booked around, reported as an ERROR, never papered over.
The logic is :class:`~sail_controller.supervision.power_monitor.PowerMonitor`; this node
validates, converts and publishes.
"""

from __future__ import annotations

import sys

from action_msgs.msg import GoalStatus, GoalStatusArray
from std_msgs.msg import String

from sail_core import optics
from sail_core.refusals import Refused
from sail_core.units import NS_PER_S as NS
from sail_core.units import wall_to_sim_ns
from sail_msgs.msg import AppliedReflectivity, EnergyReport, SailDescription
from sail_ros_common import checkpoint, qos, validation
from sail_ros_common import conversions as cv
from sail_ros_common.diagnostics import Diagnostics
from sail_ros_common.guarded_node import GuardedNode
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters
from sail_ros_common.writers import contesting_writers, doubtful_writers

from ..supervision.power_monitor import CHECKPOINT_KIND, PowerMonitor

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
     "simulated time are refused (once a clock has come), but for the one that starts "
     "where the books end, s.", (0.0, 1e6)),
    ("max_latency_s", 0.5, "A realtime plant's reports may lead this monitor's /clock by "
     "this much wall time: the stamp window widens by the simulated time that passes in "
     "it (the plant's speed factor, from sail_description, times this), s.", (0.0, 60.0)),
    ("refusal_warn_s", 10.0, "/diagnostics says WARN (ERROR for a gap in the books) for this "
     "many wall seconds after a refusal (the counts keep the history), s.", (0.0, 1e6)),
)

SETTABLE = ("power_budget_w", "diagnostics_every", "max_stamp_skew_s", "refusal_warn_s",
            "max_latency_s")
"""Thresholds settable while the node runs; w_s and the checkpoint are not."""

ACTIVE_STATUSES = (GoalStatus.STATUS_ACCEPTED, GoalStatus.STATUS_EXECUTING)
STATUS_EVERY_S = 1.0         # wall seconds between periodic /diagnostics when idle


class PowerMonitorNode(GuardedNode):
    def __init__(self, **node_options):
        super().__init__("power_monitor", **node_options)
        self.cfg = declare_node_parameters(self, NODE_PARAMETERS, SETTABLE, self._on_set)
        self.monitor = PowerMonitor(self.cfg["switching_power_w_m2"],
                                    self.cfg["power_budget_w"], self.cfg["diagnostics_every"])
        self.monitor.warn_ns = round(self.cfg["refusal_warn_s"] * NS)
        path = self.cfg["checkpoint_path"]
        if path:
            # An unreadable checkpoint, or one that does not fit, raises ValueError: the
            # node does not start, and the file is left as it is.
            payload = checkpoint.read(path, CHECKPOINT_KIND)
            if payload is not None:
                self.monitor.resume(payload, path)
        # The books: every applied period and every report must arrive; the plant and
        # this monitor keep their recent history for late joiners (sail_ros_common.qos).
        self.pub_energy = self.create_publisher(EnergyReport, "energy", qos.books_writer())
        self.pub_session = self.create_publisher(String, "energy_session", qos.LATCHED)
        self.pub_session.publish(String(data=self.monitor.books_session))
        self.diagnostics = Diagnostics(self, "power_monitor", "sail_film_switching")
        self.sub_applied = self.create_subscription(
            AppliedReflectivity, "reflectivity_applied", self.on_applied, qos.BOOKS_READER)
        self.create_subscription(GoalStatusArray, f"{self.cfg['action_name']}/_action/status",
                                 self.on_status, qos.LATCHED)
        self.speed_factor = 0.0               # the plant's, from its sail_description
        self.sub_description = self.create_subscription(
            SailDescription, "sail_description", self.on_description, qos.LATCHED)
        if path:
            self.create_timer(self.cfg["checkpoint_every_s"], self.save, clock=self.steady)
        # The status also goes out once a wall second, so an idle graph's is current.
        self.create_timer(STATUS_EVERY_S, self._check_writers_and_report, clock=self.steady,
                          not_early=True)
        resumed = self.monitor.resumed_from
        self.get_logger().info("power monitor up" + (f"; {resumed}" if resumed else ""))

    def _on_set(self, changed: dict) -> None:
        """Settable parameters changed at run time (already checked)."""
        self.cfg.update(changed)
        self.monitor.power_budget_w = self.cfg["power_budget_w"]
        self.monitor.diagnostics_every = self.cfg["diagnostics_every"]
        self.monitor.warn_ns = round(self.cfg["refusal_warn_s"] * NS)
        self.get_logger().info(f"parameters set: {changed}")
        self.publish_diagnostics()

    def save(self) -> None:
        """Write the books to the checkpoint file (atomic), if anything changed. A write
        that fails is an ERROR on /diagnostics; the books go on and the timer retries."""
        path = self.cfg["checkpoint_path"]
        if not self.monitor.dirty or not path:
            return
        try:
            checkpoint.write(path, CHECKPOINT_KIND, self.monitor.checkpoint_payload())
        except OSError as exc:
            self.get_logger().error(self.monitor.checkpoint_failed(
                f"{path}: {exc.strerror or exc}"), throttle_duration_sec=5.0)
            self.publish_diagnostics()
            return
        failed_before = bool(self.monitor.checkpoint_error)
        self.monitor.checkpoint_written()
        if failed_before:
            self.get_logger().info(f"checkpoint {path} written again")
            self.publish_diagnostics()

    def destroy_node(self):
        self.save()
        return super().destroy_node()

    def _check_writers_and_report(self) -> None:
        self._check_writers()
        if self.monitor.reread_due:
            # Not from a callback of the subscription itself (on_description checks the
            # writers too): here, once a wall second.
            self.sub_description = self.subscribe_again(self.sub_description)
            self.monitor.announcement.reread()
            self.get_logger().info("sail_description has one writer again: reading the "
                                   "plant's announcement again")
        self.publish_diagnostics(force=True)

    def _check_writers(self) -> None:
        """The single-writer rule on what the books believe (one plant): the matched
        writers' count first, the names only for a topic with more than one."""
        line = self.monitor.on_writers({
            sub.topic_name: contesting_writers(self, sub)
            for sub in (self.sub_applied, self.sub_description)},
            announced_on=self.sub_description.topic_name)
        if line:
            self.get_logger().error(line)
            self.publish_diagnostics()

    def on_description(self, msg: SailDescription) -> None:
        self._check_writers()
        try:
            validation.sail_description(msg)        # every array and string in bounds
            validation.bounded_name("plant_run_id", msg.plant_run_id)
            period_s = validation.in_range("control_period_s", msg.control_period_s,
                                           1e-9, 1e6, "s")
            area_m2 = optics.film_area_m2(cv.description_parameters(msg))
            released = self.monitor.on_description(
                msg.plant_run_id, period_s, area_m2, doubtful_writers(self, self.sub_description))
        except ValueError as exc:       # Refused, or the sail's ParameterError
            # No name but ``exc`` may hold the exception past this block: its traceback
            # holds this frame, whose locals would hold it again (a cycle only the
            # collector's rare full passes free, each with its message: a flood of
            # 1e5-name descriptions grew the monitor ~1 MB a message, test_soak).
            self.get_logger().warn(self.monitor.refuse(
                exc if isinstance(exc, Refused) else Refused("out_of_range", str(exc)),
                "sail description", self.wall_ns()))
            self.publish_diagnostics()
            return
        self.speed_factor = msg.speed_factor
        for held in released:
            self._book(*held)
        self.publish_diagnostics()

    def on_status(self, msg: GoalStatusArray) -> None:
        self.monitor.on_status(
            (cv.stamp_ns(s.goal_info.stamp), bytes(s.goal_info.goal_id.uuid))
            for s in msg.status_list if s.status in ACTIVE_STATUSES)

    def on_applied(self, msg: AppliedReflectivity) -> None:
        try:
            start_ns, period_s, area_m2 = validation.applied_period(msg)
            if not self.monitor.continues_books(start_ns, msg.plant_run_id):
                ahead_ns = round(self.cfg["max_stamp_skew_s"] * NS) \
                    + wall_to_sim_ns(self.cfg["max_latency_s"], self.speed_factor)
                validation.history_stamp_not_ahead(
                    "header.stamp", start_ns, self.get_clock().now().nanoseconds, ahead_ns)
        except Refused as exc:
            self.get_logger().warn(self.monitor.refuse(exc, wall_ns=self.wall_ns()))
            self.publish_diagnostics()
            return
        self._check_writers()
        self._book(start_ns, period_s, area_m2, msg.plant_run_id)

    def _book(self, start_ns: int, period_s: float, area_m2: float, run_id: str,
              came_contested: bool = False) -> None:
        """Book one validated period (``came_contested``: a released held period that
        came during a contest); publish the report it is due."""
        booking = self.monitor.on_applied(start_ns, period_s, area_m2, run_id, self.wall_ns(),
                                          came_contested)
        for line in booking.errors:
            self.get_logger().error(line)
        if booking.warning:
            self.get_logger().warn(booking.warning)
            self.publish_diagnostics()
        if not booking.report_due:
            return
        ledger = self.monitor.ledger
        self.pub_energy.publish(cv.energy_report_msg(
            ledger.integrated_to_ns, ledger.power_w, ledger.energy_j, ledger.turn_energy_j,
            ledger.switched_area_m2, self.monitor.power_budget_w, booking.contested,
            self.monitor.books_session, ledger.plant_run_id, period_s))
        self.publish_diagnostics(periodic=True)

    def publish_diagnostics(self, periodic: bool = False, force: bool = False) -> None:
        """The books' status (:meth:`PowerMonitor.status`), when it is due (``force``:
        the once-a-second report)."""
        level, message = self.monitor.status(self.wall_ns())
        if not force and not self.monitor.diagnostics_due(level, self.diagnostics.level,
                                                          periodic):
            return
        self.diagnostics.publish(cv.time_msg_ns(self.monitor.ledger.integrated_to_ns),
                                 level, message, self.monitor.key_values(),
                                 periodic)


def main(args=None):
    return run(PowerMonitorNode, "power_monitor", args)


if __name__ == "__main__":
    sys.exit(main())
