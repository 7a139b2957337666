"""explore_lite's frontier search (m-explore, Hörner 2016) on a :class:`PlanningGrid`.

The rule of ``frontier_search.cpp`` (read in hrnr/m-explore and its ROS 2 port; not copied):

* start at the robot's cell, or, when that is not free, at the nearest free cell;
* breadth-first over free cells, 4-connected: the free region the robot is in;
* a *frontier cell* is an unknown cell with at least one free cell among its 4 neighbours;
  a frontier cell 4-adjacent to the robot's free region starts a new frontier, which is
  grown over frontier cells 8-connected (the growth may pass frontier cells that border
  other free regions, as the original does);
* per frontier: ``size`` (cells), ``min_distance`` (m, from the centre of the robot's own
  cell to the nearest frontier cell's centre), ``middle`` (that nearest cell), ``centroid``
  (mean of the cells), ``initial`` (the first cell met);
* frontiers with ``size * resolution < min_frontier_size_m`` are dropped;
* ``cost = potential_scale * min_distance * resolution - gain_scale * size * resolution``
  (``min_distance`` is already in metres and is scaled by the resolution once more, as in
  the original), sorted ascending: the first is the goal.

Where this differs: the whole search is array labelling (scipy) instead of a cell-by-cell
BFS, so ``initial`` is the frontier cell 4-adjacent to the robot's region nearest to the
robot in a straight line (the original's first cell in BFS order; it is only drawn, never
used); every cell of a frontier is counted in ``size``, ``centroid`` and ``min_distance``
(the original skips its seed cell in the centroid and the distance, and in ROS 2 in the
size too: one cell); ties in cost keep the labelling order (``std::sort`` leaves it
unspecified).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from slam_uav.nav.planning_grid import PlanningGrid

_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class Frontier:
    """One frontier (map frame, m); see the module docstring."""

    size: int
    min_distance_m: float
    cost: float
    initial_xy: np.ndarray
    centroid_xy: np.ndarray
    middle_xy: np.ndarray
    cells_xy: np.ndarray


def frontier_cost(
    min_distance_m: float, size: int, resolution_m: float, potential_scale: float, gain_scale: float
) -> float:
    """explore_lite's ``frontierCost``: lower is better."""
    return potential_scale * min_distance_m * resolution_m - gain_scale * size * resolution_m


def search_from(
    pg: PlanningGrid,
    here_xy: np.ndarray,
    potential_scale: float,
    gain_scale: float,
    min_frontier_size_m: float,
) -> list[Frontier]:
    """The frontiers reachable from ``here_xy``, cheapest first (empty when the robot is off
    the lattice or no cell is free)."""
    start = _start_cell(pg, here_xy)
    if start is None:
        return []
    robot = pg.centre_of(*pg.cell_of(np.asarray(here_xy, float)[None, :2]))[0]
    labels4, _ = ndimage.label(pg.free, structure=_FOUR)
    region = labels4 == labels4[start]
    candidate = pg.unknown & ndimage.binary_dilation(pg.free, structure=_FOUR)
    seeds = candidate & ndimage.binary_dilation(region, structure=_FOUR)
    labels8, _ = ndimage.label(candidate, structure=_EIGHT)
    out = []
    res = pg.resolution_m
    for rows, cols, seed in _groups(labels8, seeds):
        if len(rows) * res < min_frontier_size_m:
            continue
        cells = pg.centre_of(rows, cols)
        d = np.hypot(*(cells - robot).T)
        k = int(np.argmin(d))
        first = pg.centre_of(*seed)
        initial = first[int(np.argmin(np.hypot(*(first - robot).T)))]
        cost = frontier_cost(float(d[k]), len(rows), res, potential_scale, gain_scale)
        out.append(
            Frontier(len(rows), float(d[k]), cost, initial, cells.mean(axis=0), cells[k], cells)
        )
    out.sort(key=lambda f: f.cost)
    return out


def _start_cell(pg: PlanningGrid, here_xy: np.ndarray) -> tuple[int, int] | None:
    """The robot's cell if free, else the nearest free cell; None off the lattice or when
    nothing is free."""
    rows, cols = pg.cell_of(np.asarray(here_xy, float)[None, :2])
    if not pg.inside(rows, cols)[0]:
        return None
    r, c = int(rows[0]), int(cols[0])
    if pg.free[r, c]:
        return r, c
    fr, fc = np.nonzero(pg.free)
    if len(fr) == 0:
        return None
    k = int(np.argmin((fr - r) ** 2 + (fc - c) ** 2))
    return int(fr[k]), int(fc[k])


def _groups(labels: np.ndarray, seeds: np.ndarray):
    """``(rows, cols, (seed_rows, seed_cols))`` of every labelled region holding a seed cell,
    in label order."""
    ids = np.unique(labels[seeds])
    ids = ids[ids > 0]
    if len(ids) == 0:
        return
    flat = labels.ravel()
    order = np.argsort(flat, kind="stable")
    bounds = np.searchsorted(flat[order], np.concatenate([ids, ids + 1]))
    seed_flat = seeds.ravel()
    n_cols = labels.shape[1]
    for lo, hi in zip(bounds[: len(ids)], bounds[len(ids) :], strict=True):
        idx = order[lo:hi]
        s = idx[seed_flat[idx]]
        yield idx // n_cols, idx % n_cols, (s // n_cols, s % n_cols)
