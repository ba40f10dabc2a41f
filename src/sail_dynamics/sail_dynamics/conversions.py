"""Message conversion: core dataclasses <-> sail_msgs / sensor_msgs messages.

The one place where plant numbers become messages and commands become patterns. No
rclpy context is needed, so the conversions are tested without a graph.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Vector3
from sail_msgs.msg import FilmShape, ReflectivityCommand, SailState
from sensor_msgs.msg import Imu

from .core.command import ReflectivityPattern
from .core.observation import PlantObservation
from .core.plants import omega_body_rad_s, q_body_to_inertial

NS_PER_S = 1_000_000_000


def time_msg(time_s: float) -> Time:
    """Simulated time in seconds -> builtin_interfaces/Time (exact to the nanosecond)."""
    return time_msg_ns(round(time_s * 1e9))


def time_msg_ns(total_ns: int) -> Time:
    """Nanoseconds -> builtin_interfaces/Time."""
    return Time(sec=total_ns // NS_PER_S, nanosec=total_ns % NS_PER_S)


def stamp_ns(stamp: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds (exact)."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def _vector3(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quaternion(q) -> Quaternion:
    return Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))


def sail_state_msg(obs: PlantObservation, model: str, has_flywheel: bool,
                   frame_id: str = "inertial") -> SailState:
    """Pack a :class:`PlantObservation` into a ``sail_msgs/SailState``."""
    msg = SailState()
    msg.header.stamp = time_msg(obs.time_s)
    msg.header.frame_id = frame_id
    msg.model = model
    msg.has_flywheel = has_flywheel
    msg.q_despun_to_inertial = _quaternion(obs.q_despun_to_inertial)
    msg.omega_despun_rad_s = _vector3(obs.omega_despun_rad_s)
    msg.spin_rate_rad_s = float(obs.spin_rate_rad_s)
    msg.spin_phase_rad = float(obs.spin_phase_rad) % (2.0 * math.pi)
    msg.flywheel_rate_rad_s = float(obs.flywheel_rate_rad_s)
    msg.momentum_hub_film_n_m_s = _vector3(obs.momentum_hub_film_n_m_s)
    msg.momentum_flywheel_n_m_s = _vector3(obs.momentum_flywheel_n_m_s)
    msg.momentum_total_n_m_s = _vector3(obs.momentum_total_n_m_s)
    msg.sun_angle_rad = float(obs.sun_angle_rad)
    msg.turn_angle_rad = float(obs.turn_angle_rad)
    msg.film_edge_angle_rad = float(obs.film_edge_angle_rad)
    msg.film_edge_deflection_m = float(obs.film_edge_deflection_m)
    return msg


def imu_msg(obs: PlantObservation, orientation_stddev_rad: float, rate_stddev_rad_s: float,
            rng: "np.random.Generator | None" = None, frame_id: str = "body") -> Imu:
    """A body-mounted IMU: orientation of B in I and B's angular velocity in B.

    With a standard deviation > 0 and ``rng`` given, Gaussian noise of that size is
    added (to the orientation as a small rotation vector). Covariances follow
    sensor_msgs/Imu: diagonal variances in rad^2 and (rad/s)^2, floored at (1e-9)^2 for
    the noise-free truth; no linear acceleration is measured, so element 0 of its
    covariance is -1.
    """
    q = q_body_to_inertial(obs)
    w = omega_body_rad_s(obs)
    if rng is not None and orientation_stddev_rad > 0.0:
        from .core import attitude
        dtheta = rng.normal(0.0, orientation_stddev_rad, 3)
        angle = float(np.linalg.norm(dtheta))
        if angle > 0.0:
            q = attitude.multiply(q, attitude.from_axis_angle(dtheta / angle, angle))
    if rng is not None and rate_stddev_rad_s > 0.0:
        w = w + rng.normal(0.0, rate_stddev_rad_s, 3)
    msg = Imu()
    msg.header.stamp = time_msg(obs.time_s)
    msg.header.frame_id = frame_id
    msg.orientation = _quaternion(q)
    msg.angular_velocity = _vector3(w)
    var_q = max(orientation_stddev_rad, 1e-9) ** 2
    var_w = max(rate_stddev_rad_s, 1e-9) ** 2
    msg.orientation_covariance = [var_q, 0.0, 0.0, 0.0, var_q, 0.0, 0.0, 0.0, var_q]
    msg.angular_velocity_covariance = [var_w, 0.0, 0.0, 0.0, var_w, 0.0, 0.0, 0.0, var_w]
    msg.linear_acceleration_covariance = [-1.0] + [0.0] * 8
    return msg


def film_shape_msg(cause: int, shape, time_s: float, film_radius_m: float,
                   frame_id: str = "body") -> FilmShape:
    """Pack a core film shape (radius, angle, deflection arrays) into sail_msgs/FilmShape."""
    msg = FilmShape()
    msg.header.stamp = time_msg(time_s)
    msg.header.frame_id = frame_id
    msg.cause = int(cause)
    msg.radius_m = [float(v) for v in shape.radius_m]
    msg.deflection_angle_rad = [float(v) for v in shape.angle_rad]
    msg.deflection_m = [float(v) for v in shape.deflection_m]
    msg.edge_angle_rad = shape.edge_angle_rad
    msg.edge_deflection_m = shape.edge_deflection_m
    msg.edge_deflection_ratio = shape.edge_deflection_m / film_radius_m
    return msg


def command_msg(pattern: ReflectivityPattern, stamp_time_ns: int, *,
                valid_until_ns: int = 0, switched_area_m2: float = 0.0,
                period_s: float = 0.0, frame_id: str = "despun") -> ReflectivityCommand:
    """Pack a pattern into a ReflectivityCommand stamped at ``stamp_time_ns``."""
    msg = ReflectivityCommand()
    msg.header.stamp = time_msg_ns(stamp_time_ns)
    msg.header.frame_id = frame_id
    msg.center_azimuth_rad = float(pattern.center_azimuth_rad)
    msg.width_rad = float(pattern.width_rad)
    msg.reflectivity_inside = float(pattern.reflectivity_inside)
    msg.reflectivity_outside = float(pattern.reflectivity_outside)
    msg.valid_until = time_msg_ns(valid_until_ns)
    msg.switched_area_m2 = float(switched_area_m2)
    msg.period_s = float(period_s)
    return msg
