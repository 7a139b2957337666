"""SE(2) as a group (hypothesis): composition is associative, the inverse undoes a pose, the
identity changes nothing, ``between`` is ``inverse`` then ``compose``, the matrices agree, yaw
stays in [-pi, pi), and the single-pose fast path equals the broadcasting one bit for bit."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.slam import se2

IDENTITY = np.zeros(3)
position = st.floats(-100.0, 100.0, allow_nan=False)
yaw = st.floats(-10.0, 10.0, allow_nan=False) | st.sampled_from([math.pi, -math.pi, 0.0])
poses = st.tuples(position, position, yaw).map(np.array)


def assert_same_pose(a: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> None:
    """Equal positions (m, within ``tol`` scaled by the size) and yaws (rad, modulo 2 pi)."""
    scale = 1.0 + np.abs(a[:2]).max() + np.abs(b[:2]).max()
    assert np.abs(a[:2] - b[:2]).max() <= tol * scale, (a, b)
    assert abs(math.remainder(a[2] - b[2], 2 * math.pi)) <= tol, (a, b)


def in_range(a: np.ndarray) -> bool:
    return bool(-math.pi <= a[2] < math.pi)


@settings(max_examples=200)
@given(a=poses, b=poses, c=poses)
def test_composition_is_associative(a, b, c):
    left = se2.compose(se2.compose(a, b), c)
    right = se2.compose(a, se2.compose(b, c))
    assert_same_pose(left, right)
    assert in_range(left) and in_range(right)


@settings(max_examples=200)
@given(a=poses)
def test_inverse_and_identity(a):
    assert_same_pose(se2.compose(a, se2.inverse(a)), IDENTITY)
    assert_same_pose(se2.compose(se2.inverse(a), a), IDENTITY)
    assert_same_pose(se2.inverse(se2.inverse(a)), a)
    # exact up to the wrap of the yaw to [-pi, pi) (a yaw below 1e-16 rad rounds to 0 there)
    assert_same_pose(se2.compose(IDENTITY, a), a, tol=1e-15)
    assert_same_pose(se2.compose(a, IDENTITY), a, tol=1e-15)


@settings(max_examples=200)
@given(a=poses, b=poses)
def test_between_matrices_and_points_agree_with_compose(a, b):
    assert_same_pose(se2.between(a, b), se2.compose(se2.inverse(a), b))
    assert_same_pose(se2.compose(a, se2.between(a, b)), b)
    product = se2.to_matrix(a) @ se2.to_matrix(b)
    assert_same_pose(se2.from_matrix(product), se2.compose(a, b))
    assert_same_pose(se2.from_matrix(se2.to_matrix(a, dim=4)), a)
    point = se2.transform_points(a, b[None, :2])[0]
    assert np.allclose(point, se2.compose(a, np.array([*b[:2], 0.0]))[:2], atol=1e-9)


@settings(max_examples=100)
@given(pairs=st.lists(st.tuples(poses, poses), min_size=1, max_size=6))
def test_the_single_pose_path_equals_the_broadcasting_one_bit_for_bit(pairs):
    a = np.array([p for p, _ in pairs])
    b = np.array([q for _, q in pairs])
    for fn in (se2.compose, se2.between):
        batch = fn(a, b)
        for i in range(len(pairs)):
            assert np.array_equal(fn(a[i], b[i]), batch[i])
    inv = se2.inverse(a)
    for i in range(len(pairs)):
        assert np.array_equal(se2.inverse(a[i]), inv[i])


@settings(max_examples=200)
@given(angle=st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_angle_lands_in_half_open_range(angle):
    w = se2.wrap_angle(angle)
    assert -math.pi <= w < math.pi
    assert abs(math.remainder(w - angle, 2 * math.pi)) <= 1e-9 * max(1.0, abs(angle))
