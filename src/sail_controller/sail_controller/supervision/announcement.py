"""A latched announcement of a topic with one owner, believed only while it has one writer.

The plant announces its run once, at its start, on its latched ``sail_description``; the
controller plans with the model it describes and the power monitor books the run it
names. A second writer's announcement would replace the plant's (a forged run, a forged
film), so an announcement that would change what is believed is refused while the topic
has more than one writer. The owner does not announce again, so one refused during a
contest is read again (the node subscribes anew to the latched topic, whose one writer
left is the owner) once the contest is over: :attr:`Announcement.reread_due`.
"""

from __future__ import annotations

from sail_core.refusals import Refused


class Announcement:
    """What a node believes of a latched announcement, and whether to read it again."""

    def __init__(self):
        self.refused = False          # one was refused during a contest not yet read again

    def check(self, what: str, changes: bool, contested: str) -> None:
        """The announcement ``what`` came (e.g. "plant run 'abc'"); ``changes``: it would
        change what is believed; ``contested``: why the topic cannot be trusted now, or "".

        Raises
        ------
        Refused
            ``unannounced``, for one that ``changes`` while ``contested``.
        """
        if changes and contested:
            self.refused = True
            raise Refused("unannounced", (
                f"{what} announced while {contested}: not believed until "
                "one writer is left"))

    def reread_due(self, contested: str) -> bool:
        """One was refused during a contest that is now over (``contested`` is "")."""
        return self.refused and not contested

    def reread(self) -> None:
        """The node subscribed to the latched topic again: its sample comes anew."""
        self.refused = False


def writers_contest(topic: str, writers) -> str:
    """Why ``topic`` cannot be trusted, given the names of its ``writers`` when more than
    one (discovery's, e.g. :func:`sail_ros_common.writers.doubtful_writers`), or ""."""
    return f"{len(writers)} writers on {topic}: {', '.join(writers)}" if writers else ""
