"""Graph tier: the controller's stamp window, fed by a plain rclpy node.

The plant publishes the state of t_k+1 and the /clock of t_k+1 on two topics, so the
state may reach the controller first: a state may lead the controller's clock by one
control period (plus ``max_stamp_skew_s``), never more. Were such states refused (a
period longer than the skew), a lockstep plant would wait out its timeout for the
command, and a long-period scenario's results would depend on timing."""

import math

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
from sail_msgs.msg import EnergyReport, SailState

EARLY_S = 20.0         # stamp of an energy report heard before any /clock: beyond PERIOD_S + SKEW_S
PERIOD_S = 10.0        # longer than the skew
SKEW_S = 2.0           # the controller's max_stamp_skew_s
CLOCK_S = 100          # the only /clock the controller ever hears


def _state(stamp_s: float) -> SailState:
    msg = SailState(model="paper", spin_rate_rad_s=1.0, sun_angle_rad=0.1)
    msg.header.frame_id = "inertial"
    msg.header.stamp.sec = int(stamp_s)
    msg.header.stamp.nanosec = round((stamp_s - int(stamp_s)) * 1e9)
    msg.q_despun_to_inertial.x = math.sin(0.05)
    msg.q_despun_to_inertial.w = math.cos(0.05)
    return msg


CONTROLLER = NodeSpec("sail_controller", "controller", "controller",
                      parameters={"use_sim_time": True, "control_period_s": PERIOD_S,
                                  "model_source": "parameters",
                                  "max_stamp_skew_s": SKEW_S, "diagnostics_every": 1})


def controller_status(probe) -> dict:
    """The controller's last status values, kept up to date as the probe spins."""
    status = {}

    def on_diagnostics(msg):
        for s in msg.status:
            if s.name == "sail/controller":
                status.update({kv.key: kv.value for kv in s.values})

    probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
    return status


def test_a_state_one_period_ahead_of_the_clock_is_taken_and_more_is_refused(probe, launch):
    status = controller_status(probe)
    clock = probe.create_publisher(Clock, "/clock", 10)
    states = probe.create_publisher(
        SailState, "sail_state", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))
    launch(CONTROLLER, probe_node=probe)

    def counts():
        return tuple(int(status.get(k, 0))
                     for k in ("states", "refused_stamp_future", "before_clock"))

    def outcome(stamp_s):
        """Publish one state and spin until the controller has taken or refused it."""
        before = counts()
        states.publish(_state(stamp_s))
        assert spin_until(probe, lambda: counts() != before, 10.0), status
        return ("taken", "refused", "before the clock")[
            [a > b for a, b in zip(counts(), before)].index(True)]

    # Until the controller has the clock, a state at the clock's instant is dropped (its
    # clock reads 0: nothing to judge the stamp by); then it is taken.
    for _ in range(100):
        clock.publish(Clock(clock=_state(CLOCK_S).header.stamp))
        spin_until(probe, lambda: False, 0.05)
        if outcome(CLOCK_S) == "taken":
            break
    else:
        raise AssertionError(f"the controller never took a state: {status}")
    assert outcome(CLOCK_S + PERIOD_S) == "taken"                   # one period ahead
    assert outcome(CLOCK_S + PERIOD_S + SKEW_S + 1.0) == "refused"  # beyond the window


def refused_once_clocked(probe, status: dict, clock, send) -> None:
    """Once the controller hears /clock at CLOCK_S, ``send(t_s)`` of an input stamped
    beyond the window is refused 'from the future' again (the window holds)."""
    far_s = CLOCK_S + PERIOD_S + SKEW_S + 1.0
    for _ in range(100):
        clock.publish(Clock(clock=_state(CLOCK_S).header.stamp))
        spin_until(probe, lambda: False, 0.05)
        send(far_s)
        if spin_until(probe, lambda: int(status.get("refused_total", 0)) > 0, 0.2):
            break
    else:
        raise AssertionError(f"the controller never refused the far input: {status}")
    assert f"{far_s:.9f} s is from the future" in status["refused_last"], status


def test_an_energy_report_before_the_first_clock_is_not_refused(probe, launch):
    """The power monitor's books are kept for late readers, so its reports can reach a
    controller that has not yet heard ``/clock`` (its simulated time reads 0): there is
    nothing to judge their stamps by, and they are taken. Before the fix the report at
    EARLY_S was refused as "from the future" (fresh-clone CI, the realtime-at-100x test:
    'energy report: header.stamp = 4.000000000 s is from the future: simulated time is
    0.000000000 s'). Once the clock is heard, the window holds again."""
    status = controller_status(probe)
    clock = probe.create_publisher(Clock, "/clock", 10)
    energy = probe.create_publisher(
        EnergyReport, "energy", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                                           durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def report(stamp_s):
        msg = EnergyReport(power_w=0.0, energy_j=0.0, turn_energy_j=0.0,
                           switched_area_m2=0.0, power_budget_w=1e3)
        msg.header.stamp = _state(stamp_s).header.stamp
        return msg

    # Published before the controller exists: it reads it from the history, before any
    # /clock can have reached it.
    energy.publish(report(EARLY_S))
    launch(CONTROLLER, probe_node=probe)
    # The same writer's later reports come after it in order: the first refusal heard is
    # of a report after the clock, far beyond the window (not of the early one).
    refused_once_clocked(probe, status, clock, lambda t_s: energy.publish(report(t_s)))
    assert status["refused_stamp_future"] == "1", status


def test_states_and_estimates_before_the_first_clock_are_dropped_not_refused(probe, launch):
    """A realtime turn at 100x (test_realtime_at_speed, under load): the estimator's
    estimates reached the controller before the plant's /clock did, and 217 were refused
    'from the future: simulated time is 0'. Before the first /clock a stamp cannot be
    judged: such states and estimates are dropped and counted (``before_clock``), not
    refused. Once the clock is heard, the window holds again."""
    status = controller_status(probe)
    launch(NodeSpec("sail_controller", "controller", "controller", parameters={
        **CONTROLLER.parameters, "attitude_source": "estimate"}), probe_node=probe)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    state = probe.create_publisher(SailState, "sail_state", reliable)
    estimate = probe.create_publisher(Imu, "attitude_estimate", reliable)
    clock = probe.create_publisher(Clock, "/clock", 10)

    def imu(stamp_s):
        msg = Imu()
        msg.header.frame_id = "despun"
        msg.header.stamp = _state(stamp_s).header.stamp
        msg.orientation.w = 1.0
        return msg

    for _ in range(100):
        state.publish(_state(EARLY_S))
        estimate.publish(imu(EARLY_S))
        if spin_until(probe, lambda: int(status.get("before_clock", 0)) >= 2, 0.1):
            break
    else:
        raise AssertionError(f"the early inputs never reached the controller: {status}")
    assert status["refused_total"] == "0", status
    refused_once_clocked(probe, status, clock, lambda t_s: estimate.publish(imu(t_s)))


def test_estimates_before_the_plants_description_are_dropped_not_refused(probe, launch):
    """A realtime turn at 100x under load (CI on work38): the controller refused an
    estimate stamped 316.03 s at a simulated time of 322 s, 'allowed behind 2 s', in the
    0.07 s before the plant's sail_description came. The window of a realtime plant's
    stamps is widened by its speed factor times max_latency_s (0.5 s: 50 s at 100x), and
    the speed factor is the description's: before it, an estimate cannot be judged. Such
    estimates are dropped and counted (``before_description``), never refused; the
    estimator sends more."""
    status = controller_status(probe)
    launch(NodeSpec("sail_controller", "controller", "controller", parameters={
        "use_sim_time": True, "control_period_s": PERIOD_S, "diagnostics_every": 1,
        "attitude_source": "estimate"}), probe_node=probe)     # model_source: plant
    estimate = probe.create_publisher(
        Imu, "attitude_estimate", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    clock = probe.create_publisher(Clock, "/clock", 10)
    now = Clock()
    now.clock.sec = 322
    behind = Imu()
    behind.header.frame_id = "despun"
    behind.header.stamp.sec, behind.header.stamp.nanosec = 316, 30_000_000
    behind.orientation.w = 1.0
    for _ in range(100):
        clock.publish(now)
        estimate.publish(behind)
        if spin_until(probe, lambda: int(status.get("before_description", 0)) >= 3, 0.1):
            break
    else:
        raise AssertionError(f"the estimates never reached the controller: {status}")
    assert status["refused_total"] == "0", status
