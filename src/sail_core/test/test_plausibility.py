"""Core tier: an attitude continuous with its rates (sail_core.plausibility), and the
rotation angle between two attitudes (sail_core.attitude.rotation_between_rad). No ROS.

Reference: a uniform spin, omega constant about a fixed axis, is the rotation
exp(omega dt) exactly: the attitude after dt is ``from_axis_angle(axis, |omega| dt)`` times
the one before, and the angle between them is |omega| dt."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core import attitude
from sail_core.plausibility import (
    ANGLE_FLOOR_RAD,
    RATE_MARGIN,
    AttitudeContinuity,
    attitude_step_bound_rad,
)
from sail_core.refusals import Refused

NS = 1_000_000_000
AXIS = np.array([1.0, 2.0, -2.0]) / 3.0            # a unit axis off every frame axis
Q0 = attitude.from_axis_angle([0.0, 0.6, 0.8], 0.7)
RATE = 2e-3                                        # rad/s, a fast turn of the paper's sail


def spun(dt_s, rate=RATE, q0=Q0):
    """The attitude after a uniform spin at ``rate`` about AXIS for ``dt_s`` (exact)."""
    return attitude.multiply(attitude.from_axis_angle(AXIS, rate * dt_s), q0)


@pytest.mark.parametrize("angle", [1e-9, 1e-4, 0.3, 3.0])
def test_the_angle_between_attitudes_of_a_uniform_spin_is_rate_times_time(angle):
    q = spun(angle / RATE)
    assert_allclose(attitude.rotation_between_rad(Q0, q), angle, rtol=1e-12, atol=1e-15)
    # Blind to the sign of either quaternion (both are the same attitude).
    assert_allclose(attitude.rotation_between_rad(-Q0, q), angle, rtol=1e-12, atol=1e-15)
    assert attitude.rotation_between_rad(q, -q) < 1e-15          # rounding of q * conj(q)


def test_a_uniform_spin_is_believed_at_every_period_and_over_a_gap():
    check = AttitudeContinuity()
    for k in range(50):                            # 1 s periods, then a 7 s gap
        t_s = k if k < 40 else k + 7
        check.check(t_s * NS, spun(t_s), RATE * AXIS)


def test_the_bound_is_the_larger_rate_times_dt_with_its_margin_and_floor():
    assert attitude_step_bound_rad([0, 0, 0], [0, 0, 0], 5.0) == ANGLE_FLOOR_RAD
    assert_allclose(attitude_step_bound_rad([3e-3, 0, 0], [0, 4e-3, 0], 2.0),
                    (1 + RATE_MARGIN) * 4e-3 * 2.0 + ANGLE_FLOOR_RAD, rtol=1e-15)
    assert attitude_step_bound_rad([0, 0, 1.0], [0, 0, 0], 0.0) == ANGLE_FLOOR_RAD


def test_a_state_that_moved_further_than_its_rates_allow_is_refused_and_not_believed():
    check = AttitudeContinuity()
    check.check(0, Q0, RATE * AXIS)
    dt_s = 1.0
    limit = (1 + RATE_MARGIN) * RATE * dt_s + ANGLE_FLOOR_RAD
    # Just inside the bound: believed (the spin went faster than reported, within margin).
    check.check(NS, spun(dt_s, rate=(limit - 1e-12) / dt_s), RATE * AXIS)
    # Just outside it, from there: refused, naming the motion and the bound.
    with pytest.raises(Refused, match="moved .* more than the rates allow") as info:
        check.check(2 * NS, spun(dt_s, rate=(limit + 1e-9) / dt_s, q0=check._last[1]),
                    RATE * AXIS)
    assert info.value.reason == "implausible"
    # The refused state is not the reference: the true next one is believed.
    check.check(2 * NS, spun(dt_s, q0=check._last[1]), RATE * AXIS)


def test_ten_forged_arrived_states_are_all_refused():
    # The finding: a 0.3 rad turn 0.004 rad along, and ten states at its end
    # with no rate, one period apart.
    check = AttitudeContinuity()
    check.check(0, Q0, RATE * AXIS)
    arrived = attitude.multiply(attitude.from_axis_angle(AXIS, 0.3), Q0)
    for k in range(1, 11):
        with pytest.raises(Refused):
            check.check(k * NS, arrived, np.zeros(3))


def test_time_going_back_or_a_reset_starts_the_reference_again():
    check = AttitudeContinuity()
    check.check(100 * NS, Q0, np.zeros(3))
    elsewhere = attitude.from_axis_angle(AXIS, 2.0)
    check.check(0, elsewhere, np.zeros(3))         # a restarted simulation: believed
    check.check(NS, elsewhere, np.zeros(3))
    check.reset()
    check.check(2 * NS, Q0, np.zeros(3))           # a new session: believed
    with pytest.raises(Refused):
        check.check(3 * NS, elsewhere, np.zeros(3))
