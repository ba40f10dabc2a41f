"""The levels of a node's status, as ``diagnostic_msgs/DiagnosticStatus`` defines them
(a message-tier test checks the values)."""

from __future__ import annotations

from enum import IntEnum


class Level(IntEnum):
    OK = 0          # all is well
    WARN = 1        # an input was refused
    ERROR = 2       # the books are not to be trusted, or the power is over budget
