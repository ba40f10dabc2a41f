"""The single-writer rule's inputs (sail_ros_common.writers) on a fake node: what
discovery lists, and a subscription's count of matched writers."""

from types import SimpleNamespace

from sail_ros_common.writers import UNNAMED, contesting_writers, doubtful_writers


class Discovery:
    """A node whose discovery lists ``listed`` ((namespace, name) per writer)."""

    def __init__(self, *listed):
        self.listed = list(listed)

    def get_publishers_info_by_topic(self, topic):
        return [SimpleNamespace(node_namespace=ns, node_name=name) for ns, name in self.listed]


class Subscription:
    """A subscription's matched writers and topic (a class: the names cache keeps its
    answers by the subscription, weakly)."""

    def __init__(self, count, topic):
        self.topic_name, self.count = topic, count

    def get_publisher_count(self):
        return self.count


def subscription(count, topic="/imu"):
    return Subscription(count, topic)


def test_a_matched_writer_discovery_has_not_named_or_listed_yet_counts_as_a_second():
    """test_fuzz_cdr.py's estimate fuzz, third repeat: the fuzzer's writer was matched
    (its samples arrived) before discovery named it. contesting_writers, which leaves
    unnamed writers out and keeps its answer for a second, said one writer all through
    the fuzz; doubtful_writers says two. It also says two for a writer matched but not listed by
    discovery yet: it said one, and the power monitor believed a fuzzed description of
    another run (test_fuzz_cdr.py's first test in a fresh-clone CI; the next turn ended
    NO_ENERGY)."""
    plant = ("/", "plant")
    unnamed = ("/", UNNAMED)
    sub = subscription(2)
    assert contesting_writers(Discovery(plant, unnamed), sub) == []
    assert doubtful_writers(Discovery(plant, unnamed), sub) == [f"/{UNNAMED}", "/plant"]
    assert doubtful_writers(Discovery(plant), sub) == ["/plant", UNNAMED]   # not listed yet
    assert doubtful_writers(Discovery(plant, ("/", "fuzzer")), sub) == ["/fuzzer", "/plant"]


def test_one_owner_is_one_writer_for_doubtful_writers_too():
    """A restarted plant's lingering endpoint beside its new one: one name, one owner;
    and one matched writer asks discovery nothing."""
    plant = ("/", "plant")
    assert doubtful_writers(Discovery(plant, plant), subscription(2)) == []
    assert doubtful_writers(None, subscription(1)) == []


def test_a_second_writer_is_told_as_soon_as_discovery_names_it(monkeypatch):
    """contesting_writers kept an answer for a second while the count of matched writers
    stayed. A forger matched before discovery named its node was then unseen for that
    second: at 500 lockstep periods a wall second, a closed-loop turn ran to its end NONE
    under the forged states (test_forged_writers.py, a fresh-clone CI). An answer that
    names fewer writers than are matched is kept UNNAMED_KEPT_S only; a complete one
    NAMES_KEPT_S, as before (the hot path asks discovery once a second)."""
    import sail_ros_common.writers as writers

    now = [100.0]
    monkeypatch.setattr(writers.time, "monotonic", lambda: now[0])
    # Its own cache (a burner run once read another test's answer, stamped by the real
    # clock, when the cache was keyed by id(subscription)).
    monkeypatch.setattr(writers, "_names_kept", writers.weakref.WeakKeyDictionary())
    plant, forger = ("/", "plant"), ("/", "forger")
    discovery, sub = Discovery(plant), subscription(2, "/sail_state")
    assert contesting_writers(discovery, sub) == []         # the forger matched, not named
    discovery.listed.append(forger)
    now[0] += writers.UNNAMED_KEPT_S / 2
    assert contesting_writers(discovery, sub) == []         # kept a moment
    now[0] += writers.UNNAMED_KEPT_S
    assert contesting_writers(discovery, sub) == ["/forger", "/plant"]
    # Complete answers are kept the second, whatever discovery says meanwhile.
    discovery.listed.remove(forger)
    now[0] += writers.NAMES_KEPT_S / 2
    assert contesting_writers(discovery, sub) == ["/forger", "/plant"]


def test_a_subscription_made_again_starts_without_its_predecessors_names():
    """The names kept for a subscription go with it: one made again in its place (the
    re-read of a latched announcement) asks discovery itself. Keyed by id(), the cache
    kept every dead subscription's answer, and a new one at the old address got it."""
    import gc

    import sail_ros_common.writers as writers

    discovery = Discovery(("/", "plant"), ("/", "forger"))
    old = subscription(2, "/sail_description")
    assert contesting_writers(discovery, old) == ["/forger", "/plant"]
    assert old in writers._names_kept
    del old
    gc.collect()
    assert not any(s.topic_name == "/sail_description" for s in writers._names_kept)
