"""A recording has the run from the plant's first step (plant parameter
``start_readers``, which ``./sail run`` sets to its recorder).

The fresh-clone CI ci75 recorded a turn whose first step's ``/clock`` the recorder never
got: the runner had seen the recorder subscribed, but the plant's writer had not yet
matched its reader, and a volatile sample reaches only the readers matched when it is
written. Here the recorder starts after the goal, so without the gate the plant would
surely have stepped before it: no race decides the test.
"""

import math

from mcap.reader import make_reader
from rclpy.action import ActionClient
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from graph_helpers import spin_until
from sail_bringup.launch import NodeSpec
from sail_bringup.reorient_client import send_goal
from sail_msgs.action import Reorient
from sail_ros_common.conversions import stamp_ns

SIM = {"use_sim_time": True, "control_period_s": 1.0}
HELD_S = 1.0          # wall seconds the test looks for a step before the recorder starts


def test_a_recorder_started_after_the_goal_records_the_plants_first_step(probe, launch,
                                                                           tmp_path):
    heard_ns = []                      # /clock as a reader there from the start hears it
    probe.create_subscription(Clock, "/clock", lambda m: heard_ns.append(stamp_ns(m.clock)),
                              QoSProfile(history=HistoryPolicy.KEEP_ALL,
                                         reliability=ReliabilityPolicy.RELIABLE))
    launch(NodeSpec("sail_dynamics", "plant", "plant",
                    parameters={**SIM, "start_readers": ["recorder"]}),
           NodeSpec("sail_controller", "power_monitor", "power_monitor",
                    parameters={"use_sim_time": True}),
           NodeSpec("sail_controller", "controller", "controller", parameters=SIM),
           probe_node=probe)
    client = ActionClient(probe, Reorient, "reorient")
    assert client.wait_for_server(timeout_sec=20.0)
    goal = Reorient.Goal(target_type=Reorient.Goal.TARGET_TURN_ANGLE,
                         target_turn_angle_rad=0.02, sector_angle_rad=math.pi,
                         strategy=Reorient.Goal.STRATEGY_CLOSED_LOOP)
    handle = send_goal(probe.executor_for_test, client, goal, timeout_s=20.0)
    assert handle.accepted
    # Commanded, the plant holds its first step for the recorder it was told of.
    spin_until(probe, lambda: any(heard_ns), HELD_S)
    assert not any(heard_ns), f"the plant stepped without its recorder: {heard_ns[:3]}"

    path = tmp_path / "late.mcap"
    recorder = launch(NodeSpec("sail_tools", "recorder", "recorder",
                               args=["--output", str(path)]), probe_node=probe)
    got = handle.get_result_async()
    assert spin_until(probe, got.done, 120.0), "no result"
    assert got.result().result.error_code == Reorient.Result.NONE, got.result().result.error_msg
    spin_until(probe, lambda: False, 0.5)               # the last /clock to this probe
    recorder.stop()                                     # closes the file
    with open(path, "rb") as f:
        recorded_ns = {message.log_time for _, channel, message
                       in make_reader(f).iter_messages() if channel.topic == "/clock"}
    stepped = sorted(t for t in heard_ns if t > 0)
    assert stepped, "the plant never stepped"
    # Every instant the plant published after t = 0, from the first step on: as the probe
    # heard them (t = 0 went out before the recorder was there).
    assert set(stepped) <= recorded_ns, sorted(set(stepped) - recorded_ns)[:5]
