"""The relations metric (Cartographer's compute_relations_metrics) on hand-made trajectories."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.eval.relations_metric import interpolate_poses, relation_errors, relations_metric


def _line(n: int = 11) -> tuple[np.ndarray, np.ndarray]:
    """A robot driving along x at 1 m/s, heading +x: poses at t = 0..n-1 s."""
    t = np.arange(n, dtype=float)
    return t, np.column_stack((t, np.zeros(n), np.zeros(n)))


def _truth_relations(t, poses, pairs):
    """Relations that the trajectory meets exactly: pose(t2) in the frame at t1."""
    t1 = np.array([t[i] for i, _ in pairs])
    t2 = np.array([t[j] for _, j in pairs])
    exp = []
    for i, j in pairs:
        a, b = poses[i], poses[j]
        c, s = math.cos(a[2]), math.sin(a[2])
        dx, dy = b[0] - a[0], b[1] - a[1]
        exp.append([c * dx + s * dy, -s * dx + c * dy, b[2] - a[2]])
    return t1, t2, np.array(exp)


def test_a_trajectory_that_meets_every_relation_scores_zero():
    rng = np.random.default_rng(3)
    t = np.arange(50, dtype=float)
    poses = np.column_stack((rng.normal(size=(50, 2)).cumsum(0), rng.normal(size=50).cumsum()))
    pairs = [(i, j) for i, j in rng.integers(0, 50, size=(40, 2)) if i != j]
    m = relations_metric(t, poses, *_truth_relations(t, poses, pairs))
    assert m["trans_error_m_mean"] == pytest.approx(0.0, abs=1e-12)
    assert m["rot_error_deg_mean"] == pytest.approx(0.0, abs=1e-9)
    assert m["relations_used"] == len(pairs) == m["relations_total"]


def test_a_scale_error_along_the_motion_is_its_length():
    t, poses = _line()
    trans, rot, used = relation_errors(t, poses, [0.0], [1.0], [[0.9, 0.0, 0.0]])
    assert used.all()
    assert trans[0] == pytest.approx(0.1)
    assert rot[0] == pytest.approx(0.0)


def test_a_heading_error_is_its_angle_in_degrees():
    t, poses = _line()
    expected = [[1.0, 0.0, -0.1]]
    _, rot, _ = relation_errors(t, poses, [2.0], [3.0], expected)
    assert rot[0] == pytest.approx(math.degrees(0.1))


def test_the_error_is_actual_times_expected_inverse():
    """actual = (1, 0, 90 deg), expected = (1, 0, 0): error = actual * expected^-1 has the
    rotation 90 deg and the translation (1, 0) - R(90 deg) (1, 0) = (1, -1), |t| = sqrt 2."""
    t = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, math.pi / 2]])
    trans, rot, _ = relation_errors(t, poses, [0.0], [1.0], [[1.0, 0.0, 0.0]])
    assert trans[0] == pytest.approx(math.sqrt(2.0))
    assert rot[0] == pytest.approx(90.0)


@pytest.mark.parametrize("seed", range(5))
def test_the_metric_does_not_depend_on_the_map_frame(seed):
    rng = np.random.default_rng(seed)
    t = np.arange(30, dtype=float)
    poses = np.column_stack((rng.normal(size=(30, 2)).cumsum(0), rng.normal(size=30).cumsum()))
    t1, t2 = rng.uniform(0, 29, 20), rng.uniform(0, 29, 20)
    exp = rng.normal(scale=0.5, size=(20, 3))
    yaw, shift = rng.uniform(-math.pi, math.pi), rng.normal(scale=100, size=2)
    c, s = math.cos(yaw), math.sin(yaw)
    moved = np.column_stack(
        (c * poses[:, 0] - s * poses[:, 1] + shift[0], s * poses[:, 0] + c * poses[:, 1] + shift[1])
    )
    moved = np.column_stack((moved, poses[:, 2] + yaw))
    a = relations_metric(t, poses, t1, t2, exp)
    b = relations_metric(t, moved, t1, t2, exp)
    keys = ("trans_error_m_mean", "trans_error_m_std", "rot_error_deg_mean", "rot_error_deg_std")
    for key in keys:
        assert b[key] == pytest.approx(a[key], rel=1e-9, abs=1e-9)


def test_mean_and_sample_std():
    t, poses = _line()
    # errors 0.1 and 0.3 m along x: mean 0.2, sample std sqrt(0.02) = 0.1414
    m = relations_metric(t, poses, [0.0, 4.0], [1.0, 5.0], [[0.9, 0, 0], [0.7, 0, 0]])
    assert m["trans_error_m_mean"] == pytest.approx(0.2)
    assert m["trans_error_m_std"] == pytest.approx(math.sqrt(0.02))
    assert m["trans_error_m2_mean"] == pytest.approx((0.01 + 0.09) / 2)


def test_relations_outside_the_trajectory_are_counted_not_used():
    t, poses = _line()
    m = relations_metric(t, poses, [0.0, -1.0, 9.0], [1.0, 0.5, 10.5], np.zeros((3, 3)) + [1, 0, 0])
    assert m["relations_total"] == 3
    assert m["relations_used"] == 1
    assert m["trans_error_m_mean"] == pytest.approx(0.0)
    assert math.isnan(m["trans_error_m_std"])  # one relation: no sample std


def test_interpolation_is_linear_and_takes_the_short_arc_in_yaw():
    t = np.array([0.0, 2.0])
    poses = np.array([[0.0, 0.0, math.pi - 0.1], [2.0, 4.0, -math.pi + 0.1]])
    mid = interpolate_poses(t, poses, [1.0, 0.5, 3.0])
    assert mid[0, :2] == pytest.approx([1.0, 2.0])
    assert abs(abs(mid[0, 2]) - math.pi) < 1e-9  # through +-pi, not through 0
    assert mid[1, 2] == pytest.approx(math.pi - 0.05)
    assert np.isnan(mid[2]).all()
