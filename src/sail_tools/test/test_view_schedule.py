"""The markers node's schedule, ROS-free: /tf every tf_period_s and at each array's stamp,
an instant published again sent again, the arrays every markers_period_s, a restart of
simulated time restarting both, and only the states used decoded. Stamps are those of
a 0.1 s lockstep plant; the periods are set here."""

from sail_tools.view_schedule import KEPT_STATES, ViewSchedule

MS = 1_000_000
PERIOD_NS = 100 * MS                 # the plant's control period in these tests


def run(schedule, stamps):
    """Each state, then the pattern of the same instant (the plant's order over two
    periods, taken without lag); ``(transformed, drawn)`` stamps in order."""
    transformed, drawn = [], []
    for t in stamps:
        if schedule.on_state(t, f"state {t}"):
            schedule.transform(t)
            transformed.append(t)
        if schedule.on_pattern(t):
            if not schedule.transformed(t):
                schedule.transform(t)
                transformed.append(t)
            drawn.append(t)
    return transformed, drawn


def test_tf_every_period_and_at_each_array_only_the_used_states_decoded():
    decoded = []
    schedule = ViewSchedule(1000 * MS, 2500 * MS, lambda d: decoded.append(d) or d.upper())
    transformed, drawn = run(schedule, range(0, 10_001 * MS, PERIOD_NS))   # 0 .. 10 s
    assert drawn == [0, 2500 * MS, 5000 * MS, 7500 * MS, 10_000 * MS]
    assert transformed == sorted({*range(0, 10_001 * MS, 1000 * MS), 2500 * MS, 7500 * MS})
    # 13 of the 101 states were decoded, each once: those transformed (drawn ones too).
    assert decoded == [f"state {t}" for t in transformed]
    assert schedule.state(10_000 * MS) == "STATE 10000000000" and len(decoded) == 13


def test_zero_is_every_state_and_an_instant_published_again_goes_out_again():
    every = ViewSchedule(0, 10**12, str)
    assert [every.on_state(t, b"") for t in (0, 0, PERIOD_NS, 2 * PERIOD_NS)] == [True] * 4
    rated = ViewSchedule(1000 * MS, 10**12, str)
    assert rated.on_state(0, b"") and not rated.on_state(PERIOD_NS, b"")
    assert rated.on_state(PERIOD_NS, b"")          # a waiting plant's instant, again
    assert not rated.on_state(2 * PERIOD_NS, b"")


def test_time_going_back_restarts_both_schedules():
    schedule = ViewSchedule(1000 * MS, 2500 * MS, str)
    run(schedule, range(0, 5001 * MS, PERIOD_NS))
    transformed, drawn = run(schedule, range(0, 1001 * MS, PERIOD_NS))   # a new simulation
    assert transformed == [0, 1000 * MS] and drawn == [0]


def test_a_pattern_whose_state_is_no_longer_kept_is_not_drawn():
    schedule = ViewSchedule(1000 * MS, 100 * MS, str)
    for k in range(KEPT_STATES + 1):
        schedule.on_state(k * PERIOD_NS, b"")
    assert not schedule.on_pattern(0)                        # dropped: the oldest
    assert schedule.on_pattern(PERIOD_NS)


def test_a_lost_state_moves_neither_grid():
    """The plant's sail_state writer keeps 10 states: the markers node, lagging under two
    CPU burners, lost some, and each grid then went on from the state after the lost one
    (/tf at 6.5 s, 7.5 s, ... of a 1 s grid). Now the first state after a lost grid
    instant stands in for it, and the next is on the grid again."""
    schedule = ViewSchedule(1000 * MS, 2500 * MS, str)
    stamps = [t for t in range(0, 10_001 * MS, 500 * MS) if t not in (6000 * MS, 7500 * MS)]
    transformed, drawn = run(schedule, stamps)
    assert drawn == [0, 2500 * MS, 5000 * MS, 8000 * MS, 10_000 * MS]
    assert transformed == [0, 1000 * MS, 2000 * MS, 2500 * MS, 3000 * MS, 4000 * MS,
                           5000 * MS, 6500 * MS, 7000 * MS, 8000 * MS, 9000 * MS,
                           10_000 * MS]
