"""Loop closure of the laser replay: old keyframes near the estimate, matched submap to submap.

After a keyframe (every ``attempt_every_keyframes``), the graph's marginal covariance of the
new keyframe sizes the search: old keyframes (at least ``min_keyframe_gap`` behind) within
``search_radius_m + search_sigmas * sigma`` of its estimate are candidates, nearest first.
Each is checked by matching the new keyframe's local submap (its own and its predecessors'
scans, in its frame) to the candidate's (its neighbours', in its frame) with the point-to-line
matcher from the estimate's relative pose (no prior). A match is accepted when the submaps
overlap (``min_overlap`` of the new one's points within ``overlap_distance_m`` of the old one's),
fit (``max_rmse_m``), constrains every direction (``min_weakest_points``: a
corridor seen from inside slides along itself) and moved the estimate by no more than the
search radius. When the covariance is too wide to gate (``max_position_sigma_m``), a place
recognition index, when one is given, proposes the candidates instead.

Frames: keyframe poses ``(x, y, yaw)`` (m, m, rad), map frame; scans ``(N, 2)`` m in their
keyframe's laser frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.loop_closure import ScanStore, position_sigma_m
from slam_uav.slam.scan_matcher import LineMap, MatcherConfig, match


@dataclass(frozen=True)
class LoopConfig:
    """Loop-closure gates (units in the names); one set for every log."""

    scan_voxel_m: float = 0.05
    min_keyframe_gap: int = 50
    attempt_every_keyframes: int = 3
    search_radius_m: float = 1.0
    search_sigmas: float = 3.0
    max_search_radius_m: float = 5.0
    max_position_sigma_m: float = 1.5
    submap_half_keyframes: int = 5
    candidates_per_attempt: int = 2
    min_overlap: float = 0.6
    overlap_distance_m: float = 0.1
    max_rmse_m: float = 0.05
    min_weakest_points: float = 15.0
    sigma_xy_m: float = 0.05
    sigma_yaw_rad: float = 0.01
    matcher: MatcherConfig = field(
        default_factory=lambda: MatcherConfig(max_correspondence_m=1.0, coarse_iterations=15)
    )


def submap(center: int, members: list[int], poses: np.ndarray, scans: ScanStore) -> np.ndarray:
    """The scans of keyframes ``members`` composed into keyframe ``center``'s frame, ``(M, 2)``."""
    parts = []
    for i in members:
        if i in scans:
            rel = se2.between(poses[center], poses[i])
            parts.append(se2.transform_points(rel, scans.get(i).points_xy.astype(np.float64)))
    return np.vstack(parts) if parts else np.zeros((0, 2))


class LaserLoopCloser:
    """Adds accepted loop closures to the graph; keeps ``edges`` (old, new) and counts."""

    def __init__(self, cfg: LoopConfig) -> None:
        self.cfg = cfg
        self.edges: list[tuple[int, int]] = []
        self.attempts = 0
        self.rejected = 0
        self.rejections: dict[str, int] = {}  # why, how often

    def try_close(self, k: int, graph: PoseGraph, scans: ScanStore) -> int:
        """Attempt closures from keyframe ``k`` (just added and updated); closures added."""
        cfg = self.cfg
        if k < cfg.min_keyframe_gap or k % cfg.attempt_every_keyframes:
            return 0
        poses = graph.poses()
        sigma = position_sigma_m(graph.covariance(k))
        if sigma > cfg.max_position_sigma_m:
            return 0
        radius = min(cfg.search_radius_m + cfg.search_sigmas * sigma, cfg.max_search_radius_m)
        old = poses[: k - cfg.min_keyframe_gap + 1]
        d = np.hypot(*(old[:, :2] - poses[k, :2]).T)
        near = np.flatnonzero(d <= radius)
        added = 0
        for c in near[np.argsort(d[near], kind="stable")][: cfg.candidates_per_attempt]:
            added += self._verify(int(c), k, poses, scans, graph, radius)
        if added:
            graph.update()
        return added

    def _verify(self, c, k, poses, scans, graph, radius) -> int:
        cfg = self.cfg
        h = cfg.submap_half_keyframes
        last_old = k - cfg.min_keyframe_gap
        members = list(range(max(0, c - h), min(c + h, last_old) + 1))
        target = LineMap(submap(c, members, poses, scans))
        source = submap(k, list(range(max(0, k - h), k + 1)), poses, scans)
        guess = se2.between(poses[c], poses[k])
        self.attempts += 1
        res = match(source, target, guess, None, cfg.matcher)
        overlap = _overlap(source, target, res.pose, cfg.overlap_distance_m)
        moved = float(np.hypot(*(res.pose[:2] - guess[:2])))
        why = _rejection(res, overlap, moved, radius, cfg)
        if why:
            self.rejected += 1
            self.rejections[why] = self.rejections.get(why, 0) + 1
            return 0
        sigmas = np.array([cfg.sigma_xy_m, cfg.sigma_xy_m, cfg.sigma_yaw_rad])
        graph.add_loop_closure(c, k, res.pose, sigmas)
        self.edges.append((c, k))
        return 1


def _overlap(source: np.ndarray, target: LineMap, pose: np.ndarray, within_m: float) -> float:
    """The fraction of ``source`` points (placed at ``pose``) with a target point within
    ``within_m``."""
    if target.tree is None or len(source) == 0:
        return 0.0
    dist, _ = target.tree.query(se2.transform_points(pose, source), distance_upper_bound=within_m)
    return float(np.isfinite(dist).mean())


def _rejection(res, overlap: float, moved_m: float, radius_m: float, cfg: LoopConfig) -> str:
    """Why a loop match is refused (``""``: accepted)."""
    if not res.ok:
        return "too few matched points"
    if overlap < cfg.min_overlap:
        return "overlap"
    if not res.rmse_m <= cfg.max_rmse_m:
        return "rmse"
    if res.weakest_points < cfg.min_weakest_points:
        return "degenerate"
    return "moved beyond the search radius" if moved_m > radius_m else ""
