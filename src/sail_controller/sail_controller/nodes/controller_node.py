"""Controller node: serves the Reorient action by commanding sector reflectivity.

Subscribes to ``sail_state`` (the plant's truth; it also paces the controller: one
command per state, stamped with the state's time, as lockstep requires), optionally
to an external attitude estimate ``attitude_estimate`` (sensor_msgs/Imu, remappable),
and to ``energy`` (the power monitor's books). Publishes ``reflectivity_cmd``.

While no goal is active the controller sends nothing, so a lockstep plant waits (and
its hold policy applies); the laws themselves are in :mod:`sail_controller.core.reorient`.

Every input is validated (:mod:`sail_dynamics.validation`); a refusal is logged,
counted on ``/diagnostics`` (``sail/controller``) and never used. If the plant's
simulated time goes back (the plant was restarted), the goal in progress ends ABORTED.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import rclpy
from builtin_interfaces.msg import Duration, Time
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import Imu

from sail_core.params import SailParameters
from sail_core.refusals import RefusalCounts, Refused
from sail_core.units import NS_PER_S as NS
from sail_msgs.action import Reorient
from sail_msgs.msg import EnergyReport, ReflectivityCommand, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos, validation
from sail_ros_common.diagnostics import OK, WARN, Diagnostics
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters

from ..core import reorient as core

PHASES = {"accelerate": Reorient.Feedback.PHASE_ACCELERATE,
          "coast": Reorient.Feedback.PHASE_COAST, "brake": Reorient.Feedback.PHASE_BRAKE,
          "hold": Reorient.Feedback.PHASE_HOLD, "control": Reorient.Feedback.PHASE_CONTROL,
          "free_turn": Reorient.Feedback.PHASE_FREE_TURN}

SAIL_MODEL_PARAMETERS = tuple(
    (name, float(getattr(core.SailModel(), name)),
     f"The controller's model of the sail: {name} (same name, unit and checks as the "
     "plant's).",
     (-1e12, 1e12))
    for name in core.SailModel.__dataclass_fields__)

NODE_PARAMETERS = (
    ("control_period_s", 0.1, "Control period, s: must equal the plant's.", (1e-3, 1000.0)),
    ("attitude_source", "truth", "truth: attitude from sail_state; estimate: from the "
     "sensor_msgs/Imu on attitude_estimate (frame_id 'despun' for N, or 'body' for B, "
     "which then needs sail_state's spin phase).", ("truth", "estimate")),
    ("arrive_tol_rad", 2e-3, "Closed loop: arrived when the error is below this, rad.",
     (1e-9, 1.0)),
    ("rate_tol_rad_s", 2e-5, "Closed loop: and the spin axis' rate is below this, rad/s.",
     (1e-12, 1.0)),
    ("command_valid_for_s", 5.0, "valid_until = stamp + this, s (0: no limit).",
     (0.0, 1e6)),
    ("feedback_every", 10, "Publish action feedback every this many periods.", (1, 1000000)),
    ("energy_wait_s", 30.0, "Wall seconds to wait for the power monitor's report of the "
     "goal's last period before reporting the result, s.", (0.0, 600.0)),
    ("max_stamp_skew_s", 2.0, "Inputs stamped more than this before or after the "
     "controller's simulated time are refused, s.", (0.0, 1e6)),
    ("diagnostics_every", 10, "Publish /diagnostics every this many states.", (1, 1000000)),
    ("state_timeout_s", 10.0, "A goal ends ABORTED when no sail state has come for this "
     "many wall seconds (a stalled plant or clock), s.", (0.1, 3600.0)),
)


def _t_ns(stamp: Time) -> int:
    return stamp.sec * NS + stamp.nanosec


def _vec(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z])


class ActiveGoal:
    """The goal being served and its books."""

    def __init__(self, handle, goal: core.Goal):
        self.handle, self.goal = handle, goal
        self.law = None
        self.sector = 0.0
        self.start_ns = None
        self.end_ns = None
        self.last_feedback = (0, 0.0)        # (stamp ns, energy J) at the previous feedback
        self.periods = 0
        self.result_future = Future()
        self.result = None


class ControllerNode(Node):
    def __init__(self):
        super().__init__("controller")
        self.cfg = declare_node_parameters(self, NODE_PARAMETERS)
        model_values = declare_node_parameters(self, SAIL_MODEL_PARAMETERS)
        # The sail parameters among them get the plant's checks (ranges, cross-checks).
        sail_names = {spec.name for spec in SailParameters.specs()}
        SailParameters.from_mapping({k: v for k, v in model_values.items() if k in sail_names})
        self.model = core.SailModel(**model_values)
        self.period_ns = round(self.cfg["control_period_s"] * NS)
        self.active: "ActiveGoal | None" = None
        self.estimate = None
        self.waiting_state = None
        self.processed_ns = -1               # the last instant a command was sent for
        self.energy_by_stamp: dict = {}
        self.last_state = None
        self.last_command = None             # the last command sent, for a re-send
        self._energy_timer = None
        self.steady = rclpy.clock.Clock(clock_type=rclpy.clock.ClockType.STEADY_TIME)
        self.refusals = RefusalCounts()
        self.states = 0
        self.diagnostics = Diagnostics(self, "sail/controller", "sail_controller")
        self._last_state_wall_ns = None
        self.create_timer(1.0, self._check_stall, clock=self.steady)

        self.pub_cmd = self.create_publisher(ReflectivityCommand, "reflectivity_cmd",
                                             qos.RELIABLE)
        self.create_subscription(SailState, "sail_state", self.on_state, qos.LATCHED)
        # The monitor keeps its recent reports for late joiners: a report published before
        # this reader matched (discovery can lag seconds behind the node names) still comes.
        self.create_subscription(EnergyReport, "energy", self.on_energy, qos.BOOKS_READER)
        if self.cfg["attitude_source"] == "estimate":
            self.create_subscription(Imu, "attitude_estimate", self.on_estimate, qos.RELIABLE)
        self.server = ActionServer(
            self, Reorient, "reorient", execute_callback=self.execute,
            goal_callback=self.on_goal, cancel_callback=lambda _: CancelResponse.ACCEPT)
        self.get_logger().info(f"controller up: attitude from {self.cfg['attitude_source']}")

    # -- inputs --------------------------------------------------------------------
    def on_goal(self, request) -> GoalResponse:
        # Accept everything that parses; an unservable goal ends with INVALID_GOAL and
        # a message (a plain rejection could not say why).
        return GoalResponse.ACCEPT

    def _refuse(self, exc: Refused, what: str) -> None:
        self.get_logger().warn(self.refusals.count(exc, what), throttle_duration_sec=1.0)
        self.publish_diagnostics()

    def _skew(self):
        """(now, ahead, behind) in ns for stamp checks against simulated time."""
        skew = round(self.cfg["max_stamp_skew_s"] * NS)
        return self.get_clock().now().nanoseconds, skew, skew

    def on_energy(self, msg: EnergyReport):
        # Stamped at the end of the period booked: energy_j is the total up to the stamp.
        try:
            stamp, energy, power = validation.energy_report(msg)
            # Reports may lag (the monitor books behind the plant), never lead by more
            # than the period they close (stamped at its end) and the skew.
            now, ahead, _ = self._skew()
            validation.stamp_within("header.stamp", stamp, now, ahead + self.period_ns, None)
        except Refused as exc:
            self._refuse(exc, "energy report")
            return
        self.energy_by_stamp[stamp] = (energy, power)
        self._maybe_finish()

    def energy_between(self, start_ns: int, end_ns: int) -> "float | None":
        """Energy booked by the power monitor over [start_ns, end_ns), J; None if its
        reports of those periods have not come yet. The total at start_ns is that of
        the first period's report less that period's energy (its power is constant)."""
        if end_ns <= start_ns:
            return 0.0
        first = self.energy_by_stamp.get(start_ns + self.period_ns)
        last = self.energy_by_stamp.get(end_ns)
        if first is None or last is None:
            return None
        start_total = first[0] - first[1] * self.period_ns / NS
        return last[0] - start_total

    def on_estimate(self, msg: Imu):
        try:
            validation.imu_estimate(msg, *self._skew())
        except Refused as exc:
            self._refuse(exc, "attitude estimate")
            return
        self.estimate = msg
        waiting = self.waiting_state
        if waiting is not None and _t_ns(waiting.header.stamp) == _t_ns(msg.header.stamp):
            self.waiting_state = None
            self.on_state(waiting)

    def measurement(self, state: SailState) -> core.Measurement:
        q = state.q_despun_to_inertial
        q_n = np.array([q.x, q.y, q.z, q.w])
        omega_n = _vec(state.omega_despun_rad_s)
        momentum = _vec(state.momentum_total_n_m_s)
        if self.cfg["attitude_source"] == "estimate" and self.estimate is not None:
            q_n, omega_n, momentum = self._from_estimate(state)
        return core.Measurement(_t_ns(state.header.stamp) / NS, q_n, omega_n, momentum,
                                model=state.model, has_flywheel=state.has_flywheel)

    def _from_estimate(self, state: SailState):
        """The despun attitude and rate, and the momentum, from the external estimate."""
        est = self.estimate
        q = np.array([est.orientation.x, est.orientation.y, est.orientation.z,
                      est.orientation.w])
        w = _vec(est.angular_velocity)
        if est.header.frame_id != "despun":   # body frame: take out the spin phase
            phase = state.spin_phase_rad
            half = -0.5 * phase
            rz = np.array([0.0, 0.0, math.sin(half), math.cos(half)])
            x1, y1, z1, w1 = q
            x2, y2, z2, w2 = rz
            q = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                          w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                          w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                          w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])
            c, s = math.cos(phase), math.sin(phase)
            spin = w[2]
            w = np.array([c * w[0] - s * w[1], s * w[0] + c * w[1], 0.0])
        else:
            spin = state.spin_rate_rad_s
        rot = core.rotation_matrix(q)
        z = rot[:, 2]
        wheel = self.model.flywheel_momentum_ratio if state.has_flywheel else 0.0
        inertia = self.model.transverse_inertia_kg_m2(state.has_flywheel)
        momentum = (self.model.inertia_spin_kg_m2 * spin * (1.0 - wheel) * z
                    + inertia * (rot @ np.array([w[0], w[1], 0.0])))
        return q, np.array([w[0], w[1], 0.0]), momentum

    # -- the loop ------------------------------------------------------------------
    def on_state(self, state: SailState):
        try:
            stamp = validation.sail_state(state, *self._skew())
        except Refused as exc:
            self._refuse(exc, "sail state")
            return
        self.states += 1
        self._last_state_wall_ns = self.steady.now().nanoseconds
        if self.states % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(periodic=True)
        if stamp < self.processed_ns:
            self._plant_restarted(stamp)
        self.last_state = state
        g = self.active
        if g is None or g.end_ns is not None:
            return
        if stamp <= self.processed_ns:
            # An instant already answered, re-published: a lockstep plant still waiting
            # for it did not get the command (lost before the topics had matched).
            if stamp == self.processed_ns and self.last_command is not None:
                self.pub_cmd.publish(self.last_command)
            return
        if self.cfg["attitude_source"] == "estimate" and (
                self.estimate is None or _t_ns(self.estimate.header.stamp) != stamp):
            # The estimate of this instant has not come yet (topics are not ordered):
            # pairing it with an older one would misplace the sector by the spin since.
            self.waiting_state = state
            return
        meas = self.measurement(state)
        if g.law is None:
            try:
                g.law, g.sector = core.plan(
                    g.goal, meas, self.model, self.cfg["control_period_s"],
                    self.cfg["arrive_tol_rad"], self.cfg["rate_tol_rad_s"])
            except core.GoalError as exc:
                self._end(g, stamp, exc.code, str(exc), meas, 0.0)
                return
            g.start_ns = stamp
            g.last_feedback = (stamp, 0.0)
        self.processed_ns = stamp
        elapsed_s = (stamp - g.start_ns) / NS
        decision = g.law.decide(meas)
        if g.handle.is_cancel_requested:
            self._end(g, stamp, Reorient.Result.CANCELLED, "cancelled by the client", meas,
                      decision.error_rad)
        elif decision.done:
            self._end(g, stamp, Reorient.Result.NONE, "", meas, decision.error_rad)
        elif 0.0 < g.goal.time_allowance_s <= elapsed_s:
            self._end(g, stamp, Reorient.Result.TIMEOUT,
                      f"time allowance of {g.goal.time_allowance_s} s ran out "
                      f"{decision.error_rad:.4g} rad from the target", meas, decision.error_rad)
        else:
            self._command(decision.pattern, stamp)
            g.periods += 1
            if g.periods % self.cfg["feedback_every"] == 0:
                self._feedback(g, stamp, decision)

    def _plant_restarted(self, stamp_ns: int) -> None:
        """Simulated time went back: a new plant. The goal in progress cannot go on."""
        message = (f"the plant's simulated time went back from {self.processed_ns / NS:.3f} s "
                   f"to {stamp_ns / NS:.3f} s: the plant was restarted")
        self.get_logger().error(message)
        self._abort(message)
        self.processed_ns = -1

    def _check_stall(self) -> None:
        """A goal in progress whose plant has gone silent (in wall time) ends ABORTED."""
        g = self.active
        if g is None or g.end_ns is not None or g.start_ns is None \
                or self._last_state_wall_ns is None:
            return
        silent_s = (self.steady.now().nanoseconds - self._last_state_wall_ns) / NS
        if silent_s > self.cfg["state_timeout_s"]:
            message = (f"no sail state for {silent_s:.1f} s of wall time (state_timeout_s = "
                       f"{self.cfg['state_timeout_s']} s): the plant or its clock stalled at "
                       f"{self.processed_ns / NS:.3f} s")
            self.get_logger().error(message)
            self._abort(message)

    def _abort(self, message: str) -> None:
        """End the goal in progress ABORTED, without waiting for its energy."""
        g = self.active
        if g is None or g.end_ns is not None or g.start_ns is None:
            return
        nan = float("nan")
        g.end_ns = self.processed_ns
        energy = self.energy_between(g.start_ns, g.end_ns)   # as far as booked, if it is
        g.result = Reorient.Result(error_code=Reorient.Result.ABORTED, error_msg=message,
                                   turn_time_s=(self.processed_ns - g.start_ns) / NS,
                                   energy_j=nan if energy is None else energy,
                                   final_error_rad=nan, final_rate_rad_s=nan,
                                   sector_angle_rad=g.sector)
        g.result_future.set_result(g.result)

    def publish_diagnostics(self, periodic: bool = False) -> None:
        """``sail/controller``: WARN once an input was refused, OK otherwise."""
        g = self.active
        goal = "none" if g is None else ("ended" if g.end_ns is not None else "active")
        level, message = (WARN, self.refusals.last) if self.refusals.total else (OK, "ok")
        stamp = self.get_clock().now().to_msg()
        self.diagnostics.publish(stamp, level, message, [
            ("goal", goal), ("states", self.states),
            ("last_command_s", f"{max(self.processed_ns, 0) / NS:.9f}"),
            ("attitude_source", self.cfg["attitude_source"]),
            *self.refusals.key_values()], periodic)

    def _command(self, pattern: core.Pattern, stamp_ns: int):
        valid = round(self.cfg["command_valid_for_s"] * NS)
        msg = cv.command_msg(pattern, stamp_ns, self.get_fully_qualified_name(),
                             stamp_ns + valid if valid else 0)
        self.pub_cmd.publish(msg)
        self.last_command = msg

    def _feedback(self, g: ActiveGoal, stamp_ns: int, decision: core.Decision):
        fb = Reorient.Feedback()
        fb.remaining_error_rad = float(decision.error_rad)
        elapsed = stamp_ns - g.start_ns
        fb.time_elapsed = Duration(sec=elapsed // NS, nanosec=elapsed % NS)
        latest = max(self.energy_by_stamp, default=g.start_ns)
        fb.energy_j = self.energy_between(g.start_ns, latest) or 0.0
        # The mean power booked since the previous feedback: a sector that pulses period
        # by period would alias into 0 W or full power if sampled.
        t_prev, e_prev = g.last_feedback
        fb.power_w = (fb.energy_j - e_prev) / ((latest - t_prev) / NS) if latest > t_prev \
            else 0.0
        g.last_feedback = (latest, fb.energy_j)
        fb.phase = PHASES[decision.phase]
        g.handle.publish_feedback(fb)

    def _end(self, g: ActiveGoal, stamp_ns: int, code: int, message: str,
             meas: core.Measurement, error_rad: float):
        """Stop commanding; the result goes out once the energy of the last period is in."""
        self._command(core.Pattern.uniform(self.model.reflectivity_high), stamp_ns)
        g.end_ns = stamp_ns
        if g.start_ns is None:
            g.start_ns = stamp_ns
        res = Reorient.Result()
        res.error_code = code
        res.error_msg = message
        res.turn_time_s = (stamp_ns - g.start_ns) / NS
        res.final_error_rad = float(error_rad) if g.law is None else float(
            core.angle_between(meas.spin_axis, g.law.target))
        omega = meas.omega_inertial_rad_s
        res.final_rate_rad_s = float(np.linalg.norm(omega))
        res.sector_angle_rad = float(g.sector)
        g.result = res
        self._wall_deadline_ns = self.steady.now().nanoseconds \
            + round(self.cfg["energy_wait_s"] * NS)
        self._maybe_finish()
        if not g.result_future.done():
            self._energy_timer = self.create_timer(0.05, self._maybe_finish, clock=self.steady)

    def _maybe_finish(self):
        g = self.active
        if g is None or g.result is None or g.result_future.done():
            return
        energy = self.energy_between(g.start_ns, g.end_ns)
        if energy is None and self.steady.now().nanoseconds < self._wall_deadline_ns:
            return
        if energy is not None:
            g.result.energy_j = energy
        else:
            g.result.energy_j = float("nan")
            g.result.error_msg = (g.result.error_msg + "; " if g.result.error_msg else "") + \
                "no energy report from the power monitor for the goal's periods"
        if self._energy_timer is not None:
            self._energy_timer.cancel()
            self.destroy_timer(self._energy_timer)
            self._energy_timer = None
        g.result_future.set_result(g.result)

    async def execute(self, handle):
        req = handle.request
        goal = core.Goal(
            target_type=req.target_type, strategy=req.strategy,
            target_sun_angle_rad=req.target_sun_angle_rad,
            target_spin_axis=(req.target_spin_axis.x, req.target_spin_axis.y,
                              req.target_spin_axis.z),
            target_turn_angle_rad=req.target_turn_angle_rad,
            sector_angle_rad=req.sector_angle_rad,
            time_allowance_s=req.time_allowance.sec + req.time_allowance.nanosec * 1e-9)
        if self.active is not None and not self.active.result_future.done():
            old = self.active
            old.result = old.result or Reorient.Result(
                error_code=Reorient.Result.ABORTED, error_msg="superseded by a newer goal")
            old.result_future.set_result(old.result)
        g = ActiveGoal(handle, goal)
        self.energy_by_stamp.clear()
        self.active = g
        if self.last_state is not None:
            self.on_state(self.last_state)    # the plant may already be waiting on us
        result = await g.result_future
        if result.error_code == Reorient.Result.NONE:
            handle.succeed()
        elif result.error_code == Reorient.Result.CANCELLED and handle.is_cancel_requested:
            handle.canceled()
        else:
            handle.abort()
        self.get_logger().info(
            f"goal ended: code {result.error_code} {result.error_msg!r} after "
            f"{result.turn_time_s:.1f} s, {result.energy_j:.1f} J, error "
            f"{result.final_error_rad:.3g} rad")
        return result


def main(args=None):
    return run(ControllerNode, "controller", args)


if __name__ == "__main__":
    sys.exit(main())
