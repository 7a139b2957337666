"""HouseExpo floor plans as worlds: the contour read by :mod:`slam_uav.io.houseexpo` becomes
walls, starts and anchors.

Walls: every contour edge becomes a straight wall :data:`WALL_THICKNESS_M` thick whose inner
face lies on the edge (the centre line is pushed half the thickness outwards), so the free
space keeps the plan's size and a slit becomes a solid interior wall. Frame: the plan's x, y
are the world's x, y (REP-103), metres.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from slam_uav.io.houseexpo import read_contour, signed_area_m2
from slam_uav.limits import check_extent
from slam_uav.world.world_completion import complete_world
from slam_uav.world.world_spec import Wall, WorldSpec

WALL_THICKNESS_M = 0.1


def world_name(plan_id: str) -> str:
    """A valid world name for a plan id: ``houseexpo_`` + its first 12 name characters."""
    slug = re.sub(r"[^a-z0-9_]", "_", plan_id.lower())[:12] or "plan"
    return f"houseexpo_{slug}"


def contour_walls(pts: np.ndarray, thickness_m: float = WALL_THICKNESS_M) -> list[Wall]:
    """One wall per contour edge, its inner face on the edge (see the module docstring)."""
    ccw = signed_area_m2(pts) > 0
    walls = []
    for p, q in zip(pts, np.roll(pts, -1, axis=0), strict=True):
        d = q - p
        normal = np.array([d[1], -d[0]]) / float(np.hypot(*d))  # right of p -> q
        out = (normal if ccw else -normal) * (0.5 * thickness_m)
        s, e = p + out, q + out
        walls.append(
            Wall(
                start=(round(float(s[0]), 6), round(float(s[1]), 6)),
                end=(round(float(e[0]), 6), round(float(e[1]), 6)),
                thickness_m=thickness_m,
            )
        )
    return walls


def import_houseexpo(path: str | Path) -> WorldSpec:
    """The world of a HouseExpo JSON plan: contour walls, generated starts and anchors."""
    path = Path(path)
    pts, plan_id = read_contour(path)
    lo, hi = pts.min(axis=0) - WALL_THICKNESS_M, pts.max(axis=0) + WALL_THICKNESS_M
    check_extent((*lo, *hi), f"HouseExpo plan {path}")  # before walls and rasters are made
    spec, _ = complete_world(
        world_name(plan_id),
        contour_walls(pts),
        description=f"HouseExpo plan {plan_id} (imported from {path.name})",
    )
    return spec
