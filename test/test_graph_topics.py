"""Graph tier: a plain rclpy node that imports nothing of ours but sail_msgs hears every
topic the graph publishes, with sane contents."""

import math

import pytest
from action_msgs.msg import GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
from sail_bringup.reorient_client import send_goal
from sail_msgs.action import Reorient
from sail_msgs.msg import (
    AppliedReflectivity,
    EnergyReport,
    FilmShape,
    ReflectivityCommand,
    SailState,
)
from sail_ros_common.conversions import stamp_ns

TOPICS = {
    "/clock": Clock, "/sail_state": SailState, "/imu": Imu, "/film_shape": FilmShape,
    "/reflectivity_cmd": ReflectivityCommand, "/reflectivity_applied": AppliedReflectivity,
    "/energy": EnergyReport, "/diagnostics": DiagnosticArray,
    "/reorient/_action/status": GoalStatusArray,
}


def small_turn(probe, also=lambda: True, why=lambda: None):
    """A closed-loop 0.02 rad turn with the whole sector, through the graph's action; its
    Reorient result, once it came and ``also()`` holds (else fails saying ``why()``)."""
    client = ActionClient(probe, Reorient, "reorient")
    assert client.wait_for_server(timeout_sec=20.0)
    goal = Reorient.Goal(target_type=Reorient.Goal.TARGET_TURN_ANGLE,
                         target_turn_angle_rad=0.02,
                         strategy=Reorient.Goal.STRATEGY_CLOSED_LOOP, sector_angle_rad=math.pi)
    done = send_goal(probe.executor_for_test, client, goal, timeout_s=20.0).get_result_async()
    assert spin_until(probe, lambda: done.done() and also(), 120.0), why()
    result = done.result().result
    assert result.error_code == Reorient.Result.NONE, result.error_msg
    return result


def test_plain_subscriber_receives_every_topic(probe, launch):
    heard = {name: [] for name in TOPICS}
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    # The books are summed below, so they are read as README tells a reader that needs
    # every period: keep all. A keep-last reader that falls behind drops the oldest (fresh-
    # clone CI: depth 100 missed a quarter of the 292 applied periods beside a loaded test).
    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    for name, kind in TOPICS.items():
        books = name in ("/reflectivity_applied", "/energy")
        probe.create_subscription(kind, name, heard[name].append, keep_all if books else qos)
    sim = {"use_sim_time": True}
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={**sim, "model": "multibody", "with_flywheel": True,
                                "control_period_s": 1.0, "film_shape_every": 1}),
           NodeSpec("sail_controller", "power_monitor", "power_monitor",
                    parameters={**sim, "diagnostics_every": 1}),
           NodeSpec("sail_controller", "controller", "controller",
                    parameters={**sim, "control_period_s": 1.0}),
           probe_node=probe)
    small_turn(probe, lambda: all(heard.values()), lambda: {k: len(v) for k, v in heard.items()})

    state = heard["/sail_state"][-1]
    assert state.model == "multibody" and state.has_flywheel
    q = state.q_despun_to_inertial
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0, rel_tol=1e-12)
    imu = heard["/imu"][-1]
    assert imu.header.frame_id == "body" and imu.linear_acceleration_covariance[0] == -1.0
    film = heard["/film_shape"][-1]
    assert len(film.radius_m) == len(film.deflection_m) >= 2
    assert film.radius_m[0] == 5.0 and film.radius_m[-1] == 25.0     # hub and film radii, m
    # One period, or the periods of one pattern of a schedule (the closed loop's: README,
    # "Schedules"), back to back.
    applied = heard["/reflectivity_applied"]
    assert all(a.period_s >= 1.0 and a.period_s == round(a.period_s) for a in applied)
    spans = [(stamp_ns(a.header.stamp), round(a.period_s * 1e9)) for a in applied]
    gaps = [(a, b) for a, b in zip(spans, spans[1:]) if b[0] != a[0] + a[1]]
    assert not gaps, f"applied periods not heard back to back ((start, length) ns): {gaps[:5]}"
    energy = heard["/energy"][-1]
    # Conservation of the books: the report's total is the sum of w_s * area * period
    # over every applied period it closes (eq 21), to rounding. It is stamped at the end
    # of its last period; an applied period heard after it is not in it yet (the monitor
    # may lag the plant).
    end_ns = stamp_ns(energy.header.stamp)
    booked = sum(7.0 * a.switched_area_m2 * a.period_s for a in applied
                 if stamp_ns(a.header.stamp) + round(a.period_s * 1e9) <= end_ns)
    assert math.isclose(energy.energy_j, booked, rel_tol=1e-9)
    # The monitor's last status, by name (the last array heard may be another node's).
    diag = [st for array in heard["/diagnostics"] for st in array.status
            if st.name == "sail/power_monitor"][-1]
    assert diag.level == DiagnosticStatus.OK


# The telemetry rates of the graph test below, each set here (the nodes' parameters):
TELEMETRY_PERIOD_S = 0.5      # plant control_period_s
IMU_EVERY = 4                 # plant imu_every: the IMU every 2.0 s of simulated time
TF_PERIOD_S = 1.0             # markers tf_period_s (its default)
MARKERS_PERIOD_S = 2.5        # markers markers_period_s: on the /tf grid every other array


def test_imu_and_tf_come_at_their_rates_and_a_viewer_has_each_arrays_frames(probe, launch):
    """A plain subscriber to /imu, /tf, /sail_markers and /sail_state, as a viewer is: the
    IMU comes every ``imu_every`` periods; /tf every ``tf_period_s`` of simulated time and
    at the stamp of each marker array (whose 2.5 s fall off the 1 s grid every other
    time), each transform the state of its stamp, each stamp once."""
    from tf2_msgs.msg import TFMessage
    from visualization_msgs.msg import MarkerArray

    heard = {"/imu": [], "/tf": [], "/sail_markers": [], "/sail_state": []}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    subs = [probe.create_subscription(kind, name, heard[name].append, qos)
            for name, kind in (("/imu", Imu), ("/tf", TFMessage),
                               ("/sail_markers", MarkerArray), ("/sail_state", SailState))]
    sim = {"use_sim_time": True}
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={**sim, "model": "paper", "imu_every": IMU_EVERY,
                                "control_period_s": TELEMETRY_PERIOD_S}),
           NodeSpec("sail_controller", "power_monitor", "power_monitor", parameters=sim),
           # A rendezvous every period (max_schedule_s 0): the rates below are a state's.
           NodeSpec("sail_controller", "controller", "controller",
                    parameters={**sim, "control_period_s": TELEMETRY_PERIOD_S,
                                "max_schedule_s": 0.0}),
           NodeSpec("sail_tools", "markers", "sail_markers",
                    parameters={**sim, "tf_period_s": TF_PERIOD_S,
                                "markers_period_s": MARKERS_PERIOD_S}),
           probe_node=probe)
    # Volatile readers hear only what comes after they matched: the turn starts once
    # this probe has every writer and the markers node reads the states (under two CPU
    # burners the probe's /tf matched 33 s into a turn that lockstep ran in 1.6 s), and
    # once it heard a state and a /tf: a reader that counts the writer may not yet be
    # counted by it (fresh-clone CI on work41: the first /tf heard was 83 s into the
    # turn). The plant publishes its t = 0 state again every lockstep_timeout_s while
    # it waits for the first command, and the markers node sends its /tf again.
    assert spin_until(probe, lambda: all(sub.get_publisher_count() > 0 for sub in subs)
                      and "sail_markers" in {i.node_name for i in
                                             probe.get_subscriptions_info_by_topic("/sail_state")}
                      and heard["/tf"] and heard["/sail_state"], 20.0)
    end_ns = round(small_turn(probe).turn_time_s * 1e9)
    tf_ns, markers_ns = round(TF_PERIOD_S * 1e9), round(MARKERS_PERIOD_S * 1e9)

    def newest(topic, stamp_of):
        return max((stamp_ns(stamp_of(m)) for m in heard[topic]), default=-1)

    # The markers node lags the lockstep plant (nothing waits for it): hear it to the end,
    # and the /tf of every array heard (two topics: a reader may take an array before the
    # /tf of its stamp; CI on the merge of work33-36 took the last array, 122.5 s, first).
    def tf_heard_to_the_end():
        tf_stamps = {stamp_ns(m.transforms[0].header.stamp) for m in heard["/tf"]}
        return max(tf_stamps, default=-1) >= end_ns - end_ns % tf_ns and newest(
            "/sail_markers", lambda m: m.markers[0].header.stamp) + markers_ns > end_ns \
            and all(stamp_ns(a.markers[0].header.stamp) in tf_stamps
                    for a in heard["/sail_markers"]
                    if stamp_ns(a.markers[0].header.stamp) >= min(tf_stamps))

    assert spin_until(probe, tf_heard_to_the_end, 30.0)
    assert end_ns > 10 * round(MARKERS_PERIOD_S * 1e9), end_ns     # enough of a turn

    period_ns = round(TELEMETRY_PERIOD_S * 1e9)
    states = {stamp_ns(s.header.stamp): s for s in heard["/sail_state"]}
    first = min(states)               # the probe hears from the first state it matched
    imu = sorted({stamp_ns(m.header.stamp) for m in heard["/imu"]})
    assert imu and all(t % (IMU_EVERY * period_ns) == 0 for t in imu), imu[:5]
    assert [b - a for a, b in zip(imu, imu[1:])] == [IMU_EVERY * period_ns] * (len(imu) - 1)

    tf_stamps = [stamp_ns(m.transforms[0].header.stamp) for m in heard["/tf"]]
    arrays = sorted({stamp_ns(a.markers[0].header.stamp) for a in heard["/sail_markers"]})
    # Each on its grid, or the first state after a grid instant the markers node lost
    # (the plant's sail_state writer keeps 10: a node lagging under load loses some;
    # view_schedule's grids do not move for it).
    assert arrays and all(b - b % markers_ns == a - a % markers_ns + markers_ns
                          for a, b in zip(arrays, arrays[1:])), arrays
    # From the first /tf the probe heard (it matches the markers node's writer some time
    # after its first states: volatile), to the end of the turn.
    window = range(max(first, min(tf_stamps)), end_ns + 1)
    assert window.start <= 2 * tf_ns, window
    grid = {t for t in range(0, end_ns + 1, tf_ns) if t in window}
    # /tf: the grid and the arrays' stamps, nothing else; a grid instant whose state the
    # markers node lost has its /tf at the first state after it instead.
    sent = {t for t in tf_stamps if t in window}
    in_arrays = {t for t in arrays if t in window}
    stand_ins = sent - grid - in_arrays
    assert all(t - t % tf_ns not in sent and t == min(x for x in sent if x > t - t % tf_ns)
               for t in stand_ins), sorted(stand_ins)
    assert all(g in sent or any(g < t < g + tf_ns for t in sent) for g in grid)
    assert in_arrays <= sent
    assert any(t % tf_ns for t in arrays if t in window)        # an array off the grid
    # Each once, but for an instant the plant published again while it waited: before
    # the goal (t = 0, maybe before the probe's reader matched), after it, or one the
    # probe heard twice: 1.4 a second of 2 states, not one a state.
    state_stamps = [stamp_ns(s.header.stamp) for s in heard["/sail_state"]]
    assert {t for t in tf_stamps if tf_stamps.count(t) > 1} <= \
        {0, end_ns} | {t for t in state_stamps if state_stamps.count(t) > 1}
    for msg in heard["/tf"]:
        to_despun, to_body = msg.transforms
        stamp = stamp_ns(to_despun.header.stamp)
        if stamp not in states:
            continue
        state = states[stamp]
        assert (to_despun.header.frame_id, to_despun.child_frame_id) == ("inertial", "despun")
        assert (to_body.header.frame_id, to_body.child_frame_id) == ("despun", "body")
        q, r = state.q_despun_to_inertial, to_despun.transform.rotation
        assert max(abs(q.x - r.x), abs(q.y - r.y), abs(q.z - r.z), abs(q.w - r.w)) < 1e-12
        s = to_body.transform.rotation
        assert abs(math.remainder(2 * math.atan2(s.z, s.w) - state.spin_phase_rad,
                                  2 * math.pi)) < 1e-12


def _refusal(module: str, parameter: str, value: str):
    import os
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", module, "--ros-args", "-p",
                           f"{parameter}:={value}"], capture_output=True, text=True,
                          timeout=60, env=os.environ)


@pytest.mark.parametrize("module, parameter, value", [
    ("sail_dynamics.nodes.plant_node", "imu_every", "0"),
    ("sail_dynamics.nodes.plant_node", "imu_every", "2.5"),
    ("sail_tools.nodes.markers_node", "tf_period_s", "-1.0"),
])
def test_a_bad_telemetry_rate_is_refused_naming_it(module, parameter, value):
    """The node does not start: it exits 2 with one line on stderr naming the parameter
    (sail_ros_common.node.run; a fractional number for an integer was a traceback)."""
    done = _refusal(module, parameter, value)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1, done.stderr[-2000:]
    assert parameter in lines[0], lines
