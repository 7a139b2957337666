"""Loop closure: candidate gates, SE(2) projection, and scan registration on map1 scans."""

import math
import subprocess
import sys

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from slam_uav.config import LidarConfig, LoopClosureConfig
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.world import load_world
from slam_uav.slam.loop_closure import (
    ScanStore,
    find_candidates,
    matrix_from_se2,
    position_sigma_m,
    project_se2,
    register_scans,
    voxel_downsample_xy,
)
from slam_uav.slam.se2 import wrap_angle
from slam_uav.world.world_spec import load_world_spec

LIDAR_Z_M = 1.0
# Room A of map1 (x 0-10, y 0-6): sees into the corridor and room B through doors.
POSE_A = np.array([4.0, 3.5, 0.5])
POSE_B = POSE_A + np.array([0.4 * math.cos(0.3), 0.4 * math.sin(0.3), math.radians(8.0)])
POSE_ELSEWHERE = np.array([10.0, 11.5, 0.5])  # room D, north of the corridor
GUESS_ERROR = np.array([0.15, -0.1, math.radians(3.0)])


def relative_pose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose of world pose ``b`` in the frame of world pose ``a``, (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[:2] - a[:2]
    return np.array([c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[2] - a[2])])


@pytest.fixture(scope="module")
def scans():
    """Body-frame 2D scans (1 cm range noise) from POSE_A, POSE_B and POSE_ELSEWHERE."""
    cid = p.connect(p.DIRECT)
    try:
        load_world(cid, load_world_spec("map1"))
        lidar = Lidar(cid, LidarConfig(range_noise_std_m=0.01), np.random.default_rng(0))
        out = {}
        for name, pose in (("a", POSE_A), ("b", POSE_B), ("elsewhere", POSE_ELSEWHERE)):
            origin = np.array([pose[0], pose[1], LIDAR_Z_M])
            rot = Rotation.from_euler("z", pose[2]).as_matrix()
            out[name] = lidar.scan(0.0, origin, rot).points_sensor()[:, :2]
        return out
    finally:
        p.disconnect(cid)


@pytest.fixture(scope="module")
def store(scans):
    s = ScanStore()
    s.add(0, scans["a"])
    s.add(1, scans["b"])
    s.add(2, scans["elsewhere"])
    return s


# --------------------------------------------------------------------------- registration


@pytest.mark.parametrize("stored", [False, True], ids=["raw", "stored"])
def test_same_place_registers_to_truth(scans, store, stored):
    truth = relative_pose(POSE_A, POSE_B)  # source = B's body frame, target = A's
    src, tgt = (
        (store.get(1).points_xy, store.get(0).points_xy) if stored else (scans["b"], scans["a"])
    )
    res = register_scans(src, tgt, truth + GUESS_ERROR, LoopClosureConfig())
    assert res.accepted, res.reason
    assert res.reason == "ok"
    assert np.hypot(*(res.delta[:2] - truth[:2])) < 0.02
    assert abs(math.degrees(wrap_angle(res.delta[2] - truth[2]))) < 0.5
    assert res.fitness >= 0.9
    assert res.inlier_rmse < 0.05
    assert res.correction_m == pytest.approx(np.hypot(*GUESS_ERROR[:2]), abs=0.02)


def test_wrong_place_is_rejected(scans):
    guess = relative_pose(POSE_A, POSE_B) + GUESS_ERROR
    res = register_scans(scans["elsewhere"], scans["a"], guess, LoopClosureConfig())
    assert not res.accepted
    assert res.reason != "ok"


def test_guess_that_disagrees_with_the_result_is_rejected(scans):
    truth = relative_pose(POSE_A, POSE_B)
    cfg = LoopClosureConfig(max_correction_m=0.1)  # the guess is 0.18 m off
    res = register_scans(scans["b"], scans["a"], truth + GUESS_ERROR, cfg)
    assert not res.accepted
    assert res.reason.startswith("correction")
    assert np.hypot(*(res.delta[:2] - truth[:2])) < 0.02  # the answer itself is still right


def test_too_few_points_is_rejected_without_icp(scans):
    res = register_scans(scans["b"][:5], scans["a"], np.zeros(3), LoopClosureConfig())
    assert not res.accepted
    assert "too few points" in res.reason
    np.testing.assert_array_equal(res.delta, np.zeros(3))


# --------------------------------------------------------------------------- storage


def test_store_downsamples_and_keeps_body_frame(scans, store):
    raw = scans["a"]
    kept = store.get(0).points_xy
    assert kept.shape[1] == 2 and 0 < kept.shape[0] < raw.shape[0]
    assert kept.dtype == np.float32
    # every stored point is the centroid of raw points in its 5 cm voxel: near a raw point
    d = np.min(np.linalg.norm(kept[:, None, :] - raw[None, :, :], axis=2), axis=1)
    assert d.max() < 0.05 * math.sqrt(2)
    assert 0 in store and 5 not in store and len(store) == 3
    with pytest.raises(KeyError):
        store.get(5)


def test_voxel_downsample_averages_per_cell():
    pts = np.array([[0.01, 0.01], [0.03, 0.03], [0.26, 0.01], [np.nan, 0.0]])
    out = voxel_downsample_xy(pts, 0.1)
    np.testing.assert_allclose(out, [[0.02, 0.02], [0.26, 0.01]])


# --------------------------------------------------------------------------- candidates


def _line_of_keyframes(k: int) -> np.ndarray:
    """Keyframe i at (0.1 i, 0), heading 0."""
    return np.column_stack((0.1 * np.arange(k), np.zeros(k), np.zeros(k)))


def test_candidates_respect_radius_gap_and_order():
    poses = _line_of_keyframes(100)
    cfg = LoopClosureConfig(search_radius_m=0.25, min_keyframe_gap=30)
    cov = np.diag([0.01, 0.01, 0.001])
    # back near keyframe 20 (x = 2.0) at keyframe index 99
    got = find_candidates(99, np.array([2.02, 0.0, 0.0]), cov, poses, cfg)
    assert got == [20, 21, 19, 22, 18]  # nearest first, all within 0.25 m
    # the gap: at index 50 only keyframes <= 20 qualify
    assert find_candidates(50, np.array([2.02, 0.0, 0.0]), cov, poses, cfg) == [20, 19, 18]
    # too early for any: index 29 < gap
    assert find_candidates(29, np.array([0.0, 0.0, 0.0]), cov, poses, cfg) == []
    # nothing within the radius
    assert find_candidates(99, np.array([2.0, 1.0, 0.0]), cov, poses, cfg) == []


def test_candidates_need_a_confident_estimate():
    poses = _line_of_keyframes(100)
    cfg = LoopClosureConfig(search_radius_m=0.25, min_keyframe_gap=30, max_position_sigma_m=0.5)
    here = np.array([2.0, 0.0, 0.0])
    confident = np.diag([0.2**2, 0.45**2, 1.0])  # yaw variance does not gate
    assert find_candidates(99, here, confident, poses, cfg)
    # a large sigma along a rotated direction: the largest eigenvalue gates, not the diagonal
    r = Rotation.from_euler("z", 45, degrees=True).as_matrix()[:2, :2]
    xy = r @ np.diag([0.6**2, 0.1**2]) @ r.T
    assert np.sqrt(np.diag(xy)).max() < 0.5 < position_sigma_m(np.pad(xy, (0, 1)))
    rotated = np.pad(xy, (0, 1))
    assert find_candidates(99, here, rotated, poses, cfg) == []
    assert find_candidates(99, here, np.full((3, 3), np.nan), poses, cfg) == []
    assert (
        find_candidates(99, here, confident, poses, cfg.model_copy(update={"enabled": False})) == []
    )


# --------------------------------------------------------------------------- SE(2)


def test_se2_round_trip():
    delta = np.array([1.5, -0.7, math.radians(170.0)])
    t = matrix_from_se2(delta)
    np.testing.assert_allclose(
        t[:3, :3] @ [1.0, 0.0, 0.0], [math.cos(delta[2]), math.sin(delta[2]), 0]
    )
    got, tilt, dz = project_se2(t)
    np.testing.assert_allclose(got, delta, atol=1e-12)
    assert tilt == pytest.approx(0.0, abs=1e-12) and dz == 0.0


def test_se2_projection_reports_tilt_and_z():
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("ZYX", [-2.0, 0.0, math.radians(3.0)]).as_matrix()
    t[:3, 3] = [0.3, 0.4, 0.05]
    delta, tilt, dz = project_se2(t)
    np.testing.assert_allclose(delta, [0.3, 0.4, -2.0], atol=1e-12)
    assert tilt == pytest.approx(math.radians(3.0))
    assert dz == pytest.approx(0.05)


def test_importing_the_module_does_not_import_open3d():
    code = "import sys, slam_uav.slam.loop_closure; assert 'open3d' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_registration_is_bit_for_bit_repeatable(scans):
    """open3d's threaded ICP varies in the last bits between calls; the result we use does
    not (a seed's mission must repeat exactly)."""
    truth = relative_pose(POSE_A, POSE_B)
    results = {
        (lambda r: (r.delta.tobytes(), r.fitness, r.inlier_rmse))(
            register_scans(scans["b"], scans["a"], truth + GUESS_ERROR, LoopClosureConfig())
        )
        for _ in range(40)
    }
    assert len(results) == 1
