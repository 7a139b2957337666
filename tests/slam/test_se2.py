"""SE(2) helpers: the single-pose fast path is bit-identical to the broadcasting path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.slam import se2


@pytest.fixture
def poses() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(3)
    n = 2000
    a = np.column_stack((rng.normal(0, 20, n), rng.normal(0, 20, n), rng.uniform(-4, 4, n)))
    b = np.column_stack((rng.normal(0, 5, n), rng.normal(0, 5, n), rng.uniform(-4, 4, n)))
    a[:10, 2] = [math.pi, -math.pi, 0.0, 1e-300, -0.0, 3 * math.pi, 2 * math.pi, 7.0, -7.0, 1.5]
    return a, b


@pytest.mark.parametrize("name", ["compose", "between"])
def test_single_pose_path_equals_broadcast_bitwise(poses, name: str) -> None:
    a, b = poses
    fn = getattr(se2, name)
    batched = fn(a, b)  # (N, 3): the broadcasting path
    single = np.array([fn(a[i], b[i]) for i in range(len(a))])
    assert single.tobytes() == batched.tobytes()


def test_single_inverse_equals_broadcast_bitwise(poses) -> None:
    a, _ = poses
    batched = se2.inverse(a)
    single = np.array([se2.inverse(a[i]) for i in range(len(a))])
    assert single.tobytes() == batched.tobytes()


def test_wrap_angle_scalar_equals_array_and_range() -> None:
    angles = np.linspace(-20.0, 20.0, 4001)
    wrapped = se2.wrap_angle(angles)
    scalars = np.array([se2.wrap_angle(float(x)) for x in angles])
    assert scalars.tobytes() == wrapped.tobytes()
    assert np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi)
    assert isinstance(se2.wrap_angle(7), float) and isinstance(se2.wrap_angle(7.0), float)


def test_compose_then_between_round_trips(poses) -> None:
    a, b = poses
    back = se2.between(a, se2.compose(a, b))
    assert np.allclose(back[:, :2], b[:, :2], atol=1e-9)
    assert np.allclose(np.cos(back[:, 2] - b[:, 2]), 1.0)
    assert np.allclose(se2.compose(a[0], se2.inverse(a[0])), 0.0, atol=1e-12)
    # lists and integer arrays still work
    assert np.allclose(se2.compose([1, 2, 0], [1, 0, 0]), [2.0, 2.0, 0.0])
