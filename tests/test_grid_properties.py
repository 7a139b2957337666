"""Properties of the grid's ray walk (OccupancyGrid.update_scan), against exact geometry: the
cells a beam touches are the cells its segment passes through, each once, and the endpoint
cell of a returning beam is marked occupied."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid

MISS, HIT = -0.4, 0.85


def _grid(resolution_m: float) -> OccupancyGrid:
    """No surface margin, no hit protection, no range cut: the bare ray walk."""
    cfg = GridConfig(
        resolution_m=resolution_m,
        surface_margin_m=0.0,
        protect_hit_cells=False,
        max_update_range_m=200.0,
        log_odds_miss=MISS,
        log_odds_hit=HIT,
        initial_size_m=4.0,
    )
    return OccupancyGrid(cfg)


def _clip(p0, p1, lo, hi) -> tuple[float, float]:
    """Liang-Barsky: the parameter interval of segment p0 -> p1 inside the box [lo, hi]
    (empty when t0 > t1)."""
    t0, t1 = 0.0, 1.0
    d = p1 - p0
    for axis in (0, 1):
        if d[axis] == 0.0:
            if not lo[axis] <= p0[axis] <= hi[axis]:
                return 1.0, 0.0
            continue
        a, b = (lo[axis] - p0[axis]) / d[axis], (hi[axis] - p0[axis]) / d[axis]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t0, t1


def _cell_boxes(grid: OccupancyGrid, rows, cols):
    centres = grid.cell_to_world(rows, cols)
    half = 0.5 * grid.resolution_m
    return centres - half, centres + half


coord = st.floats(-4.0, 4.0, allow_nan=False).map(lambda v: round(v, 3))  # corners too
resolution = st.sampled_from([0.05, 0.1, 0.25])


@settings(max_examples=150)
@given(ox=coord, oy=coord, ex=coord, ey=coord, res=resolution, hit=st.booleans())
def test_one_beam_touches_exactly_the_cells_of_its_segment(ox, oy, ex, ey, res, hit):
    grid = _grid(res)
    origin, end = np.array([ox, oy]), np.array([ex, ey])
    grid.update_scan(origin, end[None, :], np.array([hit]))
    lo_all = grid.log_odds
    rows, cols = np.nonzero(lo_all)
    tol = 1e-4 * res  # the walk nudges the origin by < 1e-5 cell off grid corners
    lo, hi = _cell_boxes(grid, rows, cols)
    for r, c, a, b in zip(rows, cols, lo, hi, strict=True):
        t0, t1 = _clip(origin, end, a - tol, b + tol)
        assert t0 <= t1, f"cell {(r, c)} is off the segment"
    # every cell the segment crosses for more than a hair is touched, once
    end_rc = tuple(int(v[0]) for v in grid.world_to_cell(end[None, :]))
    (r0,), (c0,) = grid.world_to_cell(np.array([np.minimum(origin, end) - res]))
    (r1,), (c1,) = grid.world_to_cell(np.array([np.maximum(origin, end) + res]))
    rr, cc = np.meshgrid(np.arange(r0, r1 + 1), np.arange(c0, c1 + 1), indexing="ij")
    lo, hi = _cell_boxes(grid, rr.ravel(), cc.ravel())
    length = np.hypot(*(end - origin))
    for r, c, a, b in zip(rr.ravel(), cc.ravel(), lo, hi, strict=True):
        t0, t1 = _clip(origin, end, a + tol, b - tol)  # through the interior, not along a side
        if (t1 - t0) * length > 1e-3 * res and (r, c) != end_rc:
            assert lo_all[r, c] == np.float32(MISS), f"cell {(r, c)} crossed, not cleared once"
    # the endpoint: occupied when the beam returned, cleared (once) when it did not
    value = lo_all[end_rc]
    assert value == np.float32(HIT if hit else MISS)
    assert (lo_all > 0).sum() == int(hit)


@settings(max_examples=40)
@given(
    origin=st.tuples(coord, coord),
    ends=st.lists(st.tuples(coord, coord), min_size=1, max_size=30),
    hits=st.lists(st.booleans(), min_size=30, max_size=30),
    res=resolution,
)
def test_a_scan_touches_only_cells_on_its_beams(origin, ends, hits, res):
    grid = _grid(res)
    o, e = np.array(origin), np.array(ends)
    grid.update_scan(o, e, np.array(hits[: len(ends)]))
    rows, cols = np.nonzero(grid.log_odds)
    lo, hi = _cell_boxes(grid, rows, cols)
    tol = 1e-4 * res
    for a, b in zip(lo, hi, strict=True):
        assert any(np.less_equal(*_clip(o, p, a - tol, b + tol)) for p in e)
    # log-odds stay within the clamp
    assert grid.log_odds.min() >= grid.config.log_odds_min
    assert grid.log_odds.max() <= grid.config.log_odds_max
