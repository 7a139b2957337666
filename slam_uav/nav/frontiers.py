"""FindOpenSpaces (the paper's Algorithm 3): the grid points still worth flying to.

A lattice cell of the :class:`~slam_uav.nav.planning_grid.PlanningGrid` is a candidate when

* CheckOccupancy: it is free,
* CheckClearance: it is flyable (free with the vehicle's clearance to occupied cells),
* it borders unknown space (one of its 8 neighbours is unknown: a frontier cell), in a
  frontier cluster (8-connected) of at least ``min_cluster_cells`` cells: single cells next
  to a speck of unobserved floor are noise, not unexplored space,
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


def frontier_mask(pg: PlanningGrid, min_cluster_cells: int) -> np.ndarray:
    """Flyable cells next to unknown space, in clusters of at least ``min_cluster_cells``."""
    near_unknown = ndimage.binary_dilation(pg.unknown, structure=_EIGHT)
    frontier = pg.flyable & near_unknown
    if min_cluster_cells > 1 and frontier.any():
        labels, n = ndimage.label(frontier, structure=_EIGHT)
        sizes = np.bincount(labels.ravel(), minlength=n + 1)
        keep = sizes >= min_cluster_cells
        keep[0] = False
        frontier = keep[labels]
    return frontier


def find_open_spaces(
    pg: PlanningGrid,
    visited_xy: np.ndarray,
    blacklist_xy: np.ndarray,
    visit_radius_m: float,
    min_cluster_cells: int,
) -> np.ndarray:
    """Candidate destinations, world xy (N, 2), m; see the module docstring."""
    rows, cols = np.nonzero(frontier_mask(pg, min_cluster_cells))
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
