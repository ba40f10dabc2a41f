"""A latched announcement of a topic with one owner, believed only while it has one writer.

The plant announces its run once, at its start, on its latched ``sail_description``; the
controller plans with the model it describes and the power monitor books the run it
names. A second writer's announcement would replace the plant's (a forged run, a forged
film), so an announcement that would change what is believed is refused while the topic
has more than one writer. The owner does not announce again, so one refused during a
contest is read again (the node subscribes anew to the latched topic, whose one writer
left is the owner) once the contest is over: :attr:`Announcement.reread_due`.

The new subscription can still be matched to the departed writer's endpoint (discovery
drops it later than the writer's node leaves its list), and deliver its sample beside
the owner's: in one such reading, an announcement that differs from one already read is
refused as well, and the topic is read again a second later (a fresh-clone CI under load:
the power monitor believed a forger's run 'f00dfeed' read just after the plant's, and
booked nothing of the plant's next goal).

A subscription that has seen a second writer is not believed either, once that writer is
gone, until the topic is read again: its queue can still hold the departed writer's
samples, taken after discovery stopped counting it (a fresh-clone CI, the raw-CDR fuzz:
the power monitor took the fuzzer's description 'f00dfeed' with one writer counted,
released the fuzzer's held reports of that run, and refused the plant's as "not the
present run": the next goal ended NO_ENERGY). Such an announcement is refused, and the
topic read again: the new subscription never had the departed writer's samples.
"""

from __future__ import annotations

from sail_core.refusals import Refused

READING_TICKS = 3
"""Askings of :meth:`Announcement.reread_due` (wall seconds) a reading since a re-read
lasts: the samples a new subscription gets come within the first."""


class Announcement:
    """What a node believes of a latched announcement, and whether to read it again."""

    def __init__(self):
        self.refused = False          # one was refused during a contest not yet read again
        self._reading = None          # since a re-read: the announcements read (None: none)
        self._ticks = 0               # reread_due asked since the re-read
        self._contest_seen = ""       # a contest the subscription saw since its reading

    def check(self, what: str, changes: bool, contested: str, content=None) -> None:
        """The announcement ``what`` came (e.g. "plant run 'abc'"); ``changes``: it would
        change what is believed; ``contested``: why the topic cannot be trusted now, or "";
        ``content``: the announcement, compared with the others read since a re-read.

        Raises
        ------
        Refused
            ``unannounced``, for one that ``changes`` while ``contested``, or since a
            contest this subscription saw (:meth:`saw_contest`: its queue may hold the
            gone writer's samples), or that ``changes`` and differs from another read
            since the topic was read again (two writers' samples: the one gone still
            delivered).
        """
        if contested:
            self.saw_contest(contested)
        if changes and contested:
            self.refused = True
            raise Refused("unannounced", (
                f"{what} announced while {contested}: not believed until "
                "one writer is left"))
        if changes and self._contest_seen:
            self.refused = True
            raise Refused("unannounced", (
                f"{what} taken after {self._contest_seen} (its samples may still be "
                "queued): not believed until the topic is read again"))
        reading = self._reading
        if reading is None or content is None:
            return
        if not any(c == content for c in reading):
            reading.append(content)
        if changes and len(reading) > 1:
            self.refused = True
            raise Refused("unannounced", (
                f"{what} read after another announcement in one reading of the topic "
                "since its contest ended (two writers' samples, one writer gone): read "
                "again"))

    def saw_contest(self, contested: str) -> None:
        """The topic was seen with more than one writer (``contested``: why, e.g. from
        the node's periodic check of its writers): from now until :meth:`reread`, an
        announcement that would change what is believed is refused."""
        self._contest_seen = contested

    def on_writers(self, contested: dict, topic: str) -> None:
        """``contested``: ``{topic: [names]}`` of the topics with more than one writer now
        (a node's periodic look at discovery); the announcement's ``topic`` among them is
        a contest seen (:meth:`saw_contest`)."""
        if topic in contested:
            self.saw_contest(writers_contest(topic, contested[topic]))

    def reread_due(self, contested: str) -> bool:
        """One was refused during a contest that is now over (``contested`` is ""). Asked
        once a wall second (the nodes' timer): a reading since a re-read ends at the
        :data:`READING_TICKS`-th asking after it (a later announcement, a restarted
        plant's, is then judged alone)."""
        if self._reading is not None:
            self._ticks += 1
            if self._ticks >= READING_TICKS:
                self._reading = None
        return self.refused and not contested

    def reread(self) -> None:
        """The node subscribed to the latched topic again: its sample comes anew (and
        any other that subscription delivers: see :meth:`check`)."""
        self.refused = False
        self._reading, self._ticks = [], 0
        self._contest_seen = ""


def writers_contest(topic: str, writers) -> str:
    """Why ``topic`` cannot be trusted, given the names of its ``writers`` when more than
    one (discovery's, e.g. :func:`sail_ros_common.writers.doubtful_writers`), or ""."""
    return f"{len(writers)} writers on {topic}: {', '.join(writers)}" if writers else ""
