"""LIDAR-based NLOS detection on a hand-made scan."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.slam.nlos import bearing_sigma, blocked_by_scan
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


def scan_along_wall(offset_m: float) -> LidarScan:
    """Flying parallel to a straight wall ``offset_m`` to the left (+y): each beam at angle a
    in (0, pi) hits it at offset / sin(a); the rest of the scan sees open space (20 m)."""
    n = 1081
    amin, inc = -math.radians(135), math.radians(270) / (n - 1)
    angles = amin + inc * np.arange(n)
    with np.errstate(divide="ignore"):
        ranges = np.where(np.sin(angles) > 1e-3, offset_m / np.sin(angles), np.inf)
    return LidarScan(0.0, np.minimum(ranges, 20.0), amin, inc, 0.1, 30.0)


def test_anchor_on_the_wall_flown_along_is_clear():
    """At a grazing angle the beams a degree nearer the wall hit it long before the anchor; the
    anchor itself is in sight (its bearing's beam reaches it)."""
    scan = scan_along_wall(1.0)
    for along in (6.0, 10.0, 15.0):
        bearing, distance = math.atan2(1.0, along), math.hypot(1.0, along)
        assert blocked_by_scan(scan, bearing, distance) is False


def test_anchor_behind_the_wall_is_blocked():
    scan = scan_along_wall(1.0)
    bearing, distance = math.atan2(4.0, 6.0), math.hypot(4.0, 6.0)  # 3 m beyond the wall
    assert blocked_by_scan(scan, bearing, distance) is True
    assert blocked_by_scan(scan, bearing, distance, bearing_sigma_rad=0.05) is True


def test_uncertain_bearing_near_an_opening_gives_clear():
    """A wall with a gap 10 deg to the side: certain bearing -> blocked; a heading sigma
    wide enough to reach the gap -> the anchor may be in sight, not blocked."""
    scan = scan_with_wall_at(0.5, 3.0)  # wall over 0.5 +- 10 deg, 20 m elsewhere
    assert blocked_by_scan(scan, 0.5, 8.0, bearing_sigma_rad=0.0) is True
    assert blocked_by_scan(scan, 0.5, 8.0, bearing_sigma_rad=math.radians(4.0)) is False


def test_bearing_sigma_adds_position_seen_from_distance():
    assert bearing_sigma(0.01, 0.0, 5.0) == pytest.approx(0.01)
    assert bearing_sigma(0.0, 1.0, 1.0) == pytest.approx(math.pi / 4)
    assert bearing_sigma(0.0, 0.5, 50.0) < bearing_sigma(0.0, 0.5, 5.0)


def test_dropped_beams_are_no_evidence_of_a_clear_path():
    """lidar_degraded drops a share of the beams (``inf``): one missing return in the window
    must not make a blocked anchor clear; too few returns give no verdict (the map decides)."""
    scan = scan_with_wall_at(0.5, 3.0)
    r = scan.ranges_m.copy()
    r[::5] = np.inf  # every fifth beam dropped
    dropped = LidarScan(0.0, r, scan.angle_min_rad, scan.angle_increment_rad, 0.1, 30.0)
    assert blocked_by_scan(dropped, 0.5, 8.0) is True
    assert blocked_by_scan(dropped, 0.5, 2.9) is False
    r[::2] = np.inf
    r[1::4] = np.inf  # three beams in four dropped
    sparse = LidarScan(0.0, r, scan.angle_min_rad, scan.angle_increment_rad, 0.1, 30.0)
    assert blocked_by_scan(sparse, 0.5, 8.0) is None
