"""UWB position fixes for the motion filter while the LIDAR is silent (a blackout).

Without scans there is no odometry and no keyframe, so the UWB ranges cannot enter the pose
graph (they wait for the keyframe of their time). The motion filter the flight controller
flies on is then dead reckoning on the accelerometer: a 0.5° levelling error alone drifts
0.4 m in 3 s. This module turns one epoch's ranges into a fix of the body's horizontal
position that the estimator feeds to the motion filter, so a vehicle holding through a
blackout holds on IMU + UWB.

A range enters the fix only if

* the map (world frame) shows no wall between the predicted tag position and the anchor
  (:func:`~slam_uav.slam.nlos.blocked_by_grid`; the scan of its time does not exist), and
* it reads at most ``gate_sigmas`` combined sigmas longer than predicted (one-sided, as the
  range association's gate: a non-line-of-sight range reads long, never short); the
  prediction's sigma is capped at ``MAX_GATE_POSITION_SIGMA_M`` so that the filter's growing
  dead-reckoning covariance does not open the gate to every multipath range.

With at least ``MIN_RANGES`` such ranges the tag is trilaterated from the prediction
(:func:`~slam_uav.slam.trilateration.trilaterate`, robust soft-L1), and the fix is kept
only if its ranges agree with it (median absolute residual within two range sigmas) and
its geometry is not degenerate (horizontal sigma at most ``MAX_FIX_SIGMA_M``).

Frames: world (the anchors', = the map frame once aligned); metres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from slam_uav.grid import OccupancyGrid
from slam_uav.slam.nlos import blocked_by_grid
from slam_uav.slam.trilateration import trilaterate
from slam_uav.types import UwbEpoch

MIN_RANGES = 3
"""Ranges a fix needs (two unknowns, and one more to check them)."""
MAX_GATE_POSITION_SIGMA_M = 0.5
"""The prediction's sigma the gate allows for at most, m (a blackout of seconds)."""
MAX_FIX_SIGMA_M = 0.5
"""A fix less certain than this (poor geometry) is not used, m."""
MIN_FIX_SIGMA_M = 0.5
"""The sigma a fix is handed out with at least, m: on map2 (3-5 of ~40 anchors in line of
sight) single-epoch fixes were 0.1-0.5 m off where their geometry claimed 0.1-0.25 m, as
ranges that pass the map and the gate still carry multipath. At this weight the fixes bound
a long hold's drift without pulling a short one around."""


@dataclass(frozen=True)
class UwbFix:
    """The body's horizontal position from one epoch, world frame."""

    t: float  # epoch time, s
    xy_m: np.ndarray  # (2,) body centre, m
    sigma_m: float  # horizontal 1-sigma: the GDOP covariance's largest axis, >= MIN_FIX_SIGMA_M
    ranges_used: int


class UwbBlackoutAid:
    """Fixes from single epochs, gated against a predicted pose and the map.

    ``anchors``: id -> (3,) world position, m; ``tag_offset_body_m``: the tag's mount in the
    body frame, m; ``range_sigma_m``: the LOS range noise, m; ``gate_sigmas``: the one-sided
    gate in combined sigmas.
    """

    def __init__(
        self,
        anchors: Mapping[int, np.ndarray],
        tag_offset_body_m: np.ndarray,
        range_sigma_m: float,
        gate_sigmas: float,
    ) -> None:
        self._anchors = anchors
        self._tag_xy = np.asarray(tag_offset_body_m, dtype=float)[:2].copy()
        self._sigma = float(range_sigma_m)
        self._gate = float(gate_sigmas)
        self.fixes = 0  # fixes handed out
        self.refused = 0  # epochs that gave no fix

    def fix(
        self,
        epoch: UwbEpoch,
        tag_height_m: float,
        body_world: np.ndarray,
        position_sigma_m: float,
        grid: OccupancyGrid,
    ) -> UwbFix | None:
        """The fix of ``epoch`` with the body predicted at ``body_world`` (x, y, yaw) whose
        horizontal sigma is ``position_sigma_m``; None if too few ranges pass or they do
        not agree."""
        yaw = float(body_world[2])
        c, s = math.cos(yaw), math.sin(yaw)
        lever = np.array(
            [c * self._tag_xy[0] - s * self._tag_xy[1], s * self._tag_xy[0] + c * self._tag_xy[1]]
        )
        tag_xy = np.asarray(body_world[:2], dtype=float) + lever
        anchors, ranges = self._gated(epoch, tag_xy, tag_height_m, position_sigma_m, grid)
        result = None
        if len(ranges) >= MIN_RANGES and math.isfinite(tag_height_m):
            result = self._solve(epoch.t, anchors, ranges, tag_height_m, tag_xy, lever)
        if result is None:
            self.refused += 1
        else:
            self.fixes += 1
        return result

    def _gated(
        self,
        epoch: UwbEpoch,
        tag_xy: np.ndarray,
        tag_height_m: float,
        position_sigma_m: float,
        grid: OccupancyGrid,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The anchors (K, 3) and ranges (K,) that pass the map's NLOS test and the gate."""
        p_sigma = min(position_sigma_m, MAX_GATE_POSITION_SIGMA_M)
        if not math.isfinite(p_sigma):
            p_sigma = MAX_GATE_POSITION_SIGMA_M
        limit = self._gate * math.hypot(self._sigma, p_sigma)
        anchors, ranges = [], []
        for r in epoch.ranges:
            a = self._anchors.get(r.anchor_id)
            if a is None or not math.isfinite(r.range_m):
                continue
            predicted = math.sqrt(
                (tag_xy[0] - a[0]) ** 2 + (tag_xy[1] - a[1]) ** 2 + (tag_height_m - a[2]) ** 2
            )
            if r.range_m - predicted > limit or blocked_by_grid(grid, tag_xy, a[:2]):
                continue
            anchors.append(a)
            ranges.append(r.range_m)
        return np.array(anchors).reshape(-1, 3), np.array(ranges)

    def _solve(
        self,
        t: float,
        anchors: np.ndarray,
        ranges: np.ndarray,
        tag_height_m: float,
        tag_xy: np.ndarray,
        lever: np.ndarray,
    ) -> UwbFix | None:
        sol = trilaterate(anchors, ranges, tag_height_m, tag_xy, self._sigma)
        dz2 = (tag_height_m - anchors[:, 2]) ** 2
        predicted = np.sqrt(np.sum((sol.xy[None, :] - anchors[:, :2]) ** 2, axis=1) + dz2)
        if np.median(np.abs(ranges - predicted)) > 2.0 * self._sigma:
            return None
        sigma = math.sqrt(max(float(np.linalg.eigvalsh(sol.covariance).max()), 0.0))
        if not sigma <= MAX_FIX_SIGMA_M:
            return None
        return UwbFix(t, sol.xy - lever, max(sigma, MIN_FIX_SIGMA_M), len(ranges))
