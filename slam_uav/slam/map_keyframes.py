"""Which retired keyframes keep their scans: the map's keyframes (lifelong mapping).

A keyframe leaving the bounded graph (:mod:`~slam_uav.slam.graph_window`) keeps its stored scan
only when no map keyframe lies within ``spacing_m`` of it at a heading less than ``angle_rad``
away; otherwise the scan is dropped (the map already has that view). Flying an explored
building again then adds no scans, so the scans kept, and the grid rebuilt from them, grow
with the area flown rather than with the mission's length. Poses world frame, m and rad.
"""

from __future__ import annotations

import numpy as np

from slam_uav.slam import se2


class MapKeyframes:
    """The poses of the map keyframes so far, and the test a retired keyframe passes."""

    def __init__(self, spacing_m: float, angle_rad: float) -> None:
        self.spacing_m, self.angle_rad = float(spacing_m), float(angle_rad)
        self._poses = np.zeros((0, 3))
        self._n = 0
        self.dropped = 0

    def __len__(self) -> int:
        return self._n

    def keep(self, pose: np.ndarray) -> bool:
        """Whether a retired keyframe at ``pose`` (x, y, yaw) becomes a map keyframe (and
        is remembered as one); counts it in :attr:`dropped` when not."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        seen = self._poses[: self._n]
        near = np.hypot(*(seen[:, :2] - pose[:2]).T) <= self.spacing_m
        turned = np.abs(se2.wrap_angle(seen[near, 2] - pose[2]))
        if np.any(turned < self.angle_rad):
            self.dropped += 1
            return False
        if self._n == len(self._poses):
            self._poses = np.resize(self._poses, (max(64, 2 * self._n), 3))
        self._poses[self._n] = pose
        self._n += 1
        return True
