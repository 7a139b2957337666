"""Information gain of a viewpoint: the unknown lattice cells a 270-degree LIDAR would see.

From a viewpoint ``p`` with heading ``yaw`` the scanner sees ``n_rays`` rays spread over the
full circle except the 90-degree blind sector behind it (bearings within 135 degrees of
``yaw``). A ray is sampled every ``step`` (half a lattice cell) out to ``range_m``; it stops
at the first occupied cell (that cell is seen, nothing behind it); cells outside the lattice
are unknown (the planning lattice stops two cells beyond the observed map). The gain is the
number of **distinct** unknown cells the rays within the field of view pass through.

:func:`ray_cells` casts all rays of all viewpoints at once (numpy arrays of shape
(viewpoints, rays, samples), no per-ray Python loop); :func:`best_yaw_gain` picks, per
viewpoint, the heading whose 270-degree window holds most unknown ray samples (a circular
window sum over the rays, so the blind sector points away from the unknown) and counts the
distinct unknown cells of that window. The range is the planner's ``gain_range_m`` (the
LIDAR reaches 30 m, but the cost grows with the range and the far cells are seen again on
the way; see :class:`slam_uav.nav.tsp.TspConfig`).
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.nav.planning_grid import PlanningGrid

FOV_HALF_RAD = math.radians(135.0)


def ray_cells(
    pg: PlanningGrid, points_xy: np.ndarray, n_rays: int, range_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint, ray and sample: the flat index of an unknown lattice cell the sample
    sees (``-1`` if the sample is not unknown or lies behind an occupied cell) and the
    rays' bearings (n_rays,). Cells outside the lattice get indices past the lattice's own
    (a padded index space, so each is counted once)."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    bearings = np.arange(n_rays) * (2.0 * math.pi / n_rays)
    step = 0.5 * pg.resolution_m
    dists = np.arange(1, int(math.ceil(range_m / step)) + 1) * step
    dx = np.cos(bearings)[:, None] * dists[None, :]
    dy = np.sin(bearings)[:, None] * dists[None, :]
    x = pts[:, 0, None, None] + dx[None]
    y = pts[:, 1, None, None] + dy[None]
    res = pg.resolution_m
    cols = np.floor((x - pg.origin_xy_m[0]) / res).astype(np.int64)
    rows = np.floor((y - pg.origin_xy_m[1]) / res).astype(np.int64)
    n_rows, n_cols = pg.shape
    inside = (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)
    rc, cc = np.clip(rows, 0, n_rows - 1), np.clip(cols, 0, n_cols - 1)
    occ = pg.occupied[rc, cc] & inside
    unk = pg.unknown[rc, cc] | ~inside
    # blocked: an occupied sample earlier on the ray (the occupied sample itself is seen)
    hit = np.cumsum(occ, axis=2)
    blocked = (hit - occ) > 0
    pad = int(math.ceil(range_m / res)) + 1
    flat = (rows + pad) * (n_cols + 2 * pad) + (cols + pad)
    return np.where(unk & ~blocked, flat, -1), bearings


def in_view(bearings: np.ndarray, yaw: float) -> np.ndarray:
    """Rays (bearings, rad) inside the 270-degree field of view of heading ``yaw``."""
    d = (bearings - yaw + math.pi) % (2.0 * math.pi) - math.pi
    return np.abs(d) <= FOV_HALF_RAD + 1e-9


def distinct_count(cells: np.ndarray) -> np.ndarray:
    """Per viewpoint (first axis) the number of distinct non-negative entries of ``cells``."""
    n = cells.shape[0]
    flat = cells.reshape(n, -1)
    vp = np.broadcast_to(np.arange(n)[:, None], flat.shape)
    ok = flat >= 0
    if not ok.any():
        return np.zeros(n, dtype=np.int64)
    key = np.unique(np.column_stack((vp[ok], flat[ok])), axis=0)
    return np.bincount(key[:, 0], minlength=n)


def best_yaw_gain(
    pg: PlanningGrid, points_xy: np.ndarray, n_rays: int, range_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint: the heading (rad) that points the blind sector away from the unknown,
    and the gain (distinct unknown cells seen) with that heading; see the module docstring."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return np.zeros(0), np.zeros(0, dtype=np.int64)
    cells, bearings = ray_cells(pg, pts, n_rays, range_m)
    per_ray = (cells >= 0).sum(axis=2)  # (V, R) unknown samples per ray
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
    gains = distinct_count(np.where(seen[:, :, None], cells, -1))
    return yaws, gains


def gain_at(pg: PlanningGrid, point_xy: np.ndarray, yaw: float, n_rays: int, range_m: float) -> int:
    """The gain of one viewpoint with a given heading."""
    cells, bearings = ray_cells(pg, np.asarray(point_xy, float)[None, :2], n_rays, range_m)
    seen = in_view(bearings, yaw)
    return int(distinct_count(np.where(seen[None, :, None], cells, -1))[0])
