"""Non-line-of-sight detection for UWB ranges from the vehicle's own LIDAR scan and map.

A range to an anchor that the LIDAR sees a wall in front of cannot be line of sight: the radio
path goes through that wall, so the range reads long (0.2–1.5 m here, metres in real
buildings). Given the estimated bearing of the anchor in the body frame and its horizontal
distance, the scan beams within a small angular window around that bearing tell: a return
clearly shorter than the anchor's distance means blocked. Bearings in the scanner's blind zone
(behind the vehicle) give no verdict.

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
"""Half width of the beam window around the anchor's bearing (covers heading uncertainty)."""
MARGIN_M = 0.4
"""A return must be this much shorter than the anchor to count as a blocker (the anchor sits
0.05 m off its own wall, which the scanner sees right behind it)."""


def blocked_by_scan(scan: LidarScan, bearing_rad: float, distance_m: float) -> bool | None:
    """True if the scan shows an obstacle between the sensor and a point at ``bearing_rad``,
    ``distance_m`` (horizontal); False if it shows free space up to it; None when the bearing
    is outside the field of view."""
    n = scan.ranges_m.size
    rel = (bearing_rad - scan.angle_min_rad) % (2 * math.pi)  # from the first beam, [0, 2 pi)
    lo = int(math.floor((rel - WINDOW_RAD) / scan.angle_increment_rad))
    hi = int(math.ceil((rel + WINDOW_RAD) / scan.angle_increment_rad))
    if lo < 0 or hi >= n:
        return None
    window = scan.ranges_m[lo : hi + 1]
    return bool(np.any(window < distance_m - MARGIN_M))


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
