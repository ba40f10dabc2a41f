"""Who writes a topic, from endpoint discovery: the single-writer rule's input.

A topic with one owner (``/clock``, ``sail_state``, ``reflectivity_applied``, ``energy``,
``reflectivity_cmd``) is contested while discovery reports more than one writer on it.
Jazzy's message info carries no publisher GID, so a sample cannot be tied to its writer:
the count is what a node can judge by.
"""

import time
import weakref

from rclpy.node import Node


def publisher_names(node: Node, topic: str) -> list:
    """Fully qualified names of the nodes publishing on ``topic``, sorted (one entry per
    writer: a node with two writers on it is named twice)."""
    return sorted(i.node_namespace.rstrip("/") + "/" + i.node_name
                  for i in node.get_publishers_info_by_topic(topic))


UNNAMED = "_NODE_NAME_UNKNOWN_"
"""rmw's node name for an endpoint whose node discovery has not named yet."""


def named_writers(node: Node, topic: str) -> list:
    """:func:`publisher_names` without the writers whose node is not named yet: a node
    that starts (or restarts) shows its endpoints a moment before its name, and is not a
    second owner for that moment. (A raw DDS writer that never names a node is not
    counted: defending against one takes access control, docs/threat-model.md.)"""
    return _named(publisher_names(node, topic))


def _named(names: list) -> list:
    """``names`` without those of writers whose node is not named yet."""
    return [name for name in names if UNNAMED not in name]


def contesting_writers(node: Node, subscription) -> list:
    """The names of the nodes writing ``subscription``'s topic (sorted, each once) while
    there are more than one, else ``[]``. The subscription's count of matched writers
    (~1 us) is asked first, the names from discovery (~60-110 us a topic) only when it is
    above one: the check costs nothing on a hot path while the topic has one owner. (A
    writer whose QoS does not match is not counted: its samples never arrive.)"""
    count = subscription.get_publisher_count()
    if count <= 1:
        return []
    # Several writers of one name (a restarted owner's lingering endpoint, or one that
    # takes the owner's name) would make every call ask discovery: its answer is kept
    # while the count stays and for at most NAMES_KEPT_S; one that did not name every
    # matched writer, for at most UNNAMED_KEPT_S (a second writer is told as soon as
    # discovery names it).
    now = time.monotonic()
    kept = _names_kept.get(subscription)
    if kept is None or kept[0] != count or now - kept[1] > kept[3]:
        listed = publisher_names(node, subscription.topic_name)
        named = _named(listed)
        kept = (count, now, sorted(set(named)),
                NAMES_KEPT_S if len(named) >= count else UNNAMED_KEPT_S)
        _names_kept[subscription] = kept
    names = kept[2]
    return names if len(names) > 1 else []


def doubtful_writers(node: Node, subscription) -> list:
    """The names of the nodes writing ``subscription``'s topic (sorted, each once) while
    it has more than one matched writer and discovery does not show them to be one
    owner, else ``[]``. Each matched writer that discovery has not listed or named yet
    counts as one more (:data:`UNNAMED`): for what is believed once or kept for later (a
    latched announcement, the controller's estimates) a writer whose samples arrive is
    judged, whether discovery names it yet or not; the owner's announcement is read
    again once one writer is left. Asks discovery each time the count is above one: not
    for a hot path.

    :func:`contesting_writers` kept a one-name answer for a second while a raw-CDR
    fuzzer, not named yet, sent all its estimates (test_fuzz_cdr.py's third repeat); and
    this function, counting only the writers discovery listed, let the power monitor
    believe a fuzzed description of run 'f00dfeed' from a writer matched but not listed
    yet: the plant's own periods were then refused for 50 s of the next turn, which
    ended NO_ENERGY (a fresh-clone CI)."""
    count = subscription.get_publisher_count()
    if count <= 1:
        return []
    names = publisher_names(node, subscription.topic_name)
    names += [UNNAMED] * (count - len(names))
    names = sorted(set(names))
    return names if len(names) > 1 else []


NAMES_KEPT_S = 1.0
"""Wall seconds the names of a topic's writers are kept while their count stays."""
UNNAMED_KEPT_S = 0.02
"""Wall seconds they are kept while discovery has not named every matched writer: kept
for NAMES_KEPT_S, a forger's writer matched before its node was named went unseen for a
second, and a lockstep closed-loop turn ran on to its end NONE under the forger's states
(test/integration/test_forged_writers.py in a fresh-clone CI: 500 periods a second)."""
_names_kept = weakref.WeakKeyDictionary()
"""contesting_writers' kept answers, by subscription: one made again
(``GuardedNode.subscribe_again``) starts without its predecessor's, which a dict keyed
by ``id()`` could hand it for up to a second when the new object took the old one's
address."""
