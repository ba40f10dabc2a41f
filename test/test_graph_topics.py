"""Graph tier: a plain rclpy node that imports nothing of ours but sail_msgs hears every
topic the graph publishes, with sane contents."""

import math

from action_msgs.msg import GoalStatusArray
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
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


def test_plain_subscriber_receives_every_topic(probe, launch):
    heard = {name: [] for name in TOPICS}
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    for name, kind in TOPICS.items():
        probe.create_subscription(kind, name, heard[name].append, qos)
    sim = {"use_sim_time": True}
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={**sim, "model": "multibody", "with_flywheel": True,
                                "control_period_s": 1.0, "film_shape_every": 1}),
           NodeSpec("sail_controller", "power_monitor", "power_monitor",
                    parameters={**sim, "diagnostics_every": 1}),
           NodeSpec("sail_controller", "controller", "controller",
                    parameters={**sim, "control_period_s": 1.0}),
           probe_node=probe)
    client = ActionClient(probe, Reorient, "reorient")
    assert client.wait_for_server(timeout_sec=20.0)
    goal = Reorient.Goal(target_type=Reorient.Goal.TARGET_TURN_ANGLE,
                         target_turn_angle_rad=0.02,
                         strategy=Reorient.Goal.STRATEGY_CLOSED_LOOP, sector_angle_rad=math.pi)
    sent = client.send_goal_async(goal)
    assert spin_until(probe, sent.done, 20.0)
    done = sent.result().get_result_async()
    assert spin_until(probe, lambda: done.done() and all(heard.values()), 120.0), \
        {k: len(v) for k, v in heard.items()}
    result = done.result().result
    assert result.error_code == Reorient.Result.NONE, result.error_msg

    state = heard["/sail_state"][-1]
    assert state.model == "multibody" and state.has_flywheel
    q = state.q_despun_to_inertial
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0, rel_tol=1e-12)
    imu = heard["/imu"][-1]
    assert imu.header.frame_id == "body" and imu.linear_acceleration_covariance[0] == -1.0
    film = heard["/film_shape"][-1]
    assert len(film.radius_m) == len(film.deflection_m) >= 2
    assert film.radius_m[0] == 5.0 and film.radius_m[-1] == 25.0     # hub and film radii, m
    applied = heard["/reflectivity_applied"]
    assert all(a.period_s == 1.0 for a in applied)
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
