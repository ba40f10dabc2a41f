"""One sail hosted by the plant node: its model, state, command arbiter and topics.

The plant node owns simulated time (``/clock``) and hosts one sail, or several (its
``sails`` parameter): each in a namespace of its own under the node's (``sail_a`` ->
``sail_a/sail_state``, ``sail_a/reflectivity_cmd``, ..., its status ``sail_a/plant`` on
``/diagnostics``), with its own model, parameters, IMU noise and arbiter. One sail with
no name has the node's own topics: the single-sail graph.
"""

from __future__ import annotations

import uuid

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Imu

from sail_core.pattern import ReflectivityPattern
from sail_core.protocol import APPLIED_MAX_PERIODS
from sail_core.refusals import Refused
from sail_core.status import Level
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
from sail_ros_common.writers import contesting_writers, named_writers, publisher_names

from ..core.film_actuator import FilmActuator
from ..core.models import make_plant
from ..supervision.command_arbiter import CommandArbiter


class HostedSail:
    """A sail of the plant node: ``name`` is its namespace relative to the node's ("" for
    the node's own topics); ``cfg`` the node's settings with this sail's overrides;
    ``advance()`` is the node's step (lockstep: it steps when every sail is ready)."""

    def __init__(self, node: Node, name: str, cfg: dict, params, advance):
        self.node, self.name, self.cfg, self._advance = node, name, cfg, advance
        self.plant = make_plant(cfg["model"], params, cfg["with_flywheel"])
        self.period_ns = round(cfg["control_period_s"] * NS_PER_S)
        self.run_id = uuid.uuid4().hex       # this simulation; time restarts with a new one
        self.state = self.plant.initial_state()
        # One step thrown away: the model's compiled kernels load now (numba's cache, ~0.2
        # s for the 3-D model), not in the first command's rendezvous, inside the turn.
        self.plant.step(self.state, ReflectivityPattern.uniform(params.reflectivity_high),
                        self.period_ns * 1e-9)
        self.arbiter = CommandArbiter(
            cfg["mode"], self.period_ns, ReflectivityPattern.uniform(params.reflectivity_high),
            round(cfg["command_timeout_s"] * NS_PER_S), cfg["hold_policy"],
            round(cfg["command_max_age_s"] * NS_PER_S), cfg["accept_multiple_sources"])
        # Between the arbiter's pattern and the film: latency and the film's own levels.
        self.actuator = FilmActuator(self.arbiter.safe, params.reflectivity_high,
                                     params.reflectivity_low, cfg["command_latency_periods"],
                                     cfg["film_levels"])
        self.held = self.arbiter.safe        # what the film held over the last period
        self._interval = None                # periods held, not reported yet: [pattern,
                                             # source, start ns, periods, sum of areas]
        self.set_timing(cfg)
        self.rng = np.random.default_rng(cfg["imu_seed"])
        self.noisy = cfg["imu_orientation_stddev_rad"] > 0.0 or cfg["imu_rate_stddev_rad_s"] > 0.0
        self.film = self.plant.film_shape(self.state, self.arbiter.pattern)  # (cause, shape)
        self.ready = False                   # lockstep: this period's command has come
        self.commands_repeated = 0           # lockstep: re-sent commands of stepped periods

        topic = self.topic
        self.pub_state = node.create_publisher(SailState, topic("sail_state"), qos.LATCHED)
        self.pub_imu = node.create_publisher(Imu, topic("imu"), qos.RELIABLE)
        self.pub_film = node.create_publisher(FilmShape, topic("film_shape"), qos.LATCHED)
        # The energy books are fed from reflectivity_applied; its recent history is kept
        # for a power monitor that joins or restarts late.
        self.pub_applied = node.create_publisher(
            AppliedReflectivity, topic("reflectivity_applied"),
            qos.books_writer(cfg["applied_history_depth"]))
        namespace = node.get_namespace().rstrip("/") + ("/" + name if name else "")
        self.diagnostics = Diagnostics(node, "plant", f"sail_plant_{self.plant.name}",
                                       namespace=namespace or "/")
        # The one description of the sail, for the controller and any other node.
        self.pub_description = node.create_publisher(SailDescription, topic("sail_description"),
                                                     qos.LATCHED)
        self.pub_description.publish(cv.description_msg(
            params, self.plant.name, self.plant.has_flywheel, cfg["mode"],
            cfg["control_period_s"], cfg["speed_factor"] if cfg["mode"] == "realtime" else 0.0,
            self.run_id, cfg["max_schedule_s"]))
        self.sub_cmd = node.create_subscription(ReflectivityCommand, topic("reflectivity_cmd"),
                                                self.on_command, qos.RELIABLE)

    def topic(self, base: str) -> str:
        """This sail's topic ``base``, relative to the node's namespace."""
        return f"{self.name}/{base}" if self.name else base

    def set_timing(self, cfg: dict) -> None:
        """The arbiter's thresholds from ``cfg`` (at start and when they are set)."""
        a = self.arbiter
        a.command_timeout_ns = round(cfg["command_timeout_s"] * NS_PER_S)
        a.max_schedule_ns = round(cfg["max_schedule_s"] * NS_PER_S)
        a.command_max_age_ns = round(cfg["command_max_age_s"] * NS_PER_S)
        a.refusal_warn_ns = round(cfg["refusal_warn_s"] * NS_PER_S)
        a.latency_ns = wall_to_sim_ns(cfg["max_latency_s"], cfg["speed_factor"]) \
            if cfg["mode"] == "realtime" else 0

    # -- inputs --------------------------------------------------------------------
    def on_command(self, msg: ReflectivityCommand):
        node = self.node
        if self.cfg["mode"] == "lockstep" \
                and cv.stamp_ns(msg.header.stamp) == self.arbiter.last_command_ns \
                and self.arbiter.last_command_ns < node.time_ns:
            # The controller sent again the command of a period already stepped (it saw
            # the instant published again while the plant waited for another sail's).
            self.commands_repeated += 1
            return
        try:
            ahead_ns, behind_ns = self.arbiter.stamp_window_ns()
            behind_ns = max(behind_ns, self.arbiter.late_schedule_behind_ns(
                cv.stamp_ns(msg.header.stamp), cv.stamp_ns(msg.next_command_at), node.time_ns))
            pattern, stamp, until, next_ns = validation.reflectivity_command(
                msg, node.time_ns, ahead_ns, behind_ns)
            accepted = self.arbiter.command(pattern, stamp, until, msg.source,
                                            self._command_publishers, next_ns)
        except Refused as exc:
            node.get_logger().warn(self.arbiter.refuse(exc, node.wall_ns()),
                                   throttle_duration_sec=1.0)
            self.publish_diagnostics()
            return
        self.report()                        # an interval of the books never spans a command
        self._log(accepted.notices)
        if accepted.status_changed:
            self.publish_diagnostics()
        if accepted.advance:
            self.ready = True
            self._advance()

    def blocks(self) -> bool:
        """lockstep: this sail holds the step back (its period's command is due: it is
        not idle, and no schedule covers the period)."""
        return not self.ready and not self.arbiter.idle \
            and not self.arbiter.covers(self.node.time_ns)

    def scheduled(self) -> bool:
        """lockstep: a schedule of this sail covers the period that starts now."""
        return self.arbiter.covers(self.node.time_ns)

    def late(self) -> bool:
        """lockstep, the wait is over: True if this sail steps (commanded, or the hold
        policy decides)."""
        self.ready = self.ready or self.arbiter.late()
        return self.ready

    def _command_publishers(self) -> list:
        return publisher_names(self.node, self.sub_cmd.topic_name)

    def check_writers(self) -> None:
        """The single-writer rule on this sail's ``reflectivity_cmd``, once a period
        (:func:`~sail_ros_common.writers.contesting_writers`: ~1 us while one node
        writes it)."""
        notices = self.arbiter.writers(self.sub_cmd.topic_name,
                                       contesting_writers(self.node, self.sub_cmd))
        if notices:
            self._log(notices)
            self.publish_diagnostics()

    def _log(self, notices):
        # One call site per severity: rclpy refuses a call site that changes severity.
        prefix = f"[{self.name}] " if self.name else ""
        for notice in notices:
            if notice.level == "warn":
                self.node.get_logger().warn(prefix + notice.text)
            else:
                self.node.get_logger().info(prefix + notice.text)

    # -- the step ------------------------------------------------------------------
    def step(self, start_ns: int) -> "tuple[ReflectivityPattern, float, str]":
        """Integrate the period from ``start_ns``: (pattern held, switched area, source)."""
        self.ready = False
        self.check_writers()
        period = self.arbiter.period(start_ns)
        if period.notices:
            self._log(period.notices)
            self.publish_diagnostics()
        self.held, source = self.actuator.hold(period.pattern, period.source)
        self.state, area = self.plant.step(self.state, self.held, self.period_ns * 1e-9)
        return self.held, area, source

    def book(self, pattern, start_ns: int, area: float, source: str) -> None:
        """A period held: it joins the interval of the periods before it if it holds
        the same pattern from the same source (and the interval is shorter than
        :data:`APPLIED_MAX_PERIODS`); else that interval is reported first."""
        last = self._interval
        if last is not None and (last[0], last[1]) == (pattern, source) \
                and last[2] + last[3] * self.period_ns == start_ns \
                and last[3] < APPLIED_MAX_PERIODS:
            last[3] += 1
            last[4] += area
            return
        self.report()
        self._interval = [pattern, source, start_ns, 1, area]
        # /clock goes out at an interval's first period's end too if the last one is
        # before its start (an interval that starts inside a schedule, between telemetry
        # instants): its report, stamped with its start, is then never ahead of a reader's
        # clock, nor its energy report by more than the interval's length. One that starts
        # at a rendezvous starts at the /clock that went out with the state (~640 /clock
        # fewer in the demo's turn, each a publish here and a take in every node).
        if not self.node.clock_at_least(start_ns):
            self.node.clock_now()

    def report(self) -> None:
        """Publish the interval of periods held since the last report, if any: one
        AppliedReflectivity whose area is the interval's time mean (eq 21 is linear in
        it: the books are those of its periods, to rounding)."""
        if self._interval is None:
            return
        pattern, source, start_ns, periods, area_sum = self._interval
        self._interval = None
        self.node.clock_now()                # the interval's end is not ahead of /clock
        self.pub_applied.publish(cv.applied_msg(
            pattern, start_ns, periods * self.period_ns * 1e-9,
            area_sum if periods == 1 else area_sum / periods, source, self.run_id))

    def publish_diagnostics(self, periodic: bool = False, clock_publishers=()):
        """``NS/plant`` with the arbiter's level, message and key-values; ERROR while more
        than one node publishes ``/clock`` (``clock_publishers``)."""
        node = self.node
        self._log(self.arbiter.writers(self.sub_cmd.topic_name,      # current when idle
                                       contesting_writers(node, self.sub_cmd)))
        d = self.arbiter.diagnostic(named_writers(node, self.sub_cmd.topic_name),
                                    node.wall_ns())
        level, message = d.level, d.message
        if len(clock_publishers) > 1:
            level = Level.ERROR
            message = (f"{len(clock_publishers)} publishers on /clock: "
                       f"{', '.join(clock_publishers)}; one plant must host every sail of "
                       "a domain (its sails parameter)")
        self.diagnostics.publish(
            cv.time_msg_ns(node.time_ns), level, message, [
                ("time_s", f"{node.time_ns * 1e-9:.9f}"),
                ("plant_run_id", self.run_id), ("commands_repeated", self.commands_repeated),
                ("lockstep_timeouts_early", node.early_timeouts),
                ("command_latency_periods", self.actuator.latency_periods),
                ("film_levels", self.actuator.levels),
                *d.values], periodic)

    def publish_state(self, time_ns: int, pattern: "ReflectivityPattern | None" = None,
                      publish: bool = True):
        """The state (film shape, IMU) at ``time_ns``; with ``publish`` False (a period
        inside a schedule, between telemetry instants) nothing is sent, but the IMU's
        noise of the period is drawn all the same."""
        cfg, noisy = self.cfg, self.noisy
        if not publish:
            if noisy:
                cv.imu_noise(cfg["imu_orientation_stddev_rad"], cfg["imu_rate_stddev_rad_s"],
                             self.rng)
            return
        pattern = pattern or self.held
        time_s = time_ns * 1e-9
        film_due = self.arbiter.periods % self.cfg["film_shape_every"] == 0
        if film_due:
            self.film = self.plant.film_shape(self.state, pattern)
        obs = self.plant.observe(self.state, time_s, self.film[1])
        # The IMU costs a message: every imu_every periods, only when someone listens. Its
        # noise is drawn every period all the same, so a run's noise depends neither on
        # who listens nor on the rate.
        due = self.arbiter.periods % cfg["imu_every"] == 0 \
            and self.pub_imu.get_subscription_count() > 0
        if due or noisy:
            imu = cv.imu_msg(obs, cfg["imu_orientation_stddev_rad"],
                             cfg["imu_rate_stddev_rad_s"], self.rng)
            if due:
                self.pub_imu.publish(imu)
        msg = cv.sail_state_msg(obs)
        msg.header.stamp = cv.time_msg_ns(time_ns)
        self.pub_state.publish(msg)
        if film_due:                         # after the state, which a controller waits for
            self.pub_film.publish(cv.film_shape_msg(*self.film, time_s,
                                                    self.plant.params.film_radius_m))
