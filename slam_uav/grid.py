"""Log-odds occupancy grid: the map that SLAM writes and the planners read.

Frames and layout
-----------------
World frame x/y in metres (REP-103). The store is a float32 array indexed ``[row, col]`` with
rows along world +y and columns along world +x (ROS ``map_server`` convention: row 0 lies at
the origin's y, *not* at the top of an image). ``origin_xy_m`` is the world position of the
lower-left corner of cell ``(0, 0)``; cells are ``resolution_m`` squares. The cell lattice is
anchored at the world origin (every cell corner is an integer multiple of the resolution), so
two grids with the same resolution always share their cells, whatever their extents.

Values
------
Each cell holds the log-odds ``l = log(p / (1 - p))`` of being occupied; ``l == 0`` exactly
means "never observed". ROS values (:meth:`OccupancyGrid.values`) are ``-1`` for unobserved
cells and ``round(100 * p)`` otherwise.

Updates
-------
:meth:`OccupancyGrid.update_scan` integrates one planar scan with an exact grid traversal
(Amanatides & Woo): the cells a beam crosses are the origin cell plus one cell per crossed
vertical grid line and one per crossed horizontal grid line, which are generated for all beams
at once with numpy (no per-beam or per-cell Python loop). Every beam therefore visits each of
its cells exactly once, so no de-duplication is needed, and the work is proportional to the
summed beam lengths (the scan), not to the map. The grid grows in chunks when a scan reaches
outside it and never shrinks.

A returning beam stops clearing ``surface_margin_m`` (perpendicular to the surface it hit, so
``margin / cos(incidence)`` along the beam) short of its hit: the pose error displaces a scan by
about a cell, and a beam grazing a wall would otherwise erase the wall's surface cells over a
long stretch. The surface direction comes from the scan's own neighbouring endpoints.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import GridConfig

GROW_MARGIN_M = 8.0
"""Extra room (m) added beyond a scan that reaches outside the grid, so growth is rare."""

_TIE_BREAK_CELLS = (3.1e-6, 7.3e-6)
"""Offset (cells; sub-micrometre at 5 cm) added to a beam's origin so that no beam passes exactly
through a grid corner; an exact corner crossing would make the traversal count one diagonal
cell twice and skip a side cell. Far below any sensor's resolution."""


_NORMAL_HALF_WINDOW = 2
"""Endpoints on either side (in bearing) that enter a surface-direction estimate."""

_MIN_COS_INCIDENCE = 0.05
"""Floor of the incidence cosine in the surface margin (a beam ~87 deg off the normal)."""


class OccupancyGrid:
    """A growing 2D log-odds occupancy grid (float32), parameters from :class:`GridConfig`.

    ``center_xy_m`` (world, m) is the centre of the initial ``initial_size_m`` square extent.
    """

    def __init__(
        self, config: GridConfig | None = None, center_xy_m: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        self.config = config if config is not None else GridConfig()
        self._res = float(self.config.resolution_m)
        n = max(1, math.ceil(self.config.initial_size_m / self._res))
        self._col0 = math.floor(center_xy_m[0] / self._res) - n // 2
        self._row0 = math.floor(center_xy_m[1] / self._res) - n // 2
        self._log_odds = np.zeros((n, n), dtype=np.float32)
        self._margin_cells = math.ceil(GROW_MARGIN_M / self._res)
        self._work = _Workspace()

    # ------------------------------------------------------------------ geometry

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the store."""
        return self._log_odds.shape  # type: ignore[return-value]

    @property
    def resolution_m(self) -> float:
        """Cell side, m."""
        return self._res

    @property
    def origin_xy_m(self) -> tuple[float, float]:
        """World xy (m) of the lower-left corner of cell ``(0, 0)``."""
        return (self._col0 * self._res, self._row0 * self._res)

    @property
    def log_odds(self) -> np.ndarray:
        """Read-only view of the log-odds store ``[row = y, col = x]``."""
        view = self._log_odds.view()
        view.flags.writeable = False
        return view

    def world_to_cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer ``(rows, cols)`` of the cells holding world points ``xy`` (``(N, 2)``, m).

        Points off the grid get indices outside ``[0, shape)``; check with :meth:`in_bounds`.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        cols = np.floor(xy[:, 0] / self._res).astype(np.int64) - self._col0
        rows = np.floor(xy[:, 1] / self._res).astype(np.int64) - self._row0
        return rows, cols

    def cell_to_world(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """World xy (``(N, 2)``, m) of the centres of cells ``(rows, cols)``."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1)
        cols = np.asarray(cols, dtype=np.float64).reshape(-1)
        x = (cols + self._col0 + 0.5) * self._res
        y = (rows + self._row0 + 0.5) * self._res
        return np.stack((x, y), axis=-1)

    def in_bounds(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Boolean mask: which ``(rows, cols)`` lie on the grid."""
        rows, cols = np.asarray(rows), np.asarray(cols)
        n_rows, n_cols = self.shape
        return (rows >= 0) & (rows < n_rows) & (cols >= 0) & (cols < n_cols)

    def grow_to_include(self, xy: np.ndarray) -> None:
        """Grow the grid (by at least :data:`GROW_MARGIN_M`) so world points ``xy`` are inside.

        Content keeps its world place; the grid never shrinks. No-op when all points fit.
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(xy) == 0:
            return
        lo = np.floor(xy.min(axis=0) / self._res).astype(np.int64)
        hi = np.floor(xy.max(axis=0) / self._res).astype(np.int64)
        self._grow_cells(int(lo[0]), int(lo[1]), int(hi[0]), int(hi[1]))

    def _grow_cells(self, col_lo: int, row_lo: int, col_hi: int, row_hi: int) -> None:
        """Make absolute lattice cells ``[col_lo, col_hi] x [row_lo, row_hi]`` part of the grid."""
        n_rows, n_cols = self.shape
        c0, r0 = self._col0, self._row0
        c1, r1 = c0 + n_cols, r0 + n_rows  # exclusive
        if col_lo >= c0 and row_lo >= r0 and col_hi < c1 and row_hi < r1:
            return
        m = self._margin_cells
        nc0 = min(c0, col_lo - m) if col_lo < c0 else c0
        nr0 = min(r0, row_lo - m) if row_lo < r0 else r0
        nc1 = max(c1, col_hi + 1 + m) if col_hi >= c1 else c1
        nr1 = max(r1, row_hi + 1 + m) if row_hi >= r1 else r1
        grown = np.zeros((nr1 - nr0, nc1 - nc0), dtype=np.float32)
        grown[r0 - nr0 : r0 - nr0 + n_rows, c0 - nc0 : c0 - nc0 + n_cols] = self._log_odds
        self._log_odds, self._col0, self._row0 = grown, nc0, nr0

    # ------------------------------------------------------------------ updates

    def update_scan(self, origin_xy: np.ndarray, endpoints_xy: np.ndarray, hit: np.ndarray) -> None:
        """Integrate one planar scan (world frame, m).

        ``origin_xy`` (2,) is the sensor position, ``endpoints_xy`` (N, 2) the beam endpoints
        and ``hit`` (N,) bool whether a beam returned (``False`` for a no-return beam given at
        its maximum range: it frees its whole length and marks nothing occupied). Every cell a
        beam crosses gets ``log_odds_miss`` once per beam; the endpoint cell of a returning
        beam gets ``log_odds_hit`` instead (that beam does not also clear it). A returning
        beam clears only up to its surface margin (see :meth:`_free_ends`; with
        ``surface_margin_m = 0`` up to its hit cell). Beams longer than ``max_update_range_m``
        are cut there and count as no-return. Beams with a
        non-finite endpoint are ignored. Cells are clamped to ``[log_odds_min, log_odds_max]``
        after the whole scan is added.
        """
        origin = np.asarray(origin_xy, dtype=np.float64).reshape(2)
        ends = np.asarray(endpoints_xy, dtype=np.float64).reshape(-1, 2)
        hit = np.asarray(hit, dtype=bool).reshape(-1)
        if len(hit) != len(ends):
            raise ValueError(f"{len(ends)} endpoints but {len(hit)} hit flags")
        if not np.isfinite(origin).all():
            raise ValueError(f"scan origin {origin} is not finite")
        finite = np.isfinite(ends).all(axis=1)
        if not finite.all():
            ends, hit = ends[finite], hit[finite]
        ends, hit = self._truncate(origin, ends, hit)
        free_ends = ends
        if self.config.surface_margin_m > 0.0 and hit.any():
            free_ends = self._free_ends(origin, ends, hit)
        self._integrate(origin, ends, free_ends, hit)

    def _truncate(
        self, origin: np.ndarray, ends: np.ndarray, hit: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cut beams at ``max_update_range_m``; a cut beam is no-return."""
        max_range = float(self.config.max_update_range_m)
        delta = ends - origin
        length = np.hypot(delta[:, 0], delta[:, 1])
        too_long = length > max_range
        if too_long.any():
            scale = max_range / length[too_long]
            ends = ends.copy()
            ends[too_long] = origin + delta[too_long] * scale[:, None]
            hit = hit & ~too_long
        return ends, hit

    def _free_ends(self, origin: np.ndarray, ends: np.ndarray, hit: np.ndarray) -> np.ndarray:
        """Where each returning beam stops clearing (world m, ``(N, 2)``): short of its hit.

        A beam tells that the space it crossed is free, but the surface it hit is only known
        up to the pose error, which displaces the whole scan by about a cell. Cells closer to
        the hit surface than ``margin = surface_margin_m + surface_margin_per_m * range`` (m,
        measured perpendicular to the surface) may therefore be the surface itself, and the
        beam does not clear them: it stops ``margin / cos(incidence)`` (at most its whole
        length) before its hit. A beam meeting a wall squarely gives up a margin; a beam
        grazing a corridor wall, which crosses the wall's surface cells over a long stretch
        and would erase them, gives up that stretch. The incidence is the angle between the
        beam and the surface normal, which is estimated from the scan itself: the principal
        direction of the returning endpoints neighbouring in bearing (a window of
        ``2 * _NORMAL_HALF_WINDOW + 1``). No-return beams are unchanged.
        """
        cfg = self.config
        idx = np.flatnonzero(hit)
        pts = ends[idx]
        delta = pts - origin
        rng = np.hypot(delta[:, 0], delta[:, 1])
        order = np.argsort(np.arctan2(delta[:, 1], delta[:, 0]), kind="stable")
        tangent = _window_direction(pts[order] - origin, _NORMAL_HALF_WINDOW)
        cos_inc = np.empty(len(idx))
        with np.errstate(divide="ignore", invalid="ignore"):
            beam = delta[order] / rng[order, None]
            # |tangent x beam| = |sin(tangent, beam)| = cos(angle between beam and normal)
            cos_inc[order] = np.abs(tangent[:, 0] * beam[:, 1] - tangent[:, 1] * beam[:, 0])
            cos_inc = np.where(np.isfinite(cos_inc), cos_inc, 1.0)
            margin = cfg.surface_margin_m + cfg.surface_margin_per_m * rng
            keep = np.minimum(margin / np.maximum(cos_inc, _MIN_COS_INCIDENCE), rng)
            scale = np.where(rng > 0.0, 1.0 - keep / rng, 0.0)
        free_ends = ends.copy()
        free_ends[idx] = origin + delta * scale[:, None]
        return free_ends

    def _integrate(
        self, origin: np.ndarray, ends: np.ndarray, free_ends: np.ndarray, hit: np.ndarray
    ) -> None:
        """Add the misses of beams from ``origin`` to ``free_ends`` and the hits at ``ends``
        (world m; a free end lies on its beam), then clamp.

        A returning beam (``hit``) does not clear the cell its free part ends in (its hit
        cell when the two ends coincide)."""
        res = self._res
        # continuous lattice coordinates (cells, world-anchored), origin nudged off corners
        u0 = origin[0] / res + _TIE_BREAK_CELLS[0]
        v0 = origin[1] / res + _TIE_BREAK_CELLS[1]
        c0, r0 = math.floor(u0), math.floor(v0)
        hit_c = np.floor(ends[hit, 0] / res).astype(np.int64)
        hit_r = np.floor(ends[hit, 1] / res).astype(np.int64)
        u1, v1 = free_ends[:, 0] / res, free_ends[:, 1] / res
        # a beam ending exactly on a grid corner crosses its last two lines at once (both
        # would enter the end cell): nudge that end as the origin, which moves the beam off
        # every corner; the nudge is positive, so the end cell (floor) is the same
        corner = (u1 == np.floor(u1)) & (v1 == np.floor(v1))
        if corner.any():
            u1 = np.where(corner, u1 + _TIE_BREAK_CELLS[0], u1)
            v1 = np.where(corner, v1 + _TIE_BREAK_CELLS[1], v1)
        c1 = np.floor(u1).astype(np.int64)
        r1 = np.floor(v1).astype(np.int64)
        box = _cell_box(c0, r0, np.concatenate((c1, hit_c)), np.concatenate((r1, hit_r)))
        # one cell of padding: a rounding slip at a near-corner crossing stays on the grid
        self._grow_cells(box[0] - 1, box[1] - 1, box[2] + 1, box[3] + 1)
        # from here on, coordinates are grid-local (cell (0, 0) of the store)
        u0, v0, u1, v1 = u0 - self._col0, v0 - self._row0, u1 - self._col0, v1 - self._row0
        c0, r0, c1, r1 = c0 - self._col0, r0 - self._row0, c1 - self._col0, r1 - self._row0
        du, dv = u1 - u0, v1 - v0
        dc, dr = c1 - c0, r1 - r0
        drop_x, drop_y = _end_entry(u0, v0, du, dv, c1, r1, dc, dr, hit)
        count_x = np.abs(dc) - drop_x
        count_y = np.abs(dr) - drop_y
        n_x = int(count_x.sum())
        n_cols = self.shape[1]
        ws = self._work
        free = ws.array("free", n_x + int(count_y.sum()), np.int64)
        _entered_cells(free[:n_x], ws, (u0, v0), (du, dv), c1, dc, count_x, (1, n_cols))
        _entered_cells(free[n_x:], ws, (v0, u0), (dv, du), r1, dr, count_y, (n_cols, 1))

        flat = self._log_odds.reshape(-1)
        hit_flat = (hit_r - self._row0) * n_cols + (hit_c - self._col0)
        if self.config.protect_hit_cells and len(hit_flat):
            free = self._unprotected(free, hit_flat, n_cols)
        miss = np.float32(self.config.log_odds_miss)
        np.add.at(flat, free, miss)
        n_origin_free = len(hit) - int(np.count_nonzero(hit & (dc == 0) & (dr == 0)))
        flat[r0 * n_cols + c0] += miss * np.float32(n_origin_free)
        np.add.at(flat, hit_flat, np.float32(self.config.log_odds_hit))
        # every touched cell lies in the scan's box: clamp that window (scan-sized, no alloc)
        window = self._log_odds[
            box[1] - self._row0 - 1 : box[3] - self._row0 + 2,
            box[0] - self._col0 - 1 : box[2] - self._col0 + 2,
        ]
        np.clip(window, self.config.log_odds_min, self.config.log_odds_max, out=window)

    def _unprotected(self, free: np.ndarray, hit_flat: np.ndarray, n_cols: int) -> np.ndarray:
        """``free`` without the cells within one cell of a hit of the same scan.

        A beam that grazes a wall passes within a centimetre of the wall's surface cells and
        would clear them, while the beams that hit that wall squarely in the same scan mark
        them; letting the scan's own hits shield their neighbourhood stops corridor walls
        from eroding. Scan-sized work: a boolean scratch the size of the grid, set and reset
        at the protected cells only.
        """
        offsets = np.array([dr * n_cols + dc for dr in (-1, 0, 1) for dc in (-1, 0, 1)])
        shield = (hit_flat[:, None] + offsets[None, :]).reshape(-1)
        size = self._log_odds.size
        shield = shield[(shield >= 0) & (shield < size)]
        mark = self._work.array("shield", size, np.bool_)
        if not self._work.shield_clean(size):
            mark.fill(False)
        mark[shield] = True
        keep = free[~mark[free]]
        mark[shield] = False
        return keep

    def clear(self) -> None:
        """Forget everything (all cells unknown), keeping the extent; for a map rebuild."""
        self._log_odds.fill(0.0)

    def copy(self) -> OccupancyGrid:
        """An independent copy (same config, extent and content)."""
        other = OccupancyGrid.__new__(OccupancyGrid)
        other.config = self.config.model_copy()
        other._res, other._col0, other._row0 = self._res, self._col0, self._row0
        other._margin_cells = self._margin_cells
        other._log_odds = self._log_odds.copy()
        other._work = _Workspace()
        return other

    # ------------------------------------------------------------------ queries

    def probabilities(self) -> np.ndarray:
        """Occupancy probability per cell, float32 ``[row, col]`` (0.5 for unobserved cells)."""
        return (1.0 / (1.0 + np.exp(-self._log_odds))).astype(np.float32)

    def values(self) -> np.ndarray:
        """ROS ``nav_msgs/OccupancyGrid`` values, int8 ``[row, col]``.

        ``-1`` where the log-odds is exactly 0 (never observed), else ``round(100 * p)``.
        """
        out = np.rint(100.0 * self.probabilities()).astype(np.int8)
        out[self._log_odds == 0.0] = -1
        return out

    def occupied_mask(self) -> np.ndarray:
        """Cells with ``p >= occupied_threshold``."""
        return self._log_odds >= _logit(self.config.occupied_threshold)

    def occupied_mask_at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Occupancy test of the given in-bounds cells only (no full-grid work)."""
        return self._log_odds[rows, cols] >= _logit(self.config.occupied_threshold)

    def free_mask(self) -> np.ndarray:
        """Cells with ``p <= free_threshold`` (observed free)."""
        return self._log_odds <= _logit(self.config.free_threshold)

    def unknown_mask(self) -> np.ndarray:
        """Cells neither free nor occupied by the thresholds: never observed or still uncertain.

        The three masks partition the grid. For "never observed" alone use ``values() == -1``.
        """
        return ~(self.occupied_mask() | self.free_mask())


def _window_direction(pts: np.ndarray, half: int) -> np.ndarray:
    """Unit principal direction (``(N, 2)``) of each point's window ``pts[i - half : i + half +
    1]`` (the ends padded by repeating the first and last point), from windowed second
    moments by cumulative sums: O(N), no per-point loop. NaN where a window is one point."""
    n, w = len(pts), 2 * half + 1
    padded = np.concatenate((np.repeat(pts[:1], half, 0), pts, np.repeat(pts[-1:], half, 0)))
    padded = padded - pts.mean(axis=0)  # centred: second moments without cancellation
    x, y = padded[:, 0], padded[:, 1]
    csum = np.zeros((5, n + w))
    np.cumsum(np.stack((x, y, x * x, x * y, y * y)), axis=1, out=csum[:, 1:])
    mx, my, mxx, mxy, myy = (csum[:, w:] - csum[:, :n]) / w
    sxx, sxy, syy = mxx - mx * mx, mxy - mx * my, myy - my * my
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    out = np.stack((np.cos(angle), np.sin(angle)), axis=-1)
    out[(sxx + syy) <= 1e-12] = np.nan
    return out


def _logit(p: float) -> np.float32:
    return np.float32(math.log(p / (1.0 - p)))


def _end_entry(
    u0: float,
    v0: float,
    du: np.ndarray,
    dv: np.ndarray,
    c1: np.ndarray,
    r1: np.ndarray,
    dc: np.ndarray,
    dr: np.ndarray,
    hit: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Which crossing enters each returning beam's endpoint cell: the last one along the beam.

    Grid-local cell coordinates. Returns boolean masks ``(drop_x, drop_y)``: drop the last
    vertical-line (respectively horizontal-line) crossing of that beam from its free cells.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        # last vertical line crossed: x = c1 moving +x, x = c1 + 1 moving -x (same for y)
        t_x = np.where(dc != 0, (c1 + (dc < 0) - u0) / du, -np.inf)
        t_y = np.where(dr != 0, (r1 + (dr < 0) - v0) / dv, -np.inf)
    by_x = (dc != 0) & (t_x > t_y)
    by_y = (dr != 0) & ~by_x
    return hit & by_x, hit & by_y


def _cell_box(c0: int, r0: int, c1: np.ndarray, r1: np.ndarray) -> tuple[int, int, int, int]:
    """``(col_lo, row_lo, col_hi, row_hi)`` (inclusive) of the origin cell and end cells."""
    if len(c1) == 0:
        return c0, r0, c0, r0
    return (
        min(c0, int(c1.min())),
        min(r0, int(r1.min())),
        max(c0, int(c1.max())),
        max(r0, int(r1.max())),
    )


class _Workspace:
    """Reusable scratch arrays for scan updates.

    A scan update needs a handful of arrays of ~10^5 elements; allocating them afresh each
    scan costs more than the arithmetic (the allocator returns big blocks to the OS and the
    pages fault in again), so they are kept and grown geometrically, never shrunk.
    """

    def __init__(self) -> None:
        self._arrays: dict[str, np.ndarray] = {}
        self._iota: dict[str, np.ndarray] = {}
        self._shield_size = -1

    def shield_clean(self, size: int) -> bool:
        """Whether the shield scratch is known all-False for a grid of ``size`` cells (it is
        reset after every use; a fresh or regrown buffer needs one fill)."""
        clean = self._shield_size == size and len(self._arrays.get("shield", ())) >= size
        self._shield_size = size
        return clean

    def array(self, name: str, n: int, dtype: type) -> np.ndarray:
        """A scratch array of ``n`` elements (contents undefined), valid until the next call."""
        buf = self._arrays.get(name)
        if buf is None or len(buf) < n:
            size = max(n, int(1.5 * len(buf)) if buf is not None else n, 1024)
            buf = self._arrays[name] = np.empty(size, dtype=dtype)
        return buf[:n]

    def iota(self, n: int, dtype: type) -> np.ndarray:
        """``0, 1, ..., n - 1`` of ``dtype`` (int64 or float64); read-only use."""
        key = np.dtype(dtype).char
        iota = self._iota.get(key)
        if iota is None or len(iota) < n:
            size = max(n, int(1.5 * len(iota)) if iota is not None else n, 1024)
            iota = self._iota[key] = np.arange(size, dtype=dtype)
        return iota[:n]

    def segment_ids(self, counts: np.ndarray) -> np.ndarray:
        """Segment number of every element for positive ``counts``: ``repeat(arange, counts)``."""
        n = int(counts.sum())
        ids = self.array("segment_ids", n, np.int64)
        ids.fill(0)
        ids[np.cumsum(counts[:-1])] = 1
        return np.cumsum(ids, out=ids)


def _entered_cells(
    out: np.ndarray,
    ws: _Workspace,
    start: tuple[float, float],
    delta: tuple[np.ndarray, np.ndarray],
    i1: np.ndarray,
    di: np.ndarray,
    count: np.ndarray,
    strides: tuple[int, int],
) -> None:
    """Write into ``out`` the flat indices of the cells beams enter across lines ``a = const``.

    Grid-local cells; ``a`` is the axis whose lines are crossed (x for vertical lines), ``b``
    the other one. Every beam starts at ``start = (a0, b0)`` and moves by ``delta[k] =
    (da[k], db[k])``, ending in the cell whose ``a`` index is ``i1[k] = floor(a0) + di[k]``.
    It crosses ``|di[k]|`` lines and so enters the cells with ``a`` indices ``floor(a0) +
    sign(di) * (1 .. |di|)``; only the first ``count[k]`` of them (``|di|`` or ``|di| - 1``,
    leaving out the endpoint cell) are written, beam after beam. A flat index is ``a *
    strides[0] + b * strides[1]``. ``len(out)`` must be ``count.sum()``.
    """
    (a0, b0), (da, db) = start, delta
    sel = np.flatnonzero(count)
    if len(sel) == 0:
        return
    counts, di_s = count[sel], di[sel]
    neg = di_s < 0
    starts = np.cumsum(counts) - counts
    # entered a-indices of a beam are contiguous: lowest .. lowest + count - 1 (any order is fine)
    lowest = np.where(neg, i1[sel] + (np.abs(di_s) - counts), math.floor(a0) + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = db[sel] / da[sel]  # finite: these beams move along a
    n = len(out)
    ids = ws.segment_ids(counts)
    a_idx = np.take(lowest - starts, ids, out=ws.array("a", n, np.int64), mode="wrap")
    a_idx += ws.iota(n, np.int64)
    # the crossed line is a = a_idx + neg; b there is b0 + (line - a0) * slope, where
    # |line - a0| <= |da| keeps the product accurate even for steep beams
    b_at = np.take(lowest - starts + neg - a0, ids, out=ws.array("b", n, np.float64), mode="wrap")
    b_at += ws.iota(n, np.float64)
    b_at *= np.take(slope, ids, out=ws.array("s", n, np.float64), mode="wrap")
    b_at += b0
    # b >= 1 - eps (the grid has a one-cell pad around the scan): truncation is floor
    np.copyto(out, b_at, casting="unsafe")
    if strides[1] != 1:
        out *= strides[1]
    if strides[0] != 1:
        a_idx *= strides[0]
    out += a_idx
