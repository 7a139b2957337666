"""Occupancy grid: hand-made scans with known cells, clamping, growth, ROS values, and agreement
with a slow cell-by-cell reference traversal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid

RES = 0.05
HIT, MISS = 0.85, -0.4


def _plain(**overrides: float) -> GridConfig:
    """A config for the plain ray walk: no shield of a scan's own hits, no surface margin and a
    30 m update range (the shield and the margin have tests of their own)."""
    overrides.setdefault("protect_hit_cells", False)
    overrides.setdefault("surface_margin_m", 0.0)
    overrides.setdefault("max_update_range_m", 30.0)
    return GridConfig(**overrides)


def _grid(**overrides: float) -> OccupancyGrid:
    """A grid with the :func:`_plain` config (plus ``overrides``) centred on the origin."""
    return OccupancyGrid(_plain(**overrides), center_xy_m=(0.0, 0.0))


def _value_at(grid: OccupancyGrid, xy: tuple[float, float]) -> float:
    rows, cols = grid.world_to_cell(np.array([xy]))
    assert grid.in_bounds(rows, cols).all()
    return float(grid.log_odds[rows[0], cols[0]])


def _touched_world_cells(grid: OccupancyGrid) -> dict[tuple[int, int], float]:
    """Touched cells keyed by world-anchored lattice index (row, col) -> log-odds."""
    rows, cols = np.nonzero(grid.log_odds)
    r0 = round(grid.origin_xy_m[1] / grid.resolution_m)
    c0 = round(grid.origin_xy_m[0] / grid.resolution_m)
    return {
        (int(r) + r0, int(c) + c0): float(grid.log_odds[r, c])
        for r, c in zip(rows, cols, strict=True)
    }


# ------------------------------------------------------------------ a slow reference


def _walk_cells(x0: float, y0: float, x1: float, y1: float) -> list[tuple[int, int]]:
    """Amanatides & Woo: the cells (row, col) a segment visits, in order, one step at a time."""
    col, row = math.floor(x0 / RES), math.floor(y0 / RES)
    end_col, end_row = math.floor(x1 / RES), math.floor(y1 / RES)
    dx, dy = x1 - x0, y1 - y0
    step_c, step_r = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    t_next_c = ((col + (dx > 0)) * RES - x0) / dx if dx != 0 else math.inf
    t_next_r = ((row + (dy > 0)) * RES - y0) / dy if dy != 0 else math.inf
    dt_c = RES / abs(dx) if dx != 0 else math.inf
    dt_r = RES / abs(dy) if dy != 0 else math.inf
    cells = [(row, col)]
    for _ in range(abs(end_col - col) + abs(end_row - row)):
        if t_next_c < t_next_r:
            col += step_c
            t_next_c += dt_c
        else:
            row += step_r
            t_next_r += dt_r
        cells.append((row, col))
    return cells


def _reference_update(
    cells: dict[tuple[int, int], float],
    origin: np.ndarray,
    ends: np.ndarray,
    hit: np.ndarray,
    cfg: GridConfig,
) -> None:
    for (x1, y1), is_hit in zip(ends, hit, strict=True):
        visited = _walk_cells(origin[0], origin[1], x1, y1)
        free = visited[:-1] if is_hit else visited
        for cell in free:
            cells[cell] = cells.get(cell, 0.0) + cfg.log_odds_miss
        if is_hit:
            cells[visited[-1]] = cells.get(visited[-1], 0.0) + cfg.log_odds_hit
    for cell, value in cells.items():
        cells[cell] = min(max(value, cfg.log_odds_min), cfg.log_odds_max)


# ------------------------------------------------------------------ hand-made scans


def test_beam_frees_its_cells_and_marks_its_endpoint() -> None:
    grid = _grid()
    origin = np.array([1.01, 1.02])  # cell col 20, row 20
    grid.update_scan(origin, np.array([[2.013, 1.02]]), np.array([True]))  # ends in col 40
    for col in range(20, 40):
        assert _value_at(grid, ((col + 0.5) * RES, 1.02)) == pytest.approx(MISS)
    assert _value_at(grid, (40.5 * RES, 1.02)) == pytest.approx(HIT)
    assert _value_at(grid, (41.5 * RES, 1.02)) == 0.0  # beyond the hit: unknown
    assert _value_at(grid, (30.5 * RES, 1.02 + RES)) == 0.0  # neighbouring row untouched
    assert np.count_nonzero(grid.log_odds) == 21


def test_no_return_beam_frees_without_a_hit() -> None:
    grid = _grid()
    grid.update_scan(np.array([1.01, 1.02]), np.array([[1.01, 2.513]]), np.array([False]))
    touched = grid.log_odds[grid.log_odds != 0]
    assert len(touched) == 31  # rows 20 .. 50 of col 20, endpoint cell included
    np.testing.assert_allclose(touched, MISS)
    assert _value_at(grid, (1.01, 2.513)) == pytest.approx(MISS)


def test_long_beams_are_cut_at_the_update_range() -> None:
    grid = _grid(max_update_range_m=1.0)
    grid.update_scan(np.array([0.01, 0.02]), np.array([[3.01, 0.02]]), np.array([True]))
    assert not (grid.log_odds > 0).any()  # the hit at 3 m is beyond the range: no hit
    assert _value_at(grid, (0.97, 0.02)) == pytest.approx(MISS)
    assert _value_at(grid, (1.07, 0.02)) == 0.0


def test_each_beam_counts_once_per_cell_even_through_grid_corners() -> None:
    grid = _grid()
    origin = np.array([0.025, 0.025])  # a cell centre: 45 deg beams pass exactly through corners
    ends = origin + np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    grid.update_scan(origin, ends, np.zeros(4, dtype=bool))
    # origin cell: one miss per beam (the clamp at -2 would need 5)
    assert _value_at(grid, tuple(origin)) == pytest.approx(4 * MISS)
    # each beam makes 20 diagonal steps, each crossing one column and one row line: it visits
    # exactly 41 cells once (the side cell of a corner is shared by two beams at most once)
    assert grid.log_odds.sum() == pytest.approx(4 * 41 * MISS, rel=1e-5)
    assert grid.log_odds.min() == pytest.approx(4 * MISS)
    for k in range(1, 21):
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            assert _value_at(grid, (0.025 + sx * k * RES, 0.025 + sy * k * RES)) < 0.0


def test_a_cell_hit_by_a_beam_is_not_cleared_by_that_beam() -> None:
    grid = _grid()
    origin = np.array([1.01, 1.02])
    # beam A ends in col 30; beam B passes through that cell and ends in col 40;
    # beam C is a short return inside the origin cell
    ends = np.array([[1.513, 1.02], [2.013, 1.02], [1.02, 1.03]])
    grid.update_scan(origin, ends, np.ones(3, dtype=bool))
    assert _value_at(grid, (1.513, 1.02)) == pytest.approx(HIT + MISS)  # only B clears it
    assert _value_at(grid, (2.013, 1.02)) == pytest.approx(HIT)
    assert _value_at(grid, (1.413, 1.02)) == pytest.approx(2 * MISS)
    assert _value_at(grid, (1.01, 1.02)) == pytest.approx(HIT + 2 * MISS)  # A and B clear it


def test_log_odds_clamp_after_many_updates() -> None:
    grid = _grid()
    origin = np.array([1.01, 1.02])
    for _ in range(30):
        grid.update_scan(origin, np.array([[2.013, 1.02]]), np.array([True]))
    assert _value_at(grid, (40.5 * RES, 1.02)) == pytest.approx(3.5)
    assert _value_at(grid, (30.5 * RES, 1.02)) == pytest.approx(-2.0)
    assert grid.log_odds.max() == pytest.approx(3.5)
    assert grid.log_odds.min() == pytest.approx(-2.0)


def test_bad_inputs_and_non_finite_beams() -> None:
    grid = _grid()
    with pytest.raises(ValueError, match="hit flags"):
        grid.update_scan(np.zeros(2), np.ones((3, 2)), np.ones(2, dtype=bool))
    with pytest.raises(ValueError, match="origin"):
        grid.update_scan(np.array([np.nan, 0.0]), np.ones((1, 2)), np.ones(1, dtype=bool))
    ends = np.array([[np.inf, 0.0], [np.nan, 1.0], [1.013, 0.01]])
    grid.update_scan(np.array([0.01, 0.01]), ends, np.ones(3, dtype=bool))
    assert np.count_nonzero(grid.log_odds) == 21  # only the finite beam
    grid.update_scan(np.array([0.01, 0.01]), np.zeros((0, 2)), np.zeros(0, dtype=bool))


# ------------------------------------------------------------------ growth and geometry


def test_growth_keeps_old_content_at_its_world_place() -> None:
    grid = OccupancyGrid(_plain(initial_size_m=2.0), center_xy_m=(0.0, 0.0))
    assert grid.shape == (40, 40)
    assert grid.origin_xy_m == pytest.approx((-1.0, -1.0))
    origin = np.array([0.01, 0.02])
    ends = np.array([[0.813, 0.02], [0.01, -0.713], [-0.51, 0.52]])
    grid.update_scan(origin, ends, np.ones(3, dtype=bool))
    before = _touched_world_cells(grid)
    grid.update_scan(np.array([12.0, 9.0]), np.array([[14.0, -6.0]]), np.array([True]))
    assert grid.shape[0] > 40 and grid.shape[1] > 40
    after = _touched_world_cells(grid)
    for cell, value in before.items():
        assert after[cell] == pytest.approx(value, abs=1e-6) or after[cell] < value
    for xy in ends:
        assert _value_at(grid, tuple(xy)) == pytest.approx(HIT)
    assert _value_at(grid, (14.0, -6.0)) == pytest.approx(HIT)
    # grows to the left/bottom too, never shrinks
    shape = grid.shape
    grid.grow_to_include(np.array([[-20.0, -20.0]]))
    assert grid.shape[0] > shape[0] and grid.shape[1] > shape[1]
    assert grid.origin_xy_m[0] <= -20.0 and grid.origin_xy_m[1] <= -20.0
    for xy in ends:
        assert _value_at(grid, tuple(xy)) == pytest.approx(HIT)
    grid.grow_to_include(np.array([[0.0, 0.0]]))
    assert grid.shape[0] >= shape[0]


def test_world_cell_round_trip_and_lattice() -> None:
    grid = OccupancyGrid(_plain(), center_xy_m=(3.33, -7.1))
    ox, oy = grid.origin_xy_m
    assert round(ox / RES) * RES == pytest.approx(ox)  # lattice anchored at the world origin
    rng = np.random.default_rng(0)
    xy = rng.uniform(-5.0, 5.0, (100, 2)) + np.array([3.33, -7.1])
    rows, cols = grid.world_to_cell(xy)
    assert grid.in_bounds(rows, cols).all()
    centres = grid.cell_to_world(rows, cols)
    assert np.abs(centres - xy).max() <= RES / 2 + 1e-9
    assert (cols == np.floor((xy[:, 0] - ox) / RES).astype(int)).all()
    assert (rows == np.floor((xy[:, 1] - oy) / RES).astype(int)).all()
    assert not grid.in_bounds(np.array([-1, 0]), np.array([0, grid.shape[1]])).any()


# ------------------------------------------------------------------ values and masks


def test_ros_values_and_masks() -> None:
    grid = _grid()
    origin = np.array([1.01, 1.02])
    grid.update_scan(origin, np.array([[2.013, 1.02]]), np.array([True]))
    values = grid.values()
    assert values.dtype == np.int8
    rows, cols = grid.world_to_cell(np.array([[40.5 * RES, 1.02], [30.5 * RES, 1.02], [0, 0]]))
    # p = 1 - 1 / (1 + e^0.85) = 0.7006, 1 - 1 / (1 + e^-0.4) = 0.4013
    assert values[rows, cols].tolist() == [70, 40, -1]
    assert (values == -1).sum() == values.size - 21
    occupied, free, unknown = grid.occupied_mask(), grid.free_mask(), grid.unknown_mask()
    assert occupied[rows[0], cols[0]] and not free[rows[0], cols[0]]
    assert unknown[rows[1], cols[1]]  # p = 0.40 is not yet below the free threshold 0.35
    grid.update_scan(origin, np.array([[2.013, 1.02]]), np.array([False]))
    assert grid.free_mask()[rows[1], cols[1]]
    assert (occupied.astype(int) + free + unknown == 1).all()  # the masks partition the grid
    for _ in range(20):
        grid.update_scan(origin, np.array([[2.013, 1.02]]), np.array([True]))
    # clamped: e^3.5 -> 97, e^-2 -> 12
    assert grid.values()[rows, cols].tolist() == [97, 12, -1]
    np.testing.assert_allclose(
        grid.probabilities()[rows, cols],
        [1 / (1 + math.exp(-3.5)), 1 / (1 + math.exp(2)), 0.5],
        rtol=1e-6,
    )


def test_clear_and_copy() -> None:
    grid = _grid()
    grid.update_scan(np.array([1.01, 1.02]), np.array([[2.013, 1.02]]), np.array([True]))
    twin = grid.copy()
    shape, origin = grid.shape, grid.origin_xy_m
    grid.clear()
    assert grid.shape == shape and grid.origin_xy_m == origin
    assert (grid.values() == -1).all()
    assert np.count_nonzero(twin.log_odds) == 21  # the copy is independent
    twin.update_scan(np.array([1.01, 1.02]), np.array([[1.01, 2.0]]), np.array([True]))
    assert (grid.values() == -1).all()


# ------------------------------------------------------------------ vectorised vs reference


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_matches_cell_by_cell_reference(seed: int) -> None:
    cfg = _plain(initial_size_m=4.0, max_update_range_m=6.0)
    grid = OccupancyGrid(cfg, center_xy_m=(0.0, 0.0))
    reference: dict[tuple[int, int], float] = {}
    rng = np.random.default_rng(seed)
    for _ in range(4):
        origin = rng.uniform(-1.0, 1.0, 2)
        angle = rng.uniform(-np.pi, np.pi, 150)
        length = rng.uniform(0.0, 5.0, 150)
        ends = origin + length[:, None] * np.stack((np.cos(angle), np.sin(angle)), axis=1)
        hit = rng.random(150) < 0.8
        grid.update_scan(origin, ends, hit)
        _reference_update(reference, origin, ends, hit, cfg)
    got = _touched_world_cells(grid)
    cells = set(got) | set(reference)
    agree = sum(abs(got.get(c, 0.0) - reference.get(c, 0.0)) < 1e-4 for c in cells)
    assert len(cells) > 1000
    assert agree / len(cells) >= 0.98


def test_a_grazing_beam_does_not_clear_a_wall_the_same_scan_hits():
    """A wall whose surface cells are the row y = 1.0 .. 1.05 m: two beams hit it, a third
    grazes it (3 degrees), passing through the first hit's cell on its way along the wall.

    (The first hit used to end exactly on a grid corner, (2.0, 1.0): the walk then crossed
    its last two lines at once and cleared the beam's own hit cell, which the shield hid;
    there was no grazing beam near it.)"""
    origin = np.array([0.0, 0.9])
    ends = np.array([[2.02, 1.02], [2.42, 1.02], [4.0, 1.11]])
    hits = np.array([True, True, False])
    shielded = _grid(protect_hit_cells=True)
    plain = _grid(protect_hit_cells=False)
    for g in (shielded, plain):
        for _ in range(5):
            g.update_scan(origin, ends, hits)
    assert _value_at(shielded, (2.02, 1.02)) > 0.0  # still occupied
    assert _value_at(shielded, (2.02, 1.02)) > _value_at(plain, (2.02, 1.02))
    assert _value_at(shielded, (1.0, 0.955)) < 0.0  # open space is still cleared


# ------------------------------------------------------------------ surface margin


def _wall_scan(xs: np.ndarray, y: float) -> np.ndarray:
    return np.stack((xs, np.full_like(xs, y)), axis=1)


def test_surface_margin_squarely_keeps_one_margin_before_the_hit() -> None:
    """Beams hitting a wall x = 1.012 m head-on, one per cell row: with a 5 cm margin the cell
    before the hit cell (0.95..1.0 m, 1.2 cm off the wall) keeps its value, the one before it
    is cleared."""
    origin = np.array([0.01, 0.025])
    ends = _wall_scan(np.linspace(-0.175, 0.225, 9), 1.012)[:, ::-1]
    hit = np.ones(9, dtype=bool)
    plain, margin = _grid(), _grid(surface_margin_m=0.05)
    for g in (plain, margin):
        g.update_scan(origin, ends, hit)
        assert _value_at(g, (1.02, 0.025)) == pytest.approx(HIT)
        assert _value_at(g, (0.92, 0.025)) == pytest.approx(MISS)
    assert _value_at(plain, (0.97, 0.025)) == pytest.approx(MISS)
    assert _value_at(margin, (0.97, 0.025)) == 0.0


def test_surface_margin_keeps_grazing_beams_off_the_wall_they_hit() -> None:
    """Beams from the origin hit a wall along y = 0.501 m at 2..4 m, 76..83 deg off its normal.
    Without a margin they cross the row just below the wall (0.45..0.5 m) and clear it over
    metres; with a 6 cm margin they stop clearing margin / cos(incidence) short of their
    hits, before that row, while the open space they crossed is still cleared."""
    origin = np.array([0.0, 0.0])
    ends = _wall_scan(np.linspace(2.0, 4.0, 41), 0.501)
    hit = np.ones(len(ends), dtype=bool)
    plain, margin = _grid(), _grid(surface_margin_m=0.06)
    for g in (plain, margin):
        g.update_scan(origin, ends, hit)
    below = np.array([[x, 0.475] for x in np.arange(2.525, 4.0, RES)])
    rows, cols = plain.world_to_cell(below)
    assert (plain.log_odds[rows, cols] < 0.0).sum() >= 10
    rows, cols = margin.world_to_cell(below)
    assert (margin.log_odds[rows, cols] == 0.0).all()
    assert _value_at(margin, (3.0, 0.52)) >= HIT - 1e-6
    assert _value_at(margin, (1.0, 0.2)) < 0.0


def test_surface_margin_grows_with_range_and_spares_no_return_beams() -> None:
    origin = np.array([0.01, 0.025])
    wall = _wall_scan(np.linspace(-0.175, 0.225, 9), 3.012)[:, ::-1]
    open_beam = np.array([[0.01, -3.0]])
    ends = np.vstack((wall, open_beam))
    hit = np.r_[np.ones(9, dtype=bool), False]
    near = _grid(surface_margin_m=0.05)
    far = _grid(surface_margin_m=0.05, surface_margin_per_m=0.02)  # 0.11 m at 3 m
    for g in (near, far):
        g.update_scan(origin, ends, hit)
        assert _value_at(g, (0.01, -2.98)) == pytest.approx(MISS)  # no-return: cleared fully
    assert _value_at(near, (2.92, 0.025)) == pytest.approx(MISS)
    assert _value_at(far, (2.92, 0.025)) == 0.0
    assert _value_at(far, (2.87, 0.025)) == pytest.approx(MISS)
