"""The repeatable point-to-plane ICP: open3d's answer where open3d is sure, the same bits on
every call, and a lone unconstrained motion left at zero."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from slam_uav.config import LidarConfig
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.world import load_world
from slam_uav.slam import loop_closure as lc
from slam_uav.slam.point_to_plane import icp_point_to_plane
from slam_uav.world.world_spec import load_world_spec

LIDAR_Z_M = 0.4


def _clouds(source_xy: np.ndarray, target_xy: np.ndarray):
    """The loop closure's extruded clouds and the target's horizontal normals (open3d's)."""
    o3d = lc.import_open3d()
    src = lc._extruded_cloud(o3d, np.asarray(source_xy, dtype=np.float64))
    tgt = lc._with_wall_normals(o3d, lc._extruded_cloud(o3d, np.asarray(target_xy, dtype=float)))
    return np.asarray(src.points), np.asarray(tgt.points), np.asarray(tgt.normals), src, tgt


def _scan(lidar: Lidar, pose) -> np.ndarray:
    origin = np.array([pose[0], pose[1], LIDAR_Z_M])
    rot = Rotation.from_euler("z", pose[2]).as_matrix()
    return lidar.scan(0.0, origin, rot).points_sensor()[:, :2]


@pytest.fixture(scope="module")
def scan_pairs():
    """Pairs of body-frame scans (1 cm noise) in map2, 0.2-0.8 m and up to 20 deg apart, with
    the second pose in the first's frame: well-conditioned rooms and an ill-posed pair."""
    cid = p.connect(p.DIRECT)
    try:
        load_world(cid, load_world_spec("map2"))
        lidar = Lidar(cid, LidarConfig(range_noise_std_m=0.01), np.random.default_rng(0))
        rng = np.random.default_rng(3)
        pairs = []
        for a in ((5.0, 5.0, 0.3), (12.0, 8.0, -1.2), (20.0, 14.0, 2.5), (8.0, 20.0, 0.0)):
            step = rng.uniform([-0.6, -0.6, -0.35], [0.6, 0.6, 0.35])
            b = np.array(a) + step
            c, s = math.cos(a[2]), math.sin(a[2])
            rel = np.array([c * step[0] + s * step[1], -s * step[0] + c * step[1], step[2]])
            pairs.append((_scan(lidar, b), _scan(lidar, a), rel))
        return pairs
    finally:
        p.disconnect(cid)


def test_equals_open3d_where_open3d_is_sure(scan_pairs):
    """From a guess 10 cm / 2 deg off, the result is open3d 0.20's to 1e-11 in every entry (the
    loop closure rounds to 1e-9): the same pairs, system and stopping rule."""
    o3d = lc.import_open3d()
    reg = o3d.pipelines.registration
    criteria = reg.ICPConvergenceCriteria(
        relative_fitness=1e-6, relative_rmse=1e-6, max_iteration=lc.ICP_MAX_ITERATIONS
    )
    for source_xy, target_xy, rel in scan_pairs:
        src_pts, tgt_pts, normals, src, tgt = _clouds(source_xy, target_xy)
        init = lc.matrix_from_se2(rel + np.array([0.1, -0.05, math.radians(2.0)]))
        theirs = reg.registration_icp(
            src, tgt, 0.5, init, reg.TransformationEstimationPointToPlane(), criteria
        )
        ours = icp_point_to_plane(src_pts, tgt_pts, normals, 0.5, init, 1e-6, 1e-6, 50)
        assert np.abs(ours.transformation - np.asarray(theirs.transformation)).max() < 1e-11
        assert ours.fitness == pytest.approx(theirs.fitness, abs=1e-12)
        assert ours.inlier_rmse_m == pytest.approx(theirs.inlier_rmse, abs=1e-11)
        delta, _, _ = lc.project_se2(ours.transformation)
        assert np.hypot(*(delta[:2] - rel[:2])) < 0.03  # and it found the truth


def test_same_bits_on_every_call(scan_pairs):
    """Also from a guess 1.5 m and 40 deg off, where the fit is poor and ill-conditioned
    (open3d's own answer varied by up to centimetres there, call to call)."""
    source_xy, target_xy, rel = scan_pairs[1]
    src_pts, tgt_pts, normals, *_ = _clouds(source_xy, target_xy)
    for offset in ((0.1, 0.0, 0.02), (1.5, -1.0, math.radians(40.0))):
        init = lc.matrix_from_se2(rel + np.array(offset))
        runs = {
            (r.transformation.tobytes(), r.fitness, r.inlier_rmse_m, r.iterations)
            for r in (
                icp_point_to_plane(src_pts.copy(), tgt_pts.copy(), normals.copy(), 0.5, init)
                for _ in range(15)
            )
        }
        assert len(runs) == 1


def test_an_unconstrained_motion_stays_zero():
    """Walls only (horizontal normals): the height is constrained by nothing and stays the
    guess's, while x, y and yaw are found."""
    xy = np.array(
        [[x, 0.0] for x in np.linspace(0, 4, 41)] + [[0.0, y] for y in np.linspace(0, 3, 31)]
    )
    src_pts, tgt_pts, normals, *_ = _clouds(xy - np.array([0.05, -0.04]), xy)
    init = np.eye(4)
    init[2, 3] = 0.07
    out = icp_point_to_plane(src_pts, tgt_pts, normals, 0.3, init)
    assert out.transformation[2, 3] == pytest.approx(0.07, abs=1e-12)
    assert out.transformation[:2, 3] == pytest.approx([0.05, -0.04], abs=1e-6)
    assert out.fitness > 0.95


def test_no_pairs_gives_the_guess_and_zero_fitness():
    far = np.array([[100.0, 100.0, 0.0], [101.0, 100.0, 0.0]])
    near = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    normals = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    out = icp_point_to_plane(far, near, normals, 0.5, np.eye(4))
    assert out.fitness == 0.0 and out.inlier_rmse_m == 0.0
    assert np.array_equal(out.transformation, np.eye(4))
