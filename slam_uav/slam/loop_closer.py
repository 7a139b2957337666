"""Loop closure in the running estimator: a rate-limited attempt after each keyframe.

Old keyframes near the current estimate (:func:`find_candidates`) are registered against the
current keyframe's scan (open3d ICP, :func:`register_scans`); an accepted registration becomes
a between factor and the graph is updated. Poses world frame, m and rad; times sim s.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import LoopClosureConfig
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.loop_closure import ScanStore, find_candidates, register_scans


class LoopCloser:
    """Tries one loop closure at a time, at most every ``cfg.min_interval_s``; keeps the
    accepted edges as ``(older keyframe, keyframe)`` index pairs and the counts."""

    def __init__(self, cfg: LoopClosureConfig) -> None:
        self._cfg = cfg
        self._last_t = -math.inf
        self.accepted = 0
        self.rejected = 0
        self.edges: list[tuple[int, int]] = []

    def try_close(self, index: int, t: float, graph: PoseGraph, scans: ScanStore) -> bool:
        """Attempt a closure from keyframe ``index`` (made at ``t`` s); True when an edge was
        added and the graph updated."""
        lc = self._cfg
        if t - self._last_t < lc.min_interval_s or index < lc.min_keyframe_gap:
            return False
        indices = graph.indices
        poses = graph.poses()
        current = poses[-1]
        old = indices <= index - lc.min_keyframe_gap
        if not old.any():
            return False
        near = np.hypot(*(poses[old, :2] - current[:2]).T) <= lc.search_radius_m
        if not near.any():
            return False
        cov = graph.covariance(index)
        # only keyframes that kept their scan (a revisit's retired keyframes drop theirs)
        candidates = [c for c in find_candidates(index, current, cov, poses, lc) if c in scans]
        if not candidates:
            return False
        self._last_t = t
        target = candidates[0]
        guess = se2.between(poses[int(np.flatnonzero(indices == target)[0])], current)
        res = register_scans(scans.get(index).points_xy, scans.get(target).points_xy, guess, lc)
        if not res.accepted:
            self.rejected += 1
            return False
        graph.add_loop_closure(
            target, index, res.delta, np.array([lc.sigma_xy_m, lc.sigma_xy_m, lc.sigma_yaw_rad])
        )
        graph.update()
        self.accepted += 1
        self.edges.append((target, index))
        return True
