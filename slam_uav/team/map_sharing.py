"""One vehicle's grid of its own and its teammates' keyframe scans, at the best known poses.

Teammates send keyframe scans with their poses (:class:`~slam_uav.team.messages.KeyframeScan`)
and, when their graphs re-optimise, the new poses (:class:`~slam_uav.team.messages.
PoseCorrections`) — not grids. :class:`SharedMap` integrates each distinct scan once, when it
first arrives (a scan sent twice, e.g. again after a reconnection, is counted and ignored);
a correction moves the stored poses (a correction that arrives before its scan is kept and
used when the scan comes), and when an integrated scan has moved by more than
``rebuild_shift_m`` the grid is rebuilt from every scan at its newest pose, in the order
(time, vehicle, keyframe), as the estimator rebuilds its own grid (:mod:`slam_uav.slam.mapping`:
every return is a hit). A vehicle out of range keeps its grid and catches up when the
backlog arrives. Frames: the shared (UWB anchor) world frame, m / rad.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.team.messages import KeyframeScan, PoseCorrections

Key = tuple[int, int]
"""(vehicle, keyframe)."""


class SharedMap:
    """The merged grid of keyframe scans; see the module docstring."""

    def __init__(self, cfg: GridConfig, rebuild_shift_m: float) -> None:
        self.grid = OccupancyGrid(cfg)
        self.rebuild_shift_m = rebuild_shift_m
        self._scans: dict[Key, tuple[float, np.ndarray]] = {}  # t, body points (N, 2)
        self._poses: dict[Key, np.ndarray] = {}  # newest known pose (3,)
        self._used: dict[Key, np.ndarray] = {}  # pose each scan was integrated at
        self.duplicates = 0
        self.rebuilds = 0

    def __len__(self) -> int:
        return len(self._scans)

    def add(self, scan: KeyframeScan) -> bool:
        """Integrate a scan not seen before (True); a duplicate is ignored (False)."""
        key = (scan.vehicle, scan.keyframe)
        if key in self._scans:
            self.duplicates += 1
            return False
        pts = np.asarray(scan.points_body_xy, dtype=float).reshape(-1, 2)
        self._scans[key] = (scan.t, pts)
        pose = self._poses.setdefault(key, np.asarray(scan.pose_xyyaw, dtype=float))
        self._integrate(key, pose)
        return True

    def correct(self, corrections: PoseCorrections) -> bool:
        """Take newer poses; rebuild when an integrated scan moved too far (True)."""
        moved = 0.0
        for kf, pose in zip(corrections.keyframes, corrections.poses_xyyaw, strict=True):
            key = (corrections.vehicle, int(kf))
            self._poses[key] = np.asarray(pose, dtype=float).copy()
            if key in self._used:
                moved = max(moved, float(np.hypot(*(self._used[key][:2] - pose[:2]))))
        if moved > self.rebuild_shift_m:
            self.rebuild()
            return True
        return False

    def rebuild(self) -> None:
        """Clear the grid and integrate every scan at its newest pose, in (t, vehicle,
        keyframe) order."""
        self.grid.clear()
        self._used.clear()
        for key in sorted(self._scans, key=lambda k: (self._scans[k][0], *k)):
            self._integrate(key, self._poses[key])
        self.rebuilds += 1

    def _integrate(self, key: Key, pose: np.ndarray) -> None:
        pts = self._scans[key][1]
        self._used[key] = pose.copy()
        if len(pts) == 0:
            return
        c, s = math.cos(pose[2]), math.sin(pose[2])
        ends = pts @ np.array([[c, s], [-s, c]]) + pose[:2]
        self.grid.update_scan(pose[:2], ends, np.ones(len(ends), dtype=bool))
