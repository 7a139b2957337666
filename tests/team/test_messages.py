"""Team messages survive the trip through bytes, and their sizes are what the radio counts."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.team.messages import KeyframeScan, PoseCorrections, StateReport, decode


@pytest.mark.parametrize("goal", [None, (3.5, -2.25)])
@pytest.mark.parametrize("held", [(), (4, 0, 17)])
def test_state_report_round_trip(goal, held):
    msg = StateReport(3, 12.345, (1.0, -2.0, 0.5), goal, held)
    back = decode(msg.to_bytes())
    assert back == msg
    assert len(msg.to_bytes()) == 53 + 4 * len(held)  # packed: no padding


def test_keyframe_scan_round_trip_and_size():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-30.0, 30.0, (700, 2)).astype(np.float32)
    msg = KeyframeScan(1, 77, 40.5, (2.0, 3.0, -1.0), pts)
    data = msg.to_bytes()
    assert len(data) < 8 * 700 + 64  # float32 pairs and a small header
    back = decode(data)
    assert (back.vehicle, back.keyframe, back.t, back.pose_xyyaw) == (1, 77, 40.5, (2.0, 3.0, -1.0))
    assert np.array_equal(back.points_body_xy, pts)


def test_pose_corrections_round_trip():
    ids = np.array([3, 4, 9])
    poses = np.array([[1.0, 2.0, 0.1], [1.5, 2.0, 0.2], [-3.0, 0.25, 3.0]])
    back = decode(PoseCorrections(2, ids, poses).to_bytes())
    assert back.vehicle == 2 and back.keyframes.tolist() == [3, 4, 9]
    assert np.array_equal(back.poses_xyyaw, poses)


@pytest.mark.parametrize("payload", [b"", b"\x09abc", b"\x01short", b"\x02" + b"\x00" * 10])
def test_garbage_is_refused(payload):
    with pytest.raises(ValueError):
        decode(payload)


def test_truncated_scan_is_refused():
    msg = KeyframeScan(0, 1, 0.0, (0.0, 0.0, 0.0), np.ones((10, 2), np.float32))
    with pytest.raises(ValueError):
        decode(msg.to_bytes()[:-4])
