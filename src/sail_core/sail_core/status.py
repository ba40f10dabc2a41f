"""What a node says of itself: the levels of its ``/diagnostics`` status, with the
values ``diagnostic_msgs/DiagnosticStatus`` gives them (a message-tier test checks
them), so the nodes' ROS-free logic can decide a level without the message."""

from __future__ import annotations

from enum import IntEnum


class Level(IntEnum):
    OK = 0          # nominal
    WARN = 1        # something to look at: an input was refused, a watchdog holds
    ERROR = 2       # something is wrong now: books not to be trusted, two command sources
