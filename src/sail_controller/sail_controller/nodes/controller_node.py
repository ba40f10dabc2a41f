"""Controller node: serves the Reorient action by commanding sector reflectivity.

Subscribes to ``sail_state`` (the plant's truth; it also paces the controller: one
command per state, stamped with the state's time, as lockstep requires), optionally to
an external attitude estimate ``attitude_estimate`` (sensor_msgs/Imu, remappable), and
to ``energy`` (the power monitor's books, believed only from the books session it
announces on ``energy_session``). Publishes ``reflectivity_cmd``.

The goals' logic is :class:`~sail_controller.supervision.goal_supervisor.GoalSupervisor`,
the laws are in :mod:`sail_controller.core`; this node validates every input
(:mod:`sail_ros_common.validation`: a refusal is logged, counted on ``/diagnostics`` as
``sail/controller`` and never used), converts it, and publishes what the supervisor
answers. While no goal is active it sends nothing, so a lockstep plant waits.
"""

from __future__ import annotations

import dataclasses
import sys

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from sail_core.refusals import Refused
from sail_core.units import NS_PER_S as NS
from sail_core.units import wall_to_sim_ns
from sail_msgs.action import Reorient
from sail_msgs.msg import EnergyReport, ReflectivityCommand, SailDescription, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos, validation, writers
from sail_ros_common.diagnostics import Diagnostics
from sail_ros_common.guarded_node import GuardedNode
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters
from sail_ros_common.writers import contesting_writers, doubtful_writers, named_writers

from ..core.estimate import AttitudeEstimate
from ..core.model import MODEL_PARAMETER_NAMES
from ..core.reorient_action import ErrorCode
from ..supervision.announcement import writers_contest
from ..supervision.goal_io import Actions, Command, SupervisorSettings
from ..supervision.goal_supervisor import GoalSupervisor
from .controller_parameters import NODE_PARAMETERS, SETTABLE
from .reorient_request import feedback_msg, goal_of, result_msg

TICK_S = 1.0                 # wall seconds between stall checks
ENERGY_POLL_S = 0.05         # wall seconds between checks while a result waits for energy


class ControllerNode(GuardedNode):
    def __init__(self, **node_options):
        super().__init__("controller", **node_options)
        self.cfg = declare_node_parameters(self, NODE_PARAMETERS, SETTABLE, self._on_set)
        params = declare_sail_parameters(self, names=MODEL_PARAMETER_NAMES)
        self.supervisor = GoalSupervisor(params, SupervisorSettings(
            use_estimate=self.cfg["attitude_source"] == "estimate",
            **self._supervisor_values(self.cfg)))
        self.goals: dict = {}                # goal id -> (goal handle, Future of its result)
        self.last_state = None
        self.state_before_description = None  # a state that came before the description
        self.states = 0
        # Stale states dropped between goals; states and estimates before the first
        # /clock and before the plant's sail_description; goal requests heard.
        self.states_late = self.before_clock = self.before_description = self.goal_requests = 0
        self._energy_timer = None
        self.diagnostics = Diagnostics(self, "controller", "sail_controller")
        self.create_timer(TICK_S, self._tick_and_report, clock=self.steady, not_early=True)

        self.pub_cmd = self.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                             qos.RELIABLE)
        self.sub_state = self.create_subscription(SailState, "sail_state", self.on_state,
                                                  qos.LATCHED)
        self.description = None              # the plant's SailDescription, once it came
        self._configured = params
        self.sub_description = self.create_subscription(
            SailDescription, "sail_description", self.on_description, qos.LATCHED)
        # The monitor keeps its recent reports for late joiners: a report published before
        # this reader matched (discovery can lag seconds behind the node names) still comes.
        self.sub_energy = self.create_subscription(EnergyReport, "energy", self.on_energy,
                                                   qos.BOOKS_READER)
        self.sub_session = self.create_subscription(String, "energy_session",
                                                    self.on_books_session, qos.LATCHED)
        # A best-effort reader hears best-effort estimators (and matches every writer: the
        # single-writer rule counts its); the reliable one keeps a reliable writer's every
        # sample (the buffer drops the second copy).
        self.sub_estimates = [self.create_subscription(Imu, "attitude_estimate",
                                                       self.on_estimate, profile)
                              for profile in (qos.RELIABLE, qos.SENSOR_READER)
                              if self.supervisor.settings.use_estimate]
        # The action server's callbacks are guarded too: a request is always answered, a
        # goal whose execution raised ends ABORTED with the fault's message.
        self.server = ActionServer(self, Reorient, "reorient",
            execute_callback=self.guard(self.execute, "reorient execute", lambda: Reorient.Result(
                error_code=int(ErrorCode.ABORTED), error_msg=self.health.last_fault)),
            goal_callback=self.guard(self.on_goal, "reorient goal", lambda: GoalResponse.REJECT),
            cancel_callback=self.guard(self.on_cancel, "reorient cancel",
                                       lambda: CancelResponse.REJECT),
            goal_service_qos_profile=qos.ACTION_SERVICES,
            cancel_service_qos_profile=qos.ACTION_SERVICES,
            result_service_qos_profile=qos.ACTION_SERVICES,
            result_timeout=round(self.cfg["result_keep_s"]))
        self.get_logger().info(f"controller up: attitude from {self.cfg['attitude_source']}")

    def _supervisor_values(self, cfg: dict) -> dict:
        """The supervisor's settings among the node parameters ``cfg``."""
        names = {f.name for f in dataclasses.fields(SupervisorSettings)}
        values = {k: v for k, v in cfg.items() if k in names}
        if "estimate_tolerance_periods" in cfg:
            values["estimate_tolerance_s"] = (cfg["estimate_tolerance_periods"]
                                              * self.cfg["control_period_s"])
        return values

    def _on_set(self, changed: dict) -> None:
        """Settable parameters changed at run time (already checked)."""
        self.cfg.update(changed)
        self.supervisor.update(**self._supervisor_values(changed))
        self.get_logger().info(f"parameters set: {changed}")

    def _skew(self):
        """(now, ahead, behind) in ns for stamp checks against simulated time. A state
        (or its estimate) may lead by one control period more than the skew: the plant
        publishes the state of t_k+1 and the /clock of t_k+1 on separate topics, and the
        state can arrive first (with a period longer than the skew it was refused, and a
        lockstep plant then waited out its timeout: results depended on timing). While a
        goal is active the window reaches back to the last instant decided
        (:meth:`GoalSupervisor.behind_window_ns`)."""
        speed = self.description.speed_factor if self.description is not None else 0.0
        skew_ns = round(self.cfg["max_stamp_skew_s"] * NS) \
            + wall_to_sim_ns(self.cfg["max_latency_s"], speed)
        now_ns = self.get_clock().now().nanoseconds
        return (now_ns, skew_ns + self.supervisor.period_ns,
                self.supervisor.behind_window_ns(now_ns, skew_ns))

    def _refuse(self, exc: Refused, what: str) -> None:
        self.get_logger().warn(self.supervisor.refuse(exc, what, self.wall_ns()),
                               throttle_duration_sec=1.0)
        self.publish_diagnostics()

    # -- messages in ----------------------------------------------------------------
    def on_goal(self, request) -> GoalResponse:
        # Accept everything that parses; an unservable goal ends with INVALID_GOAL and
        # a message (a plain rejection could not say why).
        self.goal_requests += 1
        return GoalResponse.ACCEPT

    def on_cancel(self, handle) -> CancelResponse:
        self.supervisor.request_cancel(bytes(handle.goal_id.uuid), self.wall_ns())
        return CancelResponse.ACCEPT

    def on_description(self, msg: SailDescription) -> None:
        """The plant's sail: the model to use, or the one to compare with. One that would
        change the run or the model is refused while the topic has a second writer (a
        forged run, a forged film: the monitor's rule), and read again once it has one."""
        try:
            validation.sail_description(msg)
            plant_params = cv.description_parameters(msg)
            self.supervisor.announcement.check(
                f"plant run {msg.plant_run_id!r}", msg != self.description,
                self._description_contest(), msg)
        except Refused as exc:
            self._refuse(exc, "sail description")
            return
        except ValueError as exc:
            self._refuse(Refused("out_of_range", str(exc)), "sail description")
            return
        self.description = msg
        use_plant = self.cfg["model_source"] == "plant"
        compared = [n for n in MODEL_PARAMETER_NAMES if n in _overridden(self) or not use_plant]
        for line in self.supervisor.on_plant_description(
                msg.plant_run_id, msg.control_period_s, plant_params, self._configured,
                compared, use_plant, msg.max_schedule_s, msg.mode == "lockstep"):
            self.get_logger().error(line)
        self.publish_diagnostics()
        if self.state_before_description is not None:
            self.on_state(self.state_before_description)

    def _description_contest(self) -> str:
        """Why the plant's announcement cannot be believed now (a writer not yet named
        counts: a restarted plant's is read again once it is), or ""."""
        return writers_contest(self.sub_description.topic_name,
                               doubtful_writers(self, self.sub_description))

    def _check_writers(self) -> None:
        """The single-writer rule: one plant on sail_state, sail_description and /clock,
        one power monitor on energy and energy_session, one estimator on attitude_estimate,
        this controller alone on reflectivity_cmd (from endpoint discovery, which knows a
        writer before its first sample can arrive). At every state: the counts first (~1
        us a subscription's matched writers, ~7 us the graph's count of reflectivity_cmd's),
        the names (~60-110 us a topic) only for a topic with more than one writer."""
        command_topic = self.pub_cmd.topic_name
        self._apply(self.supervisor.on_writers({
            self.sub_state.topic_name: contesting_writers(self, self.sub_state),
            self.sub_description.topic_name: contesting_writers(self, self.sub_description),
            self.sub_energy.topic_name: contesting_writers(self, self.sub_energy),
            self.sub_session.topic_name: contesting_writers(self, self.sub_session),
            "/clock": self.clock_writers(),
            **{s.topic_name: contesting_writers(self, s) for s in self.sub_estimates[-1:]},
            command_topic: named_writers(self, command_topic)
            if self.count_publishers(command_topic) > 1 else []}, self.wall_ns(),
            announced_on=self.sub_description.topic_name))

    def _before_clock(self, exc: Refused) -> bool:
        """``exc`` refused a stamp ahead of this node's time before any /clock was
        believed: nothing to judge it by (the time reads 0; /clock and the state come on
        two topics, matched in either order). Dropped and counted, not refused (a 100x
        realtime turn had 217 estimates refused while discovery matched /clock)."""
        if exc.reason != "stamp_future" or self.clock_started:
            return False
        self.before_clock += 1
        self.get_logger().info("waiting for the first /clock", throttle_duration_sec=5.0)
        return True

    def _before_description(self) -> bool:
        """Before the plant's sail_description (model_source plant) a stamp cannot be
        judged: the plant's speed factor sets the window of a realtime one (a 100x turn
        had an estimate refused 6 s behind the time against a 2 s window, the speed not
        yet known). States wait for it (:meth:`on_description`); estimates are dropped
        and counted, the estimator sends more."""
        if self.cfg["model_source"] != "plant" or self.description is not None:
            return False
        self.before_description += 1
        self.get_logger().info("waiting for the sail_description", throttle_duration_sec=5)
        return True

    def on_state(self, state: SailState) -> None:
        self._check_writers()
        self.state_before_description = None
        if self._before_description():
            # Handled with the description: a lockstep plant waits on it (2 s, else).
            self.state_before_description = state
            return
        try:
            stamp_ns = validation.sail_state(state, *self._skew())
        except Refused as exc:
            if exc.reason == "stamp_past" and self.supervisor.goal_status != "active":
                # Between goals a lockstep plant does not wait for this controller (it
                # steps for the other sails it hosts): the states it fell behind on are
                # late, not bad, and are dropped.
                self.states_late += 1
                return
            if not self._before_clock(exc):
                self._refuse(exc, "sail state")
            return
        self.states += 1
        if self.states % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(periodic=True)
        self.last_state = state
        try:
            actions = self.supervisor.on_state(stamp_ns, cv.observation(state), self.wall_ns())
        except Refused as exc:
            self._refuse(exc, "sail state")
            return
        finally:
            self.supervisor.state_handled(self.wall_ns())
        self._apply(actions)

    def on_estimate(self, msg: Imu) -> None:
        if self._before_description():
            return
        try:
            stamp_ns, frame = validation.imu_estimate(msg, *self._skew(),
                                                      tuple(self.cfg["body_frame_ids"]))
            estimate = AttitudeEstimate(stamp_ns, frame, cv.quaternion(msg.orientation),
                                        cv.vector(msg.angular_velocity))
            actions = self.supervisor.on_estimate(
                estimate, self.wall_ns(), writers.doubtful_writers(self, self.sub_estimates[-1]))
        except Refused as exc:
            if not self._before_clock(exc):
                self._refuse(exc, "attitude estimate")
            return
        self._apply(actions)

    def on_energy(self, msg: EnergyReport) -> None:
        try:
            stamp_ns, energy_j, power_w, period_ns = validation.energy_report(msg)
            # Reports may lag (the monitor books behind the plant), never lead by more
            # than the period they close (stamped at its end: one control period, or the
            # interval of a schedule, whose start, or first period's end, the plant's
            # /clock said) and the skew.
            now_ns, ahead_ns, _ = self._skew()
            ahead_ns += max(period_ns - self.supervisor.period_ns, 0)
            validation.history_stamp_not_ahead("header.stamp", stamp_ns, now_ns, ahead_ns)
        except Refused as exc:
            self._refuse(exc, "energy report")
            return
        self._check_writers()
        try:
            actions = self.supervisor.on_energy(stamp_ns, energy_j, power_w, self.wall_ns(),
                                                msg.books_session, msg.books_contested,
                                                msg.plant_run_id, period_ns)
        except Refused as exc:
            self._refuse(exc, "energy report")
            return
        self._apply(actions)

    def on_books_session(self, msg: String) -> None:
        """The power monitor's announced books session."""
        try:
            session = validation.bounded_name("energy_session", msg.data,
                                              validation.MAX_SESSION_CHARS)
        except Refused as exc:
            self._refuse(exc, "books session")
            return
        self.supervisor.on_books_session(session)

    def _tick(self) -> None:
        self._check_writers()
        self._apply(self.supervisor.tick(self.wall_ns()))

    def _tick_and_report(self) -> None:
        """Once a wall second: the timeouts, the plant's announcement read again once a
        contest that refused it is over (not from its subscription's own callback), and
        the status (current when idle too)."""
        self._tick()
        if self.supervisor.announcement.reread_due(self._description_contest()):
            self.sub_description = self.subscribe_again(self.sub_description)
            self.supervisor.announcement.reread()
            self.get_logger().info("sail_description has one writer again: reading the "
                                   "plant's announcement again")
        self.publish_diagnostics(periodic=True)

    async def execute(self, handle):
        goal_id, future = bytes(handle.goal_id.uuid), Future()
        self.goals[goal_id] = (handle, future)
        self._apply(self.supervisor.start_goal(goal_id, goal_of(handle.request),
                                               self.wall_ns()))
        if handle.is_cancel_requested:
            self.supervisor.request_cancel(goal_id, self.wall_ns())
        if self.last_state is not None:
            self.on_state(self.last_state)    # the plant may already be waiting on us
        result = result_msg(await future)
        if result.error_code == ErrorCode.NONE:
            handle.succeed()
        elif result.error_code == ErrorCode.CANCELLED and handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.abort()
        self.get_logger().info(
            f"goal ended: code {result.error_code} {result.error_msg!r} after "
            f"{result.turn_time_s:.1f} s, {result.energy_j:.1f} J, error "
            f"{result.final_error_rad:.3g} rad")
        return result

    # -- messages out ---------------------------------------------------------------
    def _apply(self, actions: Actions) -> None:
        for command in actions.commands:
            self.pub_cmd.publish(self._command_msg(command))
        for goal_id, feedback in actions.feedback:
            if goal_id in self.goals:
                self.goals[goal_id][0].publish_feedback(feedback_msg(feedback))
        for goal_id, result in actions.results:
            _, future = self.goals.pop(goal_id, (None, None))
            if future is not None and not future.done():
                future.set_result(result)
        for line in actions.errors:
            self.get_logger().error(line)
        if self.supervisor.awaiting_energy and self._energy_timer is None:
            self._energy_timer = self.create_timer(ENERGY_POLL_S, self._tick, clock=self.steady)
        elif not self.supervisor.awaiting_energy and self._energy_timer is not None:
            self._energy_timer.cancel()
            self.destroy_timer(self._energy_timer)
            self._energy_timer = None

    def _command_msg(self, command: Command) -> ReflectivityCommand:
        # valid_until: command_valid_for_s after the start of its (schedule's) last period.
        valid_ns = round(self.cfg["command_valid_for_s"] * NS)
        last_ns = command.next_ns - self.supervisor.period_ns if command.next_ns \
            else command.stamp_ns
        return cv.command_msg(command.pattern, command.stamp_ns, self.get_fully_qualified_name(),
                              last_ns + valid_ns if valid_ns and not command.hold else 0,
                              command.next_ns)

    def publish_diagnostics(self, periodic: bool = False) -> None:
        """``sail/controller``: WARN once an input was refused, OK otherwise."""
        level, message = self.supervisor.status(self.wall_ns())
        self.diagnostics.publish(self.get_clock().now().to_msg(), level, message, [
            ("goal", self.supervisor.goal_status), ("states", self.states),
            ("last_command_s", f"{max(self.supervisor.processed_ns, 0) / NS:.9f}"),
            ("attitude_source", self.cfg["attitude_source"]),
            ("plant_run_id", self.supervisor.plant_session or ""),
            ("states_late", self.states_late), ("before_clock", self.before_clock),
            ("before_description", self.before_description), ("goal_requests", self.goal_requests),
            ("estimates_late", self.supervisor.estimates_late),
            *self.supervisor.refusals.key_values()], periodic)


def _overridden(node: Node) -> set:
    """Names of the parameters given to ``node`` from outside (a parameter file, -p)."""
    return set(getattr(node, "_parameter_overrides", {}))


def main(args=None):
    return run(ControllerNode, "controller", args)


if __name__ == "__main__":
    sys.exit(main())
