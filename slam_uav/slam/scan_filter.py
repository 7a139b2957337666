"""Levelling of a tilted 2D scan into the yaw-aligned level frame (numpy only, vectorised).

The LIDAR's beams lie in the sensor's x-y plane; when the vehicle tilts, so does that plane: a
beam hits a wall above or below the scan height (its range, projected, is too long by
``1 / cos(elevation)`` if ignored), or hits the floor or ceiling. :func:`level_scan` rotates
every return by the roll/pitch rotation (from an attitude filter) into the level frame at the
sensor's origin, drops what cannot be a wall at the scan height and flattens the rest to z = 0,
the form KISS-ICP tracks in 2D.

:func:`remove_speckle` drops the returns no neighbouring beam backs (spurious echoes); the
vehicle applies it to every scan before the estimator and the planner see it.
"""

from __future__ import annotations

from dataclasses import replace
from functools import lru_cache

import numpy as np

from slam_uav.config import OdometryConfig, ScanFilterConfig
from slam_uav.types import LidarScan

MIN_FLOOR_CUT_FRACTION = 0.5
"""The floor cut never rises above ``-MIN_FLOOR_CUT_FRACTION * lidar_height``: near the floor
(take-off, landing) the margin would otherwise cut the scan plane itself."""


@lru_cache(maxsize=8)
def _beam_trig(n: int, angle_min_rad: float, angle_increment_rad: float) -> np.ndarray:
    """``(2, n)`` read-only cos/sin of a scan layout's beam angles (cached per layout)."""
    a = angle_min_rad + angle_increment_rad * np.arange(n)
    trig = np.vstack((np.cos(a), np.sin(a)))
    trig.setflags(write=False)
    return trig


def floor_cut_z(lidar_height_m: float | None, floor_margin_m: float) -> float:
    """Level-frame z (m, sensor origin) below which returns are floor hits; ``-inf`` if unknown.

    ``-(h - margin)``, but never above ``-h / 2`` (see :data:`MIN_FLOOR_CUT_FRACTION`).
    """
    if lidar_height_m is None or not np.isfinite(lidar_height_m) or lidar_height_m <= 0.0:
        return -np.inf
    h = float(lidar_height_m)
    return -max(h - floor_margin_m, MIN_FLOOR_CUT_FRACTION * h)


def level_scan(
    scan: LidarScan,
    rotation_level: np.ndarray,
    lidar_height_m: float | None,
    cfg: OdometryConfig,
) -> np.ndarray:
    """Returns of ``scan`` as levelled planar points ``(N, 3)`` (x, y, 0), m, level frame.

    Args:
        scan: the scan (ranges along beams in the sensor frame, ``inf`` = no return).
        rotation_level: (3x3) roll/pitch-only rotation from the sensor (= body axes) frame to
            the yaw-aligned level frame, e.g. :meth:`AttitudeFilter.rotation_level`.
        lidar_height_m: height of the sensor's origin above the floor, m (from the sonar
            altitude and the mount offset); ``None`` or non-finite when unknown, which
            disables the floor cut (the z band still applies).
        cfg: ``min_range_m`` / ``max_range_m`` (kept returns), ``floor_margin_m`` (returns
            within this of the floor drop) and ``z_band_m`` (returns further than this above or
            below the scan plane drop: ceiling hits, strongly tilted beams).

    Returns:
        ``(N, 3)`` float64 points in the level frame at the sensor origin: x forward (the
        sensor's heading), y left, z = 0. Origin and heading are those of the sensor.
    """
    r = scan.ranges_m
    c, s = _beam_trig(r.size, float(scan.angle_min_rad), float(scan.angle_increment_rad))
    with np.errstate(invalid="ignore"):
        ok = (r >= cfg.min_range_m) & (r <= cfg.max_range_m)  # False for inf and nan
    r, c, s = r[ok], c[ok], s[ok]
    xs, ys = r * c, r * s  # sensor frame (z_sensor = 0)
    rl = np.asarray(rotation_level, dtype=float)
    z = rl[2, 0] * xs + rl[2, 1] * ys
    keep = np.abs(z) <= cfg.z_band_m
    cut = floor_cut_z(lidar_height_m, cfg.floor_margin_m)
    if cut > -np.inf:
        keep &= z >= cut
    xs, ys = xs[keep], ys[keep]
    out = np.zeros((xs.size, 3))
    out[:, 0] = rl[0, 0] * xs + rl[0, 1] * ys
    out[:, 1] = rl[1, 0] * xs + rl[1, 1] * ys
    return out


def neighbour_spacing(points: np.ndarray) -> np.ndarray:
    """Distance from each point ``(N, 2|3)`` to its nearer neighbour in array (beam) order, m.

    ``inf`` for a lone point. Large where beams graze a surface or end at an edge.
    """
    xy = np.asarray(points, dtype=float)[:, :2]
    if len(xy) < 2:
        return np.full(len(xy), np.inf)
    d = np.hypot(*np.diff(xy, axis=0).T)
    before = np.concatenate(([np.inf], d))
    after = np.concatenate((d, [np.inf]))
    return np.minimum(before, after)


def densify_polyline(points: np.ndarray, step_m: float, max_gap_m: float) -> np.ndarray:
    """The scan as a polyline in beam order, resampled every ``step_m`` along each segment
    shorter than ``max_gap_m`` (m); returns ``(M, 3)`` (z = 0) including the input points.

    Segments longer than ``max_gap_m`` (depth jumps, openings) are not bridged.
    """
    pts = np.asarray(points, dtype=float)
    xy = pts[:, :2]
    d = np.diff(xy, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    seg = np.flatnonzero((length > step_m) & (length <= max_gap_m))
    n = np.ceil(length[seg] / step_m).astype(np.intp) - 1  # interior samples per segment
    total = int(n.sum())
    out = np.zeros((len(pts) + total, 3))
    out[: len(pts), :2] = xy
    if total:
        which = np.repeat(seg, n)
        first = np.repeat(np.cumsum(n) - n, n)
        frac = (np.arange(total) - first + 1) / np.repeat(n + 1, n)
        out[len(pts) :, :2] = xy[which] + frac[:, None] * d[which]
    return out


def speckle_mask(
    ranges_m: np.ndarray, window: int, max_difference_m: float, max_difference_per_m: float
) -> np.ndarray:
    """Which beams read a spurious echo: ``(N,)`` bool, True for a return that no neighbour
    backs and that stands in front of all of them (a speckle filter in the manner of ROS
    laser_filters' ``LaserScanSpeckleFilter``, one-sided).

    A neighbour (one of the ``window`` beams on either side) backs a return at range ``r``
    when it returned within ``tol = max_difference_m + max_difference_per_m * r`` (m). A
    surface is hit by several adjacent beams (0.25 deg apart: 4.4 mm at 1 m), so its returns
    back each other even with a beam dropped between them; an echo from glass or dust (the
    first echo wins: one beam nearer than the wall behind it) stands alone, more than ``tol``
    nearer than every neighbour (a neighbour without a return counts as farther). A lone
    return *behind* its neighbours (a far wall grazed between nearer beams) is kept: it is
    not what an echo in front looks like. Non-finite ranges and the ``window`` beams at
    either end of the scan (whose neighbours lie partly outside the field of view) are never
    flagged. Vectorised.
    """
    r = np.asarray(ranges_m, dtype=float)
    n = r.size
    finite = np.isfinite(r)
    if window < 1 or n < 2:
        return np.zeros(n, dtype=bool)
    tol = max_difference_m + max_difference_per_m * np.where(finite, r, 0.0)
    flagged = finite.copy()
    for k in range(1, min(window, n - 1) + 1):
        # a neighbour k beams away that is not farther than r + tol clears the flag
        near_left = ~(r[:-k] > r[k:] + tol[k:])  # neighbour i-k of beam i (i >= k)
        near_right = ~(r[k:] > r[:-k] + tol[:-k])  # neighbour i+k of beam i (i < n-k)
        flagged[k:] &= ~near_left
        flagged[:-k] &= ~near_right
    # the outermost beams see a surface's end past the field of view's edge: never flagged
    flagged[:window] = False
    flagged[-window:] = False
    return flagged


def remove_speckle(scan: LidarScan, cfg: ScanFilterConfig) -> LidarScan:
    """``scan`` with its spurious echoes (:func:`speckle_mask`) set to ``inf`` (no return);
    the same object when the filter is off or flags nothing."""
    if not cfg.speckle_filter:
        return scan
    r = scan.ranges_m
    spurious = speckle_mask(r, cfg.window, cfg.max_difference_m, cfg.max_difference_per_m)
    if not spurious.any():
        return scan
    out = np.where(spurious, np.inf, r)
    out.setflags(write=False)
    return replace(scan, ranges_m=out)
