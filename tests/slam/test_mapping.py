"""The grid builder: incremental integration and the rebuild from keyframe scans."""

from __future__ import annotations

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.slam.loop_closure import ScanStore
from slam_uav.slam.mapping import MapBuilder


def room_scan(pose):
    """Returns of a 6 m x 4 m room (walls x = 0, 6 and y = 0, 4) seen from ``pose``, body frame."""
    a = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    d = np.column_stack((np.cos(a + pose[2]), np.sin(a + pose[2])))
    with np.errstate(divide="ignore"):
        tx = np.where(d[:, 0] > 0, (6 - pose[0]) / d[:, 0], -pose[0] / d[:, 0])
        ty = np.where(d[:, 1] > 0, (4 - pose[1]) / d[:, 1], -pose[1] / d[:, 1])
    r = np.minimum(np.abs(tx), np.abs(ty))
    return np.column_stack((r * np.cos(a), r * np.sin(a)))


def test_rebuild_equals_integrating_at_the_corrected_poses():
    poses = np.array([[1.0, 1.0, 0.0], [3.0, 2.0, 0.5], [5.0, 3.0, -1.0]])
    store = ScanStore(voxel_m=0.02)
    for i, p in enumerate(poses):
        store.add(i, room_scan(p))
    wrong = MapBuilder(GridConfig())
    for i, p in enumerate(poses):
        wrong.integrate(p + [0.3, -0.2, 0.05], store.get(i).points_xy)
        wrong.note_keyframe(i, p + [0.3, -0.2, 0.05])
    assert wrong.max_shift_m(np.arange(3), poses) > 0.3
    wrong.rebuild(np.arange(3), poses, store)
    right = MapBuilder(GridConfig())
    for i, p in enumerate(poses):
        right.integrate(p, store.get(i).points_xy)
    a, b = wrong.grid.values(), right.grid.values()
    assert a.shape == b.shape
    assert np.array_equal(a, b)
    assert wrong.max_shift_m(np.arange(3), poses) == 0.0
    assert wrong.rebuilds == 1


def test_rebuild_only_past_the_threshold_and_remap_is_no_rebuild():
    poses = np.array([[1.0, 1.0, 0.0], [3.0, 2.0, 0.5]])
    store = ScanStore(voxel_m=0.02)
    for i, p in enumerate(poses):
        store.add(i, room_scan(p))
    builder = MapBuilder(GridConfig())
    builder.remap([0, 1], list(poses + [0.1, 0.0, 0.0]), store)  # a new frame, 0.1 m off
    assert builder.rebuilds == 0
    builder.rebuild_if_shifted(np.arange(2), poses, store, threshold_m=0.2)
    assert builder.rebuilds == 0  # 0.1 m is within the threshold
    builder.rebuild_if_shifted(np.arange(2), poses, store, threshold_m=0.05)
    assert builder.rebuilds == 1
    assert builder.max_shift_m(np.arange(2), poses) == 0.0
