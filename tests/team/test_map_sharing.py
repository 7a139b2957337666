"""Map sharing: the merged grid holds each scan once, at its best pose, whatever the delivery."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.team.map_sharing import SharedMap
from slam_uav.team.messages import KeyframeScan, PoseCorrections, decode


def room_scan(pose, rng) -> np.ndarray:
    """Returns (body frame) of a 12 m x 8 m box room seen from ``pose``."""
    x, y, yaw = pose
    out = []
    for a in np.linspace(-2.3, 2.3, 180) + yaw:
        d = np.array([math.cos(a), math.sin(a)])
        t = min(
            (b - p) / v
            for b, p, v in ((6.0, x, d[0]), (-6.0, x, d[0]), (4.0, y, d[1]), (-4.0, y, d[1]))
            if v != 0 and (b - p) / v > 0
        )
        hit = np.array([x, y]) + (t + rng.normal(0, 0.01)) * d
        c, s = math.cos(yaw), math.sin(yaw)
        out.append(np.array([[c, s], [-s, c]]) @ (hit - [x, y]))
    return np.array(out, dtype=np.float32)


def keyframes(vehicle, n, rng, y0):
    return [
        KeyframeScan(vehicle, k, 0.5 * k + 0.1 * vehicle, (-4.0 + k, y0, 0.3 * k), None)
        for k in range(n)
    ]


def with_points(scans, rng):
    return [
        KeyframeScan(s.vehicle, s.keyframe, s.t, s.pose_xyyaw, room_scan(s.pose_xyyaw, rng))
        for s in scans
    ]


def reference(scans, poses=None) -> np.ndarray:
    """One grid built from ``scans`` in the order given, each at ``poses[key]`` or its own."""
    grid = OccupancyGrid(GridConfig())
    for s in scans:
        pose = np.array((poses or {}).get((s.vehicle, s.keyframe), s.pose_xyyaw), dtype=float)
        c, sn = math.cos(pose[2]), math.sin(pose[2])
        pts = np.asarray(s.points_body_xy, dtype=float)
        ends = pts @ np.array([[c, sn], [-sn, c]]) + pose[:2]
        grid.update_scan(pose[:2], ends, np.ones(len(ends), dtype=bool))
    return grid.values()


@pytest.mark.parametrize("seed", range(3))
def test_two_vehicles_merge_like_one_grid_of_all_scans_despite_duplicates(seed):
    rng = np.random.default_rng(seed)
    a = with_points(keyframes(0, 6, rng, -2.0), rng)
    b = with_points(keyframes(1, 6, rng, 2.0), rng)
    arrivals = a[:3] + b[:2] + a[3:] + b[:4] + b[2:]  # b reconnects and resends its backlog
    shared = SharedMap(GridConfig(), rebuild_shift_m=0.2)
    for s in arrivals:
        shared.add(decode(s.to_bytes()))  # through the bytes the radio carries
    assert len(shared) == 12 and shared.duplicates == 4 and shared.rebuilds == 0
    first_arrivals = a[:3] + b[:2] + a[3:] + b[2:]
    assert np.array_equal(shared.grid.values(), reference(first_arrivals))


def test_corrections_rebuild_at_the_new_poses_even_before_their_scans():
    rng = np.random.default_rng(5)
    a = with_points(keyframes(0, 5, rng, 0.0), rng)
    shared = SharedMap(GridConfig(), rebuild_shift_m=0.2)
    for s in a[:4]:
        shared.add(s)
    small = {(0, 1): (-3.0 + 0.05, 0.0, 0.3)}
    assert not shared.correct(PoseCorrections(0, np.array([1]), np.array([small[(0, 1)]])))
    new = {(0, 2): (-2.0, 0.5, 0.6), (0, 4): (0.2, -0.3, 1.2)}  # keyframe 4 not received yet
    assert shared.correct(PoseCorrections(0, np.array([2, 4]), np.array(list(new.values()))))
    shared.add(a[4])
    poses = {**small, **new}
    assert np.array_equal(shared.grid.values(), reference(a, poses))
    assert shared.rebuilds == 1
