"""level_scan against an analytic box room: tilted beams, floor and ceiling hits; the speckle
filter against the same room with lidar_degraded's dropped beams and glints."""

import math
from dataclasses import replace

import numpy as np
import pytest

from slam_uav.config import OdometryConfig, ScanFilterConfig
from slam_uav.slam.attitude import rotation_level
from slam_uav.slam.scan_filter import (
    densify_polyline,
    floor_cut_z,
    level_scan,
    neighbour_spacing,
    remove_speckle,
    speckle_mask,
)
from slam_uav.types import LidarScan

BEAMS = 1081
ANGLE_MIN = -math.radians(135.0)
ANGLE_INC = math.radians(270.0) / (BEAMS - 1)
# room interior (world frame, m): walls at x = -3 and 14, y = -4 and 5, floor 0, ceiling 2.5
ROOM_LO = np.array([-3.0, -4.0, 0.0])
ROOM_HI = np.array([14.0, 5.0, 2.5])
WALL, FLOOR, CEILING = 0, 1, 2


def yaw_matrix(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def box_scan(origin, roll, pitch, yaw):
    """Noise-free scan of the room; returns the scan, hit points (world) and what was hit."""
    a = ANGLE_MIN + ANGLE_INC * np.arange(BEAMS)
    d_sensor = np.column_stack((np.cos(a), np.sin(a), np.zeros(BEAMS)))
    d = d_sensor @ (yaw_matrix(yaw) @ rotation_level(roll, pitch)).T
    with np.errstate(divide="ignore"):
        t_hi = (ROOM_HI - origin) / d
        t_lo = (ROOM_LO - origin) / d
    t_exit = np.where(d > 0, t_hi, np.where(d < 0, t_lo, np.inf))  # (beams, 3) per axis
    r = t_exit.min(axis=1)
    axis = t_exit.argmin(axis=1)
    what = np.where(axis < 2, WALL, np.where(d[:, 2] < 0, FLOOR, CEILING))
    hits = origin + r[:, None] * d
    scan = LidarScan(0.0, r, ANGLE_MIN, ANGLE_INC, 0.1, 30.0)
    return scan, hits, what


def expected_level_xy(hits, origin, yaw):
    """Hits in the yaw-aligned level frame at the sensor, xy."""
    return ((hits - origin) @ yaw_matrix(yaw))[:, :2]


ORIGIN = np.array([0.5, 0.3, 0.9])  # sensor 0.9 m above the floor


def test_tilted_scan_levelled_onto_the_walls():
    roll, pitch, yaw = math.radians(3.0), math.radians(-4.0), math.radians(30.0)
    scan, hits, what = box_scan(ORIGIN, roll, pitch, yaw)
    cfg = OdometryConfig()  # z band 0.6 m: the far wall hits of the tilted beams drop
    pts = level_scan(scan, rotation_level(roll, pitch), 0.9, cfg)
    keep = (what == WALL) & (np.abs(hits[:, 2] - ORIGIN[2]) <= cfg.z_band_m)
    assert 500 < keep.sum() < BEAMS
    assert pts.shape == (keep.sum(), 3) and pts.dtype == np.float64
    np.testing.assert_array_equal(pts[:, 2], 0.0)
    np.testing.assert_allclose(pts[:, :2], expected_level_xy(hits[keep], ORIGIN, yaw), atol=1e-9)
    # the points are on the room's walls (in the world, after the known heading)
    world = pts[:, :2] @ yaw_matrix(yaw)[:2, :2].T + ORIGIN[:2]
    to_wall = np.min(np.abs(np.column_stack((world - ROOM_LO[:2], world - ROOM_HI[:2]))), axis=1)
    assert to_wall.max() < 1e-9


def test_unlevelled_projection_is_wrong():
    """Without levelling the same scan's far points are off the walls (the error to avoid)."""
    roll, pitch = math.radians(3.0), math.radians(-4.0)
    scan, hits, what = box_scan(ORIGIN, roll, pitch, 0.0)
    pts = level_scan(scan, np.eye(3), None, OdometryConfig(z_band_m=2.0))
    world = pts[:, :2] + ORIGIN[:2]
    to_wall = np.min(np.abs(np.column_stack((world - ROOM_LO[:2], world - ROOM_HI[:2]))), axis=1)
    assert to_wall.max() > 0.01


def test_floor_hits_removed_when_height_known():
    pitch = math.radians(6.0)  # nose down: beams ahead reach the floor at 0.9 / sin 6 = 8.6 m
    scan, hits, what = box_scan(ORIGIN, 0.0, pitch, 0.0)
    assert (what == FLOOR).sum() > 20
    cfg = OdometryConfig(z_band_m=2.0, floor_margin_m=0.15)  # the band alone keeps the floor
    rl = rotation_level(0.0, pitch)
    pts = level_scan(scan, rl, 0.9, cfg)
    walls = (what == WALL) & (hits[:, 2] >= cfg.floor_margin_m)
    assert len(pts) == walls.sum()
    np.testing.assert_allclose(pts[:, :2], expected_level_xy(hits[walls], ORIGIN, 0.0), atol=1e-9)
    unknown = level_scan(scan, rl, None, cfg)  # no sonar: the floor hits stay
    assert len(unknown) == (what != CEILING).sum()


def test_z_band_drops_ceiling_and_steep_hits():
    low = np.array([0.5, 0.3, 2.1])  # 0.4 m under the ceiling
    roll = math.radians(8.0)  # left beams rise: ceiling from 0.4 / sin 8 = 2.9 m
    scan, hits, what = box_scan(low, roll, 0.0, 0.0)
    assert (what == CEILING).sum() > 20
    cfg = OdometryConfig(z_band_m=0.3)
    pts = level_scan(scan, rotation_level(roll, 0.0), 2.1, cfg)
    keep = (what == WALL) & (np.abs(hits[:, 2] - low[2]) <= 0.3)
    assert len(pts) == keep.sum() < (what == WALL).sum()
    np.testing.assert_allclose(pts[:, :2], expected_level_xy(hits[keep], low, 0.0), atol=1e-9)


def test_range_limits_and_missing_returns():
    r = np.array([np.inf, 0.05, 0.15, 0.25, 5.0, 29.9, 30.5, np.nan])
    scan = LidarScan(0.0, r, 0.0, 0.01, 0.1, 30.0)
    pts = level_scan(scan, np.eye(3), None, OdometryConfig(min_range_m=0.2, max_range_m=30.0))
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), [0.25, 5.0, 29.9])


def test_floor_cut_never_reaches_the_scan_plane():
    assert floor_cut_z(0.9, 0.15) == pytest.approx(-0.75)
    assert floor_cut_z(0.1, 0.15) == pytest.approx(-0.05)  # on the ground: half the height
    assert floor_cut_z(None, 0.15) == -np.inf
    assert floor_cut_z(float("inf"), 0.15) == -np.inf


def test_neighbour_spacing_and_densify():
    pts = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.0, 0.0], [2.0, 0.0, 0.0]])
    np.testing.assert_allclose(neighbour_spacing(pts), [0.1, 0.1, 0.2, 1.7])
    dense = densify_polyline(pts, step_m=0.05, max_gap_m=0.5)
    x = np.sort(dense[:, 0])
    # 0.1 gets one interior point, 0.2 gets three, the 1.7 m gap is not bridged
    np.testing.assert_allclose(x, [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 2.0])
    np.testing.assert_array_equal(dense[:, 1:], 0.0)


def degraded(r, rng, drop=0.2, glint=0.02, glint_max_m=1.5):
    """lidar_degraded's model (sim/faults.py): glints in front (first echo wins), drops."""
    n = r.size
    near = rng.uniform(0.1, glint_max_m, n)
    is_glint = (rng.random(n) < glint) & (near < r)
    out = np.where(is_glint, near, r)
    dropped = rng.random(n) < drop
    out[dropped] = np.inf
    return out, is_glint & ~dropped


def test_the_speckle_filter_keeps_every_return_of_a_clean_room():
    cfg = ScanFilterConfig()
    for yaw in np.linspace(0.0, 2 * math.pi, 7):
        scan, _, _ = box_scan(ORIGIN, 0.0, 0.0, yaw)
        assert not speckle_mask(scan.ranges_m, 2, cfg.max_difference_m, 0.03).any()
        assert remove_speckle(scan, cfg) is scan


def test_the_speckle_filter_removes_glints_and_keeps_the_walls_behind_dropped_beams():
    rng = np.random.default_rng(0)
    cfg = ScanFilterConfig()
    kept_glints, lost_real, glints, real = 0, 0, 0, 0
    for yaw in np.linspace(0.0, 2 * math.pi, 20):
        scan, _, _ = box_scan(ORIGIN, 0.0, 0.0, yaw)
        r, is_glint = degraded(scan.ranges_m, rng)
        out = remove_speckle(replace(scan, ranges_m=r), cfg).ranges_m
        glints += is_glint.sum()
        kept_glints += np.isfinite(out[is_glint]).sum()
        lost_real += (np.isfinite(r) & ~is_glint & ~np.isfinite(out)).sum()
        real += (np.isfinite(r) & ~is_glint).sum()
    assert glints > 300
    assert kept_glints / glints < 0.06  # two glints side by side may back each other
    # a wall's returns back each other across a dropped beam; only a return whose four
    # neighbours were all dropped (0.2^4 = 0.16 %) looks like an echo
    assert lost_real / real < 0.003


def test_a_lone_return_behind_its_neighbours_or_at_the_scan_ends_is_kept():
    r = np.full(20, 4.0)
    r[5] = 1.0  # in front of everything around it: an echo
    r[9] = 9.0  # behind (a far wall seen between nearer beams): kept
    r[12:15] = [1.0, np.inf, 1.02]  # a surface across a dropped beam: kept
    r[0] = 0.5  # the first beam has no neighbour to one side: kept
    mask = speckle_mask(r, 2, 0.05, 0.03)
    assert np.flatnonzero(mask).tolist() == [5]
    assert not speckle_mask(r, 2, 0.05, 0.03)[np.isinf(r)].any()
    off = ScanFilterConfig(speckle_filter=False)
    scan = LidarScan(0.0, r, ANGLE_MIN, ANGLE_INC, 0.1, 30.0)
    assert remove_speckle(scan, off) is scan
    assert np.isinf(remove_speckle(scan, ScanFilterConfig()).ranges_m[5])
