"""Single-epoch trilateration with exact 3D geometry at a known tag height."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.slam.trilateration import trilaterate

ANCHORS = np.array(
    [[0.0, 0.0, 2.6], [12.0, 0.0, 0.4], [12.0, 9.0, 2.2], [0.0, 9.0, 1.0]], dtype=float
)
TAG_Z = 1.2


def ranges_to(xy: np.ndarray, anchors: np.ndarray = ANCHORS, z: float = TAG_Z) -> np.ndarray:
    return np.sqrt(np.sum((xy - anchors[:, :2]) ** 2, axis=1) + (z - anchors[:, 2]) ** 2)


@pytest.mark.parametrize("xy", [(3.0, 4.0), (11.0, 1.0), (6.0, 4.5), (-4.0, 12.0)])
def test_exact_ranges_give_the_exact_position(xy):
    xy = np.array(xy)
    sol = trilaterate(ANCHORS, ranges_to(xy), TAG_Z)
    np.testing.assert_allclose(sol.xy, xy, atol=1e-8)
    assert sol.rms_residual < 1e-8


def test_height_difference_is_not_ignored():
    """The same ranges read at another tag height give another (wrong) position."""
    xy = np.array([3.0, 4.0])
    r = ranges_to(xy)
    right = trilaterate(ANCHORS, r, TAG_Z).xy
    wrong = trilaterate(ANCHORS, r, 0.0).xy
    assert np.linalg.norm(right - xy) < 1e-8
    assert np.linalg.norm(wrong - xy) > 0.05


def test_three_collinear_ish_anchors_find_the_right_side_from_a_bad_start():
    anchors = ANCHORS[:3].copy()
    anchors[2] = [24.0, 0.3, 2.2]  # three anchors nearly on the x axis: a mirror minimum
    xy = np.array([8.0, 5.0])
    sol = trilaterate(anchors, ranges_to(xy, anchors), TAG_Z)
    np.testing.assert_allclose(sol.xy, xy, atol=1e-6)
    # starting on the wrong side converges to the mirror image instead
    mirror = trilaterate(anchors, ranges_to(xy, anchors), TAG_Z, initial_xy=np.array([8.0, -5.0]))
    assert mirror.xy[1] < 0.0


def test_noisy_ranges_give_errors_of_sigma_times_gdop():
    rng = np.random.default_rng(0)
    xy = np.array([4.0, 3.0])
    sigma = 0.1
    errors = []
    cov = None
    for _ in range(200):
        sol = trilaterate(ANCHORS, ranges_to(xy) + rng.normal(0.0, sigma, 4), TAG_Z)
        errors.append(sol.xy - xy)
        cov = sol.covariance
    errors = np.array(errors)
    predicted_rms = np.sqrt(np.trace(cov))  # sigma * HDOP
    measured_rms = np.sqrt(np.mean(np.sum(errors**2, axis=1)))
    assert measured_rms == pytest.approx(predicted_rms, rel=0.2)
    assert 0.5 * sigma < predicted_rms < 3.0 * sigma
    # the sample covariance agrees with the predicted one (shape, not only size)
    np.testing.assert_allclose(np.cov(errors.T), cov, atol=0.3 * np.trace(cov))


def test_a_robust_loss_limits_one_nlos_range():
    xy = np.array([5.0, 4.0])
    extra = np.vstack((ANCHORS, [[6.0, -3.0, 2.0], [6.0, 12.0, 2.0]]))
    r = ranges_to(xy, extra)
    r[1] += 1.5  # one NLOS range
    robust = np.linalg.norm(trilaterate(extra, r, TAG_Z).xy - xy)
    # a loss scale far above the errors makes soft_l1 quadratic: plain least squares
    plain = np.linalg.norm(trilaterate(extra, r, TAG_Z, loss_scale_m=100.0).xy - xy)
    assert robust < 0.5 * plain
    assert robust < 0.25


def test_fewer_than_three_anchors_raise():
    with pytest.raises(ValueError, match="at least 3"):
        trilaterate(ANCHORS[:2], ranges_to(np.zeros(2))[:2], TAG_Z)


def test_bad_shapes_and_non_finite_input_raise():
    with pytest.raises(ValueError):
        trilaterate(ANCHORS, np.ones(3), TAG_Z)
    with pytest.raises(ValueError):
        trilaterate(ANCHORS[:, :2], np.ones(4), TAG_Z)
    r = ranges_to(np.zeros(2))
    r[0] = np.nan
    with pytest.raises(ValueError):
        trilaterate(ANCHORS, r, TAG_Z)
