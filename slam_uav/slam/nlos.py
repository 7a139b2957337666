"""Non-line-of-sight detection for UWB ranges from the vehicle's own LIDAR scan and map.

A range to an anchor that the LIDAR sees a wall in front of cannot be line of sight: the radio
path goes through that wall, so the range reads long (0.2–1.5 m here, metres in real
buildings). Given the estimated bearing of the anchor in the body frame and its horizontal
distance, the scan beams within an angular window around that bearing tell: the anchor is
blocked when *every* returning beam in the window returns clearly short of it (a beam with
no return, dropped or out of range, is no evidence). The window is where the
anchor may be given the bearing's uncertainty (``WINDOW_RAD`` plus three sigmas of the
estimate's heading and of its position seen from the anchor's distance). "Any beam short" would
be wrong twice: an anchor on the wall the vehicle flies along is seen at a grazing angle, where
the beams a degree or two nearer the wall hit it well before the anchor (every corridor anchor
came out blocked that way), and with a heading a few degrees off the window slides onto the
wall next to a doorway. Bearings in the scanner's blind zone (behind the vehicle) give no
verdict.

The scanner's blind zone is covered by the estimated occupancy grid: a segment from the vehicle
to just short of the anchor that crosses an occupied cell is blocked too.

Units: rad, m; bearings counter-clockwise from the body's +x (the scan's frame, level flight).
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.grid import OccupancyGrid
from slam_uav.types import LidarScan

WINDOW_RAD = math.radians(2.0)
"""Half width of the beam window around the anchor's bearing when the bearing is certain."""
MAX_WINDOW_RAD = math.radians(30.0)
"""The window never grows past this half width (a lost heading makes every verdict 'clear')."""
MIN_RETURNED_SHARE = 0.5
"""Fewer of the window's beams than this share returned: no verdict from the scan (the grid
decides). A scanner that drops beams (``lidar_degraded``) would otherwise make almost every
window "clear": one missing return among a window's dozen beams was read as free space."""
MARGIN_M = 0.4
"""A return must be this much shorter than the anchor to count as a blocker (the anchor sits
0.05 m off its own wall, which the scanner sees right behind it)."""


def blocked_by_scan(
    scan: LidarScan, bearing_rad: float, distance_m: float, bearing_sigma_rad: float = 0.0
) -> bool | None:
    """True if the scan shows an obstacle between the sensor and a point at ``bearing_rad``,
    ``distance_m`` (horizontal) wherever within ``bearing_sigma_rad`` (1 sigma) of that
    bearing it is; False if it shows free space up to it at some bearing in that window; None
    when the window leaves the field of view or fewer than ``MIN_RETURNED_SHARE`` of its
    beams returned. Beams without a return (``inf``) are no evidence either way."""
    n = scan.ranges_m.size
    half = min(WINDOW_RAD + 3.0 * max(bearing_sigma_rad, 0.0), MAX_WINDOW_RAD)
    rel = (bearing_rad - scan.angle_min_rad) % (2 * math.pi)  # from the first beam, [0, 2 pi)
    lo = int(math.floor((rel - half) / scan.angle_increment_rad))
    hi = int(math.ceil((rel + half) / scan.angle_increment_rad))
    if lo < 0 or hi >= n:
        return None
    window = scan.ranges_m[lo : hi + 1]
    returned = np.isfinite(window)
    if returned.sum() < MIN_RETURNED_SHARE * window.size:
        return None
    # a beam without a return tells nothing (dropped, or nothing within range): not "clear"
    return not bool(np.any(returned & (window >= distance_m - MARGIN_M)))


def bearing_sigma(yaw_sigma_rad: float, position_sigma_m: float, distance_m: float) -> float:
    """1-sigma uncertainty, rad, of the bearing to a known point ``distance_m`` away from a
    vehicle whose heading and horizontal position have these sigmas (small-angle sum)."""
    return yaw_sigma_rad + math.atan2(position_sigma_m, max(distance_m, 1e-6))


def blocked_by_grid(
    grid: OccupancyGrid, from_xy: np.ndarray, to_xy: np.ndarray, stop_short_m: float = MARGIN_M
) -> bool:
    """True if the straight segment from ``from_xy`` to ``stop_short_m`` before ``to_xy``
    (world frame, m) crosses a cell the grid holds as occupied (cells outside the grid are
    unknown, not blocking)."""
    d = np.asarray(to_xy, dtype=float) - np.asarray(from_xy, dtype=float)
    length = float(np.hypot(d[0], d[1])) - stop_short_m
    if length <= 0.0:
        return False
    step = 0.5 * grid.resolution_m
    s = np.arange(0.0, length, step)[1:, None]
    pts = from_xy + s * (d / np.hypot(d[0], d[1]))
    rows, cols = grid.world_to_cell(pts)
    inside = grid.in_bounds(rows, cols)
    if not inside.any():
        return False
    return bool(grid.occupied_mask_at(rows[inside], cols[inside]).any())
