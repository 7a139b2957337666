"""A ray-test-only copy of the static world: one triangle mesh in a second pybullet client.

Why a copy: Bullet's broadphase visits every bounding box a ray crosses *before* the
collision filter is applied, so a 30 m LIDAR beam through a building made of box links pays
for every wall it passes, whether or not the mask lets it hit them (measured on map2: a
1081-beam cast costs 2.2 ms with the sensor mask and the same with mask 0). All of the
world's solids merged into one static concave mesh are a single broadphase entry with
Bullet's own quantized triangle BVH behind it: the same cast costs 0.86 ms (1.4 ms against
4.0 ms on one thread), with the same hits.

The copy is taken from the *loaded* bodies' collision shapes (``getCollisionShapeData``,
``getMeshData``), so it is the geometry the physics uses: boxes become their 12 exact
triangles, convex meshes (pybullet loads URDF cylinders as 32-sided convex hulls) their hull
triangles, and the concave wall meshes of a large world (links ``walls_<ix>_<iy>``, see
:mod:`slam_uav.world.world_urdf`; ``getMeshData`` has no vertices for a concave mesh and prints
``?`` on stdout) the triangles of the OBJ file pybullet loaded them from. A scene of more than
:data:`MAX_TRIANGLES_PER_MESH` triangles is split into several meshes (Bullet's quantized
triangle BVH indexes at most 2**21 triangles per mesh). Only static bodies are mirrored into
the mesh. With several vehicles their airframes are in the scene too (:class:`AirframeCopies`:
the vehicle URDF loaded once per vehicle, each in its vehicle's collision group, moved to the
true poses before rays are cast), so a LIDAR sees its teammates and they block UWB lines of
sight; a single vehicle needs no copy (its own rays pass through its airframe anyway).
Frames: vertices are in the world frame, m.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pybullet as p
from scipy.spatial import ConvexHull

from slam_uav.sim.collision_groups import VEHICLE_MASK, vehicle_group
from slam_uav.world.world_urdf import BOX_CORNERS, BOX_TRIANGLES, is_wall_mesh_link

MAX_TRIANGLES_PER_MESH = 1 << 20
"""At most this many triangles in one ray-scene mesh (half of Bullet's per-mesh index range)."""


def read_obj_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (V, 3), triangles (T, 3) 0-based)`` of a triangulated Wavefront OBJ file
    (``v x y z`` and ``f a b c`` lines, 1-based indices without ``/`` parts, as
    :mod:`slam_uav.world.world_urdf` writes them)."""
    text = Path(path).read_text()
    v_rows: list[str] = []
    f_rows: list[str] = []
    for line in text.splitlines():
        if line.startswith("v "):
            v_rows.append(line[2:])
        elif line.startswith("f "):
            f_rows.append(line[2:])
    verts = np.array(" ".join(v_rows).split(), dtype=float).reshape(-1, 3)
    tris = np.array(" ".join(f_rows).split(), dtype=np.int64).reshape(-1, 3) - 1
    if len(tris) and (tris.min() < 0 or tris.max() >= len(verts)):
        raise ValueError(f"mesh {path}: face indices out of range")
    return verts, tris


def _rotation(quat_xyzw: Sequence[float]) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(quat_xyzw), dtype=float).reshape(3, 3)


def _link_frame(client: int, body: int, link: int) -> tuple[np.ndarray, np.ndarray]:
    """World pose of a link's inertial frame (the frame collision shape data refer to)."""
    if link == -1:
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    else:
        state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
        pos, orn = state[0], state[1]
    return np.asarray(pos, dtype=float), _rotation(orn)


def _shape_triangles(
    client: int, body: int, link: int, shape: tuple
) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (V, 3), triangles (T, 3))`` of one collision shape in its own frame."""
    geom, dims = shape[2], shape[3]
    if geom == p.GEOM_BOX:
        return BOX_CORNERS * (0.5 * np.asarray(dims, dtype=float)), BOX_TRIANGLES
    if geom == p.GEOM_MESH:
        if any(d != 1.0 for d in dims):  # whether getMeshData applies the scale is unclear
            raise ValueError(f"body {body} link {link}: scaled meshes are not mirrored")
        if link >= 0:
            name = p.getJointInfo(body, link, physicsClientId=client)[12].decode()
            if is_wall_mesh_link(name):  # concave: the triangles of the file it came from
                filename = shape[4].decode() if isinstance(shape[4], bytes) else str(shape[4])
                return read_obj_mesh(filename)
        _, verts = p.getMeshData(body, link, physicsClientId=client)
        v = np.asarray(verts, dtype=float).reshape(-1, 3)
        if len(v) < 4:
            raise ValueError(f"body {body} link {link}: mesh without vertices to mirror")
        return v, ConvexHull(v).simplices.astype(np.int64)
    raise ValueError(f"body {body} link {link}: cannot mirror collision geometry type {geom}")


def static_world_mesh(client: int, body_ids: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """All collision shapes of the static ``body_ids`` in ``client`` as one triangle soup:
    ``(vertices (V, 3) world frame m, triangles (T, 3) vertex indices)``."""
    verts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    count = 0
    for body in body_ids:
        links = range(-1, p.getNumJoints(body, physicsClientId=client))
        for link in links:
            origin, rot = _link_frame(client, body, link)
            for shape in p.getCollisionShapeData(body, link, physicsClientId=client):
                local_v, local_t = _shape_triangles(client, body, link, shape)
                shape_rot = _rotation(shape[6])
                in_link = local_v @ shape_rot.T + np.asarray(shape[5], dtype=float)
                verts.append(in_link @ rot.T + origin)
                tris.append(local_t + count)
                count += len(local_v)
    if not verts:
        raise ValueError("no collision shapes to mirror")
    return np.vstack(verts), np.vstack(tris)


class RayScene:
    """A second pybullet client holding the static world as one mesh, for sensor rays only.

    ``client`` is what the ray-cast sensors take as their client id. No physics runs in it.
    Use as a context manager or call :meth:`close`.
    """

    def __init__(self, physics_client: int, static_body_ids: Sequence[int]) -> None:
        vertices, triangles = static_world_mesh(physics_client, static_body_ids)
        self.vertex_count = len(vertices)
        self.triangle_count = len(triangles)
        self.client = p.connect(p.DIRECT)
        self.mesh_count = 0
        try:
            parts = [(vertices, triangles)]  # one mesh, as given, unless it is too big
            if len(triangles) > MAX_TRIANGLES_PER_MESH:
                parts = []
                for first in range(0, len(triangles), MAX_TRIANGLES_PER_MESH):
                    part = triangles[first : first + MAX_TRIANGLES_PER_MESH]
                    used, local = np.unique(part.ravel(), return_inverse=True)
                    parts.append((vertices[used], local.reshape(-1, 3)))
            for part_v, part_t in parts:
                shape = p.createCollisionShape(
                    p.GEOM_MESH,
                    vertices=part_v.tolist(),
                    indices=part_t.ravel().tolist(),
                    flags=p.GEOM_FORCE_CONCAVE_TRIMESH,
                    physicsClientId=self.client,
                )
                if shape < 0:
                    raise RuntimeError("pybullet could not build the ray-scene mesh")
                p.createMultiBody(0.0, shape, physicsClientId=self.client)
                self.mesh_count += 1
        except BaseException:
            p.disconnect(self.client)
            raise

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self) -> RayScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


AirframePose = tuple[Sequence[float], Sequence[float]]
"""A vehicle base's pose as pybullet gives it: position (3,) world m, quaternion xyzw."""


class AirframeCopies:
    """The vehicles' airframes in a ray-test client, posed by :meth:`move` before a cast.

    Each copy is the vehicle URDF loaded as the physics loads it (inertial frame from the
    file, so a base pose read from the physics client places the copy exactly) and put in its
    vehicle's collision group, so vehicle ``i``'s rays (mask ``sensor_ray_mask(i)``) pass
    through copy ``i`` and hit the others.
    """

    def __init__(self, client: int, urdf_path: str | Path, count: int) -> None:
        self.client = client
        self.body_ids: list[int] = []
        for index in range(count):
            body = p.loadURDF(
                str(urdf_path), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
            )
            for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
                p.setCollisionFilterGroupMask(
                    body, link, vehicle_group(index), VEHICLE_MASK, physicsClientId=client
                )
            self.body_ids.append(body)

    def move(self, poses: Sequence[AirframePose]) -> None:
        """Put every copy at its vehicle's base pose (one per vehicle, in order)."""
        if len(poses) != len(self.body_ids):
            raise ValueError(f"{len(poses)} poses for {len(self.body_ids)} airframes")
        for body, (pos, quat) in zip(self.body_ids, poses, strict=True):
            p.resetBasePositionAndOrientation(body, pos, quat, physicsClientId=self.client)
