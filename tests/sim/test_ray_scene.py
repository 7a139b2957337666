"""The ray scene (the static world copied into one triangle mesh) gives the sensors the same
geometry as the physics client."""

import math

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from slam_uav.config import LidarConfig, UwbConfig, load_config
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.ray_scene import RayScene, static_world_mesh
from slam_uav.sim.simulator import Simulator
from slam_uav.sim.uwb import UwbRadio
from slam_uav.sim.world import load_world
from slam_uav.world.world_source import resolve_world
from slam_uav.world.world_spec import Box


@pytest.fixture(scope="module")
def map2():
    spec = resolve_world("map2")
    cid = p.connect(p.DIRECT)
    world = load_world(cid, spec)
    scene = RayScene(cid, [world.body_id])
    yield spec, cid, scene, world.body_id
    scene.close()
    p.disconnect(cid)


def _free_poses(spec, n, seed):
    """Random sensor poses in the world's bounds, 5 cm clear of every solid, tilted up to
    20 deg so that some beams reach the floor and the ceiling."""
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = spec.bounds_xy()
    solids = spec.solids()
    poses = []
    while len(poses) < n:
        pos = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(0.2, 2.3)])
        if min(float(s.distance_xy(pos[0], pos[1])) for s in solids) < 0.05:
            continue
        tilt = rng.uniform(-0.35, 0.35, 2)
        yaw = rng.uniform(-math.pi, math.pi)
        poses.append((pos, Rotation.from_euler("xyz", [*tilt, yaw]).as_matrix()))
    return poses


def _box_ranges(boxes, origin, dirs):
    """Exact ray/box distances (slab method), inf where no box is hit."""
    best = np.full(len(dirs), np.inf)
    for b in boxes:
        c, s = math.cos(b.yaw_rad), math.sin(b.yaw_rad)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        o = (origin - np.array(b.center)) @ rz
        d = dirs @ rz
        h = np.array(b.half_extents)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-h - o) / d, (h - o) / d
        near = np.nanmax(np.minimum(t1, t2), axis=1)
        far = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (far >= near) & (near > 0.0)
        best = np.where(hit & (near < best), near, best)
    return best


def test_mesh_ranges_equal_exact_box_intersections(map2):
    """Beams whose first hit is a box (wall, cube, barrier, floor, ceiling) read the exact
    distance; beams that may touch a person (a 32-sided hull, not a box) are left out."""
    spec, _, scene, _ = map2
    boxes = [s for s in spec.solids() if isinstance(s, Box)]
    boxes += [spec.floor_box(), spec.ceiling_box()]
    cylinders = [s for s in spec.solids() if not isinstance(s, Box)]
    lidar = Lidar(scene.client, LidarConfig(), np.random.default_rng(0))
    errors = []
    for pos, rot in _free_poses(spec, 40, seed=3):
        dirs = lidar.directions_sensor @ rot.T
        exact = _box_ranges(boxes, pos, dirs)
        near_person = np.zeros(len(dirs), dtype=bool)
        for cyl in cylinders:  # beams passing within 0.1 m of a person's axis-aligned bounds
            x0, y0, x1, y1 = cyl.aabb_xy()
            for t in np.linspace(0.0, 30.0, 301):
                q = pos + t * dirs
                near_person |= (
                    (q[:, 0] > x0 - 0.1) & (q[:, 0] < x1 + 0.1)
                    & (q[:, 1] > y0 - 0.1) & (q[:, 1] < y1 + 0.1)
                    & (t < exact)
                )  # fmt: skip
        keep = ~near_person & (exact > 0.1) & (exact < 30.0)
        got = lidar.cast(pos, rot)[keep]
        errors.append(np.where(np.isfinite(got), np.abs(got - exact[keep]), np.inf))
    err = np.concatenate(errors)
    assert err.size > 20_000
    assert np.percentile(err, 99.9) < 1e-4
    assert np.mean(err > 1e-3) < 1e-3


def test_mesh_and_physics_client_agree_including_people(map2):
    spec, cid, scene, _ = map2
    on_mesh = Lidar(scene.client, LidarConfig(), np.random.default_rng(0))
    on_physics = Lidar(cid, LidarConfig(), np.random.default_rng(0))
    agree = total = 0
    for pos, rot in _free_poses(spec, 30, seed=4):
        a, b = on_mesh.cast(pos, rot), on_physics.cast(pos, rot)
        fa, fb = np.isfinite(a), np.isfinite(b)
        agree += int(np.sum(fa & fb & (np.abs(a - b) < 2e-3)) + np.sum(~fa & ~fb))
        total += len(a)
    assert agree / total > 0.995


def test_uwb_line_of_sight_is_the_same_on_both(map2):
    spec, cid, scene, _ = map2
    ids = [a.id for a in spec.anchors]
    anchors = np.array([a.position for a in spec.anchors], dtype=float)
    on_mesh = UwbRadio(scene.client, UwbConfig(), ids, anchors, np.random.default_rng(0))
    on_physics = UwbRadio(cid, UwbConfig(), ids, anchors, np.random.default_rng(0))
    flags = [
        (on_mesh.line_of_sight(pos), on_physics.line_of_sight(pos))
        for pos, _ in _free_poses(spec, 60, seed=5)
    ]
    mesh, physics = (np.concatenate(f) for f in zip(*flags, strict=True))
    assert 0.1 < mesh.mean() < 0.9  # both kinds occur
    assert np.mean(mesh == physics) > 0.99


def test_people_are_mirrored_as_the_physics_hull(map2):
    spec, cid, _, body = map2
    vertices, triangles = static_world_mesh(cid, [body])
    people = [s for s in spec.solids() if not isinstance(s, Box)]
    assert people
    person = people[0]
    x, y, _ = person.center
    inside = (np.hypot(vertices[:, 0] - x, vertices[:, 1] - y) <= person.radius + 1e-9).sum()
    assert inside == 64  # 32 sides, top and bottom ring
    assert triangles.max() < len(vertices)


def test_unsupported_geometry_is_refused():
    cid = p.connect(p.DIRECT)
    try:
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=0.5, physicsClientId=cid)
        body = p.createMultiBody(0.0, shape, physicsClientId=cid)
        with pytest.raises(ValueError, match="geometry type"):
            static_world_mesh(cid, [body])
    finally:
        p.disconnect(cid)


@pytest.mark.parametrize("rays", ["mesh", "physics"])
def test_simulator_scans_on_either_scene(rays):
    cfg = load_config(None, [f"physics.sensor_rays={rays}"])
    with Simulator(resolve_world("map1"), cfg, 0, seed=0) as sim:
        assert (sim.ray_scene is not None) == (rays == "mesh")
        scan = None
        while scan is None:
            scan = sim.step().scan
    hits = np.isfinite(scan.ranges_m)
    assert hits.mean() > 0.9  # a closed room: nearly every beam returns
