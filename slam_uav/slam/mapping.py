"""The occupancy grid built from scans at estimated poses, and its rebuild after corrections.

Scans are integrated incrementally at the current pose estimate. Every keyframe's levelled
scan is kept (downsampled, body frame) so that, when the optimiser moves past keyframes by
more than a threshold (a loop closure, or UWB pulling a drifted stretch back), the grid is
rebuilt from scratch from the keyframe scans at their optimised poses.
"""

from __future__ import annotations

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.slam import se2


class MapBuilder:
    """Owns the estimated :class:`OccupancyGrid` (world frame, m)."""

    def __init__(self, cfg: GridConfig) -> None:
        self.grid = OccupancyGrid(cfg)
        self._integrated: dict[int, np.ndarray] = {}  # keyframe index -> pose used, (3,)
        self.rebuilds = 0

    def integrate(self, pose_world: np.ndarray, points_body_xy: np.ndarray) -> None:
        """Add one scan: ``points_body_xy`` (N, 2) returns in the body frame at ``pose_world``."""
        if len(points_body_xy) == 0:
            return
        ends = se2.transform_points(pose_world, points_body_xy)
        self.grid.update_scan(
            np.asarray(pose_world[:2], dtype=float), ends, np.ones(len(ends), dtype=bool)
        )

    def note_keyframe(self, index: int, pose_world: np.ndarray) -> None:
        """Remember the pose a keyframe's scan was integrated at (for the rebuild test)."""
        self._integrated[index] = np.asarray(pose_world, dtype=float).copy()

    def forget(self, index: int) -> None:
        """Drop keyframe ``index``'s integration pose (its scan is no longer kept)."""
        self._integrated.pop(int(index), None)

    def max_shift_m(self, indices: np.ndarray, poses: np.ndarray) -> float:
        """Largest move of an integrated keyframe between its integration pose and ``poses``."""
        used = np.array(
            [self._integrated.get(int(i), p) for i, p in zip(indices, poses, strict=True)]
        )
        if len(used) == 0:
            return 0.0
        return float(np.hypot(*(used[:, :2] - poses[:, :2]).T).max())

    def rebuild_if_shifted(
        self, indices: np.ndarray, poses: np.ndarray, scans, threshold_m: float
    ) -> None:
        """:meth:`rebuild` when a keyframe moved more than ``threshold_m`` (m) from where its
        scan was integrated (:meth:`max_shift_m`)."""
        if self.max_shift_m(indices, poses) > threshold_m:
            self.rebuild(indices, poses, scans)

    def remap(self, indices: list[int], poses: list[np.ndarray], scans) -> None:
        """Clear the grid and integrate the scans of ``indices`` (every one in ``scans``) at
        ``poses``, in a new map frame (not counted as a rebuild)."""
        self.grid.clear()
        for i, pose in zip(indices, poses, strict=True):
            self.integrate(pose, scans.get(i).points_xy)
            self.note_keyframe(i, pose)

    def rebuild(self, indices: np.ndarray, poses: np.ndarray, scans) -> None:
        """Clear the grid and integrate every keyframe scan at its (optimised) pose.

        ``scans`` maps a keyframe index to an object with ``points_xy`` (body frame, m).
        """
        self.grid.clear()
        for i, pose in zip(indices, poses, strict=True):
            i = int(i)
            if i in scans:
                self.integrate(pose, scans.get(i).points_xy)
                self._integrated[i] = np.asarray(pose, dtype=float).copy()
        self.rebuilds += 1
