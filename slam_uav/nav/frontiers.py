"""FindOpenSpaces (the paper's Algorithm 3): the grid points still worth flying to.

A lattice cell of the :class:`~slam_uav.nav.planning_grid.PlanningGrid` is a candidate when

* CheckOccupancy: it is free,
* CheckClearance: it is flyable (free with the vehicle's clearance to occupied cells),
* it borders unknown space: one of its 8 neighbours is unknown, in an unknown region of at
  least ``min_unknown_cells`` cells (far from the scanner the beams spread apart and leave
  specks of unobserved floor between them: holes, not unexplored space),
* its frontier cluster (the 8-connected free cells bordering unknown space, with or without
  clearance) has at least ``min_cluster_cells`` cells (a doorway seen edge-on is a cluster
  the width of the door, of which only the middle has the clearance),
* CheckAlreadyVisitedList: it is farther than ``visit_radius_m`` from every destination
  already reached (and from every blacklisted one),
* CheckToBeVisitedList: each cell appears once (the list is rebuilt from the map each time
  the planner re-examines it, so a point explored meanwhile drops out).

All numpy / scipy on the lattice (no per-cell Python loop).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from slam_uav.nav.planning_grid import PlanningGrid

_EIGHT = np.ones((3, 3), dtype=bool)


def frontier_cells(
    pg: PlanningGrid, min_cluster_cells: int, min_unknown_cells: int = 1
) -> np.ndarray:
    """Free cells bordering unknown space, with or without clearance (bool mask of the
    lattice); see the module docstring for the two size thresholds."""
    unknown = _without_small_regions(pg.unknown, min_unknown_cells)
    near_unknown = ndimage.binary_dilation(unknown, structure=_EIGHT)
    frontier = pg.free & near_unknown
    if min_cluster_cells > 1 and frontier.any():
        frontier = _without_small_regions(frontier, min_cluster_cells)
    return frontier


def frontier_mask(
    pg: PlanningGrid, min_cluster_cells: int, min_unknown_cells: int = 1
) -> np.ndarray:
    """Flyable frontier cells (the candidates' mask): :func:`frontier_cells` with clearance."""
    return frontier_cells(pg, min_cluster_cells, min_unknown_cells) & pg.flyable


def _without_small_regions(mask: np.ndarray, min_cells: int) -> np.ndarray:
    """``mask`` minus its 8-connected regions of fewer than ``min_cells`` cells."""
    if min_cells <= 1 or not mask.any():
        return mask
    labels, n = ndimage.label(mask, structure=_EIGHT)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    keep = sizes >= min_cells
    keep[0] = False
    return keep[labels]


def find_open_spaces(
    pg: PlanningGrid,
    visited_xy: np.ndarray,
    blacklist_xy: np.ndarray,
    visit_radius_m: float,
    min_cluster_cells: int,
    min_unknown_cells: int = 1,
) -> np.ndarray:
    """Candidate destinations, world xy (N, 2), m; see the module docstring."""
    rows, cols = np.nonzero(frontier_mask(pg, min_cluster_cells, min_unknown_cells))
    xy = pg.centre_of(rows, cols)
    excluded = np.vstack(
        [
            np.asarray(visited_xy, float).reshape(-1, 2),
            np.asarray(blacklist_xy, float).reshape(-1, 2),
        ]
    )
    if len(xy) and len(excluded):
        xy = xy[_farther_than(xy, excluded, visit_radius_m)]
    return xy


def _farther_than(xy: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """Mask of ``xy`` rows farther than ``radius`` from all ``points`` (chunked, O(N*M))."""
    keep = np.ones(len(xy), dtype=bool)
    r2 = radius * radius
    for lo in range(0, len(points), 256):
        p = points[lo : lo + 256]
        d2 = ((xy[:, None, :] - p[None, :, :]) ** 2).sum(axis=-1)
        keep &= (d2 > r2).all(axis=1)
    return keep
