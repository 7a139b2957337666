"""Simulated LIDAR against small inline pybullet scenes (DIRECT mode)."""

import math

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from slam_uav.config import LidarConfig
from slam_uav.sim.collision_groups import SENSOR_RAY_MASK, VEHICLE_GROUP, VEHICLE_MASK
from slam_uav.sim.lidar import Lidar

SIGMA = 0.01
ORIGIN = np.array([0.0, 0.0, 1.0])
LEVEL = np.eye(3)


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def box(cid, center, half_extents, mass=0.0):
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents, physicsClientId=cid)
    return p.createMultiBody(mass, shape, basePosition=center, physicsClientId=cid)


def wall_x(cid, surface_x, half_y=20.0):
    """A wall whose near face is the plane x = surface_x (facing the origin)."""
    return box(cid, [surface_x + 0.1, 0.0, 1.0], [0.1, half_y, 3.0])


def floor(cid, half=40.0):
    """Floor whose top face is z = 0."""
    return box(cid, [0.0, 0.0, -0.1], [half, half, 0.1])


def make(cid, seed=0, **kw):
    return Lidar(cid, LidarConfig(**kw), np.random.default_rng(seed))


def test_beam_layout_matches_hokuyo(client):
    lidar = make(client)
    scan = lidar.scan(0.0, ORIGIN, LEVEL)
    assert scan.ranges_m.shape == (1081,)
    assert scan.angle_increment_rad == pytest.approx(math.radians(0.25))
    assert scan.angles_rad[0] == pytest.approx(-math.radians(135.0))
    assert scan.angles_rad[-1] == pytest.approx(math.radians(135.0))
    assert scan.angles_rad[540] == pytest.approx(0.0, abs=1e-12)
    assert scan.range_min_m == 0.1 and scan.range_max_m == 30.0


def test_empty_world_is_all_inf(client):
    scan = make(client).scan(0.0, ORIGIN, LEVEL)
    assert np.all(np.isinf(scan.ranges_m))


def test_range_to_known_wall_within_noise(client):
    wall_x(client, 5.0)
    scan = make(client).scan(1.5, ORIGIN, LEVEL)
    assert scan.t == 1.5
    a = scan.angles_rad
    front = np.abs(a) < math.radians(60.0)
    expected = 5.0 / np.cos(a[front])
    err = scan.ranges_m[front] - expected
    n = err.size
    assert n > 400
    assert abs(err.mean()) < 3 * SIGMA / math.sqrt(n)
    assert np.all(np.abs(err) < 5 * SIGMA)
    assert 0.7 * SIGMA < err.std() < 1.3 * SIGMA  # noise really is applied
    # beams pointing away from the only wall see nothing: inf, not range_max
    back = np.abs(a) > math.radians(100.0)
    assert np.all(np.isinf(scan.ranges_m[back]))


def test_noise_free_ranges_are_exact(client):
    wall_x(client, 5.0)
    lidar = make(client, range_noise_std_m=0.0)
    r = lidar.scan(0.0, ORIGIN, LEVEL).ranges_m
    front = np.abs(lidar.angles_rad) < math.radians(60.0)
    np.testing.assert_allclose(r[front], 5.0 / np.cos(lidar.angles_rad[front]), atol=1e-9)


def test_max_range_boundary(client):
    wall_x(client, 29.5, half_y=2.0)
    near = make(client).scan(0.0, ORIGIN, LEVEL).ranges_m
    assert abs(near[540] - 29.5) < 5 * SIGMA
    assert near[540] <= 30.0

    cid2 = p.connect(p.DIRECT)
    try:
        wall_x(cid2, 31.0, half_y=2.0)
        far = make(cid2).scan(0.0, ORIGIN, LEVEL).ranges_m
    finally:
        p.disconnect(cid2)
    assert np.all(np.isinf(far))


def test_noise_never_exceeds_limits(client):
    wall_x(client, 29.995, half_y=3.0)  # noise would push half the beams past 30 m
    scan = make(client, range_noise_std_m=0.05).scan(0.0, ORIGIN, LEVEL)
    hits = np.isfinite(scan.ranges_m)
    assert hits.sum() > 5
    assert np.all(scan.ranges_m[hits] <= 30.0)
    assert np.any(scan.ranges_m[hits] == 30.0)


def test_counter_clockwise_ordering(client):
    box(client, [0.0, 3.1, 1.0], [0.5, 0.1, 3.0])  # left (+y), near face at y = 3
    lidar = make(client, range_noise_std_m=0.0)
    r = lidar.scan(0.0, ORIGIN, LEVEL).ranges_m
    left = int(np.argmin(np.abs(lidar.angles_rad - math.pi / 2)))
    right = int(np.argmin(np.abs(lidar.angles_rad + math.pi / 2)))
    assert lidar.angles_rad[left] == pytest.approx(math.pi / 2)
    assert r[left] == pytest.approx(3.0, abs=1e-9)
    assert np.isinf(r[right])
    assert np.isinf(r[540])
    hit_angles = lidar.angles_rad[np.isfinite(r)]
    assert np.all(hit_angles > 0.0)


def test_yawed_sensor_rotates_beams(client):
    box(client, [0.0, 3.1, 1.0], [0.5, 0.1, 3.0])  # wall on the world's left
    lidar = make(client, range_noise_std_m=0.0)
    yaw90 = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    r = lidar.scan(0.0, ORIGIN, yaw90).ranges_m
    assert r[540] == pytest.approx(3.0, abs=1e-9)  # sensor +x now points at world +y


def test_pitched_down_beams_hit_floor(client):
    floor(client)
    wall_x(client, 10.0)
    lidar = make(client, range_noise_std_m=0.0)
    level = lidar.scan(0.0, ORIGIN, LEVEL).ranges_m
    assert level[540] == pytest.approx(10.0)
    pitch = math.radians(20.0)
    down = Rotation.from_euler("y", pitch).as_matrix()  # +pitch about y: nose down
    r = lidar.scan(0.0, ORIGIN, down).ranges_m
    assert r[540] == pytest.approx(ORIGIN[2] / math.sin(pitch), abs=1e-9)
    # the side beams (+-90 deg) lie on the pitch axis and stay level: they see nothing
    side = np.abs(np.abs(lidar.angles_rad) - math.pi / 2) < 1e-9
    assert np.all(np.isinf(r[side]))


def test_rays_ignore_vehicle_group(client):
    wall_x(client, 5.0)
    vehicle = box(client, [1.0, 0.0, 1.0], [0.3, 0.3, 0.3], mass=1.0)
    p.setCollisionFilterGroupMask(vehicle, -1, VEHICLE_GROUP, VEHICLE_MASK, physicsClientId=client)
    # control: the vehicle box does block a ray that does not mask its group out
    (unmasked,) = p.rayTest([0, 0, 1], [30, 0, 1], physicsClientId=client)
    assert unmasked[0] == vehicle
    (masked,) = p.rayTest(
        [0, 0, 1], [30, 0, 1], collisionFilterMask=SENSOR_RAY_MASK, physicsClientId=client
    )
    assert masked[0] != vehicle
    r = make(client, range_noise_std_m=0.0).scan(0.0, ORIGIN, LEVEL).ranges_m
    assert r[540] == pytest.approx(5.0, abs=1e-9)


def test_obstacle_in_default_group_is_seen(client):
    wall_x(client, 5.0)
    box(client, [1.0, 0.0, 1.0], [0.3, 0.3, 0.3], mass=1.0)  # dynamic body, default group
    r = make(client, range_noise_std_m=0.0).scan(0.0, ORIGIN, LEVEL).ranges_m
    assert r[540] == pytest.approx(0.7, abs=1e-9)


def test_same_seed_same_scan(client):
    wall_x(client, 5.0)
    floor(client)
    tilt = Rotation.from_euler("xyz", [5, -8, 30], degrees=True).as_matrix()
    a = make(client, seed=7)
    b = make(client, seed=7)
    c = make(client, seed=8)
    for k in range(3):
        ra = a.scan(k, ORIGIN, tilt).ranges_m
        rb = b.scan(k, ORIGIN, tilt).ranges_m
        rc = c.scan(k, ORIGIN, tilt).ranges_m
        np.testing.assert_array_equal(ra, rb)
        assert not np.array_equal(ra, rc)


def test_scan_array_is_read_only(client):
    scan = make(client).scan(0.0, ORIGIN, LEVEL)
    with pytest.raises(ValueError):
        scan.ranges_m[0] = 1.0


def test_points_sensor_roundtrip(client):
    wall_x(client, 5.0)
    scan = make(client, range_noise_std_m=0.0).scan(0.0, ORIGIN, LEVEL)
    pts = scan.points_sensor()
    assert pts.shape[0] == np.isfinite(scan.ranges_m).sum()
    np.testing.assert_allclose(pts[:, 0], 5.0, atol=1e-9)


def test_full_circle_does_not_duplicate_end_beam(client):
    lidar = make(client, beams=360, fov_deg=360.0)
    assert lidar.angle_increment_rad == pytest.approx(math.radians(1.0))
    assert lidar.angles_rad[0] == pytest.approx(-math.pi)
    assert lidar.angles_rad[-1] == pytest.approx(math.pi - math.radians(1.0))


def test_too_many_rays_rejected(client):
    cfg = LidarConfig.model_construct(**{**LidarConfig().model_dump(), "beams": 16384})
    with pytest.raises(ValueError, match="16383"):
        Lidar(client, cfg, np.random.default_rng(0))


def test_largest_batch_still_returns_every_beam(client):
    wall_x(client, 5.0)
    lidar = make(client, beams=16383, fov_deg=90.0, range_noise_std_m=0.0)
    r = lidar.scan(0.0, ORIGIN, LEVEL).ranges_m
    assert r.shape == (16383,)
    np.testing.assert_allclose(r, 5.0 / np.cos(lidar.angles_rad), atol=1e-9)


def test_segmented_cast_equals_one_full_length_cast():
    """The short-first-segment optimisation must not change a single range (map2, tilted too)."""
    from scipy.spatial.transform import Rotation

    from slam_uav.sim.world import load_world
    from slam_uav.world.world_spec import load_world_spec

    cid = p.connect(p.DIRECT)
    try:
        spec = load_world_spec("map2")
        load_world(cid, spec)
        base = LidarConfig(range_noise_std_m=0.0)
        whole = Lidar(
            cid, base.model_copy(update={"first_segment_m": 0.0}), np.random.default_rng(0)
        )
        split = Lidar(
            cid, base.model_copy(update={"first_segment_m": 4.0}), np.random.default_rng(0)
        )
        rng = np.random.default_rng(7)
        for start in spec.starts:
            origin = np.array([start.x, start.y, 0.9])
            rot = Rotation.from_euler(
                "xyz", [*rng.uniform(-0.2, 0.2, 2), start.yaw_rad]
            ).as_matrix()
            a, b = whole.cast(origin, rot), split.cast(origin, rot)
            assert np.array_equal(np.isinf(a), np.isinf(b))
            finite = np.isfinite(a)
            # Bullet's ray/box precision depends on ray length: sub-mm, far below the 1 cm noise
            assert np.abs(a[finite] - b[finite]).max() < 1e-3
            assert finite.sum() > 500
    finally:
        p.disconnect(cid)
