"""Deterministic URDF text for a world spec (run by ``tools/build_worlds.py``, not at runtime).

The world is one fixed-base multi-link body: the base link is the floor slab, every solid of
:meth:`WorldSpec.solids` and the ceiling slab are links attached by fixed joints whose origin
is the solid's centre (world frame, m; yaw about z, rad). Links have zero mass so pybullet
treats them as static. Link names are the solid names; joints are ``<link>_joint``.
Floats are printed with at most 6 decimals, so the same spec always gives the same bytes.
"""

from __future__ import annotations

from slam_uav.sim.world_spec import Box, Cylinder, Solid, WorldSpec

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


def world_urdf_text(spec: WorldSpec) -> str:
    """The URDF of ``spec`` as text (ends with a newline)."""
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
    for solid in [*spec.solids(), spec.ceiling_box()]:
        material = kinds.get(solid.name, "ceiling" if solid.name == "ceiling" else "wall")
        lines += _link(solid, material, zero)
        lines += _joint(solid)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
