"""Rows in fixed blocks read back as one array would, wherever the block edges fall."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.eval.trajectory import TrajectoryLog
from slam_uav.slam import se2
from slam_uav.slam.chunked_rows import ChunkedRows
from slam_uav.slam.front_end import PoseTrack

sorted_times = st.lists(st.integers(0, 40), min_size=0, max_size=60).map(
    lambda steps: np.cumsum(np.array(steps, dtype=float)) * 0.025
)


@settings(max_examples=200, deadline=None)
@given(times=sorted_times, block=st.integers(1, 7), probe=st.floats(-1.0, 40.0))
def test_chunked_rows_equal_one_array(times, block, probe):
    """Columns, rows and the sorted search of a time column (repeats across block edges
    too) are numpy's on the same rows in one array."""
    rows = np.column_stack((times, np.arange(len(times)) * 1.5))
    chunked = ChunkedRows(2, block_rows=block)
    for r in rows:
        chunked.append(r)
    assert len(chunked) == len(rows)
    assert np.array_equal(chunked.columns(0, 2), rows.reshape(-1, 2))
    for value in (probe, *times[:5]):
        assert chunked.searchsorted(0, value) == np.searchsorted(times, value, side="left")
    if len(rows):
        assert np.array_equal(chunked.row(-1), rows[-1])
        assert np.array_equal(chunked.row(0), rows[0])
    with pytest.raises(IndexError):
        chunked.row(len(rows))


def _interpolated(times: np.ndarray, poses: np.ndarray, t: float) -> np.ndarray:
    """The track's pose at ``t`` as one array gives it (the doubling buffer's code)."""
    i = int(np.searchsorted(times, t, side="left"))
    if i <= 0:
        return poses[0].copy()
    if i >= len(times):
        return poses[-1].copy()
    w = (t - times[i - 1]) / max(times[i] - times[i - 1], 1e-9)
    return se2.compose(poses[i - 1], w * se2.between(poses[i - 1], poses[i]))


def test_pose_track_across_blocks_is_bit_for_bit():
    """20,000 poses (three blocks): every probe time gives the pose one array gave."""
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.01, 0.05, 20_000))
    poses = np.column_stack((rng.normal(size=(20_000, 2)), rng.uniform(-3, 3, 20_000)))
    track = PoseTrack()
    for t, p in zip(times, poses, strict=True):
        track.append(t, p)
    assert track.last_time_s == times[-1]
    assert np.array_equal(track.times_s, times) and np.array_equal(track.poses, poses)
    for t in np.concatenate((rng.uniform(-1, times[-1] + 1, 500), times[8190:8195])):
        assert np.array_equal(track.at(t), _interpolated(times, poses, t))


def test_trajectory_log_reads_back_its_samples():
    log = TrajectoryLog()
    xyz = np.arange(30_000.0).reshape(10_000, 3)
    for k in range(10_000):
        log.append(k * 0.025, xyz[k], (0.0, 0.0, 0.0, 1.0))
    assert len(log) == 10_000
    assert np.array_equal(log.xyz, xyz)
    assert np.array_equal(log.t, np.arange(10_000) * 0.025)
    assert np.array_equal(log.quat_xyzw[:, 3], np.ones(10_000))
