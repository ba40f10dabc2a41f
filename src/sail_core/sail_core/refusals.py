"""Refused inputs: the reasons an input is not applied, and their counts.

Shared by the validators of the ROS glue (:mod:`sail_ros_common.validation`) and the
ROS-free logic of the nodes (the plant's command arbiter, the controller's goal
supervisor), so that one set of reasons is counted on ``/diagnostics`` across the graph:

- ``not_finite``: NaN or infinity in a number;
- ``out_of_range``: a number outside its range (a reflectivity outside [0, 1], ...);
- ``frame``: a frame_id other than the one the field is defined in;
- ``stamp_future``: stamped later than the receiver's simulated time allows;
- ``stamp_past``: stamped earlier than the receiver's simulated time allows;
- ``not_unit``: a quaternion that is not of unit length;
- ``length``: an array of the wrong length, or a string longer than its bound;
- ``second_source``: a command from a second command source (see the plant);
- ``implausible``: in range, but not what its owner or the dynamics can send (an
  applied period longer than the plant's control period, or an area past the film's:
  see the power monitor; an attitude that moved more than its rates allow:
  :mod:`sail_core.plausibility`);
- ``not_contiguous``: an applied period that does not start where the plant run's last
  one ended (the books move only period by period);
- ``conflicting``: a second report of a period already booked that says otherwise (two
  writers: one of the two is not the owner's, and the receiver cannot tell which);
- ``unannounced``: from a session its owner has not announced on its latched topic (a
  plant run missing from ``sail_description``, an energy report of another books
  session).
"""

from __future__ import annotations

REASONS = ("not_finite", "out_of_range", "frame", "stamp_future", "stamp_past", "not_unit",
           "length", "second_source", "implausible", "not_contiguous", "conflicting", "unannounced")


class Refused(ValueError):
    """An input that must not be applied; ``reason`` is one of :data:`REASONS`."""

    def __init__(self, reason: str, message: str):
        assert reason in REASONS, reason
        super().__init__(message)
        self.reason = reason


class RefusalCounts:
    """How many inputs a node refused, by reason, and the last refusal's message."""

    def __init__(self):
        self.by_reason = dict.fromkeys(REASONS, 0)
        self.last = ""

    def count(self, exc: Refused, what: str) -> str:
        """Count ``exc``; return the line to log ("refused WHAT: MESSAGE")."""
        self.by_reason[exc.reason] += 1
        self.last = f"refused {what}: {exc}"
        return self.last

    @property
    def total(self) -> int:
        return sum(self.by_reason.values())

    def key_values(self) -> list:
        """``[(key, value), ...]`` for a diagnostic status: the total, each reason, the last."""
        return ([("refused_total", str(self.total))]
                + [(f"refused_{r}", str(n)) for r, n in self.by_reason.items()]
                + [("refused_last", self.last)])
