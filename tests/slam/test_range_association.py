"""Ranges that arrive between keyframes go to the keyframe nearest in time, with the motion
since that keyframe in their lever arm; ranges newer than the newest keyframe wait; the NLOS
check and the one innovation gate drop what they should."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import Config
from slam_uav.slam.front_end import KeyframeRecord
from slam_uav.slam.range_association import PendingRange, PoseSigmas, RangeAssociation

TAG = np.array([-0.07, 0.05, 0.04])
ANCHORS = {0: np.array([10.0, 0.0, 2.0]), 1: np.array([0.0, 10.0, 1.0])}
# keyframe 0 at t = 0 at the origin, keyframe 1 at t = 1 s, 1 m ahead, turned 90 degrees
KEYFRAMES = {
    0: KeyframeRecord(0, 0.0, np.zeros(3), 1.0),
    1: KeyframeRecord(1, 1.0, np.array([1.0, 0.0, np.pi / 2]), 1.0),
}
GUESSES = {k: kf.odom_pose for k, kf in KEYFRAMES.items()}  # world = odometry here
SIGMAS = PoseSigmas(0.0, 0.3)


def _association(gate_sigmas: float) -> RangeAssociation:
    cfg = Config()
    cfg.slam.range_gate_sigmas = gate_sigmas
    return RangeAssociation(cfg.slam, ANCHORS, TAG)


def test_nearest_keyframe_and_lever_arm():
    assoc = _association(0.0)  # association only
    at = {0.2: np.array([0.2, 0.0, 0.0]), 0.8: np.array([0.8, 0.0, np.pi / 2])}
    assoc.pending = [
        PendingRange(0.2, 0, 9.9, 1.0, None, at[0.2]),
        PendingRange(0.8, 1, 9.5, 1.0, None, at[0.8]),
        PendingRange(1.3, 0, 9.0, 1.0, None, np.array([1.0, 0.3, np.pi / 2])),
    ]
    factors = assoc.attach(1, KEYFRAMES, GUESSES, SIGMAS, grid=None)
    by_anchor = {f.anchor_id: f for f in factors}
    assert set(by_anchor) == {0, 1}
    # t = 0.2 is nearer keyframe 0: lever arm = 0.2 m of motion + the tag offset
    assert by_anchor[0].keyframe == 0
    assert np.allclose(by_anchor[0].lever_xy_m, [0.2 + TAG[0], TAG[1]])
    # t = 0.8 is nearer keyframe 1: the body was 0.2 m behind it (along keyframe 1's -y)
    assert by_anchor[1].keyframe == 1
    assert np.allclose(by_anchor[1].lever_xy_m, [TAG[0], 0.2 + TAG[1]])
    # the range after the newest keyframe waits for the next one
    assert [r.t for r in assoc.pending] == [1.3]
    assert assoc.innovations_m == []  # no gate, no innovations


@pytest.mark.parametrize("initial", [False, True])
def test_one_gate_drops_long_ranges_only(initial):
    """The gate is one-sided and the same before and after the world alignment."""
    assoc = _association(3.0)
    odom = np.zeros(3)
    true_range = float(np.linalg.norm(ANCHORS[0] - [TAG[0], TAG[1], 1.0 + TAG[2]]))
    ranges = [
        PendingRange(0.0, 0, true_range - 2.0, 1.0 + TAG[2], None, odom),  # short: kept
        PendingRange(0.0, 0, true_range + 2.0, 1.0 + TAG[2], None, odom),  # long: dropped
    ]
    if initial:
        factors = assoc.attach_initial(ranges, KEYFRAMES, np.zeros(3), SIGMAS, 0.3, grid=None)
    else:
        assoc.pending = ranges
        factors = assoc.attach(0, KEYFRAMES, GUESSES, SIGMAS, grid=None)
    assert [f.range_m for f in factors] == [true_range - 2.0]
    assert assoc.rejected_gate == 1 and assoc.rejected_nlos == 0
    assert len(assoc.innovations_m) == (0 if initial else 2)
