"""Message tier: core observations become SailState messages without a ROS context."""

import math

import numpy as np
import pytest

from sail_core.observation import initial_observation
from sail_core.params import SailParameters
from sail_ros_common.conversions import sail_state_msg, time_msg


@pytest.mark.parametrize("time_s, sec, nanosec", [
    (0.0, 0, 0), (0.1, 0, 100_000_000), (677.25, 677, 250_000_000), (1e-9, 0, 1)])
def test_time_msg_is_exact_to_the_nanosecond(time_s, sec, nanosec):
    stamp = time_msg(time_s)
    assert (stamp.sec, stamp.nanosec) == (sec, nanosec)


def test_initial_state_packs_field_by_field():
    params = SailParameters().replace(initial_sun_angle_rad=0.3)
    obs = initial_observation(params, model="multibody", has_flywheel=True)
    msg = sail_state_msg(obs)
    assert msg.model == "multibody" and msg.has_flywheel
    assert msg.header.frame_id == "inertial"
    # Reference: eq. (8), a rotation by theta0 about x: q = [sin(theta0/2), 0, 0, cos(theta0/2)].
    assert msg.q_despun_to_inertial.x == pytest.approx(math.sin(0.15), abs=1e-15)
    assert msg.q_despun_to_inertial.w == pytest.approx(math.cos(0.15), abs=1e-15)
    # Reference: L = I_z omega_s along the tilted spin axis (0, -sin theta0, cos theta0).
    L = np.array([msg.momentum_total_n_m_s.x, msg.momentum_total_n_m_s.y,
                  msg.momentum_total_n_m_s.z])
    np.testing.assert_allclose(L, 20000.0 * np.array([0.0, -math.sin(0.3), math.cos(0.3)]),
                               rtol=0, atol=1e-9)
    assert msg.sun_angle_rad == 0.3
    assert msg.spin_rate_rad_s == 1.0


def test_spin_phase_is_wrapped_into_one_turn():
    obs = initial_observation(SailParameters(), model="paper")
    from dataclasses import replace
    msg = sail_state_msg(replace(obs, spin_phase_rad=7.0))
    assert msg.spin_phase_rad == pytest.approx(7.0 - 2 * math.pi, abs=1e-15)


def test_imu_is_the_body_frame_of_the_observation():
    """The IMU orientation is N turned by the spin phase about z (reference: the
    quaternion product q_N * q_z(phi)), and its rate is N's rate seen in B plus the spin."""
    from dataclasses import replace

    from sail_core import attitude
    from sail_ros_common.conversions import imu_msg

    obs = replace(initial_observation(SailParameters()), spin_phase_rad=1.3,
                  omega_despun_rad_s=np.array([1e-3, -2e-3, 0.0]))
    msg = imu_msg(obs, 0.0, 0.0)
    want = attitude.multiply(obs.q_despun_to_inertial,
                             attitude.from_axis_angle((0.0, 0.0, 1.0), 1.3))
    got = [msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w]
    np.testing.assert_allclose(got, want, atol=1e-15)
    w = attitude.rotate(attitude.from_axis_angle((0.0, 0.0, 1.0), -1.3), [1e-3, -2e-3, 0.0])
    np.testing.assert_allclose([msg.angular_velocity.x, msg.angular_velocity.y,
                                msg.angular_velocity.z], [w[0], w[1], 1.0], atol=1e-15)
    assert msg.linear_acceleration_covariance[0] == -1.0     # not measured (sensor_msgs/Imu)
