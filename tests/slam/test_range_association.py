"""Ranges that arrive between keyframes go to the keyframe nearest in time, with the motion
since that keyframe in their lever arm; ranges newer than the newest keyframe wait."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import Config
from slam_uav.slam.estimator import Estimator, _PendingRange

TAG = np.array([-0.07, 0.05, 0.04])


@pytest.fixture()
def est():
    cfg = Config()
    cfg.slam.range_gate_sigmas = 0.0  # association only
    anchors = {0: np.array([10.0, 0.0, 2.0]), 1: np.array([0.0, 10.0, 1.0])}
    e = Estimator(cfg, anchors, np.zeros(3), np.zeros(3), TAG)
    e.odom_to_world = np.zeros(3)
    # keyframe 0 at t = 0 at the origin, keyframe 1 at t = 1 s, 1 m ahead, turned 90 degrees
    e._kf_odom = {0: np.zeros(3), 1: np.array([1.0, 0.0, np.pi / 2])}
    e._kf_t = {0: 0.0, 1: 1.0}
    e.graph.add_first_pose(0.0, np.zeros(3), index=0)
    e.graph.add_keyframe(1, 1.0, e._kf_odom[1])
    calls = []
    real = e.graph.add_range
    e.graph.add_range = lambda *a: (calls.append(a), real(*a))
    e.calls = calls
    return e


def test_nearest_keyframe_and_lever_arm(est):
    at = {0.2: np.array([0.2, 0.0, 0.0]), 0.8: np.array([0.8, 0.0, np.pi / 2])}
    est._pending = [
        _PendingRange(0.2, 0, 9.9, 1.0, None, at[0.2]),
        _PendingRange(0.8, 1, 9.5, 1.0, None, at[0.8]),
        _PendingRange(1.3, 0, 9.0, 1.0, None, np.array([1.0, 0.3, np.pi / 2])),
    ]
    est._attach_ranges(1)
    by_anchor = {c[1]: c for c in est.calls}
    assert set(by_anchor) == {0, 1}
    # t = 0.2 is nearer keyframe 0: lever arm = 0.2 m of motion + the tag offset
    k, _, _, _, lever = by_anchor[0]
    assert k == 0
    assert np.allclose(lever, [0.2 + TAG[0], TAG[1]])
    # t = 0.8 is nearer keyframe 1: the body was 0.2 m behind it (along keyframe 1's -y)
    k, _, _, _, lever = by_anchor[1]
    assert k == 1
    assert np.allclose(lever, [TAG[0], 0.2 + TAG[1]])
    # the range after the newest keyframe waits for the next one
    assert [r.t for r in est._pending] == [1.3]
