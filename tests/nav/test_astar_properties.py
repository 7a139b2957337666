"""A* as a property (hypothesis): on any small grid, from any cell to any cell, the path is
connected 8-neighbour steps over traversable cells that never cut a corner, as short as a
brute-force Dijkstra's, and None exactly when Dijkstra finds no way (start == goal, a blocked
start, a blocked goal, one-row grids and cells off the grid included)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slam_uav.nav.astar import astar, path_length_cells

from .test_astar import assert_valid, dijkstra_cost


@st.composite
def problems(draw):
    rows, cols = draw(st.integers(1, 12)), draw(st.integers(1, 12))
    cells = draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))
    free = np.array(cells, dtype=bool).reshape(rows, cols)
    cell = st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1))
    return free, draw(cell), draw(cell)


@settings(max_examples=300)
@given(problem=problems())
def test_astar_is_a_shortest_valid_path_or_none_iff_unreachable(problem):
    free, start, goal = problem
    expected = dijkstra_cost(free, start, goal) if free[goal] else math.inf
    path = astar(free, start, goal)
    if math.isinf(expected):
        assert path is None
        return
    assert path is not None
    assert_valid(path, free, start, goal)
    assert path_length_cells(path) == pytest.approx(expected, abs=1e-9)
    assert len(set(path)) == len(path)  # no cell twice


@settings(max_examples=50)
@given(problem=problems(), off=st.tuples(st.integers(-3, 15), st.integers(-3, 15)))
def test_a_start_or_goal_off_the_grid_has_no_path(problem, off):
    free, start, goal = problem
    if 0 <= off[0] < free.shape[0] and 0 <= off[1] < free.shape[1]:
        return
    assert astar(free, off, goal) is None
    assert astar(free, start, off) is None
