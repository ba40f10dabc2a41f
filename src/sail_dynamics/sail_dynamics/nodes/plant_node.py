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

A command past its ``valid_until`` lapses to the safe pattern.
"""

from __future__ import annotations

import sys

import numpy as np
import rclpy
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sail_msgs.msg import FilmShape, ReflectivityCommand, SailState
from sensor_msgs.msg import Imu

from .. import conversions as cv
from ..core.command import ReflectivityPattern
from ..core.params import ParameterError
from ..core.plants import MODELS, make_plant
from ..ros_params import declare_node_parameters, declare_sail_parameters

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
        self.state = self.plant.initial_state()
        self.safe = ReflectivityPattern.uniform(params.reflectivity_high)
        self.pattern = self.safe             # last pattern applied
        self.pattern_until_ns = 0            # its valid_until, 0 = none
        self.pending = None                  # lockstep: the command for the current period
        self.commanded = False               # lockstep: no hold policy before the first command
        self.periods = 0
        self.late_commands = 0
        self.refused_commands = 0
        self.rng = np.random.default_rng(cfg["imu_seed"])
        self.film = self.plant.film_shape(self.state, self.pattern)   # (cause, FilmShape)

        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # The energy books are fed from reflectivity_applied: no sample may be lost.
        books = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_clock = self.create_publisher(Clock, "/clock", reliable)
        self.pub_state = self.create_publisher(SailState, "sail_state", latched)
        self.pub_imu = self.create_publisher(Imu, "imu", reliable)
        self.pub_film = self.create_publisher(FilmShape, "film_shape", latched)
        self.pub_applied = self.create_publisher(ReflectivityCommand, "reflectivity_applied",
                                                 books)
        self.create_subscription(ReflectivityCommand, "reflectivity_cmd", self.on_command,
                                 reliable)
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
        try:
            pattern = cv.pattern_from_command(msg)
        except ValueError as exc:
            self.refused_commands += 1
            self.get_logger().warn(f"refused reflectivity command: {exc}")
            return
        stamp = cv.stamp_ns(msg.header.stamp)
        until = cv.stamp_ns(msg.valid_until)
        if self.cfg["mode"] == "realtime":
            if stamp <= self.time_ns + self.period_ns:
                self.pattern, self.pattern_until_ns = pattern, until
            return
        if stamp == self.time_ns:
            self.commanded = True
            self.pending = (pattern, until)
            self.advance()
        elif stamp < self.time_ns:
            self.late_commands += 1          # for a period already run: ignore
        else:
            self.refused_commands += 1
            self.get_logger().warn(f"refused reflectivity command stamped {stamp} ns, ahead "
                                   f"of simulated time {self.time_ns} ns")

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
        dt_s = self.period_ns * 1e-9
        area = self.plant.switched_area_m2(self.state, pattern, dt_s)
        self.pub_applied.publish(cv.command_msg(pattern, self.time_ns, switched_area_m2=area,
                                                period_s=dt_s))
        self.state = self.plant.step(self.state, pattern, dt_s)
        self.time_ns += self.period_ns
        self.periods += 1
        self.publish_state(pattern)
        if self.cfg["mode"] == "lockstep":
            self.timer.reset()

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
        msg = cv.sail_state_msg(obs, self.plant.name, self.plant.has_flywheel)
        msg.header.stamp = stamp
        self.pub_state.publish(msg)


def main(args=None):
    rclpy.init(args=args)
    try:
        node = PlantNode()
    except (ParameterError, InvalidParameterValueException, ValueError) as exc:
        print(f"plant: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
