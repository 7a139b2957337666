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
search radius. Every closure, gated or proposed, must also agree with the estimate within the
drift the graph path between its keyframes allows (:mod:`slam_uav.slam.travel_graph`:
``drift_base_m + drift_fraction`` times the travel in position, ``heading_drift_base_rad +
heading_drift_rad_per_m`` times it in heading). When the covariance is too wide to gate
(``max_position_sigma_m``: after a long loop without closure), the search still tries the old
keyframes within ``max_search_radius_m`` (the estimate is often better than its covariance
says), and if none is accepted the place-recognition index
(:mod:`slam_uav.slam.place_recognition`, every ``place_every_keyframes``-th keyframe's local
submap) proposes old keyframes and the relative pose, and the same match verifies them within
``place_radius_m`` of its proposal. The drift gate is what refuses a repetitive building's
look-alikes there (ACES: corridors matched turned by 90 or 180 degrees, or 13 m along).

Frames: keyframe poses ``(x, y, yaw)`` (m, m, rad), map frame; scans ``(N, 2)`` m in their
keyframe's laser frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.loop_closure import ScanStore, position_sigma_m
from slam_uav.slam.place_recognition import PlaceConfig, PlaceIndex
from slam_uav.slam.scan_matcher import LineMap, MatcherConfig, match
from slam_uav.slam.travel_graph import TravelGraph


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
    place_every_keyframes: int = 5
    place_radius_m: float = 1.0
    place_pair_keyframes: int = 30
    place_pair_m: float = 0.3
    place_pair_rad: float = 0.05
    drift_base_m: float = 1.0
    drift_fraction: float = 0.1
    heading_drift_base_rad: float = 0.1
    heading_drift_rad_per_m: float = 0.02
    turn_travel_m_per_rad: float = 0.5
    places: PlaceConfig = field(default_factory=PlaceConfig)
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
        self.rejections: dict[str, int] = {}  # why, how often
        self._places = PlaceIndex(cfg.places)
        self.place_candidates = 0
        self.place_closures = 0
        self._recent_places: list[tuple[int, int, np.ndarray]] = []  # verified, to confirm
        self._added: set[tuple[int, int]] = set()
        self._travel = TravelGraph(cfg.turn_travel_m_per_rad)
        self._travel_k: tuple[int, np.ndarray] | None = None  # (k, travel from k), cached

    def add_step(self, k: int, delta_xy_yaw: np.ndarray) -> None:
        """Keyframe ``k``'s odometry step from ``k - 1`` (``(dx, dy, dyaw)``, m, rad)."""
        self._travel.add_step(k, delta_xy_yaw)

    def try_close(self, k: int, graph: PoseGraph, scans: ScanStore) -> int:
        """Attempt closures from keyframe ``k`` (just added and updated); closures added."""
        cfg = self.cfg
        poses = None
        if k % cfg.place_every_keyframes == 0:
            poses = graph.poses()
            self._places.add(k, submap(k, self._recent(k), poses, scans))
        gated_turn = k % cfg.attempt_every_keyframes == 0
        if k < cfg.min_keyframe_gap or not (gated_turn or k % cfg.place_every_keyframes == 0):
            return 0
        poses = graph.poses() if poses is None else poses
        sigma = position_sigma_m(graph.covariance(k))
        wide = sigma > cfg.max_position_sigma_m
        added = self._try_gated(k, poses, scans, graph, sigma) if gated_turn else 0
        if wide and not added:
            added = self._try_place(k, poses, scans, graph)
        return added

    def _try_gated(self, k, poses, scans, graph, sigma: float) -> int:
        """Old keyframes within ``search_radius_m + search_sigmas * sigma`` of the estimate
        (at most ``max_search_radius_m``), nearest first, verified from the estimate."""
        cfg = self.cfg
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

    def _recent(self, k: int) -> list[int]:
        """Keyframe ``k`` and its predecessors that make its local submap."""
        return list(range(max(0, k - self.cfg.submap_half_keyframes), k + 1))

    def _try_place(self, k: int, poses: np.ndarray, scans: ScanStore, graph: PoseGraph) -> int:
        """The fallback when the covariance cannot gate: place recognition proposes old
        keyframes and the relative pose, the submap match verifies it, and it is added only
        once another verified proposal of the last ``place_pair_keyframes`` agrees with it
        (:meth:`_agree`; both are added then): a repetitive building (ACES's corridors and
        doors) shows one place at several spots, a true revisit shows it keyframe after
        keyframe."""
        cfg = self.cfg
        if k % cfg.place_every_keyframes:
            return 0
        query = submap(k, self._recent(k), poses, scans)
        found = self._places.query(query, k - cfg.min_keyframe_gap, k=cfg.candidates_per_attempt)
        for m in found:
            self.place_candidates += 1
            guess = np.array([m.x_m, m.y_m, m.yaw_rad])
            delta = self._match(m.index, k, poses, scans, cfg.place_radius_m, guess)
            if delta is None:
                continue
            now = (m.index, k, delta)
            self._recent_places = [
                p for p in self._recent_places if k - p[1] <= cfg.place_pair_keyframes
            ]
            agreeing = [p for p in self._recent_places if self._agree(p, now, poses)]
            self._recent_places.append(now)
            if not agreeing:
                continue
            added = 0
            for c, kk, d in [*agreeing, now]:
                if (c, kk) not in self._added:
                    self._add(c, kk, d, graph)
                    added += 1
            self.place_closures += added
            graph.update()
            return added
        return 0

    def _agree(self, first, second, poses: np.ndarray) -> bool:
        """Two place closures ``(old, new, delta)`` agree when the old keyframes' relative pose
        through the closures and the new keyframes' odometry matches the graph's (both pairs
        within ``place_pair_keyframes`` of each other: consecutive revisits)."""
        (c1, k1, d1), (c2, k2, d2) = first, second
        cfg = self.cfg
        if k2 - k1 > cfg.place_pair_keyframes or abs(c2 - c1) > cfg.place_pair_keyframes:
            return False
        through = se2.compose(se2.compose(d1, se2.between(poses[k1], poses[k2])), se2.inverse(d2))
        error = se2.between(se2.between(poses[c1], poses[c2]), through)
        return bool(
            np.hypot(error[0], error[1]) <= cfg.place_pair_m and abs(error[2]) <= cfg.place_pair_rad
        )

    def _verify(self, c, k, poses, scans, graph, radius) -> int:
        delta = self._match(c, k, poses, scans, radius, se2.between(poses[c], poses[k]))
        if delta is None:
            return 0
        self._add(c, k, delta, graph)
        return 1

    def _add(self, c: int, k: int, delta: np.ndarray, graph: PoseGraph) -> None:
        cfg = self.cfg
        sigmas = np.array([cfg.sigma_xy_m, cfg.sigma_xy_m, cfg.sigma_yaw_rad])
        graph.add_loop_closure(c, k, delta, sigmas)
        self.edges.append((c, k))
        self._added.add((c, k))
        self._travel.add_link(c, k)
        self._travel_k = None

    def _match(self, c, k, poses, scans, radius, guess) -> np.ndarray | None:
        """Keyframe ``k``'s pose in ``c``'s frame by the submap match from ``guess``; None
        when a gate refuses it (the reason is counted in ``rejections``)."""
        cfg = self.cfg
        h = cfg.submap_half_keyframes
        last_old = k - cfg.min_keyframe_gap
        members = list(range(max(0, c - h), min(c + h, last_old) + 1))
        target = LineMap(submap(c, members, poses, scans))
        source = submap(k, self._recent(k), poses, scans)
        self.attempts += 1
        res = match(source, target, guess, None, cfg.matcher)
        overlap = _overlap(source, target, res.pose, cfg.overlap_distance_m)
        moved = float(np.hypot(*(res.pose[:2] - guess[:2])))
        why = _rejection(res, overlap, moved, radius, cfg)
        if not why and not self._within_drift(c, k, res.pose, poses):
            why = "beyond the drift of the graph path"
        if why:
            self.rejections[why] = self.rejections.get(why, 0) + 1
            return None
        return res.pose

    def _within_drift(self, c: int, k: int, delta: np.ndarray, poses: np.ndarray) -> bool:
        """Whether closure ``delta`` (``k`` in ``c``'s frame) is within the drift the graph's
        shortest path from ``c`` to ``k`` allows of the estimate's relative pose."""
        cfg = self.cfg
        if self._travel_k is None or self._travel_k[0] != k:
            self._travel_k = (k, self._travel.travel_from(k))
        travel = float(self._travel_k[1][c])
        error = se2.between(se2.between(poses[c], poses[k]), delta)
        return bool(
            np.hypot(error[0], error[1]) <= cfg.drift_base_m + cfg.drift_fraction * travel
            and abs(error[2]) <= cfg.heading_drift_base_rad + cfg.heading_drift_rad_per_m * travel
        )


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
