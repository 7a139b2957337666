"""Viewpoint gains kept between replans while nothing they depend on has changed (FUEL's
cached viewpoints, made exact).

The gain of a viewpoint and its best heading (:func:`~slam_uav.nav.info_gain.best_yaw_gain`)
depend only on the lattice cells within ``reach`` cells of the viewpoint's cell (the ray
window, :func:`~slam_uav.nav.info_gain.window_reach`): their state (unknown / free /
occupied, cells outside the lattice unknown) and whether an unknown cell is a hole. A cached
value is reused while no such cell differs from when it was computed, which a summed-area
table of the changed cells answers per viewpoint in O(1); so the cached answer always equals
a fresh computation (the tests check it), and only viewpoints near what the LIDAR changed
since the last replan are ray-cast again.

Cells are keyed by **global** lattice indices relative to a fixed reference origin (the
planning window moves as the map grows), as in :mod:`slam_uav.nav.clusters`. A change of map
frame, resolution or ray settings empties the cache.
"""

from __future__ import annotations

import numpy as np

from slam_uav.nav.clusters import LatticeState
from slam_uav.nav.info_gain import best_yaw_gain, lattice_code, window_reach
from slam_uav.nav.planning_grid import PlanningGrid

BATCH = 128
"""Viewpoints ray-cast per call (bounds the (viewpoints, rays, samples) arrays' memory)."""


class GainCache:
    """Best heading and gain per viewpoint cell, valid while its ray window is unchanged."""

    def __init__(self, n_rays: int, range_m: float) -> None:
        self.n_rays = n_rays
        self.range_m = range_m
        self.hits = 0
        self.misses = 0
        self.reset()

    def reset(self) -> None:
        self._ref: tuple[float, float] | None = None
        self._res = 0.0
        self._prev: LatticeState | None = None  # the previous lattice's codes
        self._offset = (0, 0)  # global index of the current lattice's cell (0, 0)
        self._values: dict[tuple[int, int], tuple[float, int]] = {}

    def gains(
        self, pg: PlanningGrid, spots_xy: np.ndarray, holes: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per spot (N, 2; lattice cell centres, map frame m): the best heading (rad) and the
        gain, as :func:`~slam_uav.nav.info_gain.best_yaw_gain` would give them."""
        spots_xy = np.asarray(spots_xy, dtype=float).reshape(-1, 2)
        self._advance(pg, holes)
        rows, cols = pg.cell_of(spots_xy)
        global_rows = (rows + self._offset[0]).tolist()
        keys = list(zip(global_rows, (cols + self._offset[1]).tolist(), strict=True))
        todo = [k for k, key in enumerate(keys) if key not in self._values]
        self.misses += len(todo)
        self.hits += len(keys) - len(todo)
        for b in range(0, len(todo), BATCH):
            part = todo[b : b + BATCH]
            yaws, gains = best_yaw_gain(pg, spots_xy[part], self.n_rays, self.range_m, holes)
            for k, yaw, gain in zip(part, yaws.tolist(), gains.tolist(), strict=True):
                self._values[keys[k]] = (yaw, gain)
        out = [self._values[key] for key in keys]
        yaws = np.array([v[0] for v in out], dtype=float)
        return yaws, np.array([v[1] for v in out], dtype=np.int64)

    def _advance(self, pg: PlanningGrid, holes: np.ndarray | None) -> None:
        """Move to the lattice ``pg``: drop the cached values whose window changed."""
        if self._ref is None or abs(pg.resolution_m - self._res) > 1e-9:
            self.reset()
            self._ref, self._res = pg.origin_xy_m, pg.resolution_m
        shift = (
            (pg.origin_xy_m[1] - self._ref[1]) / pg.resolution_m,
            (pg.origin_xy_m[0] - self._ref[0]) / pg.resolution_m,
        )
        offset = (round(shift[0]), round(shift[1]))
        if max(abs(shift[0] - offset[0]), abs(shift[1] - offset[1])) > 1e-6:
            self.reset()  # the lattice moved by a fraction of a cell: nothing lines up
            self._ref, self._res, offset = pg.origin_xy_m, pg.resolution_m, (0, 0)
        new = LatticeState(lattice_code(pg, holes), offset)
        if self._prev is not None and self._values:
            self._drop_changed(self._prev, new, window_reach(pg, self.range_m))
        self._prev, self._offset = new, offset

    def _drop_changed(self, old: LatticeState, new: LatticeState, reach: int) -> None:
        a, b = old.bounds(), new.bounds()
        r0, c0 = min(a[0], b[0]), min(a[1], b[1])
        r1, c1 = max(a[2], b[2]), max(a[3], b[3])
        changed = old.window(r0, c0, r1, c1) != new.window(r0, c0, r1, c1)
        table = np.zeros((r1 - r0 + 1, c1 - c0 + 1), dtype=np.int64)
        table[1:, 1:] = changed.cumsum(axis=0).cumsum(axis=1)
        keys = np.array(list(self._values), dtype=np.int64).reshape(-1, 2) - (r0, c0)
        lo = np.clip(keys - reach, 0, changed.shape)
        hi = np.clip(keys + reach + 1, 0, changed.shape)
        n_changed = (
            table[hi[:, 0], hi[:, 1]]
            - table[lo[:, 0], hi[:, 1]]
            - table[hi[:, 0], lo[:, 1]]
            + table[lo[:, 0], lo[:, 1]]
        )
        stale = np.flatnonzero(n_changed > 0)
        for k in stale.tolist():
            del self._values[(int(keys[k, 0] + r0), int(keys[k, 1] + c0))]
