"""The world-from-odometry alignment from ranges along an odometry path (no heading known)."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.slam import se2
from slam_uav.slam.initializer import align_odometry_to_anchors

ANCHORS = np.array(
    [[0.0, 0.0, 2.2], [12.0, 0.5, 0.8], [11.0, 9.0, 1.9], [0.5, 8.0, 1.2], [6.0, 10.0, 2.0]]
)


def synthetic(truth_transform, nlos_fraction, seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, 120)
    # an L-shaped path in the odometry frame: 3 m forward, then 2 m to the left
    path = np.where(
        s[:, None] < 0.6,
        np.column_stack((5 * s, 0 * s)),
        np.column_stack((3 + 0 * s, 5 * (s - 0.6))),
    )
    idx = rng.integers(0, len(ANCHORS), len(s))
    world = se2.transform_points(truth_transform, path)
    tag_z = np.full(len(s), 1.05)
    true_r = np.linalg.norm(np.column_stack((world, tag_z)) - ANCHORS[idx], axis=1)
    r = true_r + rng.normal(0.0, 0.1, len(s))
    nlos = rng.random(len(s)) < nlos_fraction
    r[nlos] += rng.uniform(0.2, 1.5, nlos.sum())
    return path, tag_z, ANCHORS[idx], r


@pytest.mark.parametrize("yaw", [-2.5, -0.3, 0.0, 1.2, 3.0])
def test_recovers_position_and_heading(yaw):
    truth = np.array([4.0, 3.0, yaw])
    path, z, anchors, r = synthetic(truth, nlos_fraction=0.0)
    fit = align_odometry_to_anchors(path, z, anchors, r, 0.1)
    assert np.hypot(*(fit.transform[:2] - truth[:2])) < 0.1
    assert abs(se2.wrap_angle(fit.transform[2] - yaw)) < 0.03


def test_long_reading_outliers_do_not_drag_it():
    truth = np.array([4.0, 3.0, 0.7])
    path, z, anchors, r = synthetic(truth, nlos_fraction=0.3, seed=3)
    fit = align_odometry_to_anchors(path, z, anchors, r, 0.1)
    assert np.hypot(*(fit.transform[:2] - truth[:2])) < 0.15
    assert abs(se2.wrap_angle(fit.transform[2] - 0.7)) < 0.05


def test_too_few_ranges_raise():
    with pytest.raises(ValueError):
        align_odometry_to_anchors(np.zeros((3, 2)), np.ones(3), ANCHORS[:3], np.ones(3), 0.1)


def corridor(truth_transform, seed=0):
    """An 8 m straight flight down a corridor: 2 of 12 anchors in line of sight, the rest read
    through walls with a bias that persists per anchor (the same wall stays in the way)."""
    rng = np.random.default_rng(seed)
    anchors = np.column_stack(
        (rng.uniform(-5.0, 20.0, 12), rng.uniform(-8.0, 8.0, 12), rng.uniform(0.8, 2.4, 12))
    )
    los_anchor = np.zeros(12, dtype=bool)
    los_anchor[:2] = True
    bias = np.where(los_anchor, 0.0, rng.uniform(0.2, 1.5, 12))
    n = 900
    path = np.column_stack((np.linspace(0.0, 8.0, n), np.zeros(n)))
    idx = rng.integers(0, 12, n)
    world = se2.transform_points(truth_transform, path)
    tag_z = np.full(n, 1.05)
    true_r = np.linalg.norm(np.column_stack((world, tag_z)) - anchors[idx], axis=1)
    r = true_r + bias[idx] + rng.normal(0.0, 0.1, n) + rng.uniform(0.0, 0.3, n) * (bias[idx] > 0)
    return path, tag_z, anchors[idx], r


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mostly_nlos_straight_path_keeps_the_heading(seed):
    """Measured in map2's corridor: 83-88 % of the buffered ranges NLOS. A symmetric robust fit
    settles where the long readings pull it (degrees off); the one-sided first pass fits the
    lower envelope, which the line-of-sight ranges define."""
    truth = np.array([1.5, 0.0, 0.05])
    path, z, anchors, r = corridor(truth, seed)
    fit = align_odometry_to_anchors(path, z, anchors, r, 0.1)
    assert abs(se2.wrap_angle(fit.transform[2] - truth[2])) < np.radians(1.5)
    assert np.hypot(*(fit.transform[:2] - truth[:2])) < 0.3


@pytest.mark.parametrize("one_sided", [False, True])
def test_analytic_jacobian_matches_finite_differences(one_sided):
    from scipy.optimize import approx_fprime

    from slam_uav.slam import initializer

    res, jac = (
        (initializer._one_sided_residuals, initializer._one_sided_jacobian)
        if one_sided
        else (initializer._residuals, initializer._jacobian)
    )
    rng = np.random.default_rng(0)
    tag = rng.uniform(-5.0, 5.0, (40, 2))
    z = np.full(40, 1.0)
    anchors = rng.uniform(-10.0, 10.0, (40, 3))
    ranges = rng.uniform(2.0, 15.0, 40)
    for params in (np.array([1.0, 2.0, 0.3]), np.array([-3.0, 0.5, 2.9])):
        numeric = np.array(
            [
                approx_fprime(params, lambda q, i=i: res(q, tag, z, anchors, ranges)[i], 1e-7)
                for i in range(40)
            ]
        )
        np.testing.assert_allclose(jac(params, tag, z, anchors, ranges), numeric, atol=1e-5)
