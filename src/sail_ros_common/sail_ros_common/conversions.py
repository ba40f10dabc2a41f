"""Message conversion, both directions: core values <-> sail_msgs / standard messages.

The one place where numbers become messages and messages become numbers. No rclpy
context is needed, so the conversions are tested without a graph. Incoming messages are
validated first (:mod:`sail_ros_common.validation`); these functions only convert.
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Quaternion, Vector3
from sensor_msgs.msg import Imu

from sail_core import attitude, frames
from sail_core.observation import SailObservation
from sail_core.params import SailParameters
from sail_core.pattern import ReflectivityPattern
from sail_core.units import NS_PER_S, seconds_to_ns
from sail_msgs.action import Reorient
from sail_msgs.msg import (
    AppliedReflectivity,
    EnergyReport,
    FilmShape,
    ReflectivityCommand,
    SailDescription,
    SailState,
)

PHASE_NAMES = {value: name.removeprefix("PHASE_").lower()
               for name, value in vars(Reorient.Feedback).items() if name.startswith("PHASE_")}
"""Reorient feedback phase -> its name ("accelerate", "coast", ...), for displays."""


# -- time -----------------------------------------------------------------------------
def time_msg_ns(total_ns: int) -> Time:
    """Nanoseconds -> builtin_interfaces/Time."""
    return Time(sec=total_ns // NS_PER_S, nanosec=total_ns % NS_PER_S)


def time_msg(time_s: float) -> Time:
    """Simulated time in seconds -> builtin_interfaces/Time (exact to the nanosecond)."""
    return time_msg_ns(seconds_to_ns(time_s))


def duration_msg_ns(total_ns: int) -> Duration:
    """Nanoseconds -> builtin_interfaces/Duration."""
    return Duration(sec=total_ns // NS_PER_S, nanosec=total_ns % NS_PER_S)


def stamp_ns(stamp) -> int:
    """builtin_interfaces/Time or Duration -> integer nanoseconds (exact)."""
    return stamp.sec * NS_PER_S + stamp.nanosec


# -- vectors --------------------------------------------------------------------------
def vector3_msg(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def quaternion_msg(q) -> Quaternion:
    return Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))


def vector(msg) -> np.ndarray:
    """geometry_msgs/Vector3 -> (3,) array."""
    return np.array([msg.x, msg.y, msg.z])


def quaternion(msg) -> np.ndarray:
    """geometry_msgs/Quaternion -> (4,) array [x, y, z, w]."""
    return np.array([msg.x, msg.y, msg.z, msg.w])


# -- the sail's state -----------------------------------------------------------------
def sail_state_msg(obs: SailObservation) -> SailState:
    """Pack a :class:`SailObservation` into a ``sail_msgs/SailState``."""
    msg = SailState()
    msg.header.stamp = time_msg(obs.time_s)
    msg.header.frame_id = frames.INERTIAL
    msg.model = obs.model
    msg.has_flywheel = bool(obs.has_flywheel)
    msg.q_despun_to_inertial = quaternion_msg(obs.q_despun_to_inertial)
    msg.omega_despun_rad_s = vector3_msg(obs.omega_despun_rad_s)
    msg.spin_rate_rad_s = float(obs.spin_rate_rad_s)
    msg.spin_phase_rad = float(obs.spin_phase_rad) % (2.0 * math.pi)
    msg.flywheel_rate_rad_s = float(obs.flywheel_rate_rad_s)
    msg.momentum_hub_film_n_m_s = vector3_msg(obs.momentum_hub_film_n_m_s)
    msg.momentum_flywheel_n_m_s = vector3_msg(obs.momentum_flywheel_n_m_s)
    msg.momentum_total_n_m_s = vector3_msg(obs.momentum_total_n_m_s)
    msg.sun_angle_rad = float(obs.sun_angle_rad)
    msg.turned_angle_rad = float(obs.turned_angle_rad)
    msg.film_edge_angle_rad = float(obs.film_edge_angle_rad)
    msg.film_edge_deflection_m = float(obs.film_edge_deflection_m)
    return msg


def observation(msg: SailState) -> SailObservation:
    """Unpack a (validated) ``sail_msgs/SailState`` into a :class:`SailObservation`."""
    return SailObservation(
        time_s=stamp_ns(msg.header.stamp) / NS_PER_S,
        q_despun_to_inertial=quaternion(msg.q_despun_to_inertial),
        omega_despun_rad_s=vector(msg.omega_despun_rad_s),
        momentum_total_n_m_s=vector(msg.momentum_total_n_m_s),
        spin_rate_rad_s=msg.spin_rate_rad_s, spin_phase_rad=msg.spin_phase_rad,
        flywheel_rate_rad_s=msg.flywheel_rate_rad_s,
        momentum_hub_film_n_m_s=vector(msg.momentum_hub_film_n_m_s),
        momentum_flywheel_n_m_s=vector(msg.momentum_flywheel_n_m_s),
        sun_angle_rad=msg.sun_angle_rad, turned_angle_rad=msg.turned_angle_rad,
        film_edge_angle_rad=msg.film_edge_angle_rad,
        film_edge_deflection_m=msg.film_edge_deflection_m,
        model=msg.model, has_flywheel=msg.has_flywheel)


def imu_noise(orientation_stddev_rad: float, rate_stddev_rad_s: float,
              rng: "np.random.Generator | None"):
    """One IMU sample's noise, drawn in :func:`imu_msg`'s order: (rotation vector, rad,
    (3,) or None; rate, rad/s, (3,) or None). A period whose sample is not sent draws
    it all the same, so the noise of a run does not depend on the rate it is sent at."""
    dtheta = rng.normal(0.0, orientation_stddev_rad, 3) \
        if rng is not None and orientation_stddev_rad > 0.0 else None
    dw = rng.normal(0.0, rate_stddev_rad_s, 3) \
        if rng is not None and rate_stddev_rad_s > 0.0 else None
    return dtheta, dw


def imu_msg(obs: SailObservation, orientation_stddev_rad: float, rate_stddev_rad_s: float,
            rng: "np.random.Generator | None" = None) -> Imu:
    """A body-mounted IMU: orientation of B in I and B's angular velocity in B.

    With a standard deviation > 0 and ``rng`` given, Gaussian noise of that size is
    added (to the orientation as a small rotation vector). Covariances follow
    sensor_msgs/Imu: diagonal variances in rad^2 and (rad/s)^2, floored at (1e-9)^2 for
    the noise-free truth; no linear acceleration is measured, so element 0 of its
    covariance is -1.
    """
    q = obs.q_body_to_inertial()
    w = obs.omega_body_rad_s()
    dtheta, dw = imu_noise(orientation_stddev_rad, rate_stddev_rad_s, rng)
    if dtheta is not None:
        angle = float(np.linalg.norm(dtheta))
        if angle > 0.0:
            q = attitude.multiply(q, attitude.from_axis_angle(dtheta / angle, angle))
    if dw is not None:
        w = w + dw
    msg = Imu()
    msg.header.stamp = time_msg(obs.time_s)
    msg.header.frame_id = frames.BODY
    msg.orientation = quaternion_msg(q)
    msg.angular_velocity = vector3_msg(w)
    var_q = max(orientation_stddev_rad, 1e-9) ** 2
    var_w = max(rate_stddev_rad_s, 1e-9) ** 2
    msg.orientation_covariance = [var_q, 0.0, 0.0, 0.0, var_q, 0.0, 0.0, 0.0, var_q]
    msg.angular_velocity_covariance = [var_w, 0.0, 0.0, 0.0, var_w, 0.0, 0.0, 0.0, var_w]
    msg.linear_acceleration_covariance = [-1.0] + [0.0] * 8
    return msg


def film_shape_msg(cause: int, shape, time_s: float, film_radius_m: float) -> FilmShape:
    """Pack a core film shape (radius, angle, deflection arrays) into sail_msgs/FilmShape."""
    msg = FilmShape()
    msg.header.stamp = time_msg(time_s)
    msg.header.frame_id = frames.BODY
    msg.cause = int(cause)
    msg.radius_m = [float(v) for v in shape.radius_m]
    msg.deflection_angle_rad = [float(v) for v in shape.angle_rad]
    msg.deflection_m = [float(v) for v in shape.deflection_m]
    msg.edge_angle_rad = shape.edge_angle_rad
    msg.edge_deflection_m = shape.edge_deflection_m
    msg.edge_deflection_ratio = shape.edge_deflection_m / film_radius_m
    return msg


# -- reflectivity ---------------------------------------------------------------------
def _set_pattern(msg, pattern: ReflectivityPattern):
    msg.center_azimuth_rad = float(pattern.center_azimuth_rad)
    msg.width_rad = float(pattern.width_rad)
    msg.reflectivity_inside = float(pattern.reflectivity_inside)
    msg.reflectivity_outside = float(pattern.reflectivity_outside)
    return msg


def pattern(msg) -> ReflectivityPattern:
    """The pattern of a (validated) ReflectivityCommand or AppliedReflectivity."""
    return ReflectivityPattern(msg.center_azimuth_rad, msg.width_rad,
                               msg.reflectivity_inside, msg.reflectivity_outside)


def command_msg(pattern: ReflectivityPattern, stamp_time_ns: int, source: str,
                valid_until_ns: int = 0, next_command_ns: int = 0) -> ReflectivityCommand:
    """A ReflectivityCommand for ``pattern`` from ``source``, stamped at ``stamp_time_ns``
    (valid_until 0: no limit; next_command_at 0: one period)."""
    msg = _set_pattern(ReflectivityCommand(), pattern)
    msg.header.stamp = time_msg_ns(stamp_time_ns)
    msg.header.frame_id = frames.DESPUN
    msg.source = source
    msg.valid_until = time_msg_ns(valid_until_ns)
    msg.next_command_at = time_msg_ns(next_command_ns)
    return msg


def applied_msg(pattern: ReflectivityPattern, start_ns: int, period_s: float,
                switched_area_m2: float, source: str, plant_run_id: str
                ) -> AppliedReflectivity:
    """The plant's report of what it held over the period that started at ``start_ns``."""
    msg = _set_pattern(AppliedReflectivity(), pattern)
    msg.header.stamp = time_msg_ns(start_ns)
    msg.header.frame_id = frames.DESPUN
    msg.source = source
    msg.switched_area_m2 = float(switched_area_m2)
    msg.period_s = float(period_s)
    msg.plant_run_id = plant_run_id
    return msg


def energy_report_msg(booked_to_ns: int, power_w: float, energy_j: float,
                      turn_energy_j: float, switched_area_m2: float,
                      power_budget_w: float, books_contested: bool = False,
                      books_session: str = "", plant_run_id: str = "",
                      period_s: float = 0.0) -> EnergyReport:
    """The power monitor's books up to ``booked_to_ns`` as a sail_msgs/EnergyReport, closing
    an applied period of ``period_s``."""
    msg = EnergyReport(books_contested=bool(books_contested), books_session=books_session,
                       plant_run_id=plant_run_id, period_s=float(period_s))
    msg.header.stamp = time_msg_ns(booked_to_ns)
    msg.power_w = float(power_w)
    msg.energy_j = float(energy_j)
    msg.turn_energy_j = float(turn_energy_j)
    msg.switched_area_m2 = float(switched_area_m2)
    msg.power_budget_w = float(power_budget_w)
    return msg


# -- the sail's description -------------------------------------------------------------
def description_msg(params: SailParameters, model: str, has_flywheel: bool, mode: str,
                    control_period_s: float, speed_factor: float,
                    plant_run_id: str, max_schedule_s: float = 0.0) -> SailDescription:
    """The plant's sail_msgs/SailDescription (``speed_factor`` 0 in lockstep)."""
    values = params.to_dict()
    return SailDescription(model=model, has_flywheel=bool(has_flywheel), mode=mode,
                           control_period_s=float(control_period_s),
                           speed_factor=float(speed_factor), plant_run_id=plant_run_id,
                           max_schedule_s=float(max_schedule_s),
                           parameter_names=list(values),
                           parameter_values=[float(v) for v in values.values()])


def description_parameters(msg: SailDescription) -> SailParameters:
    """The sail of a SailDescription, with the checks of :class:`SailParameters`
    (ParameterError names a bad or unknown entry). Integer parameters come back as ints."""
    if len(msg.parameter_names) != len(msg.parameter_values):
        raise ValueError(f"sail description: {len(msg.parameter_names)} names for "
                         f"{len(msg.parameter_values)} values")
    kinds = {spec.name: spec.kind for spec in SailParameters.specs()}
    return SailParameters.from_mapping({
        name: (int(value) if kinds.get(name) == "int" and float(value).is_integer() else value)
        for name, value in zip(msg.parameter_names, msg.parameter_values)})
