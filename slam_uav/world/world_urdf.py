"""Deterministic URDF text for a world spec (``tools/build_worlds.py`` for the shipped worlds,
:func:`slam_uav.world.world_source.ensure_urdf` into a cache for the others).

The world is one fixed-base multi-link body: the base link is the floor slab, every solid of
:meth:`WorldSpec.solids` and the ceiling slab are links attached by fixed joints whose origin
is the solid's centre (world frame, m; yaw about z, rad). Links have zero mass so pybullet
treats them as static. Link names are the solid names; joints are ``<link>_joint``.
Floats are printed with at most 6 decimals, so the same spec always gives the same bytes.

*Large worlds.* pybullet cannot load a body of many thousand links: it copies the body's
description (every link and joint name) into a fixed-size buffer after parsing the URDF, and
past about 8,500 links that copy corrupts memory (measured with pybullet 3.2.7 on this
module's URDFs: 8,500 wall links load, 8,700-9,300 end in a segmentation fault inside
``loadURDF``, 10,000 load and abort at exit; issue 13 D). A world with more than
:data:`MESH_WALLS_ABOVE` wall pieces (a real robot's SLAM map: thousands of boxes from its
ragged walls and speckle) therefore gets its walls as a few static concave triangle meshes
(``concave="yes"``, pybullet's ``GEOM_FORCE_CONCAVE_TRIMESH``): the wall pieces whose centres
fall into one :data:`WALL_TILE_M` square tile become one link ``walls_<ix>_<iy>`` holding the
12 exact triangles of each of its boxes (vertices in the world frame, 6 decimals, as the box
links' numbers), written as an OBJ file beside the URDF (:func:`world_urdf_files`). A box of
those walls and the mesh have the same surface, so collisions and rays against them are the
same; a contact is reported on the tile's link (``walls_2_3``), not on the wall piece.
Obstacles and the slabs stay box and cylinder links. Worlds up to the threshold (every
shipped one) keep one link per solid and byte-identical URDFs. :func:`check_world_links` is
the remaining limit (:data:`MAX_WORLD_LINKS`), checked before pybullet sees the file.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from slam_uav.errors import UserError
from slam_uav.world.world_spec import Box, Cylinder, Solid, WorldSpec

MESH_WALLS_ABOVE = 2000
"""A world with more wall pieces than this gets its walls as tile meshes (module docstring)."""
WALL_TILE_M = 10.0
"""Side of the square tiles whose wall pieces form one mesh link, m (world frame, from the
walls' lower-left bound)."""
MAX_BOXES_PER_MESH = 50_000
"""At most this many boxes (600,000 triangles) in one mesh link; a fuller tile is split into
``walls_<ix>_<iy>_<k>`` (Bullet's quantized triangle BVH indexes 2**21 triangles per mesh)."""
MAX_WORLD_LINKS = 4000
"""At most this many links (solids, wall meshes and the ceiling) in a world body: half the
smallest count measured to crash pybullet (about 8,700); :func:`check_world_links`."""

# box corners as index = 4*x + 2*y + z (each bit 0 for -1, 1 for +1) and the 12 triangles
BOX_CORNERS = np.array(
    [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float
)
BOX_TRIANGLES = np.array(
    [
        [0, 1, 3], [0, 3, 2],  # x = -1
        [4, 6, 7], [4, 7, 5],  # x = +1
        [0, 4, 5], [0, 5, 1],  # y = -1
        [2, 3, 7], [2, 7, 6],  # y = +1
        [0, 2, 6], [0, 6, 4],  # z = -1
        [1, 5, 7], [1, 7, 3],  # z = +1
    ],
    dtype=np.int64,
)  # fmt: skip

_MATERIALS = {
    "floor": "0.55 0.55 0.52 1",
    "ceiling": "0.9 0.9 0.9 0.15",
    "wall": "0.82 0.80 0.74 1",
    "person": "0.85 0.45 0.25 1",
    "cube": "0.30 0.50 0.80 1",
    "barrier": "0.90 0.75 0.15 1",
}


def _f(v: float) -> str:
    """Stable float text: at most 6 decimals, no trailing zeros, no negative zero."""
    s = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _vec(*vs: float) -> str:
    return " ".join(_f(v) for v in vs)


def _geometry(solid: Solid) -> str:
    if isinstance(solid, Cylinder):
        return f'<cylinder radius="{_f(solid.radius)}" length="{_f(solid.height)}"/>'
    hx, hy, hz = solid.half_extents
    return f'<box size="{_vec(2 * hx, 2 * hy, 2 * hz)}"/>'


def _link(solid: Solid, material: str, origin: str) -> list[str]:
    geom = _geometry(solid)
    return [
        f'  <link name="{solid.name}">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        '      <mass value="0"/>',
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        "    </inertial>",
        "    <visual>",
        f"      {origin}",
        f"      <geometry>{geom}</geometry>",
        f'      <material name="{material}"/>',
        "    </visual>",
        "    <collision>",
        f"      {origin}",
        f"      <geometry>{geom}</geometry>",
        "    </collision>",
        "  </link>",
    ]


def _pose(solid: Solid) -> str:
    yaw = solid.yaw_rad if isinstance(solid, Box) else 0.0
    return f'<origin xyz="{_vec(*solid.center)}" rpy="0 0 {_f(yaw)}"/>'


def _joint(solid: Solid) -> list[str]:
    return [
        f'  <joint name="{solid.name}_joint" type="fixed">',
        '    <parent link="floor"/>',
        f'    <child link="{solid.name}"/>',
        f"    {_pose(solid)}",
        "  </joint>",
    ]


WALL_MESH_PREFIX = "walls_"


def is_wall_mesh_link(name: str) -> bool:
    """True for the name of a wall mesh link (no solid's name starts so: walls are
    ``wall_<i>_<j>``, obstacles start with their kind)."""
    return name.startswith(WALL_MESH_PREFIX)


@dataclass(frozen=True)
class WallMesh:
    """One mesh link of a large world's walls: ``name`` and its boxes (the wall pieces whose
    footprint centres lie in its tile)."""

    name: str
    boxes: tuple[Box, ...]

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices (8 B, 3) world m, rounded to 6 decimals; triangles (12 B, 3))``."""
        return box_mesh(self.boxes)

    def obj_text(self) -> str:
        """The mesh as Wavefront OBJ text (1-based faces), deterministic."""
        verts, tris = self.arrays()
        lines = [f"# {self.name}: {len(self.boxes)} wall boxes, generated; do not edit"]
        lines += [f"v {_vec(*v)}" for v in verts.tolist()]
        lines += [f"f {a} {b} {c}" for a, b, c in (tris + 1).tolist()]
        return "\n".join(lines) + "\n"


def box_mesh(boxes: tuple[Box, ...] | list[Box]) -> tuple[np.ndarray, np.ndarray]:
    """The 8 corners (world frame, m, rounded to 6 decimals) and 12 triangles of every box."""
    if not boxes:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    centers = np.array([b.center for b in boxes], dtype=float)
    halves = np.array([b.half_extents for b in boxes], dtype=float)
    yaws = np.array([b.yaw_rad for b in boxes], dtype=float)
    local = BOX_CORNERS[None, :, :] * halves[:, None, :]  # (B, 8, 3)
    c, s = np.cos(yaws)[:, None], np.sin(yaws)[:, None]
    x = c * local[..., 0] - s * local[..., 1] + centers[:, None, 0]
    y = s * local[..., 0] + c * local[..., 1] + centers[:, None, 1]
    z = local[..., 2] + centers[:, None, 2]
    verts = np.round(np.stack([x, y, z], axis=-1).reshape(-1, 3), 6) + 0.0  # no -0.0
    tris = (BOX_TRIANGLES[None, :, :] + 8 * np.arange(len(boxes))[:, None, None]).reshape(-1, 3)
    return verts, tris


def wall_meshes(spec: WorldSpec, wall_boxes: list[Box] | None = None) -> list[WallMesh]:
    """The wall mesh links of ``spec`` (empty unless it has more than
    :data:`MESH_WALLS_ABOVE` wall pieces), tiles in row-major order from the lower left."""
    boxes = spec.wall_boxes() if wall_boxes is None else wall_boxes
    if len(boxes) <= MESH_WALLS_ABOVE:
        return []
    x0 = min(b.aabb_xy()[0] for b in boxes)
    y0 = min(b.aabb_xy()[1] for b in boxes)
    tiles: dict[tuple[int, int], list[Box]] = {}
    for b in boxes:
        key = (
            int(math.floor((b.center[1] - y0) / WALL_TILE_M)),
            int(math.floor((b.center[0] - x0) / WALL_TILE_M)),
        )
        tiles.setdefault(key, []).append(b)
    meshes: list[WallMesh] = []
    for (iy, ix), members in sorted(tiles.items()):
        step = MAX_BOXES_PER_MESH
        parts = [members[i : i + step] for i in range(0, len(members), step)]
        for k, part in enumerate(parts):
            suffix = f"_{k}" if len(parts) > 1 else ""
            meshes.append(WallMesh(f"{WALL_MESH_PREFIX}{ix}_{iy}{suffix}", tuple(part)))
    return meshes


def world_link_names(spec: WorldSpec, meshes: list[WallMesh] | None = None) -> list[str]:
    """Names of the links of ``spec``'s URDF after the base (``floor``), in URDF order."""
    meshes = wall_meshes(spec) if meshes is None else meshes
    if not meshes:
        return [s.name for s in spec.solids()] + ["ceiling"]
    return [m.name for m in meshes] + [o.name for o in spec.obstacles] + ["ceiling"]


def check_world_links(spec: WorldSpec, link_count: int) -> None:
    """:class:`UserError` (one line) when a world body of ``link_count`` links (after the
    base) is more than pybullet can load safely (:data:`MAX_WORLD_LINKS`)."""
    if link_count > MAX_WORLD_LINKS:
        raise UserError(
            f"world '{spec.name}' needs {link_count} pybullet links ({len(spec.obstacles)} "
            f"obstacles); at most {MAX_WORLD_LINKS} load safely (pybullet crashes on bodies "
            "of about 8,700 links): merge obstacles or split the world"
        )


def _mesh_link(name: str, filename: str) -> list[str]:
    return [
        f'  <link name="{name}">',
        "    <inertial>",
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        '      <mass value="0"/>',
        '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
        "    </inertial>",
        '    <collision concave="yes">',
        '      <origin xyz="0 0 0" rpy="0 0 0"/>',
        f'      <geometry><mesh filename="{filename}"/></geometry>',
        "    </collision>",
        "  </link>",
        f'  <joint name="{name}_joint" type="fixed">',
        '    <parent link="floor"/>',
        f'    <child link="{name}"/>',
        '    <origin xyz="0 0 0" rpy="0 0 0"/>',
        "  </joint>",
    ]


def world_urdf_files(spec: WorldSpec) -> tuple[str, dict[str, str]]:
    """``(URDF text, {mesh file name: OBJ text})`` of ``spec``. The mesh files (none for a
    world up to :data:`MESH_WALLS_ABOVE` wall pieces) go beside the URDF, which names them
    relative to itself; each name holds the SHA-256 of its text."""
    boxes = spec.wall_boxes()
    meshes = wall_meshes(spec, boxes)
    check_world_links(spec, len(world_link_names(spec, meshes)))
    kinds = {o.name: o.kind for o in spec.obstacles}
    lines = [
        '<?xml version="1.0"?>',
        f"<!-- generated from {spec.name}.yaml by tools/build_worlds.py; do not edit -->",
        f'<robot name="{spec.name}">',
    ]
    lines += [
        f'  <material name="{m}"><color rgba="{c}"/></material>' for m, c in _MATERIALS.items()
    ]
    floor = spec.floor_box()
    lines += _link(floor, "floor", _pose(floor))
    zero = '<origin xyz="0 0 0" rpy="0 0 0"/>'
    files: dict[str, str] = {}
    for mesh in meshes:
        text = mesh.obj_text()
        digest = hashlib.sha256(text.encode()).hexdigest()[:16]
        filename = f"{spec.name}-{mesh.name}-{digest}.obj"
        files[filename] = text
        lines += _mesh_link(mesh.name, filename)
    solids = spec.obstacle_solids() if meshes else spec.solids()
    for solid in [*solids, spec.ceiling_box()]:
        material = kinds.get(solid.name, "ceiling" if solid.name == "ceiling" else "wall")
        lines += _link(solid, material, zero)
        lines += _joint(solid)
    lines.append("</robot>")
    return "\n".join(lines) + "\n", files


def world_urdf_text(spec: WorldSpec) -> str:
    """The URDF of ``spec`` as text (ends with a newline); a large world's mesh files are
    :func:`world_urdf_files`'s second item."""
    return world_urdf_files(spec)[0]
