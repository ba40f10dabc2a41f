"""Plant node: runs a sail model, owns simulated time, publishes what the sail does.

Publishes ``/clock``, ``sail_state`` (sail_msgs/SailState), ``imu`` (sensor_msgs/Imu,
body-mounted), ``film_shape`` (sail_msgs/FilmShape) and ``reflectivity_applied`` (the
pattern it actually held over each period, with its switched area). Subscribes to
``reflectivity_cmd``.

Time
----
- ``lockstep``: after publishing the state at t_k the plant waits for the command
  stamped t_k, then advances one control period. If that command has not come within
  ``lockstep_timeout_s`` of wall time, the ``hold_policy`` decides: ``hold_last``
  repeats the last pattern, ``safe`` holds the uniform film (no torque). Before the
  first command ever arrives the plant waits indefinitely, re-publishing the initial
  state every ``lockstep_timeout_s`` for nodes that join late. Runs are then
  deterministic: the same commands give bit-identical states.
- ``realtime``: one control period every ``control_period_s / speed_factor`` of wall
  time, with the newest command in force.

Safety
------
- Every command is validated (:mod:`sail_ros_common.validation`): frame N, finite numbers
  in range, a stamp the mode allows. A refusal is logged, counted in ``/diagnostics``
  and never applied.
- A command past its ``valid_until`` lapses to the safe pattern (the uniform film).
- Watchdog: when no command has been accepted for ``command_timeout_s`` of simulated
  time (a dead controller, a stalled link), the plant holds the safe pattern and says
  so; when commands come back it resumes from them and says so.
- Command source: commands carry their ``source`` (the issuing node's name). The plant
  follows one source at a time; while it is on the graph, commands from any other are
  refused (``accept_multiple_sources`` lifts that). More than one publisher on the
  command topic raises an ERROR diagnostic naming them.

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
from sail_core.refusals import RefusalCounts, Refused
from sail_msgs.msg import AppliedReflectivity, FilmShape, ReflectivityCommand, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos, validation
from sail_ros_common.diagnostics import ERROR, OK, WARN, Diagnostics
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters

from ..core.models import MODELS, make_plant

NODE_PARAMETERS = (
    ("model", "paper", "Plant model: the paper's reduced model or the 3-D multibody model.",
     MODELS),
    ("with_flywheel", False, "Carry the compensating flywheel.", None),
    ("mode", "lockstep", "lockstep: advance when the period's command arrives (deterministic); "
     "realtime: paced to wall time by speed_factor.", ("lockstep", "realtime")),
    ("control_period_s", 0.1, "Simulated time advanced per command, s.", (1e-3, 1000.0)),
    ("speed_factor", 1.0, "realtime mode: simulated seconds per wall second.", (1e-3, 1e6)),
    ("lockstep_timeout_s", 2.0, "lockstep mode: wall seconds to wait for a period's command "
     "before the hold policy decides, s.", (1e-3, 3600.0)),
    ("hold_policy", "hold_last", "lockstep mode: what to hold when a command is late: the "
     "last pattern, or the safe uniform film.", ("hold_last", "safe")),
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
)


class PlantNode(Node):
    def __init__(self):
        super().__init__("plant")
        cfg = declare_node_parameters(self, NODE_PARAMETERS)
        params = declare_sail_parameters(self)
        self.plant = make_plant(cfg["model"], params, cfg["with_flywheel"])
        self.cfg = cfg
        self.period_ns = round(cfg["control_period_s"] * 1e9)
        self.time_ns = 0
        self.run_id = uuid.uuid4().hex       # this simulation; time restarts with a new one
        self.state = self.plant.initial_state()
        self.safe = ReflectivityPattern.uniform(params.reflectivity_high)
        self.pattern = self.safe             # last pattern applied
        self.pattern_until_ns = 0            # its valid_until, 0 = none
        self.pending = None                  # lockstep: the command for the current period
        self.commanded = False               # lockstep: no hold policy before the first command
        self.periods = 0
        self.late_commands = 0               # lockstep periods run by the hold policy
        self.refusals = RefusalCounts()
        self.last_command_ns = None          # stamp of the last accepted command
        self.watchdog_tripped = False
        self.source = None                   # the command source followed
        self.cmd_publishers: list = []       # names of the command topic's publishers
        self.rng = np.random.default_rng(cfg["imu_seed"])
        self.film = self.plant.film_shape(self.state, self.pattern)   # (cause, FilmShape)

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
        self.sub_cmd = self.create_subscription(ReflectivityCommand, "reflectivity_cmd",
                                                self.on_command, qos.RELIABLE)
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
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
        if self.cfg["mode"] == "realtime":
            ahead, behind = self.period_ns, round(self.cfg["command_max_age_s"] * 1e9)
        else:
            ahead = behind = 0               # lockstep: only the current period's command
        try:
            pattern, stamp, until = validation.reflectivity_command(
                msg, self.time_ns, ahead, behind)
            self._check_source(msg.source)
        except Refused as exc:
            self.get_logger().warn(self.refusals.count(exc, "reflectivity command"),
                                   throttle_duration_sec=1.0)
            self.publish_diagnostics()
            return
        self.last_command_ns = stamp
        if self.watchdog_tripped:
            self.watchdog_tripped = False
            self.get_logger().info(f"commands are back (from {msg.source or '(unnamed)'} at "
                                   f"{stamp * 1e-9:.3f} s): resuming from them")
            self.publish_diagnostics()
        if self.cfg["mode"] == "realtime":
            self.pattern, self.pattern_until_ns = pattern, until
            return
        self.commanded = True
        self.pending = (pattern, until)
        self.advance()

    def _check_source(self, source: str) -> None:
        """Follow one command source; Refused(second_source) for another while the one
        followed is still publishing (unless accept_multiple_sources)."""
        if source == self.source or self.cfg["accept_multiple_sources"]:
            self.source = source
            return
        if self.source is not None and self.source in self._command_publishers():
            raise Refused(
                "second_source", f"source {source!r} is not {self.source!r}, the command "
                f"source followed (publishers on the topic: {', '.join(self.cmd_publishers)})")
        if self.source is not None:
            self.get_logger().warn(f"command source changed from {self.source!r} (gone from "
                                   f"the graph) to {source!r}")
        self.source = source

    def _command_publishers(self) -> list:
        """Fully qualified names of the nodes publishing on the command topic."""
        infos = self.get_publishers_info_by_topic(self.sub_cmd.topic_name)
        self.cmd_publishers = sorted(
            (i.node_namespace.rstrip("/") + "/" + i.node_name) for i in infos)
        return self.cmd_publishers

    def on_late(self):
        """lockstep: the period's command did not come in time; the hold policy decides.
        Until a first command has come, the plant waits: a run starts when its
        controller does, so its simulated history does not depend on start-up timing."""
        if not self.commanded:
            self.publish_state()     # the same instant again, for nodes that joined late
            return
        self.late_commands += 1
        if self.cfg["hold_policy"] == "safe":
            self.pending = (self.safe, 0)
        self.advance()

    # -- the step ------------------------------------------------------------------
    def advance(self):
        if self.pending is not None:
            self.pattern, self.pattern_until_ns = self.pending
            self.pending = None
        pattern = self.pattern
        if self.pattern_until_ns and self.time_ns >= self.pattern_until_ns:
            pattern = self.safe              # lapsed
        if self._watchdog():
            pattern = self.safe
        dt_s = self.period_ns * 1e-9
        self.state, area = self.plant.step(self.state, pattern, dt_s)
        self.pub_applied.publish(cv.applied_msg(
            pattern, self.time_ns, dt_s, area,
            "" if pattern is self.safe else (self.source or ""), self.run_id))
        self.time_ns += self.period_ns
        self.periods += 1
        self.publish_state(pattern)
        if self.periods % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(periodic=True)
        if self.cfg["mode"] == "lockstep":
            self.timer.reset()

    def _watchdog(self) -> bool:
        """True (and said once) when no command has been accepted for command_timeout_s."""
        if self.last_command_ns is None:
            return False                     # never commanded: the film is uniform anyway
        silent_ns = self.time_ns - self.last_command_ns
        if silent_ns <= round(self.cfg["command_timeout_s"] * 1e9):
            return False
        if not self.watchdog_tripped:
            self.watchdog_tripped = True
            self.get_logger().warn(
                f"no command since {self.last_command_ns * 1e-9:.3f} s "
                f"(> command_timeout_s = {self.cfg['command_timeout_s']} s): holding the "
                "safe pattern")
            self.publish_diagnostics()
        return True

    def publish_diagnostics(self, periodic: bool = False):
        """``sail/plant``: ERROR with two command publishers; WARN when the watchdog
        holds the safe pattern or an input was refused; OK otherwise."""
        publishers = self._command_publishers()
        if len(publishers) > 1:
            level = WARN if self.cfg["accept_multiple_sources"] else ERROR
            message = f"{len(publishers)} publishers on the command topic: " \
                + ", ".join(publishers)
        elif self.watchdog_tripped:
            level, message = WARN, "command watchdog: holding the safe pattern"
        elif self.refusals.total:
            level, message = WARN, self.refusals.last
        else:
            level, message = OK, "ok"
        self.diagnostics.publish(
            cv.time_msg_ns(self.time_ns), level, message, [
                ("time_s", f"{self.time_ns * 1e-9:.9f}"),
                ("plant_run_id", self.run_id),
                ("periods", self.periods),
                ("mode", self.cfg["mode"]),
                ("command_source", self.source if self.source is not None else "(none)"),
                ("command_publishers", ", ".join(publishers)),
                ("watchdog", "safe pattern" if self.watchdog_tripped else "ok"),
                ("periods_by_hold_policy", self.late_commands),
                *self.refusals.key_values()], periodic)

    def publish_state(self, pattern: "ReflectivityPattern | None" = None):
        pattern = pattern or self.pattern
        time_s = self.time_ns * 1e-9
        if self.periods % self.cfg["film_shape_every"] == 0:
            self.film = self.plant.film_shape(self.state, pattern)
            self.pub_film.publish(cv.film_shape_msg(*self.film, time_s,
                                                    self.plant.params.film_radius_m))
        obs = self.plant.observe(self.state, time_s, self.film[1])
        stamp = cv.time_msg_ns(self.time_ns)
        self.pub_clock.publish(Clock(clock=stamp))
        # The IMU costs a message per period: only when someone listens. Its noise is
        # drawn every period all the same, so a run's noise does not depend on who listens.
        imu = cv.imu_msg(obs, self.cfg["imu_orientation_stddev_rad"],
                         self.cfg["imu_rate_stddev_rad_s"], self.rng)
        if self.pub_imu.get_subscription_count() > 0:
            self.pub_imu.publish(imu)
        msg = cv.sail_state_msg(obs)
        msg.header.stamp = stamp
        self.pub_state.publish(msg)


def main(args=None):
    return run(PlantNode, "plant", args)


if __name__ == "__main__":
    sys.exit(main())
