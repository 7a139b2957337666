"""The planner's view of the estimated occupancy grid: a coarser lattice with clearance.

:class:`PlanningGrid` pools the estimated grid (0.05 m) by an integer factor into cells of
``resolution_m`` (0.1 m by default) so that frontier search and A* work on 4x fewer cells:

* **occupied** if any pooled cell is occupied (conservative),
* **free** if not occupied and at least half of the pooled cells are observed free,
* **unknown** otherwise (never observed, or still uncertain).

``clearance_m`` of a cell is the distance from its centre to the nearest occupied cell's
centre minus half a cell (so an obstacle anywhere in that cell is no nearer than it says).
A cell is **flyable** when it is free and its clearance is at least the vehicle's required
clearance; only flyable cells are planned through (unknown space is never flown into blind).

Frames: the same map frame as the grid, metres; cell ``(row, col)`` has rows along +y.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from slam_uav.grid import OccupancyGrid

MAX_VISIBILITY_TESTS = 400
"""Cells tried (nearest first) by :meth:`PlanningGrid.nearest_reachable` for one that sees."""


class PlanningGrid:
    """Coarse masks of one grid snapshot; see the module docstring."""

    def __init__(self, grid: OccupancyGrid, resolution_m: float, clearance_m: float) -> None:
        factor = max(1, round(resolution_m / grid.resolution_m))
        self.factor = factor
        self.resolution_m = factor * grid.resolution_m
        self.required_clearance_m = clearance_m
        # only the observed part of the grid (plus two lattice cells of unknown around it)
        # matters: the grid grows in big chunks of unknown margin
        lo, (r0, c0) = _observed_window(grid.log_odds, 2 * factor, factor)
        gx, gy = grid.origin_xy_m
        self.origin_xy_m = (gx + c0 * grid.resolution_m, gy + r0 * grid.resolution_m)
        cfg = grid.config
        occ = _pool(lo >= _logit(cfg.occupied_threshold), factor)
        free_count = _pool_count(lo <= _logit(cfg.free_threshold), factor)
        self.occupied = occ > 0
        self.free = ~self.occupied & (free_count * 2 >= factor * factor)
        self.unknown = ~self.occupied & ~self.free
        if self.occupied.any():
            dist = ndimage.distance_transform_edt(~self.occupied)
            self.clearance_m = dist * self.resolution_m - 0.5 * self.resolution_m
        else:
            self.clearance_m = np.full(self.occupied.shape, np.inf)
        self.flyable = self.free & (self.clearance_m >= clearance_m)
        self._labels: np.ndarray | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # type: ignore[return-value]

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` of world points ``xy`` (N, 2), m (may fall outside the lattice)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        cols = np.floor((xy[:, 0] - self.origin_xy_m[0]) / self.resolution_m).astype(np.int64)
        rows = np.floor((xy[:, 1] - self.origin_xy_m[1]) / self.resolution_m).astype(np.int64)
        return rows, cols

    def centre_of(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """World xy (N, 2), m, of the centres of cells ``(rows, cols)``."""
        rows = np.asarray(rows, dtype=float).reshape(-1)
        cols = np.asarray(cols, dtype=float).reshape(-1)
        res = self.resolution_m
        return np.column_stack(
            (self.origin_xy_m[0] + (cols + 0.5) * res, self.origin_xy_m[1] + (rows + 0.5) * res)
        )

    def inside(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        n_rows, n_cols = self.shape
        return (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)

    def nearest_flyable(self, xy: np.ndarray, radius_m: float) -> tuple[int, int] | None:
        """The flyable cell ``(row, col)`` nearest to world point ``xy`` within ``radius_m``
        (the point's own cell when that is flyable), or None."""
        r, c = (int(v[0]) for v in self.cell_of(np.asarray(xy, dtype=float)[None, :2]))
        n_rows, n_cols = self.shape
        if 0 <= r < n_rows and 0 <= c < n_cols and self.flyable[r, c]:
            return r, c
        reach = max(1, math.ceil(radius_m / self.resolution_m))
        rows, cols = self._flyable_near(r, c, reach)
        if len(rows) == 0:
            return None
        d2 = (rows - r) ** 2 + (cols - c) ** 2
        k = int(np.argmin(d2))
        if d2[k] > reach * reach:
            return None
        return int(rows[k]), int(cols[k])

    def _flyable_near(self, r: int, c: int, reach: int) -> tuple[np.ndarray, np.ndarray]:
        """``(rows, cols)`` of the flyable cells within ``reach`` cells (square window) of
        cell ``(r, c)``, clipped to the lattice."""
        n_rows, n_cols = self.shape
        r0, r1 = max(r - reach, 0), min(r + reach + 1, n_rows)
        c0, c1 = max(c - reach, 0), min(c + reach + 1, n_cols)
        if r0 >= r1 or c0 >= c1:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        rows, cols = np.nonzero(self.flyable[r0:r1, c0:c1])
        return rows + r0, cols + c0

    def reachable_from(self, here_xy: np.ndarray, targets_xy: np.ndarray) -> np.ndarray:
        """Which ``targets_xy`` (N, 2) lie in the 4-connected flyable region of ``here_xy``
        (or, if the vehicle stands in a blocked cell, of the nearest flyable cell within
        the required clearance). Bool (N,)."""
        targets_xy = np.asarray(targets_xy, dtype=float).reshape(-1, 2)
        if self._labels is None:
            self._labels, _ = ndimage.label(self.flyable)
        labels = self._labels
        start = self.nearest_flyable(here_xy, self.required_clearance_m + self.resolution_m)
        if start is None:
            return np.zeros(len(targets_xy), dtype=bool)
        own = {int(labels[start])}
        tr, tc = self.cell_of(targets_xy)
        inside = self.inside(tr, tc)
        out = np.zeros(len(targets_xy), dtype=bool)
        out[inside] = np.isin(labels[tr[inside], tc[inside]], list(own))
        return out

    def nearest_reachable(
        self, here_xy: np.ndarray, point_xy: np.ndarray, radius_m: float, visible: bool = False
    ) -> np.ndarray | None:
        """Centre (world xy, m) of the flyable cell in the vehicle's 4-connected flyable
        region (see :meth:`reachable_from`) nearest to ``point_xy`` within ``radius_m``, or
        None. With ``visible`` the cell must also see the point: the straight segment between
        them crosses no occupied cell (the nearest cell through a wall is no place to look
        from)."""
        r, c = (int(v[0]) for v in self.cell_of(np.asarray(point_xy, dtype=float)[None, :2]))
        rows, cols = self._flyable_near(r, c, max(1, math.ceil(radius_m / self.resolution_m)))
        if len(rows) == 0:
            return None
        centres = self.centre_of(rows, cols)
        centres = centres[self.reachable_from(here_xy, centres)]
        if len(centres) == 0:
            return None
        point = np.asarray(point_xy, dtype=float)[:2]
        d = np.hypot(*(centres - point).T)
        for k in np.argsort(d, kind="stable")[:MAX_VISIBILITY_TESTS]:
            if d[k] > radius_m:
                return None
            if not visible or self.sees(centres[k], point):
                return centres[k]
        return None

    def sees(self, a_xy: np.ndarray, b_xy: np.ndarray) -> bool:
        """True when the straight segment a -> b (world m) crosses no occupied cell (sampled
        every half cell; cells outside the lattice are unknown, so they do not block)."""
        a = np.asarray(a_xy, dtype=float)[:2]
        b = np.asarray(b_xy, dtype=float)[:2]
        n = max(2, int(math.ceil(float(math.hypot(*(b - a))) / (0.5 * self.resolution_m))) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        rows, cols = self.cell_of(pts)
        inside = self.inside(rows, cols)
        return not bool(self.occupied[rows[inside], cols[inside]].any())

    def sees_all(self, points_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
        """:meth:`sees` from each of ``points_xy`` (N, 2) to ``b_xy``, at once (the same
        samples, so the same answers). Bool (N,)."""
        a = np.asarray(points_xy, dtype=float).reshape(-1, 2)
        b = np.asarray(b_xy, dtype=float)[:2]
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        lengths = np.hypot(*(b - a).T)
        n = np.maximum(2, np.ceil(lengths / (0.5 * self.resolution_m)).astype(np.int64) + 1)
        i = np.arange(int(n.max()))[None, :]
        s = i * (1.0 / (n - 1))[:, None]  # np.linspace(0, 1, n), row by row
        s[np.arange(len(a)), n - 1] = 1.0
        pts = a[:, None, :] + s[:, :, None] * (b - a)[:, None, :]
        rows, cols = self.cell_of(pts.reshape(-1, 2))
        hit = self.inside(rows, cols) & (i < n[:, None]).ravel()
        hit[hit] = self.occupied[rows[hit], cols[hit]]
        return ~hit.reshape(len(a), -1).any(axis=1)

    def is_flyable(self, a_xy: np.ndarray, b_xy: np.ndarray, exempt_start_m: float = 0.0) -> bool:
        """isFlyable (the paper's Algorithm 4): the straight segment a -> b (world m) crosses
        only flyable cells, sampled every half cell; samples within ``exempt_start_m`` of
        ``a`` are not checked (the vehicle may stand in a cell the inflation marks blocked)."""
        a = np.asarray(a_xy, dtype=float)[:2]
        b = np.asarray(b_xy, dtype=float)[:2]
        length = float(math.hypot(*(b - a)))
        n = max(2, int(math.ceil(length / (0.5 * self.resolution_m))) + 1)
        s = np.linspace(0.0, 1.0, n)
        pts = a + s[:, None] * (b - a)
        pts = pts[s * length >= exempt_start_m]
        if len(pts) == 0:
            return True
        rows, cols = self.cell_of(pts)
        inside = self.inside(rows, cols)
        if not inside.all():
            return False
        return bool(self.flyable[rows, cols].all())


def _logit(p: float) -> np.float32:
    return np.float32(math.log(p / (1.0 - p)))


def _observed_window(
    log_odds: np.ndarray, margin: int, align: int
) -> tuple[np.ndarray, tuple[int, int]]:
    """The sub-array of ``log_odds`` holding every observed (non-zero) cell plus ``margin``
    cells, its start aligned to multiples of ``align``; and that start ``(row, col)``."""
    observed = log_odds != 0
    rows = np.flatnonzero(observed.any(axis=1))
    if len(rows) == 0:
        return log_odds, (0, 0)
    cols = np.flatnonzero(observed.any(axis=0))
    n_rows, n_cols = log_odds.shape
    r0 = max(int(rows[0]) - margin, 0) // align * align
    c0 = max(int(cols[0]) - margin, 0) // align * align
    r1 = min(int(rows[-1]) + margin + 1, n_rows)
    c1 = min(int(cols[-1]) + margin + 1, n_cols)
    return log_odds[r0:r1, c0:c1], (r0, c0)


def _pad_to(mask: np.ndarray, factor: int) -> np.ndarray:
    n_rows, n_cols = mask.shape
    pr, pc = (-n_rows) % factor, (-n_cols) % factor
    if pr or pc:
        mask = np.pad(mask, ((0, pr), (0, pc)))
    return mask


def _pool(mask: np.ndarray, factor: int) -> np.ndarray:
    """Per coarse cell: whether any fine cell of ``mask`` is set (uint8)."""
    if factor == 1:
        return mask.astype(np.uint8)
    m = _pad_to(mask, factor)
    r, c = m.shape
    return m.reshape(r // factor, factor, c // factor, factor).any(axis=(1, 3)).astype(np.uint8)


def _pool_count(mask: np.ndarray, factor: int) -> np.ndarray:
    """Per coarse cell: how many fine cells of ``mask`` are set."""
    if factor == 1:
        return mask.astype(np.int32)
    m = _pad_to(mask, factor)
    r, c = m.shape
    return m.reshape(r // factor, factor, c // factor, factor).sum(axis=(1, 3), dtype=np.int32)
