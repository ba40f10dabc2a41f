"""Quaternion utilities ([x, y, z, w], a-to-b convention): core tier, no ROS."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from sail_core import attitude

ROUND_OFF = 1e-12


def _random_quaternions(n, seed=1):
    return attitude.normalize(np.random.default_rng(seed).normal(size=(n, 4)))


def test_rotation_about_z_by_quarter_turn_maps_x_to_y():
    q = attitude.from_axis_angle([0.0, 0.0, 2.0], math.pi / 2)
    assert_allclose(attitude.rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=ROUND_OFF)


def test_product_composes_rotations_and_matches_matrices():
    p, q = _random_quaternions(50, 2), _random_quaternions(50, 3)
    v = np.random.default_rng(4).normal(size=(50, 3))
    # q_a_to_c = q_b_to_c * q_a_to_b: rotating by q then p.
    assert_allclose(attitude.rotate(attitude.multiply(p, q), v),
                    attitude.rotate(p, attitude.rotate(q, v)), atol=ROUND_OFF)
    assert_allclose(attitude.to_matrix(attitude.multiply(p, q)),
                    attitude.to_matrix(p) @ attitude.to_matrix(q), atol=ROUND_OFF)


def test_one_quaternion_gets_the_same_matrix_bits_as_a_batch():
    rng = np.random.default_rng(7)
    q = rng.normal(size=(20000, 4)) * 10.0 ** rng.uniform(-3, 3, size=(20000, 1))
    batch = attitude.to_matrix(q)
    # Exactly: the controller's matrices must not depend on which path built them.
    assert all(np.array_equal(attitude.to_matrix(one), m) for one, m in zip(q, batch))
    assert all(np.array_equal(attitude.to_matrix(list(one)), m) for one, m in zip(q[:100], batch))
    for bad in ([np.nan, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]):
        with pytest.raises(ValueError, match="q must"):
            attitude.to_matrix(bad)


def test_inverse_rotation_and_conjugate_undo_the_rotation():
    q = _random_quaternions(20, 5)
    v = np.random.default_rng(6).normal(size=(20, 3))
    assert_allclose(attitude.rotate_inverse(q, attitude.rotate(q, v)), v, atol=ROUND_OFF)
    assert_allclose(attitude.rotate(attitude.conjugate(q), attitude.rotate(q, v)), v,
                    atol=ROUND_OFF)


def test_angle_between_is_accurate_for_tiny_angles():
    angle = 1e-9
    assert_allclose(attitude.angle_between([1.0, 0.0, 0.0],
                                           [math.cos(angle), math.sin(angle), 0.0]),
                    angle, rtol=1e-9)


@pytest.mark.parametrize("call, name", [
    (lambda: attitude.normalize([1.0, 0.0, 0.0]), "q"),
    (lambda: attitude.normalize([np.nan, 0.0, 0.0, 1.0]), "q"),
    (lambda: attitude.normalize([0.0, 0.0, 0.0, 0.0]), "q"),
    (lambda: attitude.rotate([0.0, 0.0, 0.0, 1.0], [1.0, 0.0]), "v_a"),
    (lambda: attitude.from_axis_angle([0.0, 0.0, 0.0], 1.0), "axis"),
    (lambda: attitude.from_axis_angle([0.0, 0.0, 1.0], np.inf), "angle_rad"),
])
def test_bad_input_raises_value_error_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_from_matrix_round_trips_an_axis_angle_matrix():
    rng = np.random.default_rng(9)
    for angle in [0.0, 0.3, 2.0, math.pi - 1e-9, math.pi]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        q = attitude.from_matrix(attitude.axis_angle_matrix(axis, angle))
        # Reference: q = [axis sin(angle/2), cos(angle/2)] (scalar last, w >= 0).
        expected = np.concatenate((axis * math.sin(angle / 2), [math.cos(angle / 2)]))
        assert_allclose(q, expected, atol=1e-7 if angle > 3 else 1e-14)


def test_the_one_vector_paths_give_the_batch_and_numpys_bits():
    """norm3, cross3, angle_between and axis_angle_matrix of one float vector (the closed
    loop's rollout calls them each period it predicts) take floats instead of numpy's
    array handling. Reference: np.linalg.norm, np.cross and the numpy scalars they took
    before, equal to the bit; a non-finite vector is still refused."""
    rng = np.random.default_rng(8)
    u = rng.normal(size=(5000, 3)) * 10.0 ** rng.uniform(-6, 6, size=(5000, 1))
    v = rng.normal(size=(5000, 3))
    for a, b in zip(u, v):
        assert attitude.norm3(a) == np.linalg.norm(a)
        assert np.array_equal(attitude.cross3(a, b), np.cross(a, b))
        assert attitude.angle_between(a, b) == math.atan2(float(np.linalg.norm(np.cross(a, b))),
                                                          float(np.dot(a, b)))
    axis = v[0] / np.linalg.norm(v[0])
    scalars = [np.float64(k) for k in axis]            # what the matrix took before
    assert np.array_equal(attitude.axis_angle_matrix(axis, 0.3),
                          np.array([attitude.rotate_vector(scalars, 0.3, e)
                                    for e in np.eye(3)]).T)
    with pytest.raises(ValueError, match="u must be finite"):
        attitude.angle_between(np.array([np.inf, 0.0, 0.0]), v[0])
    # The continuity check's rotation between two attitudes, one pair against the
    # arrays' operations (conjugate's products by -1, the product on numpy scalars).
    qs = rng.normal(size=(2001, 4)) * 10.0 ** rng.uniform(-3, 3, size=(2001, 1))
    for p, q in zip(qs[:-1], qs[1:]):
        x, y, z, w = attitude.multiply_components(q, attitude.conjugate(p))
        assert attitude.rotation_between_rad(p, q) == \
            2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))
    for bad, match in (([0.0, np.nan, 0.0, 1.0], "q must be finite"),
                       ([0.0, 0.0, 0.0, 0.0], "q must have a non-zero norm")):
        with pytest.raises(ValueError, match=match):
            attitude.rotation_between_rad(qs[0], np.array(bad))
