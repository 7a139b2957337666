"""LIDAR-based NLOS detection on a hand-made scan."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.slam.nlos import blocked_by_scan
from slam_uav.types import LidarScan


def scan_with_wall_at(bearing_rad: float, range_m: float) -> LidarScan:
    n = 1081
    amin, inc = -math.radians(135), math.radians(270) / (n - 1)
    ranges = np.full(n, 20.0)
    angles = amin + inc * np.arange(n)
    ranges[np.abs(angles - bearing_rad) < math.radians(10)] = range_m
    return LidarScan(0.0, ranges, amin, inc, 0.1, 30.0)


def test_wall_in_front_of_the_anchor_blocks():
    scan = scan_with_wall_at(0.5, 3.0)
    assert blocked_by_scan(scan, 0.5, 8.0) is True


def test_anchor_in_front_of_the_wall_is_clear():
    scan = scan_with_wall_at(0.5, 3.0)
    assert blocked_by_scan(scan, 0.5, 2.9) is False  # the anchor sits on that wall
    assert blocked_by_scan(scan, -1.0, 15.0) is False  # free up to 20 m there


def test_blind_zone_gives_no_verdict():
    scan = scan_with_wall_at(0.0, 3.0)
    assert blocked_by_scan(scan, math.pi, 5.0) is None  # straight behind
