"""Frontier clusters of the planning lattice, maintained incrementally (the FUEL tour's nodes).

A **frontier cell** is a free lattice cell (:class:`~slam_uav.nav.planning_grid.PlanningGrid`)
with an unknown 8-neighbour. A **raw cluster** is an 8-connected component of frontier cells;
a raw cluster of fewer than ``min_cells`` cells is dropped (noise), one whose extent along its
principal axis exceeds ``max_extent_m`` is split along that axis (PCA, then equal-width bins,
recursively), so each cluster can be seen from one viewpoint.

:class:`FrontierClusters` keeps the raw clusters between calls and, on :meth:`update`, only
re-examines the bounding box of lattice cells whose state (unknown / free / occupied) changed
since the last update, grown by one cell (a frontier cell depends on its 3x3 neighbourhood):
raw clusters away from that box are kept as they are; the ones touching it are rebuilt from
the new frontier mask inside the box plus their own cells outside it (components never join
except through changed cells). The lattice may grow or shift (the grid grows, the planning
window follows the observed cells): cells are kept in **global** lattice indices, relative to
a fixed reference origin, so a shift only moves the window. The result equals a from-scratch
extraction (:func:`extract_clusters`), which the tests check on random grids and changes.

Frames: cluster cells are global ``(row, col)`` indices; :meth:`FrontierClusters.centres_xy`
and the cells' centres are in the planner's map frame, m. A change of map frame (reframe)
resets the state (the next update is a full extraction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from slam_uav.nav.planning_grid import PlanningGrid

_EIGHT = np.ones((3, 3), dtype=bool)
UNKNOWN, FREE, OCCUPIED = 0, 1, 2


@dataclass(frozen=True)
class LatticeState:
    """Cell states (``UNKNOWN`` / ``FREE`` / ``OCCUPIED``, int8) of a lattice window whose cell
    ``(0, 0)`` is global cell ``offset``; outside the window every cell is unknown."""

    state: np.ndarray
    offset: tuple[int, int]

    @staticmethod
    def of(pg: PlanningGrid, ref_xy: tuple[float, float]) -> LatticeState:
        state = np.zeros(pg.shape, dtype=np.int8)
        state[pg.free] = FREE
        state[pg.occupied] = OCCUPIED
        res = pg.resolution_m
        r0 = round((pg.origin_xy_m[1] - ref_xy[1]) / res)
        c0 = round((pg.origin_xy_m[0] - ref_xy[0]) / res)
        return LatticeState(state, (int(r0), int(c0)))

    def window(self, r0: int, c0: int, r1: int, c1: int) -> np.ndarray:
        """States of global cells ``[r0, r1) x [c0, c1)`` (unknown outside the window)."""
        out = np.zeros((r1 - r0, c1 - c0), dtype=np.int8)
        orr, oc = self.offset
        n_rows, n_cols = self.state.shape
        a0, a1 = max(r0, orr), min(r1, orr + n_rows)
        b0, b1 = max(c0, oc), min(c1, oc + n_cols)
        if a0 < a1 and b0 < b1:
            out[a0 - r0 : a1 - r0, b0 - c0 : b1 - c0] = self.state[
                a0 - orr : a1 - orr, b0 - oc : b1 - oc
            ]
        return out

    def bounds(self) -> tuple[int, int, int, int]:
        orr, oc = self.offset
        return orr, oc, orr + self.state.shape[0], oc + self.state.shape[1]


def frontier_of(state: np.ndarray) -> np.ndarray:
    """Frontier cells of a state window: free with an unknown 8-neighbour (the window's own
    border is judged with unknown outside it)."""
    unknown = np.pad(state == UNKNOWN, 1, constant_values=True)
    near = ndimage.binary_dilation(unknown, structure=_EIGHT)[1:-1, 1:-1]
    return (state == FREE) & near


def components(mask: np.ndarray, r0: int, c0: int) -> list[np.ndarray]:
    """8-connected components of ``mask`` as arrays (K, 2) of global cells, sorted."""
    labels, n = ndimage.label(mask, structure=_EIGHT)
    if n == 0:
        return []
    rows, cols = np.nonzero(labels)
    lab = labels[rows, cols]
    order = np.argsort(lab, kind="stable")
    splits = np.flatnonzero(np.diff(lab[order])) + 1
    cells = np.column_stack((rows[order] + r0, cols[order] + c0))
    return [_sorted(c) for c in np.split(cells, splits)]


def _sorted(cells: np.ndarray) -> np.ndarray:
    return cells[np.lexsort((cells[:, 1], cells[:, 0]))]


def split_cluster(cells: np.ndarray, res_m: float, max_extent_m: float) -> list[np.ndarray]:
    """``cells`` (K, 2) cut along its principal axis into pieces of extent <= max_extent_m
    (deterministic: a function of the cell set only)."""
    if len(cells) < 2:
        return [cells]
    pts = cells.astype(float)
    centred = pts - pts.mean(axis=0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    axis = vecs[:, -1]
    if axis[np.argmax(np.abs(axis))] < 0:
        axis = -axis  # the eigenvector's sign is arbitrary: fix it
    proj = centred @ axis * res_m
    extent = float(proj.max() - proj.min())
    if extent <= max_extent_m:
        return [cells]
    n = int(np.ceil(extent / max_extent_m))
    edges = np.linspace(proj.min(), proj.max(), n + 1)
    bins = np.clip(np.searchsorted(edges, proj, side="right") - 1, 0, n - 1)
    out = []
    for b in range(n):
        piece = cells[bins == b]
        if len(piece):
            out.extend(split_cluster(piece, res_m, max_extent_m))
    return out


def finish(raw: list[np.ndarray], min_cells: int, res_m: float, max_extent_m: float) -> list:
    """The clusters of raw components: small ones dropped, large ones split; sorted by their
    first cell (so two extractions of the same mask list them alike)."""
    out = []
    for cells in raw:
        if len(cells) >= min_cells:
            out.extend(_sorted(p) for p in split_cluster(cells, res_m, max_extent_m))
    out.sort(key=lambda c: (int(c[0, 0]), int(c[0, 1]), len(c)))
    return out


def extract_clusters(
    state: LatticeState, min_cells: int, res_m: float, max_extent_m: float
) -> list[np.ndarray]:
    """From-scratch clusters of a lattice state (the reference :meth:`update` must equal)."""
    r0, c0, r1, c1 = state.bounds()
    win = state.window(r0 - 1, c0 - 1, r1 + 1, c1 + 1)
    raw = components(frontier_of(win), r0 - 1, c0 - 1)
    return finish(raw, min_cells, res_m, max_extent_m)


class FrontierClusters:
    """Raw frontier components kept across updates; see the module docstring."""

    def __init__(self, min_cells: int, max_extent_m: float) -> None:
        self.min_cells = min_cells
        self.max_extent_m = max_extent_m
        self.ref_xy: tuple[float, float] | None = None
        self.res_m = 0.0
        self.prev: LatticeState | None = None
        self.raw: list[np.ndarray] = []
        self.clusters: list[np.ndarray] = []
        self.changed_box: tuple[int, int, int, int] | None = None  # last update's, global
        self.updates = 0
        self.full_updates = 0

    def reset(self) -> None:
        self.ref_xy, self.prev, self.raw, self.clusters = None, None, [], []

    def update(self, pg: PlanningGrid) -> list[np.ndarray]:
        """The clusters of ``pg`` (global cells), re-examining only what changed."""
        self.updates += 1
        if self.ref_xy is None or abs(pg.resolution_m - self.res_m) > 1e-9:
            self.ref_xy, self.res_m = pg.origin_xy_m, pg.resolution_m
            self.prev = None
        new = LatticeState.of(pg, self.ref_xy)
        if self.prev is None:
            self.full_updates += 1
            r0, c0, r1, c1 = new.bounds()
            self.raw = components(
                frontier_of(new.window(r0 - 1, c0 - 1, r1 + 1, c1 + 1)), r0 - 1, c0 - 1
            )
            self.changed_box = (r0 - 1, c0 - 1, r1 + 1, c1 + 1)
        else:
            self._incremental(self.prev, new)
        self.prev = new
        self.clusters = finish(self.raw, self.min_cells, self.res_m, self.max_extent_m)
        return self.clusters

    def _incremental(self, old: LatticeState, new: LatticeState) -> None:
        box = _changed_box(old, new)
        self.changed_box = box
        if box is None:
            return
        r0, c0, r1, c1 = box[0] - 1, box[1] - 1, box[2] + 1, box[3] + 1  # frontier reach
        keep, touched = [], []
        for cells in self.raw:
            inside = _in_box(cells, r0 - 1, c0 - 1, r1 + 1, c1 + 1)
            (touched if inside.any() else keep).append(cells)
        pieces = [c[~_in_box(c, r0, c0, r1, c1)] for c in touched]
        cells = np.vstack([np.zeros((0, 2), dtype=np.int64), *pieces])
        wr0 = min([r0, *cells[:, 0].tolist()]) if len(cells) else r0
        wc0 = min([c0, *cells[:, 1].tolist()]) if len(cells) else c0
        wr1 = max([r1, *(cells[:, 0] + 1).tolist()]) if len(cells) else r1
        wc1 = max([c1, *(cells[:, 1] + 1).tolist()]) if len(cells) else c1
        mask = np.zeros((wr1 - wr0, wc1 - wc0), dtype=bool)
        # the new frontier inside the box (its state one cell around it decides)
        inner = frontier_of(new.window(r0 - 1, c0 - 1, r1 + 1, c1 + 1))[1:-1, 1:-1]
        mask[r0 - wr0 : r1 - wr0, c0 - wc0 : c1 - wc0] = inner
        if len(cells):
            mask[cells[:, 0] - wr0, cells[:, 1] - wc0] = True
        self.raw = keep + components(mask, wr0, wc0)

    def centres_xy(self) -> np.ndarray:
        """Mean cell centre of each cluster, map frame (N, 2), m."""
        return np.array([self.cells_xy(c).mean(axis=0) for c in self.clusters]).reshape(-1, 2)

    def cells_xy(self, cells: np.ndarray) -> np.ndarray:
        """Centres of global cells ``cells`` (K, 2), map frame, m."""
        assert self.ref_xy is not None
        res = self.res_m
        return np.column_stack(
            (self.ref_xy[0] + (cells[:, 1] + 0.5) * res, self.ref_xy[1] + (cells[:, 0] + 0.5) * res)
        )


def _in_box(cells: np.ndarray, r0: int, c0: int, r1: int, c1: int) -> np.ndarray:
    return (cells[:, 0] >= r0) & (cells[:, 0] < r1) & (cells[:, 1] >= c0) & (cells[:, 1] < c1)


def _changed_box(old: LatticeState, new: LatticeState) -> tuple[int, int, int, int] | None:
    """Bounding box ``(r0, c0, r1, c1)`` of global cells whose state differs, or None."""
    a, b = old.bounds(), new.bounds()
    r0, c0 = min(a[0], b[0]), min(a[1], b[1])
    r1, c1 = max(a[2], b[2]), max(a[3], b[3])
    diff = old.window(r0, c0, r1, c1) != new.window(r0, c0, r1, c1)
    rows = np.flatnonzero(diff.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(diff.any(axis=0))
    return r0 + int(rows[0]), c0 + int(cols[0]), r0 + int(rows[-1]) + 1, c0 + int(cols[-1]) + 1
