"""A GNC integrator's own nodes, written with plain rclpy against the installed
interfaces only (sail_msgs and standard messages; nothing of the project's Python): an
attitude estimator and the helpers to drive the Reorient action."""

import math
import time

from rclpy.action import ActionClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

from sail_msgs.action import Reorient
from sail_msgs.msg import SailState


def spin_until(node, executor, predicate, timeout_s, what):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        executor.spin_once(timeout_sec=0.02)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


class Estimator:
    """Publishes the body attitude of every sail_state it hears, as a user's estimator
    would: on ``topic``, in frame ``frame_id`` (REP 105's base_link is the body), stamped
    ``lead_s`` after the state (its attitude turned on by the spin over that lead),
    best effort or reliable. ``stop()`` makes it fall silent (a dead estimator)."""

    def __init__(self, node, topic="attitude_estimate", frame_id="base_link", lead_s=0.03,
                 reliability=ReliabilityPolicy.BEST_EFFORT):
        self.frame_id, self.lead_s, self.running = frame_id, lead_s, True
        self.sent = 0
        self.pub = node.create_publisher(Imu, topic, QoSProfile(depth=10,
                                                                reliability=reliability))
        node.create_subscription(SailState, "sail_state", self._on_state, 10)

    def stop(self):
        self.running = False

    def _on_state(self, state: SailState):
        if not self.running:
            return
        phase = state.spin_phase_rad + state.spin_rate_rad_s * self.lead_s
        # q_body_to_inertial = q_despun_to_inertial * (0, 0, sin(phase/2), cos(phase/2))
        q, s, c = state.q_despun_to_inertial, math.sin(phase / 2), math.cos(phase / 2)
        w = state.omega_despun_rad_s
        msg = Imu()
        stamp_ns = state.header.stamp.sec * 10**9 + state.header.stamp.nanosec \
            + round(self.lead_s * 1e9)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        msg.header.frame_id = self.frame_id
        msg.orientation.x, msg.orientation.y = q.x * c + q.y * s, q.y * c - q.x * s
        msg.orientation.z, msg.orientation.w = q.z * c + q.w * s, q.w * c - q.z * s
        cp, sp = math.cos(phase), math.sin(phase)
        msg.angular_velocity.x, msg.angular_velocity.y = cp * w.x + sp * w.y, cp * w.y - sp * w.x
        msg.angular_velocity.z = state.spin_rate_rad_s
        msg.orientation_covariance = [1e-8, 0.0, 0.0, 0.0, 1e-8, 0.0, 0.0, 0.0, 1e-8]
        msg.angular_velocity_covariance = [1e-10, 0.0, 0.0, 0.0, 1e-10, 0.0, 0.0, 0.0, 1e-10]
        msg.linear_acceleration_covariance = [-1.0] + [0.0] * 8
        self.pub.publish(msg)
        self.sent += 1


def turn_goal(angle_rad=0.05, strategy=Reorient.Goal.STRATEGY_CLOSED_LOOP):
    return Reorient.Goal(target_type=Reorient.Goal.TARGET_TURN_ANGLE,
                         target_turn_angle_rad=angle_rad, strategy=strategy,
                         sector_angle_rad=math.pi)


class Client:
    """A plain Reorient action client: send, wait, cancel."""

    def __init__(self, node, executor, action="reorient"):
        self.node, self.executor = node, executor
        self.client = ActionClient(node, Reorient, action)
        self.feedback = []

    def send(self, goal, timeout_s=30.0):
        assert self.client.wait_for_server(timeout_sec=timeout_s), "no reorient server"
        sent = self.client.send_goal_async(goal, feedback_callback=self.feedback.append)
        handle = spin_until(self.node, self.executor, lambda: sent.done() and sent.result(),
                            timeout_s, "the goal to be accepted")
        assert handle.accepted
        return handle

    def result(self, handle, timeout_s=120.0):
        got = handle.get_result_async()
        return spin_until(self.node, self.executor, lambda: got.done() and got.result(),
                          timeout_s, "the result")

    def cancel(self, handle, timeout_s=10.0):
        sent = handle.cancel_goal_async()
        return spin_until(self.node, self.executor, lambda: sent.done() and sent.result(),
                          timeout_s, "the cancel to be answered")
