"""Markers node: the sail in 3-D for Foxglove's 3D panel and RViz.

Subscribes to the plant's ``sail_state`` and ``reflectivity_applied`` and publishes

- ``/tf`` (tf2_msgs/TFMessage) every ``tf_period_s`` of simulated time (0: at every
  state), at the stamp of every marker array, and again with an instant a waiting
  plant publishes again (:class:`sail_tools.view_schedule.ViewSchedule` decides):
  ``inertial`` -> ``despun`` (the attitude of N) and ``despun`` -> ``body`` (the spin
  phase about z_N). A viewer interpolates between two
  (:data:`sail_tools.view.TF_PERIOD_S` says why 1 s);
- ``sail_markers`` (visualization_msgs/MarkerArray) every ``markers_period_s`` of
  simulated time: the film's panels in ``despun``, each coloured by the reflectivity it
  holds (the pattern held from that state on, mapped at its spin phase), the hub with a
  spoke along x_B in ``body`` (frame-locked, so it turns with the spin between marker
  updates), and in ``inertial`` the spin axis, the sun line, the target axis and the
  three momentum vectors (hub + film, flywheel, total; one scale for the run).

It takes both topics serialized (``raw``) and reads only their stamps
(:func:`sail_tools.cdr.cdr_stamp_ns`); it deserializes the states and patterns it draws
or transforms, not the other nine in ten.

The view is :mod:`sail_tools.view`; this node converts and publishes. It only listens to
the plant: nothing in the graph waits for it, so a lockstep run's results do not change
with it; under load it lags, and ``./sail run`` waits for its last array before it
stops the graph (:func:`sail_bringup.run_scenario.wait_for_last_markers`). Where the
wheels lack ``tf2_msgs``, ``./sail`` builds its TFMessage from ``vendor/tf2_msgs`` (same
definition, same type on the wire).
"""

from __future__ import annotations

import math
import sys

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, Quaternion, TransformStamped
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from std_msgs.msg import ColorRGBA
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker, MarkerArray

from sail_core import attitude, frames
from sail_core.units import NS_PER_S
from sail_msgs.msg import AppliedReflectivity, SailState
from sail_ros_common import conversions as cv
from sail_ros_common import qos
from sail_ros_common.guarded_node import GuardedNode
from sail_ros_common.node import run
from sail_ros_common.parameters import declare_node_parameters, declare_sail_parameters

from ..cdr import cdr_stamp_ns
from ..view import (
    MARKERS_PERIOD_S,
    TF_PERIOD_S,
    FilmGeometry,
    momentum_scale_m_per_n_m_s,
    reflectivity_rgb,
    view_frame,
)
from ..view_schedule import ViewSchedule

NODE_PARAMETERS = (
    ("markers_period_s", MARKERS_PERIOD_S, "Simulated seconds between two marker arrays, s.",
     (0.0, 1e9)),
    ("tf_period_s", TF_PERIOD_S, "Simulated seconds between two /tf messages (0: at every "
     "state; a marker array's stamp always has one), s.", (0.0, 1e9)),
    ("target_axis", [0.0, 0.0, 0.0], "The goal's target for z_B, in the inertial frame "
     "(0, 0, 0 = none drawn).", None),
)
TF_QOS = QoSProfile(depth=100)      # tf2_ros's dynamic broadcaster: reliable, volatile
QUARTER_TURN_RAD = 0.5 * math.pi
ARROWS = {   # name: colour (r, g, b), shaft diameter as a fraction of the film radius
    "spin_axis": ((0.2, 0.9, 0.3), 0.03), "sun_line": ((1.0, 0.85, 0.1), 0.03),
    "target_axis": ((0.1, 0.8, 0.9), 0.03),
    "momentum_hub_film": ((0.95, 0.35, 0.25), 0.05),
    "momentum_flywheel": ((0.35, 0.5, 1.0), 0.05),
    "momentum_total": ((1.0, 1.0, 1.0), 0.06)}


def _color(rgb, alpha=1.0) -> ColorRGBA:
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=alpha)


def _point(v) -> Point:
    return Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def film_marker(frame, geometry: FilmGeometry, stamp) -> Marker:
    """The panels as one triangle list in ``despun``, two triangles per panel, with a
    colour per vertex."""
    m = Marker(ns="film", id=0, type=Marker.TRIANGLE_LIST, action=Marker.ADD)
    m.header.frame_id, m.header.stamp = frames.DESPUN, stamp
    m.pose.orientation.w = 1.0
    m.scale.x = m.scale.y = m.scale.z = 1.0
    corners = geometry.panel_corners_despun(frame.spin_phase_rad)
    colours = reflectivity_rgb(frame.panel_reflectivity)
    for (a, b, c, d), rgb in zip(corners, colours):
        colour = _color(rgb)
        m.points += [_point(a), _point(b), _point(c), _point(a), _point(c), _point(d)]
        m.colors += [colour] * 6
    return m


def hub_markers(geometry: FilmGeometry, stamp) -> list:
    """The hub, and a spoke along x_B: in ``body``, locked to it."""
    hub = Marker(ns="hub", id=0, type=Marker.CYLINDER, action=Marker.ADD, frame_locked=True)
    hub.header.frame_id, hub.header.stamp = frames.BODY, stamp
    hub.pose.orientation.w = 1.0
    hub.scale.x = hub.scale.y = 2.0 * geometry.hub_radius_m
    hub.scale.z = 0.1 * geometry.hub_radius_m
    hub.color = _color((0.6, 0.6, 0.6))
    spoke = Marker(ns="x_body", id=0, type=Marker.LINE_LIST, action=Marker.ADD,
                   frame_locked=True)
    spoke.header.frame_id, spoke.header.stamp = frames.BODY, stamp
    spoke.pose.orientation.w = 1.0
    spoke.scale.x = 0.02 * geometry.film_radius_m
    spoke.points = [_point((0.0, 0.0, 0.0)), _point((geometry.film_radius_m, 0.0, 0.0))]
    spoke.color = _color((1.0, 0.5, 0.0))
    return [hub, spoke]


def axis_markers(frame, geometry: FilmGeometry, stamp) -> list:
    out = []
    for name, vector in frame.axes_inertial_m.items():
        rgb, shaft = ARROWS[name]
        m = Marker(ns=name, id=0, type=Marker.ARROW, action=Marker.ADD)
        m.header.frame_id, m.header.stamp = frames.INERTIAL, stamp
        m.pose.orientation.w = 1.0
        m.points = [_point((0.0, 0.0, 0.0)), _point(vector)]
        m.scale.x = shaft * geometry.film_radius_m            # shaft diameter, m
        m.scale.y = 2.0 * shaft * geometry.film_radius_m      # head diameter, m
        m.scale.z = 0.0                                       # head length: default
        m.color = _color(rgb)
        m.lifetime = Duration()                               # until replaced
        out.append(m)
    return out


def transforms(q_despun_to_inertial, spin_phase_rad: float, stamp) -> TFMessage:
    """inertial -> despun (the attitude of N) and despun -> body (the spin phase)."""
    q_spin = attitude.from_axis_angle((0.0, 0.0, 1.0), spin_phase_rad)
    out = TFMessage()
    for parent, child, q in ((frames.INERTIAL, frames.DESPUN,
                              attitude.normalize(q_despun_to_inertial)),
                             (frames.DESPUN, frames.BODY, q_spin)):
        t = TransformStamped()
        t.header.frame_id, t.header.stamp, t.child_frame_id = parent, stamp, child
        t.transform.rotation = Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                          w=float(q[3]))
        out.transforms.append(t)
    return out


class MarkersNode(GuardedNode):
    def __init__(self, **node_options):
        super().__init__("sail_markers", **node_options)
        params = declare_sail_parameters(self, {"film_radius_m", "hub_radius_m",
                                                "panel_count"})
        self.cfg = declare_node_parameters(self, NODE_PARAMETERS)
        target = [float(v) for v in self.cfg["target_axis"]]
        self.target = target if any(target) else None
        self.geometry = FilmGeometry(params.film_radius_m, params.hub_radius_m,
                                     params.panel_count)
        self.momentum_scale = None
        self.schedule = ViewSchedule(round(self.cfg["tf_period_s"] * NS_PER_S),
                                     round(self.cfg["markers_period_s"] * NS_PER_S),
                                     self._decode)
        self.pub_tf = self.create_publisher(TFMessage, "/tf", TF_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, "sail_markers", qos.LATCHED)
        # Keep all: a node that falls behind the lockstep plant (nothing waits for it)
        # queues the states and patterns and draws every one, instead of losing those a
        # keep-last reader would overwrite. Serialized: of a state neither transformed
        # nor drawn only the stamp is read.
        self.create_subscription(SailState, "sail_state", self.on_state, qos.BOOKS_READER,
                                 raw=True)
        self.create_subscription(AppliedReflectivity, "reflectivity_applied",
                                 self.on_applied, qos.BOOKS_READER, raw=True)

    def _decode(self, data: bytes):
        obs = cv.observation(deserialize_message(data, SailState))
        if self.momentum_scale is None:
            self.momentum_scale = momentum_scale_m_per_n_m_s(obs, self.geometry)
            self._check_tf_period(obs.spin_rate_rad_s)
        return obs

    def _check_tf_period(self, spin_rate_rad_s: float) -> None:
        step_rad = spin_rate_rad_s * self.cfg["tf_period_s"]
        if step_rad > QUARTER_TURN_RAD:
            self.get_logger().warn(
                f"tf_period_s = {self.cfg['tf_period_s']} s turns the body {step_rad:.2f} rad "
                f"between two /tf at the spin rate {spin_rate_rad_s} rad/s: past half a turn a "
                f"viewer's interpolation turns it the wrong way; set tf_period_s below "
                f"{QUARTER_TURN_RAD / spin_rate_rad_s:.3g} s")

    def on_state(self, data: bytes) -> None:
        stamp = cdr_stamp_ns(data)
        if stamp is not None and self.schedule.on_state(stamp, data):
            self.publish_tf(stamp)

    def publish_tf(self, stamp_ns: int) -> None:
        obs = self.schedule.transform(stamp_ns)
        self.pub_tf.publish(transforms(obs.q_despun_to_inertial, obs.spin_phase_rad,
                                       cv.time_msg_ns(stamp_ns)))

    def on_applied(self, data: bytes) -> None:
        """The pattern held from t_k on, drawn on the state of t_k."""
        stamp = cdr_stamp_ns(data)
        if stamp is None or not self.schedule.on_pattern(stamp):
            return
        if not self.schedule.transformed(stamp):
            self.publish_tf(stamp)          # the array's frames at its own stamp
        obs = self.schedule.state(stamp)
        msg = deserialize_message(data, AppliedReflectivity)
        frame = view_frame(obs, cv.pattern(msg), self.geometry, self.momentum_scale,
                           self.target)
        out = MarkerArray()
        out.markers = [film_marker(frame, self.geometry, msg.header.stamp),
                       *hub_markers(self.geometry, msg.header.stamp),
                       *axis_markers(frame, self.geometry, msg.header.stamp)]
        self.pub_markers.publish(out)


def main(args=None) -> int:
    return run(MarkersNode, "sail_markers", args)


if __name__ == "__main__":
    sys.exit(main())
