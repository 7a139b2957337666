"""World alignment: the world-from-odometry transform, solved from buffered UWB ranges.

Before the graph exists the estimator flies on odometry and hands its ranges here; once the
odometry has flown ``INIT_DISTANCE_M`` the transform is solved from them
(:func:`align_odometry_to_anchors`), never from ground truth, and accepted once the ranges pin
its heading (``INIT_MAX_YAW_SIGMA_RAD``) or after ``INIT_MAX_DISTANCE_M`` of path. Ranges the
LIDAR sees blocked at a candidate alignment are left out of the next solve.

Frames: the transform is the odometry frame's pose ``(x m, y m, yaw rad)`` in the world
(anchors') frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slam_uav.config import SlamConfig
from slam_uav.slam import se2
from slam_uav.slam.initializer import InitialAlignment, align_odometry_to_anchors
from slam_uav.slam.range_association import PendingRange, PoseSigmas

INIT_DISTANCE_M = 2.0
"""Odometry path length flown before the world alignment is solved."""
INIT_MIN_RANGES = 30
"""Buffered ranges needed for an alignment attempt."""
INIT_RETRY_M = 0.5
"""Path flown between two alignment attempts."""
INIT_MAX_RANGES = 800
"""At most about this many buffered ranges enter one alignment attempt."""
INIT_MAX_YAW_SIGMA_RAD = 0.005
"""The alignment is accepted once its heading sigma is below this (a turn or a longer path),"""
INIT_MAX_DISTANCE_M = 8.0
"""or, failing that, after this much odometry path."""
FINAL_MAX_YAW_SIGMA_RAD = math.radians(1.0)
"""A run that ends before the in-flight alignment is aligned at the end only if the ranges
pin its heading this well (1 deg: 17 cm at 10 m); otherwise its map stays in the odometry
frame and says so, rather than sitting in the world at a guessed heading. Measured: 3 m of
path in the small world gives 0.67-0.68 deg (true errors 0.3-1.1 deg); 0.3-0.5 m after
take-off in an open room 18-40 deg (true error 11 deg, the map visibly rotated)."""

BlockedTest = Callable[[PendingRange, np.ndarray, PoseSigmas], bool]
"""(range, body pose in the world, its sigmas) -> the LIDAR sees a wall to the anchor."""


@dataclass(frozen=True)
class AlignmentRange:
    """A range buffered for the alignment, with the tag where the odometry put it."""

    range: PendingRange  # its ``odom`` is set
    tag_xy_odom: np.ndarray  # (2,) tag position at the range's time, odometry frame, m


def horizontal_sigma(cov: np.ndarray) -> float:
    """Horizontal position sigma (largest eigenvalue of the xy block), m, of a (3, 3) pose
    covariance."""
    return float(np.sqrt(max(np.linalg.eigvalsh(cov[:2, :2]).max(), 0.0)))


def fit_sigmas(fit: InitialAlignment) -> PoseSigmas:
    """Yaw and horizontal position sigmas of an initial alignment."""
    cov = fit.covariance
    return PoseSigmas(float(np.sqrt(max(cov[2, 2], 0.0))), horizontal_sigma(cov))


def prior_sigmas(fit: InitialAlignment) -> np.ndarray:
    """(3,) sigmas (m, m, rad) of the first keyframe's prior from an alignment: its own
    covariance assumes Gaussian ranges; NLOS makes it optimistic, so the prior is kept loose
    and later ranges may still move the start."""
    sig = 3.0 * np.sqrt(np.clip(np.diag(fit.covariance), 1e-6, None))
    return np.maximum(sig, [1.0, 1.0, 0.3])


class WorldAlignment:
    """Buffers ranges with their odometry tag positions and solves the alignment."""

    def __init__(self, cfg: SlamConfig, anchors: dict[int, np.ndarray], tag_offset_body_m):
        self._cfg = cfg
        self._anchors = anchors
        self._tag_off = tag_offset_body_m
        self.ranges: list[AlignmentRange] = []
        self.world_from_odom: np.ndarray | None = None  # (3,) once solved
        self.yaw_sigma_rad = math.nan  # heading sigma of the accepted alignment
        #: position sigma the range gate allows for until the graph has a marginal, m
        self.position_sigma_m = 0.3
        self._next_try_m = INIT_DISTANCE_M

    def add(self, ranges: list[PendingRange]) -> None:
        """Keep ranges that have an odometry pose of their time."""
        for r in ranges:
            if r.odom is None:
                continue
            tag = se2.transform_points(r.odom, self._tag_off[None, :2])[0]
            self.ranges.append(AlignmentRange(r, tag))

    def take_ranges(self) -> list[PendingRange]:
        """Hand over (and forget) the buffered ranges (to the graph, once aligned)."""
        out = [x.range for x in self.ranges]
        self.ranges = []
        return out

    def try_solve(
        self,
        path_m: float,
        blocked: BlockedTest,
        force: bool = False,
        max_yaw_sigma_rad: float = math.inf,
    ) -> InitialAlignment | None:
        """Solve once the odometry has flown far enough (``path_m``, m; ``force``: now, with
        whatever ranges there are, accepted if its heading sigma is at most
        ``max_yaw_sigma_rad``). The accepted alignment, or None (keep flying on odometry)."""
        if len(self.ranges) < INIT_MIN_RANGES:
            return None
        if path_m < self._next_try_m and not force:
            return None
        self._next_try_m = path_m + INIT_RETRY_M
        fit = self._solve(blocked)
        sigmas = fit_sigmas(fit)
        yaw_sigma, position_sigma = sigmas.yaw_rad, sigmas.position_m
        if yaw_sigma > INIT_MAX_YAW_SIGMA_RAD and path_m < INIT_MAX_DISTANCE_M and not force:
            return None  # heading not pinned down yet (straight path): keep flying on odometry
        if force and yaw_sigma > max_yaw_sigma_rad:
            return None  # the ranges do not pin the heading: no alignment is better than a guess
        self.yaw_sigma_rad = yaw_sigma
        self.world_from_odom = fit.transform
        self.position_sigma_m = max(3.0 * position_sigma, 0.2)
        return fit

    def _solve(self, blocked: BlockedTest) -> InitialAlignment:
        """One robust solve on an even subsample of the buffered ranges, re-solved on the
        ranges the LIDAR does not see blocked at that alignment (twice: a better alignment
        classifies better)."""
        # the subsample bounds the cost of each attempt (12 headings x 3 robust solves)
        used = self.ranges[:: max(1, len(self.ranges) // INIT_MAX_RANGES)]
        tag_xy = np.array([x.tag_xy_odom for x in used])
        anchors = np.array([self._anchors[x.range.anchor_id] for x in used])
        ranges = np.array([x.range.range_m for x in used])
        heights = np.array([x.range.tag_height_m for x in used])
        sigma = self._cfg.graph.range_sigma_m
        fit = align_odometry_to_anchors(tag_xy, heights, anchors, ranges, sigma)
        odom_at_range = np.array([x.range.odom for x in used])
        for _ in range(2):
            world = se2.compose(fit.transform, odom_at_range)
            sigmas = fit_sigmas(fit)
            los = np.array(
                [not blocked(x.range, w, sigmas) for x, w in zip(used, world, strict=True)]
            )
            if los.sum() < INIT_MIN_RANGES // 2:
                break
            fit = align_odometry_to_anchors(
                tag_xy[los], heights[los], anchors[los], ranges[los], sigma
            )
        return fit
