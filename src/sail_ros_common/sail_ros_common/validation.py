"""Validation of everything that comes into a node: messages, with their stamps.

Each validator takes a message (duck-typed: no rclpy context is needed, so the
validators are tested with generated inputs, without a graph) and returns the values
to apply, or raises :class:`Refused` with a short ``reason`` (counted in
``/diagnostics``) and a message that names the field, the value and what is allowed.
A refused input is never applied.

The reasons are those of :mod:`sail_core.refusals`.

Used by the plant (``sail_dynamics``) and by the controller and the power monitor
(``sail_controller``), so that one set of rules holds across the graph.
"""

from __future__ import annotations

import math

from sail_core import frames
from sail_core.pattern import ReflectivityPattern
from sail_core.refusals import Refused
from sail_core.units import NS_PER_S

from .conversions import stamp_ns

UNIT_QUATERNION_TOL = 1e-5      # | |q| - 1 | allowed on incoming quaternions
MAX_NAME_CHARS = 255
"""The bound on a name carried in a message (a command ``source``, a ``plant_run_id``,
a ``model``), characters: RMW_TOPIC_MAX_NAME_LENGTH, the longest fully qualified name
ROS 2 gives a topic. A longer one is refused, not kept: the plant keeps each applied
period's source for late readers (5000 deep), so a 256 kB source was 1.3 GB."""
MAX_PARAMETERS = 256
"""The bound on ``SailDescription.parameter_names`` (and ``parameter_values``, of the same
length), entries: :class:`sail_core.params.SailParameters` has a few dozen; a longer list
is refused before it is read (a 1e6-name list was kept as the controller's description)."""
MAX_FILM_SAMPLES = 10_000
"""The bound on each array of ``FilmShape`` (``radius_m``, ``deflection_angle_rad``,
``deflection_m``, all of one length), samples: the plant sends
``sail_dynamics.core.film.DEFAULT_GRID_POINTS`` (401)."""


# -- the pieces -------------------------------------------------------------------
def finite(name: str, value) -> float:
    """``value`` as a float, or Refused(not_finite)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise Refused("not_finite", f"{name} = {value!r}: must be a finite number")
    return float(value)


def in_range(name: str, value, lo: float, hi: float, unit: str = "") -> float:
    """A finite ``value`` in the closed range [lo, hi], or Refused."""
    v = finite(name, value)
    if not lo <= v <= hi:
        raise Refused("out_of_range", f"{name} = {v!r}{' ' + unit if unit else ''}: must lie "
                      f"in [{lo!r}, {hi!r}]")
    return v


def valid_stamp_ns(name: str, stamp) -> int:
    """A builtin_interfaces/Time as integer ns, or Refused (nanosec must be < 1e9)."""
    if not 0 <= stamp.nanosec < NS_PER_S:
        raise Refused("out_of_range", f"{name}.nanosec = {stamp.nanosec}: must lie in "
                      "[0, 999999999]")
    return stamp_ns(stamp)


def stamp_within(name: str, t_ns: int, now_ns: int, ahead_ns: int,
                 behind_ns: "int | None") -> int:
    """Refuse a stamp more than ``ahead_ns`` after or ``behind_ns`` before ``now_ns``
    (``behind_ns`` None: any age is allowed)."""
    if t_ns > now_ns + ahead_ns:
        raise Refused("stamp_future", f"{name} = {t_ns * 1e-9:.9f} s is from the future: "
                      f"simulated time is {now_ns * 1e-9:.9f} s (allowed ahead "
                      f"{ahead_ns * 1e-9:g} s)")
    if behind_ns is not None and t_ns < now_ns - behind_ns:
        raise Refused("stamp_past", f"{name} = {t_ns * 1e-9:.9f} s is too far in the past: "
                      f"simulated time is {now_ns * 1e-9:.9f} s (allowed behind "
                      f"{behind_ns * 1e-9:g} s)")
    return t_ns


def history_stamp_not_ahead(name: str, t_ns: int, now_ns: int, ahead_ns: int) -> int:
    """A stamp of a books topic (``reflectivity_applied``, ``energy``: kept for late
    readers, so their history can arrive before the reader's first ``/clock``): refused
    more than ``ahead_ns`` after ``now_ns``, and not judged while the reader's simulated
    clock has not started (``now_ns`` 0: nothing to judge it by)."""
    if now_ns <= 0:
        return t_ns
    return stamp_within(name, t_ns, now_ns, ahead_ns, None)


def bounded_name(name: str, value: str, max_chars: int = MAX_NAME_CHARS) -> str:
    """``value`` if at most ``max_chars`` long, or Refused(length) (naming its length, not
    quoting it)."""
    if len(value) > max_chars:
        raise Refused("length", f"{name} has {len(value)} characters: at most {max_chars}")
    return value


def frame(name: str, frame_id: str, allowed: tuple) -> str:
    """``frame_id`` if one of ``allowed``, or Refused(frame) (quoting it only when it is at
    most :data:`MAX_NAME_CHARS` long: a refusal is logged and kept on ``/diagnostics``)."""
    if frame_id not in allowed:
        shown = (repr(frame_id) if len(frame_id) <= MAX_NAME_CHARS
                 else f"a string of {len(frame_id)} characters")
        raise Refused("frame", f"{name} = {shown}: must be one of "
                      + ", ".join(repr(a) for a in allowed))
    return frame_id


def unit_quaternion(name: str, q) -> tuple:
    """(x, y, z, w) of a geometry_msgs/Quaternion of unit length, or Refused."""
    xyzw = tuple(finite(f"{name}.{c}", getattr(q, c)) for c in "xyzw")
    norm = math.sqrt(sum(c * c for c in xyzw))
    if abs(norm - 1.0) > UNIT_QUATERNION_TOL:
        raise Refused("not_unit", f"{name} has norm {norm!r}: must be 1 within "
                      f"{UNIT_QUATERNION_TOL:g}")
    return xyzw


def vector3(name: str, v, bound: float = 1e12) -> tuple:
    """(x, y, z) of a geometry_msgs/Vector3, each finite and within +-bound, or Refused."""
    return tuple(in_range(f"{name}.{c}", getattr(v, c), -bound, bound) for c in "xyz")


def array(name: str, values, length: int, lo: float = -math.inf, hi: float = math.inf) -> list:
    """A float array of exactly ``length`` finite values in [lo, hi], or Refused."""
    values = list(values)
    if len(values) != length:
        raise Refused("length", f"{name} has {len(values)} elements: must have {length}")
    return [in_range(f"{name}[{i}]", v, lo, hi) for i, v in enumerate(values)]


def bounded_length(name: str, values, max_items: int) -> int:
    """The length of the array ``values`` if at most ``max_items``, or Refused(length)."""
    if len(values) > max_items:
        raise Refused("length", f"{name} has {len(values)} elements: at most {max_items}")
    return len(values)


# -- the messages -----------------------------------------------------------------
def reflectivity_command(msg, now_ns: int, ahead_ns: int, behind_ns: int):
    """A sail_msgs/ReflectivityCommand on ``reflectivity_cmd``: returns
    ``(pattern, stamp_ns, valid_until_ns, next_command_ns)`` (valid_until 0 = no limit,
    next_command_at 0 = one period), or Refused.

    The pattern must be in frame N ("despun"), every number finite and in range, the
    stamp within [now - behind, now + ahead] of the plant's simulated time, a non-zero
    valid_until not before the stamp and a non-zero next_command_at after it (the
    schedule's length and grid are the plant's arbiter's to judge).
    """
    frame("header.frame_id", msg.header.frame_id, (frames.DESPUN,))
    bounded_name("source", msg.source)
    t = stamp_within("header.stamp", valid_stamp_ns("header.stamp", msg.header.stamp), now_ns,
                     ahead_ns, behind_ns)
    until = valid_stamp_ns("valid_until", msg.valid_until)
    if until and until < t:
        raise Refused("out_of_range", f"valid_until = {until * 1e-9:.9f} s is before the "
                      f"stamp {t * 1e-9:.9f} s")
    next_ns = valid_stamp_ns("next_command_at", msg.next_command_at)
    if next_ns and next_ns <= t:
        raise Refused("out_of_range", f"next_command_at = {next_ns * 1e-9:.9f} s is not "
                      f"after the stamp {t * 1e-9:.9f} s")
    finite("center_azimuth_rad", msg.center_azimuth_rad)
    in_range("width_rad", msg.width_rad, 0.0, 2.0 * math.pi, "rad")
    in_range("reflectivity_inside", msg.reflectivity_inside, 0.0, 1.0)
    in_range("reflectivity_outside", msg.reflectivity_outside, 0.0, 1.0)
    pattern = ReflectivityPattern(msg.center_azimuth_rad, msg.width_rad,
                                  msg.reflectivity_inside, msg.reflectivity_outside)
    return pattern, t, until, next_ns


def applied_period(msg, max_period_s: float = 1e6, max_area_m2: float = 1e9):
    """A sail_msgs/AppliedReflectivity on ``reflectivity_applied``: returns
    ``(start_ns, period_s, switched_area_m2)``, or Refused. Whether the period fits the
    books (in order, no overlap) is the ledger's to say."""
    frame("header.frame_id", msg.header.frame_id, (frames.DESPUN,))
    bounded_name("source", msg.source)
    bounded_name("plant_run_id", msg.plant_run_id)
    start = valid_stamp_ns("header.stamp", msg.header.stamp)
    period = in_range("period_s", msg.period_s, 0.0, max_period_s, "s")
    if period == 0.0:
        raise Refused("out_of_range", "period_s = 0.0 s: an applied period must last > 0 s")
    area = in_range("switched_area_m2", msg.switched_area_m2, 0.0, max_area_m2, "m^2")
    return start, period, area


def sail_state(msg, now_ns: int, ahead_ns: int, behind_ns: int) -> int:
    """A sail_msgs/SailState: every number finite, the quaternion of unit length, the
    frame "inertial", the stamp near the receiver's simulated time. Returns the stamp
    (ns) or raises Refused."""
    frame("header.frame_id", msg.header.frame_id, (frames.INERTIAL,))
    bounded_name("model", msg.model)
    t = stamp_within("header.stamp", valid_stamp_ns("header.stamp", msg.header.stamp), now_ns,
                     ahead_ns, behind_ns)
    unit_quaternion("q_despun_to_inertial", msg.q_despun_to_inertial)
    for name in ("omega_despun_rad_s", "momentum_hub_film_n_m_s", "momentum_flywheel_n_m_s",
                 "momentum_total_n_m_s"):
        vector3(name, getattr(msg, name))
    for name in ("spin_rate_rad_s", "flywheel_rate_rad_s", "film_edge_angle_rad",
                 "film_edge_deflection_m"):
        in_range(name, getattr(msg, name), -1e12, 1e12)
    in_range("spin_phase_rad", msg.spin_phase_rad, 0.0, 2.0 * math.pi, "rad")
    in_range("sun_angle_rad", msg.sun_angle_rad, 0.0, math.pi, "rad")
    in_range("turned_angle_rad", msg.turned_angle_rad, 0.0, math.pi, "rad")
    return t


def imu_estimate(msg, now_ns: int, ahead_ns: int, behind_ns: int,
                 body_frame_ids=(frames.BODY,)) -> "tuple[int, str]":
    """A sensor_msgs/Imu used as an attitude estimate: frame "despun", or one of
    ``body_frame_ids`` (names of the spinning body B, e.g. REP 105's "base_link"), the
    orientation of unit length, finite rates and covariances (9 each; a covariance of
    -1 in element 0 marks "not provided" as the message defines). Returns the stamp and
    the frame as :mod:`sail_core.frames` names it (DESPUN or BODY)."""
    frame("header.frame_id", msg.header.frame_id, (frames.DESPUN, *body_frame_ids))
    t = stamp_within("header.stamp", valid_stamp_ns("header.stamp", msg.header.stamp), now_ns,
                     ahead_ns, behind_ns)
    unit_quaternion("orientation", msg.orientation)
    vector3("angular_velocity", msg.angular_velocity, 1e6)
    array("orientation_covariance", msg.orientation_covariance, 9)
    array("angular_velocity_covariance", msg.angular_velocity_covariance, 9)
    return t, (frames.DESPUN if msg.header.frame_id == frames.DESPUN else frames.BODY)


MAX_SESSION_CHARS = 64
"""Bound on a books session id (the monitor's are 32 hex digits)."""


def energy_report(msg) -> tuple:
    """A sail_msgs/EnergyReport: returns ``(stamp_ns, energy_j, power_w, period_ns)``
    (period_s 0: a monitor that does not say, taken as one control period) or Refused."""
    bounded_name("books_session", msg.books_session, MAX_SESSION_CHARS)
    bounded_name("plant_run_id", msg.plant_run_id)
    t = valid_stamp_ns("header.stamp", msg.header.stamp)
    energy = in_range("energy_j", msg.energy_j, 0.0, math.inf, "J")
    power = in_range("power_w", msg.power_w, 0.0, math.inf, "W")
    in_range("turn_energy_j", msg.turn_energy_j, 0.0, math.inf, "J")
    period_ns = round(in_range("period_s", msg.period_s, 0.0, 1e6, "s") * 1e9)
    return t, energy, power, period_ns


def sail_description(msg) -> None:
    """A sail_msgs/SailDescription: its names bounded (:data:`MAX_NAME_CHARS`), at most
    :data:`MAX_PARAMETERS` parameters, as many values as names, no name twice, the control
    period finite and > 0, the speed factor and the longest schedule finite and >= 0; or
    Refused. Whether the names and values make a sail is
    :class:`sail_core.params.SailParameters`' to say."""
    for name in ("model", "mode", "plant_run_id"):
        bounded_name(name, getattr(msg, name))
    names = bounded_length("parameter_names", msg.parameter_names, MAX_PARAMETERS)
    if len(msg.parameter_values) != names:
        raise Refused("length", f"parameter_values has {len(msg.parameter_values)} elements: "
                      f"must have one per name of parameter_names ({names})")
    for i, name in enumerate(msg.parameter_names):
        bounded_name(f"parameter_names[{i}]", name)
    if len(set(msg.parameter_names)) != names:
        twice = sorted({n for n in msg.parameter_names if msg.parameter_names.count(n) > 1})
        raise Refused("length", "parameter_names names " + ", ".join(twice) + " twice")
    period = in_range("control_period_s", msg.control_period_s, 0.0, math.inf, "s")
    if period == 0.0:
        raise Refused("out_of_range", "control_period_s = 0.0 s: must be > 0 s")
    in_range("speed_factor", msg.speed_factor, 0.0, math.inf)
    in_range("max_schedule_s", msg.max_schedule_s, 0.0, math.inf, "s")


def film_shape(msg) -> int:
    """A sail_msgs/FilmShape: three arrays of one length, at most :data:`MAX_FILM_SAMPLES`,
    finite, the radii increasing; frame "body". Returns the number of samples, or
    Refused."""
    frame("header.frame_id", msg.header.frame_id, (frames.BODY,))
    n = bounded_length("radius_m", msg.radius_m, MAX_FILM_SAMPLES)
    radii = array("radius_m", msg.radius_m, n, 0.0)
    array("deflection_angle_rad", msg.deflection_angle_rad, n)
    array("deflection_m", msg.deflection_m, n)
    for i in range(1, n):
        if not radii[i] > radii[i - 1]:
            raise Refused("out_of_range", f"radius_m[{i}] = {radii[i]!r} m: must exceed "
                          f"radius_m[{i - 1}] = {radii[i - 1]!r} m (radii increase)")
    for name in ("edge_angle_rad", "edge_deflection_m", "edge_deflection_ratio"):
        finite(name, getattr(msg, name))
    return n
