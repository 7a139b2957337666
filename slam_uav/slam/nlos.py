"""Non-line-of-sight detection for UWB ranges from the vehicle's own LIDAR scan.

A range to an anchor that the LIDAR sees a wall in front of cannot be line of sight: the radio
path goes through that wall, so the range reads long (0.2–1.5 m here, metres in real
buildings). Given the estimated bearing of the anchor in the body frame and its horizontal
distance, the scan beams within a small angular window around that bearing tell: a return
clearly shorter than the anchor's distance means blocked. Bearings in the scanner's blind zone
(behind the vehicle) give no verdict.

Units: rad, m; bearings counter-clockwise from the body's +x (the scan's frame, level flight).
"""

from __future__ import annotations

import math

import numpy as np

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
