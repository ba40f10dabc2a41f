"""Plant node: runs sail models, owns simulated time, publishes what the sails do.

Publishes ``/clock``, and for each sail it hosts ``sail_state`` (sail_msgs/SailState),
``imu`` (sensor_msgs/Imu, body-mounted; every ``imu_every`` periods), ``film_shape``
(sail_msgs/FilmShape), ``reflectivity_applied`` (the pattern it actually held over each
period, with its switched area) and ``sail_description`` (latched); subscribes to
``reflectivity_cmd``.

One sail by default, on the node's own topics. With ``sails: [sail_a, sail_b]`` it hosts
several, each in its namespace under the node's (``sail_a/sail_state``, ...; see
:mod:`.hosted_sail`), each with its own parameters: ``sail_a.model``,
``sail_a.film_radius_m``, ... (the node's own values are the defaults). One process is
the one time authority of the domain: one ``/clock``, and in lockstep a period is
stepped when every sail that is not idle has its command (a run starts when every
sail's controller has spoken), so each sail's run is the one it has alone.

Which pattern is held over each period (lockstep and realtime modes, the hold policy,
lapse past ``valid_until``, the command watchdog, following one command source) and the
``/diagnostics`` level are decided by the ROS-free
:class:`~sail_dynamics.supervision.command_arbiter.CommandArbiter`; the model is a
:class:`~sail_dynamics.core.plant.Plant` of :func:`~sail_dynamics.core.models.make_plant`;
what the film holds of the arbiter's pattern (``command_latency_periods`` periods later,
at the sail's own levels with ``film_levels: two_state``) is a
:class:`~sail_dynamics.core.film_actuator.FilmActuator`'s.
This node validates each command (:mod:`sail_ros_common.validation`: frame N, finite
numbers in range, a stamp in the arbiter's window), passes it on, steps the model and
publishes. In lockstep the same commands give bit-identical states.

A command may be a schedule (``next_command_at``): in lockstep the node steps every
period it covers without waiting (in slices of :data:`SLICE_PERIODS`, taking messages
between), publishes the state and ``/clock`` every ``schedule_state_period_s`` and at the
schedule's end, and reports the periods of one pattern from one source as one interval
on ``reflectivity_applied`` (at most :data:`~sail_core.protocol.APPLIED_MAX_PERIODS`),
``/clock`` going out before each interval's report and, for one that starts after the
last ``/clock``, at its first period's end.

``/diagnostics`` (``NS/plant`` for each sail, ``sail/plant`` in the root namespace) every
``diagnostics_every`` periods and on a change; ERROR while another node publishes
``/clock`` too.
"""

from __future__ import annotations

import re
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from sail_core.health import TimerSlots
from sail_core.params import ParameterError
from sail_core.units import NS_PER_S
from sail_ros_common import conversions as cv
from sail_ros_common import qos
from sail_ros_common.guarded_node import GuardedNode
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters
from sail_ros_common.writers import publisher_names

from ..core.film_actuator import LEVELS as FILM_LEVELS
from ..core.models import MODELS
from ..supervision.command_arbiter import HOLD_POLICIES, MODES
from ..supervision.start_gate import START_READERS_WAIT_S, StartGate
from .hosted_sail import HostedSail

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
    ("imu_every", 1, "Publish imu every this many periods (its noise is drawn every period "
     "all the same); 1 wherever something steers on it (an estimator, the controller's "
     "attitude_estimate).", (1, 1000000)),
    ("imu_orientation_stddev_rad", 0.0, "IMU orientation noise, 1-sigma per axis, rad "
     "(0: truth).", (0.0, 1.0)),
    ("imu_rate_stddev_rad_s", 0.0, "IMU rate noise, 1-sigma per axis, rad/s (0: truth).",
     (0.0, 1.0)),
    ("imu_seed", 1, "Seed of the IMU noise generator (runs repeat exactly).", (0, 2**31 - 1)),
    ("command_latency_periods", 0, "Control periods between the period a pattern is "
     "commanded for and the film holding it (a slow film or command bus); the safe film "
     "until the first arrives. The books are of what the film held.", (0, 100000)),
    ("film_levels", "commanded", "commanded: the film reflects the commanded levels; "
     "two_state: a cell is switched or not, and reflects the sail's own reflectivity_low "
     "or reflectivity_high (a commanded level below their midpoint is switched).",
     FILM_LEVELS),
    ("max_schedule_s", 1000.0, "The longest schedule a command may set (its "
     "next_command_at after its stamp), simulated s; announced on sail_description "
     "(controllers command no longer ones; 0: every period).", (0.0, 1e6)),
    ("schedule_state_period_s", 10.0, "Inside a schedule the state (and /clock, the film "
     "shape, the IMU, /diagnostics at their own rates) goes out every this many simulated "
     "seconds, and at the schedule's end; without one, every period, s.", (1e-3, 1e6)),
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

PER_SAIL = ("model", "with_flywheel", "imu_orientation_stddev_rad", "imu_rate_stddev_rad_s",
            "imu_seed", "imu_every", "command_latency_periods", "film_levels")
"""Node parameters each hosted sail may override (``NAME.model``, ...), besides the sail's
physical parameters; the others (time, mode, thresholds) are the node's."""

SLICE_PERIODS = 2000
"""Periods of a schedule stepped in one callback (~40 ms of the paper model's)."""

GATE_POLL_S = 0.005
"""Wall seconds between looks at the start gate's readers (each look ~0.1 ms a topic)."""

SAIL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")

SETTABLE = ("command_timeout_s", "command_max_age_s", "diagnostics_every", "film_shape_every",
            "refusal_warn_s", "max_latency_s", "schedule_state_period_s")
"""Thresholds settable while the node runs; the model, its sail and the mode are not, nor
``max_schedule_s`` (announced once, on the latched sail_description)."""


class PlantNode(GuardedNode):
    """The adapter: messages in, each hosted sail's arbiter and model, messages out."""

    def __init__(self):
        super().__init__("plant")
        cfg = declare_node_parameters(self, NODE_PARAMETERS, SETTABLE, self._on_set)
        params = declare_sail_parameters(self)
        self.cfg = cfg
        self.period_ns = round(cfg["control_period_s"] * NS_PER_S)
        self.state_period_ns = round(cfg["schedule_state_period_s"] * NS_PER_S)
        self.time_ns = 0
        self._clock_ns = None                # the instant last published on /clock
        self.early_timeouts = 0              # lockstep timer callbacks that came early
        steady = self.steady
        self.pub_clock = self.create_publisher(Clock, "/clock", qos.RELIABLE)
        self.sails = [HostedSail(self, name, *self._sail_config(name, cfg, params), self.advance)
                      for name in self._sail_names()]
        # The status also goes out once a wall second, so an idle plant's is current.
        self.create_timer(1.0, lambda: self.publish_diagnostics(periodic=True), clock=steady)
        if cfg["mode"] == "lockstep":
            # The wait: armed (steady ns) at the last step, or at the start.
            self._wait = TimerSlots(round(cfg["lockstep_timeout_s"] * NS_PER_S), self.wall_ns())
            self.timer = self.create_timer(cfg["lockstep_timeout_s"], self.on_late, clock=steady)
            # A long schedule is stepped in slices, so that messages are taken between.
            self._more = self.create_timer(1e-6, self._resume, clock=steady)
            self._more.cancel()
            self._gate = StartGate(tuple(self.declare_parameter(
                "start_readers", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
                    description="lockstep mode: nodes (names) that must read every topic "
                    "this plant writes, matched by its writers, before its first step, so "
                    "that they hear the run from its start (./sail run names its recorder); "
                    "waited for START_READERS_WAIT_S at most.", read_only=True)).value or ()))
            self._gate_retry = self.create_timer(GATE_POLL_S, self._retry_start, clock=steady)
            self._gate_retry.cancel()
        else:
            # One step per period of wall time, never ahead of it (early calls counted).
            self.timer = self.create_timer(cfg["control_period_s"] / cfg["speed_factor"],
                                           self.step_all, clock=steady, not_early=True)
        self.publish_state()
        for sail in self.sails:
            self.get_logger().info(
                f"plant up: sail={sail.name or '(one)'} "
                f"model={sail.cfg['model']} flywheel={sail.cfg['with_flywheel']} "
                f"mode={cfg['mode']} period={cfg['control_period_s']} s")

    def _sail_names(self) -> list:
        """The ``sails`` parameter, checked: [""] (one sail, the node's topics) if unset."""
        names = self.declare_parameter("sails", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description="Sails hosted, each a namespace under the node's (empty: one sail "
            "on the node's own topics).", read_only=True)).value or []
        for name in names:
            if not SAIL_NAME.fullmatch(name):
                raise ParameterError("sails", list(names), "names of letters, digits and _ "
                                     f"starting with a letter ({name!r} is not)")
        if len(set(names)) != len(names):
            raise ParameterError("sails", list(names), "each name once")
        return list(names) or [""]

    def _sail_config(self, name: str, cfg: dict, params) -> tuple:
        """A hosted sail's settings and parameters: the node's, with its own overrides."""
        if not name:
            return cfg, params
        own = declare_node_parameters(self, [(f"{name}.{n}", cfg[n], d, a)
                                             for n, _, d, a in NODE_PARAMETERS if n in PER_SAIL])
        sail_cfg = dict(cfg, **{n.split(".", 1)[1]: v for n, v in own.items()})
        return sail_cfg, declare_sail_parameters(self, prefix=f"{name}.", base=params)

    def _on_set(self, changed: dict) -> None:
        """Settable parameters changed at run time (already checked)."""
        self.cfg.update(changed)
        self.state_period_ns = round(self.cfg["schedule_state_period_s"] * NS_PER_S)
        for sail in self.sails:
            sail.cfg.update(changed)
            sail.set_timing(sail.cfg)
        self.get_logger().info(f"parameters set: {changed}")

    # -- the step ------------------------------------------------------------------
    def advance(self):
        """A sail's period command came: step, if no sail holds the step back."""
        if self.cfg["mode"] == "lockstep" and not any(s.blocks() for s in self.sails):
            self.run()

    def _continues(self) -> bool:
        """lockstep: the next period is stepped without waiting (a schedule covers it
        for some sail, and no sail waits for its command)."""
        return any(s.scheduled() for s in self.sails) and not any(s.blocks() for s in self.sails)

    def run(self):
        """Step the period that is due, and every period after it that schedules
        cover, in slices of :data:`SLICE_PERIODS` (messages are taken between); the first
        once the start gate is open (tried again every :data:`GATE_POLL_S` till then)."""
        if not self._gate.open and not self._start_gate_open():
            self._gate_retry.reset()
            return
        for _ in range(SLICE_PERIODS):
            more = self.step_all()
            if not more:
                break
        # The lockstep wait is timed from the slice's last step (no callback runs inside
        # a slice; reset at each of its periods, it cost ~5 us a period).
        self._rearm()
        if more:
            self._more.reset()

    def _retry_start(self):
        self._gate_retry.cancel()
        self.advance()

    def _start_gate_open(self) -> bool:
        writers = [(p.topic_name, p.get_subscription_count(),
                    [i.node_name for i in self.get_subscriptions_info_by_topic(p.topic_name)])
                   for p in self.publishers]
        if not self._gate.check(self.wall_ns(), writers):
            return False
        if self._gate.missing:
            self.get_logger().warn(f"first step after {START_READERS_WAIT_S} s without "
                                   f"start_readers on: {'; '.join(self._gate.missing)}")
        return True

    def _resume(self):
        self._more.cancel()
        if self._continues():
            self.run()

    def on_late(self):
        """lockstep: some sail's command did not come in time. Each such sail's hold
        policy decides; if no sail steps (all idle), or a sail has never been commanded (a
        run starts when every sail's controller has spoken, whenever that is), the same
        instant is published again for nodes that joined late.

        Only once ``lockstep_timeout_s`` of steady time has passed since the last step:
        rclpy's EventsExecutor runs a timer's callback again before its period is over
        (queued timer events, released in a burst). Measured on a loaded machine: 10-80 ms
        after the step that reset the 2 s timer, 977 times in one Table 1 turn whose
        controller was stopped 80 ms at a time; each stepped a period by the hold policy,
        the watchdog then held the safe pattern inside the controller's schedule, and the
        goal ended NONE with 8 % less energy and twice the final error (and in a burner
        round, test_graph_turns' Table 1 turn, 3 runs of 3). A callback that comes early is counted
        (``lockstep_timeouts_early`` on /diagnostics) and re-arms the timer: the wait
        then lasts ``lockstep_timeout_s`` from that early callback."""
        if not self._wait.take(self.wall_ns()):
            self._rearm()
            self.early_timeouts += 1
            return
        if all(sail.arbiter.commanded for sail in self.sails) \
                and any([sail.late() for sail in self.sails]):
            self.run()
        else:
            self.publish_state()

    def step_all(self) -> bool:
        """Step one period. Returns whether the next one follows without waiting
        (lockstep, inside a schedule)."""
        start_ns = self.time_ns
        held = [sail.step(start_ns) for sail in self.sails]
        self.time_ns += self.period_ns
        more = self.cfg["mode"] == "lockstep" and self._continues()
        # Inside a schedule the telemetry goes out at its own instants, and the books
        # as intervals; at a rendezvous (or without schedules) everything, every period.
        state_ns = self.state_period_ns
        telemetry = not more or self.time_ns // state_ns != start_ns // state_ns
        if telemetry:
            self.clock_now()
        for sail, (pattern, area, source) in zip(self.sails, held):
            sail.book(pattern, start_ns, area, source)
        for sail, (pattern, _, _) in zip(self.sails, held):
            sail.publish_state(self.time_ns, pattern, publish=telemetry)
        if not more:
            # After the states: at a rendezvous the controller waits for its state, not
            # for the books (the power monitor's), so the state goes out first.
            for sail in self.sails:
                sail.report()
        if telemetry and self.sails[0].arbiter.periods % self.cfg["diagnostics_every"] == 0:
            self.publish_diagnostics(periodic=True)
        return more

    def _rearm(self):
        """lockstep: the wait for the next command starts now (stamped just before the
        timer is armed, so a callback on time reads at least its period)."""
        self._wait.arm(self.wall_ns())
        self.timer.reset()

    def publish_diagnostics(self, periodic: bool = False):
        # The names only for a second writer (all a status says of them): discovery's
        # list costs ~60-110 us, its count ~7 us, and a status goes out at every
        # telemetry state of a schedule, the plant's periods waiting meanwhile.
        clocks = publisher_names(self, "/clock") if self.count_publishers("/clock") > 1 \
            else []
        for sail in self.sails:
            sail.publish_diagnostics(periodic, clocks)

    def _publish_clock(self):
        self.pub_clock.publish(Clock(clock=cv.time_msg_ns(self.time_ns)))
        self._clock_ns = self.time_ns

    def clock_at_least(self, time_ns: int) -> bool:
        """Whether the last /clock published is at ``time_ns`` or later."""
        return self._clock_ns is not None and self._clock_ns >= time_ns

    def clock_now(self):
        """Publish the present instant on /clock unless it went out already: before
        anything stamped up to it (a state, the books), so that a subscriber judging
        the stamps against its clock is not behind them (inside a schedule the clock
        goes out only with the telemetry, and an interval of the books may end later)."""
        if self._clock_ns != self.time_ns:
            self._publish_clock()

    def publish_state(self):
        """Every sail's state at the present instant, after its /clock."""
        self._publish_clock()
        for sail in self.sails:
            sail.publish_state(self.time_ns)


def main(args=None):
    return run(PlantNode, "plant", args)


if __name__ == "__main__":
    sys.exit(main())
