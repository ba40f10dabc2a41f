"""The lockstep plant's start gate, without DDS: what the plant's graph view and its
writers' matched counts say, and when the first step may be taken."""

from sail_dynamics.supervision.start_gate import StartGate

S = 1_000_000_000


def test_the_gate_opens_only_when_the_reader_is_listed_on_every_topic_and_matched():
    gate = StartGate(("recorder",))
    # Listed by the graph view on /clock, but the writer has not matched it yet (ci75).
    assert not gate.check(0, [("/clock", 1, ["controller", "recorder"]),
                              ("/sail_state", 2, ["controller", "recorder"])])
    assert gate.missing == ["/clock: 1 of 2 readers matched"]
    # Matched on /clock; not yet subscribed to /sail_state.
    assert not gate.check(S, [("/clock", 2, ["controller", "recorder"]),
                              ("/sail_state", 1, ["controller"])])
    assert gate.missing == ["/sail_state: recorder"]
    assert gate.check(2 * S, [("/clock", 2, ["controller", "recorder"]),
                              ("/sail_state", 2, ["controller", "recorder"])])
    assert gate.missing == []
    # Open for good: a reader that leaves later does not stop the run.
    assert gate.check(3 * S, [("/clock", 0, [])])


def test_a_reader_that_never_comes_holds_the_first_step_no_longer_than_the_wait():
    gate = StartGate(("recorder",), wait_ns=10 * S)
    writers = [("/clock", 1, ["controller"])]
    assert not gate.check(5 * S, writers)
    assert not gate.check(15 * S - 1, writers)       # the wait runs from the first try
    assert gate.check(15 * S, writers) and gate.missing == ["/clock: recorder"]


def test_no_readers_named_opens_at_once():
    assert StartGate(()).check(0, [("/clock", 0, ["recorder"])])
