"""Complete a bare floor plan (walls and obstacles only) into a :class:`WorldSpec`: the free
space the vehicle can reach, 10 start poses in it with clearance, and UWB anchors on the walls.

Used by the importers (HouseExpo, map_server) and the floor-plan generator, whose sources carry
no start poses and no anchors. Frame: world (REP-103), metres, yaw counter-clockwise from +x.

The free space is judged on a raster of the solids at the LIDAR plane (``LIDAR_PLANE_Z_M``,
:data:`RASTER_M` cells, the occupancy rule of :func:`rasterize_solid_list`):

* *interior*: free cells not 4-connected to the raster's border (the border ring is outside
  every wall, so whatever reaches it is the outdoors around the building);
* *clearance*: distance (m) from a free cell's centre to the nearest occupied cell's centre,
  minus half a cell (a conservative distance to the solid's surface);
* *navigable region*: the largest 4-connected component of the interior cells with clearance
  >= :data:`PASSAGE_CLEARANCE_M` (where the vehicle fits; the planners inflate by 0.40 m).

Starts lie in the navigable region with clearance >= :data:`START_CLEARANCE_M`, chosen by
farthest-point sampling (the first at the largest clearance), so they are deterministic, spread
over the world and all reachable from each other. Pure geometry: no pybullet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from slam_uav.errors import UserError
from slam_uav.world.anchor_placement import SITE_HEIGHTS_M, place_anchors
from slam_uav.world.world_spec import (
    LIDAR_PLANE_Z_M,
    START_COUNT,
    Obstacle,
    Solid,
    StartPose,
    Wall,
    WorldSpec,
    rasterize_solid_list,
)

RASTER_M = 0.05
"""Cell side of the free-space raster, m."""
PASSAGE_CLEARANCE_M = 0.45
"""The vehicle passes where every solid is at least this far, m (planners inflate by 0.40 m)."""
START_CLEARANCE_M = 0.6
"""Every start pose is at least this far from every solid at the LIDAR plane, m."""
START_LATTICE_M = 0.25
"""Start candidates are the navigable cells on this lattice (bounds the sampling cost), m."""
ANCHOR_SAMPLE_BUDGET = 1200
"""Anchor placement: at most about this many free-space samples (spacing grows with area)."""
ANCHOR_SITE_BUDGET = 1200
"""Anchor placement: at most this many candidate sites (wall site x mounting height)."""
AUTO_ANCHORS_PER_M2 = 0.1
"""Anchor budget per m² of free space, clipped to :data:`AUTO_ANCHOR_RANGE`."""
AUTO_ANCHOR_RANGE = (16, 60)


@dataclass(frozen=True)
class Navigable:
    """The raster of a floor plan's free space (``[row = y, col = x]``, see module docstring).

    ``region`` is the navigable region, ``interior`` the enclosed free cells, ``clearance_m``
    the clearance of every cell (0 on solids), ``components`` how many 4-connected pieces the
    interior cells with passage clearance form (1 for a world in one piece).
    """

    region: np.ndarray
    interior: np.ndarray
    clearance_m: np.ndarray
    components: int
    origin_xy_m: tuple[float, float]
    resolution_m: float

    def centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(N, 2) world xy (m) of the centres of cells ``(rows, cols)``."""
        ox, oy = self.origin_xy_m
        res = self.resolution_m
        return np.column_stack((ox + (cols + 0.5) * res, oy + (rows + 0.5) * res))

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column (int) of the cells holding world points ``xy`` ((N, 2), m)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        col = np.floor((xy[:, 0] - self.origin_xy_m[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((xy[:, 1] - self.origin_xy_m[1]) / self.resolution_m).astype(np.int64)
        return row, col

    @property
    def interior_area_m2(self) -> float:
        return float(self.interior.sum()) * self.resolution_m**2


def navigable_space(
    solids: Sequence[Solid],
    resolution_m: float = RASTER_M,
    passage_clearance_m: float = PASSAGE_CLEARANCE_M,
) -> Navigable:
    """The :class:`Navigable` raster of ``solids`` (world frame, m)."""
    res = float(resolution_m)
    occupied, origin = rasterize_solid_list(list(solids), LIDAR_PLANE_Z_M, res, margin_m=1.0)
    free = ~occupied
    labels, _ = ndimage.label(free)
    border = np.unique(np.concatenate((labels[0], labels[-1], labels[:, 0], labels[:, -1])))
    interior = free & ~np.isin(labels, border[border > 0])
    clearance = np.maximum(ndimage.distance_transform_edt(free) - 0.5, 0.0) * res
    passable = interior & (clearance >= passage_clearance_m)
    plabels, count = ndimage.label(passable)
    if count:
        sizes = np.bincount(plabels.ravel())[1:]
        region = plabels == (int(np.argmax(sizes)) + 1)
    else:
        region = np.zeros_like(passable)
    return Navigable(region, interior, clearance, int(count), origin, res)


def place_starts(
    nav: Navigable,
    count: int = START_COUNT,
    clearance_m: float = START_CLEARANCE_M,
    lattice_m: float = START_LATTICE_M,
) -> list[StartPose]:
    """``count`` start poses in the navigable region with ``clearance_m`` (m), farthest-point
    sampled on a ``lattice_m`` lattice of cells; each faces the region's centroid (whole
    degrees). Raises :class:`UserError` when fewer than ``count`` lattice cells qualify."""
    ok = nav.region & (nav.clearance_m >= clearance_m)
    step = max(1, round(lattice_m / nav.resolution_m))
    lattice = np.zeros_like(ok)
    lattice[::step, ::step] = True
    rows, cols = np.nonzero(ok & lattice)
    if len(rows) < count:
        rows, cols = np.nonzero(ok)  # a small world: every qualifying cell
    if len(rows) < count:
        raise UserError(
            f"the floor plan has no room for {count} start poses {clearance_m:g} m clear of "
            "every wall (is there free space inside the walls?)"
        )
    pts = np.round(nav.centres(rows, cols), 3)
    clear = nav.clearance_m[rows, cols]
    chosen = [int(np.argmax(clear))]
    dist = np.hypot(*(pts - pts[chosen[0]]).T)
    while len(chosen) < count:
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.hypot(*(pts - pts[nxt]).T))
    rr, cc = np.nonzero(nav.region)
    centroid = nav.centres(rr, cc).mean(axis=0)
    starts = []
    for i in chosen:
        dx, dy = centroid - pts[i]
        yaw = round(math.degrees(math.atan2(dy, dx))) if math.hypot(dx, dy) > 0.5 else 0
        starts.append(StartPose(x=float(pts[i, 0]), y=float(pts[i, 1]), yaw_deg=float(yaw)))
    return starts


def auto_anchors(spec: WorldSpec, free_area_m2: float) -> list[tuple[float, float, float]]:
    """Wall-mounted anchors by :func:`place_anchors`: >= 4 in line of sight over 95 % of the
    free space, or as many as the budget (:data:`AUTO_ANCHORS_PER_M2` of ``free_area_m2``,
    within :data:`AUTO_ANCHOR_RANGE`) allows, with sample and site spacings grown with the
    world's size so the exact line-of-sight computation stays within a few seconds (a large
    many-roomed floor gets fewer than 4 anchors in sight in many rooms)."""
    lo, hi = AUTO_ANCHOR_RANGE
    budget = int(min(hi, max(lo, round(AUTO_ANCHORS_PER_M2 * free_area_m2))))
    sample_spacing = max(0.5, math.sqrt(max(free_area_m2, 1.0) / ANCHOR_SAMPLE_BUDGET))
    face_length = sum(4.0 * b.half_extents[0] for b in spec.wall_boxes())
    site_spacing = max(1.0, face_length * len(SITE_HEIGHTS_M) / ANCHOR_SITE_BUDGET)
    return place_anchors(
        spec,
        min_los=4,
        target_fraction=0.95,
        max_anchors=budget,
        spacing_m=site_spacing,
        sample_spacing_m=sample_spacing,
        max_sites=ANCHOR_SITE_BUDGET,
    )


def complete_world(
    name: str,
    walls: Sequence[Wall],
    obstacles: Sequence[Obstacle] = (),
    *,
    description: str = "",
    wall_height_m: float = 2.5,
) -> tuple[WorldSpec, Navigable]:
    """A :class:`WorldSpec` of ``walls`` and ``obstacles`` with generated starts and anchors
    (no tour), and the :class:`Navigable` raster it was judged on.

    Raises :class:`UserError` when the plan has no navigable free space for the starts.
    """
    base = WorldSpec(
        name=name,
        description=description,
        wall_height_m=wall_height_m,
        walls=list(walls),
        obstacles=list(obstacles),
        starts=[StartPose(x=0.0, y=0.0)] * START_COUNT,
    )
    nav = navigable_space(base.solids())
    starts = place_starts(nav)
    spec = base.model_copy(update={"starts": starts})
    anchors = auto_anchors(spec, nav.interior_area_m2)
    data = spec.model_dump()
    data["anchors"] = [{"id": i, "position": a} for i, a in enumerate(anchors)]
    return WorldSpec.model_validate(data), nav
