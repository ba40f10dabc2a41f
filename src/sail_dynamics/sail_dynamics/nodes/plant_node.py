"""Plant node: runs a sail model, owns simulated time, publishes what the sail does.

Publishes ``/clock``, ``sail_state`` (sail_msgs/SailState), ``imu`` (sensor_msgs/Imu,
body-mounted), ``film_shape`` (sail_msgs/FilmShape) and ``reflectivity_applied`` (the
pattern it actually held over each period, with its switched area). Subscribes to
``reflectivity_cmd``.

Which pattern is held over each period (lockstep and realtime modes, the hold policy,
lapse past ``valid_until``, the command watchdog, following one command source) and the
``/diagnostics`` level are decided by the ROS-free
:class:`~sail_dynamics.supervision.command_arbiter.CommandArbiter`; the model is a
:class:`~sail_dynamics.core.plant.Plant` of :func:`~sail_dynamics.core.models.make_plant`.
This node validates each command (:mod:`sail_ros_common.validation`: frame N, finite
numbers in range, a stamp in the arbiter's window), passes it on, steps the model and
publishes. In lockstep the same commands give bit-identical states.

``/diagnostics`` (``sail/plant``) every ``diagnostics_every`` periods and on a change.
"""

from __future__ import annotations

import sys
import uuid

import numpy as np
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from sail_core.pattern import ReflectivityPattern
from sail_core.refusals import Refused
from sail_core.units import NS_PER_S, wall_to_sim_ns
from sail_msgs.msg import (
    AppliedReflectivity,
    FilmShape,
    ReflectivityCommand,
    SailDescription,
    SailState,
)
from sail_ros_common import conversions as cv
from sail_ros_common import qos, validation
from sail_ros_common.diagnostics import Diagnostics
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters

from ..core.models import MODELS, make_plant
from ..supervision.command_arbiter import HOLD_POLICIES, MODES, CommandArbiter

NODE_PARAMETERS = (
    ("model", "paper", "Plant model: the paper's reduced model or the 3-D multibody model.",
     MODELS),
    ("with_flywheel", False, "Carry the compensating flywheel.", None),
    ("mode", "lockstep", "lockstep: advance when the period's command arrives (deterministic); "
     "realtime: paced to wall time by speed_factor.", MODES),
    ("control_period_s", 0.1, "Simulated time advanced per command, s.", (1e-3, 1000.0)),
    ("speed_factor", 1.0, "realtime mode: simulated seconds per wall second.", (1e-3, 1e6)),
    ("lockstep_timeout_s", 2.0, "lockstep mode: wall seconds to wait for a period's command "
     "before the hold policy decides, s.", (1e-3, 3600.0)),
    ("hold_policy", "hold_last", "lockstep mode: what to hold when a command is late: the "
     "last pattern, or the safe uniform film.", HOLD_POLICIES),
    ("film_shape_every", 10, "Publish film_shape every this many periods.", (1, 1000000)),
    ("imu_orientation_stddev_rad", 0.0, "IMU orientation noise, 1-sigma per axis, rad "
     "(0: truth).", (0.0, 1.0)),
    ("imu_rate_stddev_rad_s", 0.0, "IMU rate noise, 1-sigma per axis, rad/s (0: truth).",
     (0.0, 1.0)),
    ("imu_seed", 1, "Seed of the IMU noise generator (runs repeat exactly).", (0, 2**31 - 1)),
    ("command_timeout_s", 1.0, "Watchdog: simulated seconds without an accepted command "
     "after which the safe pattern is held, s.", (1e-3, 1e6)),
    ("command_max_age_s", 1.0, "realtime mode: oldest command stamp accepted, simulated "
     "seconds before now, s (lockstep accepts only the current period's).", (0.0, 1e6)),
    ("accept_multiple_sources", False, "Accept commands from any source, not only the "
     "one followed.", None),
    ("applied_history_depth", qos.MAX_HISTORY_DEPTH, "Periods of reflectivity_applied kept "
     "for late-joining or restarted subscribers (the power monitor).",
     (1, qos.MAX_HISTORY_DEPTH)),
    ("diagnostics_every", 10, "Publish /diagnostics every this many periods.", (1, 1000000)),
    ("max_latency_s", 0.5, "realtime mode: the wall-time latency a command may have; the "
     "stamp window widens by the simulated time that passes in it (speed_factor times "
     "this), s.", (0.0, 60.0)),
    ("refusal_warn_s", 10.0, "/diagnostics says WARN while a command was refused less than "
     "this many wall seconds ago (the counts keep the history), s.", (0.0, 1e6)),
)

SETTABLE = ("command_timeout_s", "command_max_age_s", "diagnostics_every", "film_shape_every",
            "refusal_warn_s", "max_latency_s")
"""Thresholds settable while the node runs; the model, its sail and the mode are not."""


class PlantNode(Node):
    """The adapter: messages in, :class:`CommandArbiter` and model calls, messages out."""

    def __init__(self):
        super().__init__("plant")
        cfg = declare_node_parameters(self, NODE_PARAMETERS, SETTABLE, self._on_set)
        params = declare_sail_parameters(self)
        self.plant = make_plant(cfg["model"], params, cfg["with_flywheel"])
        self.cfg = cfg
        self.period_ns = round(cfg["control_period_s"] * NS_PER_S)
        self.time_ns = 0
        self.run_id = uuid.uuid4().hex       # this simulation; time restarts with a new one
        self.state = self.plant.initial_state()
        self.arbiter = CommandArbiter(
            cfg["mode"], self.period_ns, ReflectivityPattern.uniform(params.reflectivity_high),
            round(cfg["command_timeout_s"] * NS_PER_S), cfg["hold_policy"],
            round(cfg["command_max_age_s"] * NS_PER_S), cfg["accept_multiple_sources"])
        self._set_arbiter_timing()
        self.rng = np.random.default_rng(cfg["imu_seed"])
        self.film = self.plant.film_shape(self.state, self.arbiter.pattern)  # (cause, shape)

        self.pub_clock = self.create_publisher(Clock, "/clock", qos.RELIABLE)
        self.pub_state = self.create_publisher(SailState, "sail_state", qos.LATCHED)
        self.pub_imu = self.create_publisher(Imu, "imu", qos.RELIABLE)
        self.pub_film = self.create_publisher(FilmShape, "film_shape", qos.LATCHED)
        # The energy books are fed from reflectivity_applied; its recent history is kept
        # for a power monitor that joins or restarts late.
        self.pub_applied = self.create_publisher(
            AppliedReflectivity, "reflectivity_applied",
            qos.books_writer(cfg["applied_history_depth"]))
        self.diagnostics = Diagnostics(self, "sail/plant", f"sail_plant_{self.plant.name}")
        # The one description of the sail, for the controller and any other node.
        self.pub_description = self.create_publisher(SailDescription, "sail_description",
                                                     qos.LATCHED)
        self.pub_description.publish(cv.description_msg(
            params, self.plant.name, self.plant.has_flywheel, cfg["mode"],
            cfg["control_period_s"], cfg["speed_factor"] if cfg["mode"] == "realtime" else 0.0,
            self.run_id))
        self.sub_cmd = self.create_subscription(ReflectivityCommand, "reflectivity_cmd",
                                                self.on_command, qos.RELIABLE)
        self.steady = steady = RosClock(clock_type=ClockType.STEADY_TIME)
        # The status also goes out once a wall second, so an idle plant's is current.
        self.create_timer(1.0, lambda: self.publish_diagnostics(periodic=True), clock=steady)
        if cfg["mode"] == "lockstep":
            self.timer = self.create_timer(cfg["lockstep_timeout_s"], self.on_late, clock=steady)
        else:
            self.timer = self.create_timer(cfg["control_period_s"] / cfg["speed_factor"],
                                           self.advance, clock=steady)
        self.publish_state()
        self.get_logger().info(
            f"plant up: model={cfg['model']} flywheel={cfg['with_flywheel']} "
            f"mode={cfg['mode']} period={cfg['control_period_s']} s")

    # -- inputs --------------------------------------------------------------------
    def on_command(self, msg: ReflectivityCommand):
        try:
            pattern, stamp, until = validation.reflectivity_command(
                msg, self.time_ns, *self.arbiter.stamp_window_ns())
            accepted = self.arbiter.command(pattern, stamp, until, msg.source,
                                            self._command_publishers)
        except Refused as exc:
            self.get_logger().warn(self.arbiter.refuse(exc, self.steady.now().nanoseconds),
                                   throttle_duration_sec=1.0)
            self.publish_diagnostics()
            return
        self._log(accepted.notices)
        if accepted.status_changed:
            self.publish_diagnostics()
        if accepted.advance:
            self.advance()

    def _on_set(self, changed: dict) -> None:
        """Settable parameters changed at run time (already checked)."""
        self.cfg.update(changed)
        self._set_arbiter_timing()
        self.get_logger().info(f"parameters set: {changed}")

    def _set_arbiter_timing(self) -> None:
        a, cfg = self.arbiter, self.cfg
        a.command_timeout_ns = round(cfg["command_timeout_s"] * NS_PER_S)
        a.command_max_age_ns = round(cfg["command_max_age_s"] * NS_PER_S)
        a.refusal_warn_ns = round(cfg["refusal_warn_s"] * NS_PER_S)
        a.latency_ns = wall_to_sim_ns(cfg["max_latency_s"], cfg["speed_factor"]) \
            if cfg["mode"] == "realtime" else 0

    def _command_publishers(self) -> list:
        """Fully qualified names of the nodes publishing on the command topic."""
        infos = self.get_publishers_info_by_topic(self.sub_cmd.topic_name)
        return sorted((i.node_namespace.rstrip("/") + "/" + i.node_name) for i in infos)

    def _log(self, notices):
        # One call site per severity: rclpy refuses a call site that changes severity.
        for notice in notices:
            if notice.level == "warn":
                self.get_logger().warn(notice.text)
            else:
                self.get_logger().info(notice.text)

    def on_late(self):
        """lockstep: the period's command did not come in time; the arbiter's hold
        policy decides, or, before any command, the same instant is published again for
        nodes that joined late."""
        if self.arbiter.late():
            self.advance()
        else:
            self.publish_state()

    # -- the step ------------------------------------------------------------------
    def advance(self):
        period = self.arbiter.period(self.time_ns)
        if period.notices:
            self._log(period.notices)
            self.publish_diagnostics()
        dt_s = self.period_ns * 1e-9
        self.state, area = self.plant.step(self.state, period.pattern, dt_s)
        start_ns = self.time_ns
        self.time_ns += self.period_ns
        # The new instant goes out first, so that a subscriber judging the stamps of what
        # follows (the state, the books) against its clock is not one period behind.
        self._publish_clock()
        self.pub_applied.publish(cv.applied_msg(
            period.pattern, start_ns, dt_s, area, period.source, self.run_id))
        self.publish_state(period.pattern, clock_sent=True)
        if self.arbiter.periods % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(periodic=True)
        if self.cfg["mode"] == "lockstep":
            self.timer.reset()

    def publish_diagnostics(self, periodic: bool = False):
        """``sail/plant`` with the arbiter's level, message and key-values."""
        d = self.arbiter.diagnostic(self._command_publishers(), self.steady.now().nanoseconds)
        self.diagnostics.publish(
            cv.time_msg_ns(self.time_ns), d.level, d.message, [
                ("time_s", f"{self.time_ns * 1e-9:.9f}"),
                ("plant_run_id", self.run_id), *d.values], periodic)

    def _publish_clock(self):
        self.pub_clock.publish(Clock(clock=cv.time_msg_ns(self.time_ns)))

    def publish_state(self, pattern: "ReflectivityPattern | None" = None,
                      clock_sent: bool = False):
        pattern = pattern or self.arbiter.pattern
        time_s = self.time_ns * 1e-9
        if self.arbiter.periods % self.cfg["film_shape_every"] == 0:
            self.film = self.plant.film_shape(self.state, pattern)
            self.pub_film.publish(cv.film_shape_msg(*self.film, time_s,
                                                    self.plant.params.film_radius_m))
        obs = self.plant.observe(self.state, time_s, self.film[1])
        if not clock_sent:
            self._publish_clock()
        # The IMU costs a message per period: only when someone listens. Its noise is
        # drawn every period all the same, so a run's noise does not depend on who listens.
        imu = cv.imu_msg(obs, self.cfg["imu_orientation_stddev_rad"],
                         self.cfg["imu_rate_stddev_rad_s"], self.rng)
        if self.pub_imu.get_subscription_count() > 0:
            self.pub_imu.publish(imu)
        msg = cv.sail_state_msg(obs)
        msg.header.stamp = cv.time_msg_ns(self.time_ns)
        self.pub_state.publish(msg)


def main(args=None):
    return run(PlantNode, "plant", args)


if __name__ == "__main__":
    sys.exit(main())
