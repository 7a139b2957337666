"""The range-only back end's parts: odometry path, keyframes (the shared selector), range
association with lever arms, and the rotation the two initialisers share."""

from __future__ import annotations

import numpy as np

from slam_uav.config import KeyframeConfig
from slam_uav.slam.initializer import rotate_xy
from slam_uav.slam.odometry import KeyframeSelector
from slam_uav.slam.odometry_path import integrate_odometry
from slam_uav.slam.range_plan import keyframe_indices, make_plan

CFG = KeyframeConfig(distance_m=0.5, angle_deg=10.0, max_interval_s=1.0)


def quarter_turn_path():
    """1 m straight at 0.1 m per 0.1 s, a quarter turn in place, 1.2 m straight again."""
    steps = [(0.1, 0.0)] * 10 + [(0.0, np.pi / 20)] * 10 + [(0.1, 0.0)] * 12
    d = np.array(steps)
    t = 0.1 * np.arange(1, len(d) + 1)
    return integrate_odometry(t, d[:, 0], d[:, 1], t_start=0.0)


def test_the_path_is_integrated_with_the_midpoint_rule():
    path = integrate_odometry(np.array([1.0]), np.array([2.0]), np.array([np.pi / 2]), 0.5)
    assert path.t.tolist() == [0.5, 1.0] and path.distance.tolist() == [0.0, 2.0]
    np.testing.assert_allclose(path.pose[1], [np.sqrt(2.0), np.sqrt(2.0), np.pi / 2])
    assert path.time_at_distance(1.0) == 1.0 and path.time_at_distance(5.0) == 1.0


def test_batch_selection_is_the_live_rule_offered_pose_by_pose():
    path = quarter_turn_path()
    live = KeyframeSelector(CFG)
    expected = [i for i in range(len(path.t)) if live.update(path.t[i], path.pose[i])]
    chosen = KeyframeSelector.select_indices(CFG, path.t, path.pose)
    assert chosen.tolist() == expected and chosen[0] == 0
    # distance keyframes on the straights, angle ones in the turn (9 deg steps), the last added
    kf = keyframe_indices(path, CFG)
    assert kf[-1] == len(path.t) - 1 and kf[:-1].tolist() == expected
    assert kf.tolist() == [0, 5, 10, 12, 14, 16, 18, 20, 25, 30, 32]  # turn: every 18 deg


def test_each_range_goes_to_the_nearest_keyframe_with_its_lever_arm():
    path = quarter_turn_path()
    range_t = np.array([0.0, 0.72, 2.3])
    plan = make_plan(path, CFG, range_t, np.array([3, 4, 3]), np.array([5.0, 6.0, 7.0]))
    np.testing.assert_allclose(plan.kf_t[plan.range_kf], [0.0, 0.5, 2.5], atol=1e-12)
    # 0.72 s: 0.22 m ahead of the keyframe at 0.5 s (x = t on the first straight)
    np.testing.assert_allclose(plan.range_lever[1], [0.22, 0.0], atol=1e-9)
    # 2.3 s: 0.2 m behind the keyframe at 2.5 s, which heads +y after the turn (body frame)
    np.testing.assert_allclose(plan.range_lever[2], [-0.2, 0.0], atol=1e-9)
    # a range is fed at the first keyframe at or after its time, never before its keyframe
    assert np.all(plan.kf_t[plan.range_step] >= range_t - 1e-12)
    assert np.all(plan.range_step >= plan.range_kf)
    assert plan.range_beacon.tolist() == [3, 4, 3] and plan.range_m.tolist() == [5.0, 6.0, 7.0]


def test_rotate_xy_turns_points_counter_clockwise():
    xy = np.array([[1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(rotate_xy(xy, np.pi / 2), [[0.0, 1.0], [-2.0, 0.0]], atol=1e-15)
    np.testing.assert_allclose(rotate_xy(np.array([1.0, 1.0]), np.pi), [-1.0, -1.0])
