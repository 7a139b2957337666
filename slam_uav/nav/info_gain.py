"""Information gain of a viewpoint: the unknown lattice cells a 270-degree LIDAR would see.

From a viewpoint ``p`` with heading ``yaw`` the scanner sees ``n_rays`` rays spread over the
full circle except the 90-degree blind sector behind it (bearings within 135 degrees of
``yaw``). A ray is sampled every ``step`` (half a lattice cell) out to ``range_m``; it stops
at the first occupied cell (that cell is seen, nothing behind it); cells outside the lattice
are unknown (the planning lattice stops two cells beyond the observed map). The gain is the
number of **distinct** unknown cells the rays within the field of view pass through (counted
on a per-viewpoint bitmap of the window the range covers).

:func:`ray_cells` casts all rays of all viewpoints at once (numpy arrays of shape
(viewpoints, rays, samples), no per-ray Python loop); :func:`best_yaw_gain` picks, per
viewpoint, the heading whose 270-degree window holds most unknown ray samples (a circular
window sum over the rays, so the blind sector points away from the unknown) and counts the
distinct unknown cells of that window. The range is the planner's ``gain_range_m`` (the
LIDAR reaches 30 m, but the cost grows with the range and the far cells are seen again on
the way; see :class:`slam_uav.nav.tsp.TspConfig`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import ndimage

from slam_uav.nav.planning_grid import PlanningGrid

FOV_HALF_RAD = math.radians(135.0)


@functools.lru_cache(maxsize=8)
def ray_template(
    res_m: float, n_rays: int, range_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell offsets ``(drow, dcol)`` (n_rays, cells) of the cells the ray samples fall in,
    cast from a cell's centre (the same for every cell: viewpoints are cell centres), and
    how many samples fall in each (``weight``). A ray's samples pass through its cells in
    order, so each cell is listed once; rays with fewer cells repeat their last one with
    weight 0."""
    bearings = np.arange(n_rays) * (2.0 * math.pi / n_rays)
    step = 0.5 * res_m
    dists = np.arange(1, int(math.ceil(range_m / step)) + 1) * step
    dx = np.cos(bearings)[:, None] * dists[None, :]
    dy = np.sin(bearings)[:, None] * dists[None, :]
    dcol = np.floor(0.5 + dx / res_m).astype(np.int64)
    drow = np.floor(0.5 + dy / res_m).astype(np.int64)
    new_cell = np.ones(drow.shape, dtype=bool)
    new_cell[:, 1:] = (np.diff(drow, axis=1) != 0) | (np.diff(dcol, axis=1) != 0)
    width = int(new_cell.sum(axis=1).max())
    rows, cols, weights = (np.zeros((n_rays, width), dtype=np.int64) for _ in range(3))
    for k in range(n_rays):
        starts = np.flatnonzero(new_cell[k])
        n = len(starts)
        rows[k, :n], cols[k, :n] = drow[k, starts], dcol[k, starts]
        weights[k, :n] = np.diff(np.append(starts, drow.shape[1]))
        rows[k, n:], cols[k, n:] = rows[k, n - 1], cols[k, n - 1]
    return rows, cols, weights


def ray_cells(
    pg: PlanningGrid,
    points_xy: np.ndarray,
    n_rays: int,
    range_m: float,
    ignore: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint, ray and cell of :func:`ray_template`: the index of the unknown lattice
    cell seen, in a window of side ``2 * reach + 1`` cells centred on the viewpoint's own
    cell (``-1`` if not unknown or behind an occupied cell); and the rays' bearings
    (n_rays,). Rays start at the centre of the viewpoint's cell; cells outside the lattice
    are unknown; unknown cells marked in ``ignore`` (holes) are not counted."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    bearings = np.arange(n_rays) * (2.0 * math.pi / n_rays)
    drow, dcol, _ = ray_template(pg.resolution_m, n_rays, range_m)
    reach = window_reach(pg, range_m)
    code = np.pad(lattice_code(pg, ignore), reach).ravel()  # one flat gather
    width = pg.shape[1] + 2 * reach
    vr, vc = pg.cell_of(pts)
    vr, vc = np.clip(vr, 0, pg.shape[0] - 1), np.clip(vc, 0, pg.shape[1] - 1)
    base = (vr + reach) * width + (vc + reach)
    samples = code[base[:, None, None] + (drow * width + dcol)[None]]
    occ, unk = samples == 2, samples == 0
    # blocked: an occupied sample earlier on the ray (the occupied sample itself is seen)
    blocked = (np.cumsum(occ, axis=2) - occ) > 0
    side = 2 * reach + 1
    local = (drow + reach) * side + (dcol + reach)
    return np.where(unk & ~blocked, local[None], -1), bearings


def lattice_code(pg: PlanningGrid, holes: np.ndarray | None) -> np.ndarray:
    """One int8 per lattice cell: 0 unknown, 1 free, 2 occupied, 3 an unknown hole (all a
    viewpoint's gain depends on; outside the lattice counts as 0)."""
    code = pg.occupied.astype(np.int8) * 2 + pg.free
    if holes is not None:
        code = code + 3 * (holes & pg.unknown)
    return code.astype(np.int8)


def unknown_holes(pg: PlanningGrid, min_cells: int) -> np.ndarray:
    """Unknown cells in 8-connected unknown regions of fewer than ``min_cells`` cells (specks
    of floor between far beams: holes, not space; not counted as gain)."""
    labels, n = ndimage.label(pg.unknown, structure=np.ones((3, 3), dtype=bool))
    sizes = np.bincount(labels.ravel(), minlength=n + 1)
    small = sizes < min_cells
    small[0] = False
    return small[labels]


def window_reach(pg: PlanningGrid, range_m: float) -> int:
    """Half-side (cells) of the window that holds every cell a ray of ``range_m`` reaches."""
    return int(math.ceil(range_m / pg.resolution_m)) + 1


def in_view(bearings: np.ndarray, yaw: float) -> np.ndarray:
    """Rays (bearings, rad) inside the 270-degree field of view of heading ``yaw``."""
    d = (bearings - yaw + math.pi) % (2.0 * math.pi) - math.pi
    return np.abs(d) <= FOV_HALF_RAD + 1e-9


def distinct_count(cells: np.ndarray, reach: int) -> np.ndarray:
    """Per viewpoint (first axis) the number of distinct non-negative entries of ``cells``
    (window indices below ``(2 * reach + 1) ** 2``): a bitmap per viewpoint."""
    n = cells.shape[0]
    flat = cells.reshape(n, -1)
    seen = np.zeros((n, (2 * reach + 1) ** 2 + 1), dtype=bool)
    vp = np.broadcast_to(np.arange(n)[:, None], flat.shape)
    seen[vp, np.where(flat >= 0, flat, -1)] = True  # -1: the spare last column
    return seen[:, :-1].sum(axis=1)


def best_yaw_gain(
    pg: PlanningGrid,
    points_xy: np.ndarray,
    n_rays: int,
    range_m: float,
    ignore: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint: the heading (rad) that points the blind sector away from the unknown,
    and the gain (distinct unknown cells seen) with that heading; see the module docstring."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    cells, bearings = ray_cells(pg, pts, n_rays, range_m, ignore)
    weight = ray_template(pg.resolution_m, n_rays, range_m)[2]
    per_ray = ((cells >= 0) * weight[None]).sum(axis=2)  # (V, R) unknown samples per ray
    window = in_view(bearings, 0.0).astype(float)  # FOV of yaw 0, rolled per yaw below
    # circular correlation: score[v, k] = sum_j per_ray[v, (k + j)] * window[j]
    score = np.real(
        np.fft.ifft(np.fft.fft(per_ray, axis=1) * np.conj(np.fft.fft(window))[None, :], axis=1)
    )
    k = np.argmax(np.round(score, 6), axis=1)
    yaws = bearings[k]
    # rays seen with heading bearings[k]: window shifted by k
    idx = (np.arange(n_rays)[None, :] - k[:, None]) % n_rays
    seen = window[idx] > 0
    gains = distinct_count(np.where(seen[:, :, None], cells, -1), window_reach(pg, range_m))
    return yaws, gains


def gain_at(
    pg: PlanningGrid,
    point_xy: np.ndarray,
    yaw: float,
    n_rays: int,
    range_m: float,
    ignore: np.ndarray | None = None,
) -> int:
    """The gain of one viewpoint with a given heading."""
    cells, bearings = ray_cells(pg, np.asarray(point_xy, float)[None, :2], n_rays, range_m, ignore)
    seen = in_view(bearings, yaw)
    reach = window_reach(pg, range_m)
    return int(distinct_count(np.where(seen[None, :, None], cells, -1), reach)[0])
