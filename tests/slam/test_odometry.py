"""ScanOdometry on scans ray-cast in map1 along a known path; SE(2) helpers; keyframes.

The scans are cast with the simulator's LIDAR model (pybullet DIRECT; the estimator itself
never sees pybullet): 11.2 m through map1's corridor and a doorway into room A with two 90 deg
turns (radius 0.5 m), accelerating from rest at 1 m/s^2 to 1 m/s, 40 Hz, 1 cm range noise,
the sensor 0.9 m above the floor and wobbling 3 deg in roll and 4 deg in pitch.
"""

import math

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import KeyframeConfig, LidarConfig, OdometryConfig
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.world import load_world
from slam_uav.slam import se2
from slam_uav.slam.attitude import rotation_level
from slam_uav.slam.odometry import MAX_PREDICTED_SCANS, KeyframeSelector, ScanOdometry
from slam_uav.slam.scan_filter import level_scan
from slam_uav.world.world_spec import load_world_spec

RATE_HZ = 40.0
SPEED_MPS = 1.0
ACCEL_MPS2 = 1.0
WAYPOINTS = [(1.5, 7.1), (5.0, 7.1), (5.0, 3.0), (9.0, 3.0)]  # map1: corridor, door, room A
CORNER_RADIUS_M = 0.5


def rounded_polyline(waypoints, radius, step=0.002):
    """Dense (N, 2) samples of the polyline with circular-arc corners, and their arc length."""
    wp = np.asarray(waypoints, dtype=float)
    pieces = [wp[:1]]
    for a, b, c in zip(wp[:-2], wp[1:-1], wp[2:], strict=True):
        u, w = (b - a) / np.linalg.norm(b - a), (c - b) / np.linalg.norm(c - b)
        turn = math.atan2(u[0] * w[1] - u[1] * w[0], u @ w)
        start = b - radius * math.tan(abs(turn) / 2) * u
        n = max(2, int(np.linalg.norm(start - pieces[-1][-1]) / step))
        pieces.append(np.linspace(pieces[-1][-1], start, n)[1:])
        sign = math.copysign(1.0, turn)
        centre = start + radius * sign * np.array([-u[1], u[0]])
        a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
        ang = a0 + sign * np.linspace(0, abs(turn), max(2, int(radius * abs(turn) / step)))[1:]
        pieces.append(centre + radius * np.column_stack((np.cos(ang), np.sin(ang))))
    n = max(2, int(np.linalg.norm(wp[-1] - pieces[-1][-1]) / step))
    pieces.append(np.linspace(pieces[-1][-1], wp[-1], n)[1:])
    xy = np.vstack(pieces)
    return xy, np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))


def trajectory():
    """Per scan: time, sensor position (3,), yaw, roll, pitch; and the path length."""
    xy, s = rounded_polyline(WAYPOINTS, CORNER_RADIUS_M)
    t_acc = SPEED_MPS / ACCEL_MPS2
    t = np.arange(0.0, s[-1] / SPEED_MPS + 0.5 * t_acc, 1.0 / RATE_HZ)
    sk = np.where(t < t_acc, 0.5 * ACCEL_MPS2 * t**2, SPEED_MPS * (t - 0.5 * t_acc))
    sk = np.minimum(sk, s[-1])
    heading = np.unwrap(np.arctan2(*np.diff(xy, axis=0).T[::-1]))
    pos = np.column_stack(
        (
            np.interp(sk, s, xy[:, 0]),
            np.interp(sk, s, xy[:, 1]),
            0.9 + 0.03 * np.sin(2 * np.pi * 0.3 * t),
        )
    )
    yaw = np.interp(sk, s[1:], heading)
    roll = math.radians(3.0) * np.sin(2 * np.pi * 0.7 * t)
    pitch = math.radians(4.0) * np.sin(2 * np.pi * 0.45 * t + 1.0)
    return t, pos, yaw, roll, pitch, float(s[-1])


@pytest.fixture(scope="module")
def flight():
    t, pos, yaw, roll, pitch, length = trajectory()
    cid = p.connect(p.DIRECT)
    try:
        load_world(cid, load_world_spec("map1"))
        lidar = Lidar(cid, LidarConfig(range_noise_std_m=0.01), np.random.default_rng(7))
        scans = []
        for k in range(len(t)):
            c, s = math.cos(yaw[k]), math.sin(yaw[k])
            rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            scans.append(lidar.scan(t[k], pos[k], rz @ rotation_level(roll[k], pitch[k])))
    finally:
        p.disconnect(cid)
    truth = np.column_stack((pos[:, :2], yaw))
    return {
        "scans": scans,
        "roll": roll,
        "pitch": pitch,
        "height": pos[:, 2],
        "truth_rel": se2.between(truth[0], truth),  # sensor poses in the first scan's frame
        "length": length,
    }


def run_odometry(flight, level: bool, cfg: OdometryConfig | None = None):
    cfg = cfg or OdometryConfig()
    odo = ScanOdometry(cfg)
    poses = []
    for k, scan in enumerate(flight["scans"]):
        rl = rotation_level(flight["roll"][k], flight["pitch"][k]) if level else np.eye(3)
        poses.append(odo.register(level_scan(scan, rl, flight["height"][k], cfg)))
    err = np.array(poses) - flight["truth_rel"]
    err[:, 2] = se2.wrap_angle(err[:, 2])
    return odo, np.hypot(err[:, 0], err[:, 1]), np.abs(err[:, 2])


@pytest.fixture(scope="module")
def levelled(flight):
    return run_odometry(flight, level=True)


def test_path_is_what_the_drift_figures_assume(flight):
    assert 10.5 < flight["length"] < 12.0
    assert len(flight["scans"]) > 400
    assert abs(flight["truth_rel"][-1, 2]) < 1e-6  # two opposite turns: heading back to 0


def test_levelled_odometry_drift_is_small(flight, levelled):
    odo, trans_err, yaw_err = levelled
    length = flight["length"]
    assert trans_err[-1] < 0.01 * length  # < 1 % of the distance flown (0.8 % measured)
    assert trans_err.max() < 0.02 * length
    assert yaw_err.max() < math.radians(1.0)
    assert odo.num_degenerate == 0 and odo.num_scans == len(flight["scans"])
    assert 500 < odo.num_points_last <= 1081 and 0 < odo.num_source_last < odo.num_points_last
    assert np.all(odo.durations_s() > 0.0)


def test_sparser_map_voxels_drift_less(flight):
    """max_points_per_voxel = 10 (default 20) measured 2-5x less drift on six noise seeds."""
    _, trans_err, yaw_err = run_odometry(flight, True, OdometryConfig(max_points_per_voxel=10))
    assert trans_err[-1] < 0.005 * flight["length"]
    assert trans_err.max() < 0.01 * flight["length"]
    assert yaw_err.max() < math.radians(0.5)


def test_unlevelled_tilted_scans_are_worse(flight, levelled):
    _, trans_lev, yaw_lev = levelled
    _, trans_raw, yaw_raw = run_odometry(flight, level=False)
    assert trans_raw[-1] > 2.0 * trans_lev[-1]
    assert yaw_raw.max() > 2.0 * yaw_lev.max()


def test_first_scan_defines_the_frame(flight):
    odo = ScanOdometry(OdometryConfig())
    cfg = OdometryConfig()
    pose = odo.register(level_scan(flight["scans"][0], np.eye(3), 0.9, cfg))
    np.testing.assert_allclose(pose, 0.0, atol=1e-12)


def test_degenerate_scans_coast_then_hold(flight):
    cfg = OdometryConfig()
    odo = ScanOdometry(cfg)
    for k in range(40):  # up to speed along the corridor
        rl = rotation_level(flight["roll"][k], flight["pitch"][k])
        odo.register(level_scan(flight["scans"][k], rl, flight["height"][k], cfg))
    before = odo.pose
    step = se2.between(flight["truth_rel"][38], flight["truth_rel"][39])
    assert step[0] > 0.015  # moving ~2.4 cm per scan
    pose = odo.register(np.zeros((5, 3)))  # e.g. every beam lost in the open
    assert odo.degenerate_last and odo.num_degenerate == 1
    moved = se2.between(before, pose)
    assert moved[0] == pytest.approx(step[0], abs=0.01)  # constant-velocity prediction
    for _ in range(MAX_PREDICTED_SCANS + 3):
        held = odo.register(np.empty((0, 3)))
    np.testing.assert_allclose(odo.register(np.empty((0, 3))), held)  # holds, no runaway
    rl = rotation_level(flight["roll"][40], flight["pitch"][40])
    odo.register(level_scan(flight["scans"][40], rl, flight["height"][40], cfg))
    assert not odo.degenerate_last


def test_kiss_config_is_set_from_ours():
    cfg = OdometryConfig(voxel_size_m=0.15, max_points_per_voxel=7, max_range_m=25.0)
    kc = ScanOdometry(cfg).kiss_config
    assert kc.mapping.voxel_size == 0.15 and kc.mapping.max_points_per_voxel == 7
    assert kc.data.max_range == 25.0 and kc.data.min_range == cfg.min_range_m
    assert kc.data.deskew is False


# -- SE(2) -----------------------------------------------------------------------------


def random_poses(rng, n):
    return np.column_stack((rng.uniform(-5, 5, (n, 2)), rng.uniform(-np.pi, np.pi, n)))


def test_se2_matches_matrix_products():
    rng = np.random.default_rng(1)
    a, b = random_poses(rng, 50), random_poses(rng, 50)
    got = se2.compose(a, b)
    for i in range(50):
        m = se2.to_matrix(a[i]) @ se2.to_matrix(b[i])
        np.testing.assert_allclose(got[i], se2.from_matrix(m), atol=1e-12)
        np.testing.assert_allclose(se2.from_matrix(se2.to_matrix(a[i], dim=4)), a[i], atol=1e-12)


def test_se2_round_trips():
    rng = np.random.default_rng(2)
    a, b = random_poses(rng, 100), random_poses(rng, 100)
    np.testing.assert_allclose(se2.compose(a, se2.between(a, b)), b, atol=1e-12)
    np.testing.assert_allclose(se2.compose(se2.inverse(a), a), 0.0, atol=1e-12)
    np.testing.assert_allclose(se2.inverse(se2.inverse(a)), a, atol=1e-12)
    np.testing.assert_allclose(se2.between(a, b), se2.compose(se2.inverse(a), b), atol=1e-12)
    assert se2.compose(a[0], b[0]).shape == (3,)


def test_between_is_expressed_in_the_first_frame():
    facing_north = np.array([1.0, 2.0, np.pi / 2])
    ahead = np.array([1.0, 2.5, np.pi / 2 + 0.1])  # 0.5 m further north
    np.testing.assert_allclose(se2.between(facing_north, ahead), [0.5, 0.0, 0.1], atol=1e-12)
    assert se2.wrap_angle(3 * np.pi) == pytest.approx(-np.pi)
    pts = se2.transform_points(facing_north, np.array([[1.0, 0.0]]))
    np.testing.assert_allclose(pts, [[1.0, 3.0]], atol=1e-12)


# -- keyframes ---------------------------------------------------------------------------


def test_keyframe_fires_at_distance():
    sel = KeyframeSelector(KeyframeConfig(distance_m=0.3, angle_deg=10.0, max_interval_s=60.0))
    first = sel.update(0.0, [0.0, 0.0, 0.0])
    assert first.reason == "first" and first.relative is None and first.index == 0
    fired = [(i, kf) for i in range(1, 80) if (kf := sel.update(0.01 * i, [0.01 * i, 0, 0]))]
    assert [i for i, _ in fired] == [30, 60]
    assert all(kf.reason == "distance" for _, kf in fired)
    np.testing.assert_allclose(fired[1][1].relative, [0.3, 0.0, 0.0], atol=1e-12)
    assert sel.count == 3


def test_keyframe_fires_at_angle_and_interval():
    sel = KeyframeSelector(KeyframeConfig(distance_m=1.0, angle_deg=10.0, max_interval_s=1.0))
    sel.update(0.0, [2.0, 1.0, 0.0])
    assert sel.update(0.1, [2.0, 1.0, math.radians(9.9)]) is None
    kf = sel.update(0.2, [2.0, 1.0, math.radians(-10.0)])
    assert kf.reason == "angle"
    assert kf.relative[2] == pytest.approx(math.radians(-10.0))
    assert sel.update(1.1, [2.0, 1.0, math.radians(-10.0)]) is None
    kf = sel.update(1.2, [2.0, 1.0, math.radians(-10.0)])
    assert kf.reason == "interval" and kf.index == 2


def test_keyframe_relative_motion_in_previous_frame():
    sel = KeyframeSelector(KeyframeConfig(distance_m=0.3))
    sel.update(0.0, [1.0, 1.0, np.pi / 2])  # facing +y
    kf = sel.update(0.5, [0.9, 1.4, np.pi / 2 + 0.2])  # 0.4 m ahead, 0.1 m to its left
    np.testing.assert_allclose(kf.relative, [0.4, 0.1, 0.2], atol=1e-12)
    np.testing.assert_allclose(se2.compose([1.0, 1.0, np.pi / 2], kf.relative), kf.pose)
