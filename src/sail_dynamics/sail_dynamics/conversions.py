"""Message conversion: core dataclasses <-> sail_msgs messages.

The one place where plant numbers become messages. No rclpy context is needed, so the
conversions are tested without a graph.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion, Vector3
from sail_msgs.msg import SailState

from .core.observation import PlantObservation


def time_msg(time_s: float) -> Time:
    """Simulated time in seconds -> builtin_interfaces/Time (exact to the nanosecond)."""
    total_ns = round(time_s * 1e9)
    return Time(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def _vector3(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def sail_state_msg(obs: PlantObservation, model: str, has_flywheel: bool,
                   frame_id: str = "inertial") -> SailState:
    """Pack a :class:`PlantObservation` into a ``sail_msgs/SailState``."""
    msg = SailState()
    msg.header.stamp = time_msg(obs.time_s)
    msg.header.frame_id = frame_id
    msg.model = model
    msg.has_flywheel = has_flywheel
    q = obs.q_despun_to_inertial
    msg.q_despun_to_inertial = Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                          w=float(q[3]))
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
