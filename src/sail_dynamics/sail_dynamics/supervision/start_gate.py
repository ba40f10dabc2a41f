"""The lockstep plant's first step waits for the readers that must hear the run from its
start (a recorder: ``./sail run`` names its own).

A volatile sample reaches the readers its writer has matched when it is written, and no
other. Another node seeing a reader in the graph (``./sail run``'s wait for the
recorder) does not make the plant's writer match it: the fresh-clone CI ci75 recorded a
run whose first step's ``/clock`` the recorder never got, though the runner had seen the
recorder subscribed to ``/clock`` before it sent the goal. The plant alone can tell: on
each topic it writes, the node is listed among the readers in its own view of the
graph, and its writer has matched at least as many readers as that view lists.

The gate knows nothing of ROS: the node gives it what its graph view and its writers
say.
"""

from __future__ import annotations

from dataclasses import dataclass, field

START_READERS_WAIT_S = 10.0
"""Wall seconds the first step waits for the readers; then it is taken all the same, and
the plant says which were missing (a reader that never comes must not hold a run)."""


@dataclass
class StartGate:
    """Open once every one of ``readers`` (node names) reads every topic, matched."""

    readers: tuple
    wait_ns: int = round(START_READERS_WAIT_S * 1e9)
    first_try_ns: "int | None" = None
    open: bool = False
    missing: list = field(default_factory=list)   # what the last closed check lacked

    def check(self, now_ns: int, writers) -> bool:
        """Whether the first step may be taken now. ``writers``: for each topic the plant
        writes, ``(topic, readers matched by its writer, node names of the readers its
        graph view lists)``. True from the first time it holds, or once the wait is over
        (``missing`` then says what never came)."""
        if self.open or not self.readers:
            self.open = True
            return True
        if self.first_try_ns is None:
            self.first_try_ns = now_ns
        self.missing = [f"{topic}: " + (", ".join(r for r in self.readers if r not in names)
                                        or f"{matched} of {len(names)} readers matched")
                        for topic, matched, names in writers
                        if not set(self.readers) <= set(names) or matched < len(names)]
        self.open = not self.missing or now_ns - self.first_try_ns >= self.wait_ns
        return self.open
