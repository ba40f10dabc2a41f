"""The QoS profiles of the graph, defined once so that every writer and reader agrees.

- :data:`RELIABLE`: commands, ``/clock``, the IMU (keep last 10).
- :data:`SENSOR_READER`: best effort, keep last 10 (SensorDataQoS's reliability): a
  reader that matches best-effort writers (a user's estimator) as well as reliable ones.
- :data:`LATCHED`: the newest state for late joiners (``sail_state``, ``film_shape``,
  the action status): reliable, transient local, keep last 10.
- :data:`ACTION_SERVICES`: an action server's goal, cancel and result services: reliable,
  keep all, so that every request of a burst is answered (rclpy's default keeps the last
  10: of a burst of 500 goals, 477 requests were never answered).
- the books (``reflectivity_applied``, ``energy``): every sample must arrive and a
  reader that joins or restarts late gets the recent history. Writers keep the last
  :data:`MAX_HISTORY_DEPTH` samples transient-local (:func:`books_writer`); readers keep
  all (:data:`BOOKS_READER`), so a burst is queued, not dropped.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

MAX_HISTORY_DEPTH = 5000
"""Fast DDS's default resource limits hold at most this many samples per writer."""

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SENSOR_READER = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
ACTION_SERVICES = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                             reliability=ReliabilityPolicy.RELIABLE)
BOOKS_READER = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


def books_writer(depth: int = MAX_HISTORY_DEPTH) -> QoSProfile:
    """A writer of the books keeping its last ``depth`` samples for late readers."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
