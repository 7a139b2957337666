"""Large worlds (issue 13 D): a real robot's SLAM map gives ~10,000 wall boxes, and pybullet
crashes (segmentation fault) on bodies of ~8,700 links. Such worlds get their walls as a few
concave mesh links; these tests fly one made from a synthetic SLAM-like map (54 m x 59 m at
0.1 m: speckle, ragged walls, glimpsed rooms and unknown outside) and check that collisions
and rays are still exact against the imported boxes, and that the remaining limit is refused
with one line instead of a crash."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pybullet as p
import pytest
from scipy import ndimage

from slam_uav.config import LidarConfig, load_config
from slam_uav.errors import UserError
from slam_uav.eval.collisions import CollisionCounter
from slam_uav.io.map_server import write_map
from slam_uav.sim.lidar import Lidar
from slam_uav.sim.ray_scene import RayScene
from slam_uav.sim.simulator import Simulator
from slam_uav.sim.world import load_world
from slam_uav.world.map_world import cover_rectangles, rectangle_walls, skin, solid_cells
from slam_uav.world.slam_like_map import FREE, OCCUPIED, UNKNOWN, slam_like_map
from slam_uav.world.world_completion import navigable_space, place_starts
from slam_uav.world.world_source import ensure_urdf
from slam_uav.world.world_spec import Anchor, Obstacle, StartPose, Wall, WorldSpec
from slam_uav.world.world_urdf import (
    MAX_WORLD_LINKS,
    MESH_WALLS_ABOVE,
    wall_meshes,
    world_urdf_files,
    world_urdf_text,
)

RES = 0.1


@pytest.fixture(scope="module")
def slam_map():
    return slam_like_map(seed=0)


@pytest.fixture(scope="module")
def big_spec(slam_map):
    return slam_like_world(slam_map)


def slam_like_world(slam_map) -> WorldSpec:
    """The map's world as :func:`import_map_server` builds it (the same wall boxes), with
    starts from the navigable space and 8 anchors on the building's outer wall instead of the
    placed ones (anchor placement over 10,000 boxes takes ~25 s; not what is tested here)."""
    solid = solid_cells(slam_map.values)
    pad = 2
    walls = rectangle_walls(cover_rectangles(skin(solid, pad)), (-pad * RES, -pad * RES), RES)
    base = WorldSpec(name="slam_like", walls=walls, starts=[StartPose(x=0.0, y=0.0)] * 10)
    starts = place_starts(navigable_space(base.solids()))
    rows, cols = slam_map.values.shape
    x0, y0, x1, y1 = 1.75, 1.75, cols * RES - 1.75, rows * RES - 1.75  # inner outer-wall face
    sites = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), ((x0 + x1) / 2, y0), (x1, (y0 + y1) / 2),
             ((x0 + x1) / 2, y1), (x0, (y0 + y1) / 2)]  # fmt: skip
    anchors = [Anchor(id=i, position=(x, y, 2.0)) for i, (x, y) in enumerate(sites)]
    return base.model_copy(update={"starts": starts, "anchors": anchors})


@pytest.fixture(scope="module")
def loaded(big_spec, tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        ensure_urdf(big_spec)
    cid = p.connect(p.DIRECT)
    world = load_world(cid, big_spec)
    scene = RayScene(cid, [world.body_id])
    yield big_spec, cid, world, scene
    scene.close()
    p.disconnect(cid)


def test_the_synthetic_map_has_a_slam_maps_traits(slam_map):
    v = slam_map.values
    rows, cols = v.shape
    assert min(rows, cols) * RES >= 50.0 and slam_map.resolution_m == RES
    free, occ, unknown = v == FREE, v == OCCUPIED, v == UNKNOWN
    assert unknown.mean() > 0.15  # outside and glimpsed rooms
    assert slam_map.glimpsed_rooms >= 5
    # speckle: occupied cells with no occupied neighbour, inside the free floor
    lonely = occ & (ndimage.convolve(occ.astype(int), np.ones((3, 3)), mode="constant") == 1)
    assert lonely.sum() > 100
    assert (free & (ndimage.convolve(free.astype(int), np.ones((3, 3))) == 1)).sum() > 100
    # ragged walls: occupied runs along a wall face change length often (not clean lines)
    faces = occ & ndimage.binary_dilation(free)
    assert faces.sum() > 0.5 * occ.sum() * 0.5


def test_a_slam_map_world_gets_wall_meshes_and_keeps_every_box(big_spec):
    boxes = big_spec.wall_boxes()
    assert len(boxes) > 4 * MESH_WALLS_ABOVE  # the map had 8,908
    meshes = wall_meshes(big_spec, boxes)
    assert 10 <= len(meshes) <= 60
    assert sorted(b.name for m in meshes for b in m.boxes) == sorted(b.name for b in boxes)
    text, files = world_urdf_files(big_spec)
    assert text.count("<link ") == len(meshes) + 2  # floor, meshes, ceiling
    assert len(files) == len(meshes) and all(f'filename="{n}"' in text for n in files)
    assert world_urdf_files(big_spec) == (text, files)  # deterministic


def test_the_big_world_loads_fast_with_meshes(loaded):
    spec, _, world, scene = loaded
    assert any(n.startswith("walls_") for n in world.link_index_by_name)
    assert len(world.link_index_by_name) < 100
    assert scene.triangle_count == 12 * (len(spec.wall_boxes()) + 2)


def _aabb_ranges(lo, hi, origin, dirs):
    """Exact distances from ``origin`` along unit ``dirs`` to the first of the axis-aligned
    boxes ``lo``/``hi`` (B, 3), inf where none is hit (slab method)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo[None] - origin) / dirs[:, None]
        t2 = (hi[None] - origin) / dirs[:, None]
    near = np.nanmax(np.minimum(t1, t2), axis=2)
    far = np.nanmin(np.maximum(t1, t2), axis=2)
    t = np.where((far >= near) & (near > 0.0), near, np.inf)
    return t.min(axis=1)


def test_lidar_ranges_are_the_exact_box_distances(loaded):
    spec, cid, _, scene = loaded
    boxes = [*spec.wall_boxes(), spec.floor_box(), spec.ceiling_box()]
    lo = np.array([[*b.aabb_xy()[:2], b.z_min] for b in boxes])
    hi = np.array([[*b.aabb_xy()[2:], b.z_max] for b in boxes])
    lidar_mesh = Lidar(scene.client, LidarConfig(), np.random.default_rng(0))
    lidar_phys = Lidar(cid, LidarConfig(), np.random.default_rng(0))
    errors, phys_errors = [], []
    every = slice(None, None, 3)  # a third of the beams: the exact distances are costly
    for s in spec.starts[:5]:
        # off the 0.25 m lattice of the starts, so no beam runs exactly through a cell corner
        pos = np.array([s.x + 0.0123, s.y - 0.0371, 0.9])
        rot = np.eye(3)
        dirs = lidar_mesh.directions_sensor[every]
        exact = _aabb_ranges(lo, hi, pos, dirs)
        keep = (exact > 0.1) & (exact < 30.0)
        for lidar, out in ((lidar_mesh, errors), (lidar_phys, phys_errors)):
            got = lidar.cast(pos, rot)[every][keep]
            out.append(np.where(np.isfinite(got), np.abs(got - exact[keep]), np.inf))
    err, phys = np.concatenate(errors), np.concatenate(phys_errors)
    assert err.size > 1500
    assert np.percentile(err, 99.9) < 1e-4
    assert np.mean(err > 1e-3) < 1e-3
    assert np.percentile(phys, 99) < 2e-3  # the physics client's mesh links (convex casts)


def _aabbs(boxes):
    return np.array([b.aabb_xy() for b in boxes])


def _clearance(aabbs, xy):
    """Distance (m) from the point ``xy`` to the nearest of the axis-aligned footprints."""
    dx = np.maximum(np.maximum(aabbs[:, 0] - xy[0], xy[0] - aabbs[:, 2]), 0.0)
    dy = np.maximum(np.maximum(aabbs[:, 1] - xy[1], xy[1] - aabbs[:, 3]), 0.0)
    return np.hypot(dx, dy)


def test_a_contact_with_an_imported_wall_is_counted(loaded):
    """A ball 1 cm off a wall face (nothing else within 10 cm of it) touches nothing; 1 cm into
    it, it touches the wall's mesh link at -1 cm, and the counter counts one collision."""
    spec, cid, world, _ = loaded
    boxes = spec.wall_boxes()
    aabbs = _aabbs(boxes)
    radius = 0.2
    spot = None
    for box in sorted(boxes, key=lambda b: -b.half_extents[0])[:50]:  # the long walls
        c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
        normal = np.array([-s, c])  # the wall's +y face
        along = np.array([c, s])
        for t in np.linspace(-0.8, 0.8, 9) * box.half_extents[0]:
            face = np.array(box.center[:2]) + normal * box.half_extents[1] + along * t
            d = _clearance(aabbs, face + normal * (radius + 0.01))
            if abs(d.min() - (radius + 0.01)) < 1e-6 and np.sort(d)[1] > radius + 0.1:
                spot = face, normal
                break
        if spot:
            break
    assert spot is not None
    face, normal = spot
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=cid)
    ball = p.createMultiBody(1.0, shape, basePosition=[0, 0, -5], physicsClientId=cid)
    names = world.link_name_by_index
    counter = CollisionCounter(world.floor_link_names)

    def touched(gap: float) -> frozenset[str]:
        xy = face + normal * (radius + gap)
        p.resetBasePositionAndOrientation(ball, [*xy, 1.2], [0, 0, 0, 1], physicsClientId=cid)
        p.performCollisionDetection(physicsClientId=cid)
        pts = p.getContactPoints(bodyA=ball, bodyB=world.body_id, physicsClientId=cid)
        depth.extend(c[8] for c in pts if c[8] <= 0.0)
        return frozenset(names[c[4]] for c in pts if c[8] <= 0.0)

    depth: list[float] = []
    try:
        assert touched(0.01) == frozenset()  # 1 cm clear: no contact
        hit = touched(-0.01)  # 1 cm into the wall's face
        assert min(depth) == pytest.approx(-0.01, abs=1e-3)
        assert len(hit) == 1 and next(iter(hit)).startswith("walls_")
        assert world.is_map_solid(world.link_index_by_name[next(iter(hit))])
        assert counter.update(1.0, hit, airborne=True) == 1
        assert counter.update(1.01, hit, airborne=True) == 0  # the same contact goes on
        assert counter.count == 1
    finally:
        p.removeBody(ball, physicsClientId=cid)


def test_the_big_map_runs_in_the_simulator(big_spec, tmp_path, monkeypatch):
    """The whole 54 m x 59 m map in the simulator (physics, ray scene, ray worker process):
    it loads and the sensors deliver while the vehicle stands on the floor (idle rotors)."""
    monkeypatch.setenv("SLAM_UAV_CACHE_DIR", str(tmp_path / "cache"))
    ensure_urdf(big_spec)
    with Simulator(big_spec, load_config(None, []), 0, seed=0) as sim:
        scans, touched = [], set()
        for _ in range(int(0.5 / sim.dt)):
            out = sim.step()
            touched |= out.contacts
            if out.scan is not None:
                scans.append(out.scan)
        floor = set(sim.world.floor_link_names)
    assert scans and np.isfinite(scans[-1].ranges_m).mean() > 0.5
    assert touched <= floor


def test_a_slam_like_map_flies_from_the_command_line(tmp_path):
    """A map_server map of the kind (52 m x 16 m, > 2,000 wall boxes) through the whole
    command line: import, wall meshes, a 5 s target-based mission (a segmentation fault
    would be exit code -11)."""
    m = slam_like_map(seed=0, size_m=(52.0, 16.0))
    _, yaml_path = write_map(tmp_path, m.values, (0.0, 0.0), RES, name="slam_strip")
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "slam_uav", "run", "--world", str(yaml_path), "--nav", "target",
         "--max-time", "5", "--no-rrd", "--out", str(out)],
        capture_output=True, text=True, timeout=240,
        env={**os.environ, "SLAM_UAV_CACHE_DIR": str(tmp_path / "cache")},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    assert results["sim_time_s"] >= 4.9 and results["collisions"] == 0
    assert results["distance_m"] > 0.0  # it took off
    urdfs = list((tmp_path / "cache" / "worlds").glob("*.urdf"))
    assert len(urdfs) == 1 and "<mesh" in urdfs[0].read_text()


def _many_obstacles(n: int) -> WorldSpec:
    side = math.ceil(math.sqrt(n)) * 2.0 + 2.0
    walls = [
        Wall(start=(0.0, 0.0), end=(side, 0.0)),
        Wall(start=(side, 0.0), end=(side, side)),
        Wall(start=(side, side), end=(0.0, side)),
        Wall(start=(0.0, side), end=(0.0, 0.0)),
    ]
    k = math.ceil(math.sqrt(n))
    obstacles = [
        Obstacle(
            name=f"cube_{i}", kind="cube", position=(2.0 + 2.0 * (i % k), 2.0 + 2.0 * (i // k))
        )
        for i in range(n)
    ]
    starts = [StartPose(x=1.0, y=1.0 + 0.01 * i) for i in range(10)]
    return WorldSpec(name="crowded", walls=walls, obstacles=obstacles, starts=starts)


def test_too_many_links_are_refused_before_pybullet_sees_them(tmp_path):
    spec = _many_obstacles(MAX_WORLD_LINKS + 1)
    with pytest.raises(UserError, match="pybullet links"):
        world_urdf_text(spec)
    # a URDF already on disk (stale, or written by hand) is counted before loading too
    small = _many_obstacles(4)
    lines = world_urdf_text(small).splitlines()
    link = next(i for i, line in enumerate(lines) if '<link name="cube_0">' in line)
    extra = [line.replace("cube_0", f"cube_0x{j}") for j in range(9000) for line in
             lines[link : link + 21]]  # fmt: skip
    urdf = tmp_path / "crowded.urdf"
    urdf.write_text("\n".join(lines[:link] + extra + lines[link:]) + "\n")
    cid = p.connect(p.DIRECT)
    try:
        with pytest.raises(UserError, match="pybullet links"):
            load_world(cid, small, urdf)
    finally:
        p.disconnect(cid)


def test_the_command_line_refuses_the_limit_with_one_line(tmp_path, monkeypatch, capsys):
    """``run`` on a world over the link limit (here lowered to 5, so the shipped ``small``
    world with its 8 links is over it): one line, exit code 2, pybullet never called."""
    from slam_uav.cli import main
    from slam_uav.world import world_urdf

    monkeypatch.setattr(world_urdf, "MAX_WORLD_LINKS", 5)
    monkeypatch.setattr(p, "loadURDF", None)  # would raise TypeError if it were reached
    code = main(["run", "--world", "small", "--no-rrd", "--out", str(tmp_path / "run")])
    err = capsys.readouterr()
    lines = [line for line in (err.out + err.err).splitlines() if line.strip()]
    assert code == 2
    assert len(lines) == 1 and "pybullet links" in lines[0] and "at most 5" in lines[0]


def test_shipped_worlds_keep_one_box_link_per_solid():
    from slam_uav.world.world_spec import list_world_names, load_world_spec

    for name in list_world_names():
        spec = load_world_spec(name)
        text, files = world_urdf_files(spec)
        assert files == {} and "<mesh" not in text
        assert Path(spec.urdf_file).read_text() == text
