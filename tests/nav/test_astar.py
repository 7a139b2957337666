"""A* (8-connected, Euclidean heuristic) against a brute-force Dijkstra on random grids."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from slam_uav.nav.astar import astar, path_length_cells


def dijkstra_cost(free: np.ndarray, start, goal) -> float:
    """Shortest path cost with the same move rules, by exhaustive Dijkstra (no heuristic)."""
    n_rows, n_cols = free.shape
    free = free.copy()
    free[start] = True
    dist = np.full(free.shape, np.inf)
    dist[start] = 0.0
    heap = [(0.0, start)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                if dr == dc == 0:
                    continue
                nr, nc = r + dr, c + dc
                if not (0 <= nr < n_rows and 0 <= nc < n_cols) or not free[nr, nc]:
                    continue
                if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                    continue
                nd = d + math.hypot(dr, dc)
                if nd < dist[nr, nc]:
                    dist[nr, nc] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return float(dist[goal])


def assert_valid(path, free, start, goal):
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    for (r0, c0), (r1, c1) in zip(path[:-1], path[1:], strict=True):
        dr, dc = r1 - r0, c1 - c0
        assert max(abs(dr), abs(dc)) == 1
        assert free[r1, c1]
        if dr and dc:
            assert free[r0 + dr, c0] and free[r0, c0 + dc], "cut a corner"


@pytest.mark.parametrize("seed", range(40))
def test_astar_matches_brute_force_dijkstra(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(8, 40, size=2))
    free = rng.random(shape) > rng.uniform(0.1, 0.45)
    cells = np.argwhere(free)
    start, goal = (
        tuple(int(v) for v in cells[i]) for i in rng.choice(len(cells), 2, replace=False)
    )
    expected = dijkstra_cost(free, start, goal)
    path = astar(free, start, goal)
    if math.isinf(expected):
        assert path is None
        return
    assert path is not None
    assert_valid(path, free, start, goal)
    assert path_length_cells(path) == pytest.approx(expected, abs=1e-9)


def test_astar_goes_round_a_wall():
    free = np.ones((10, 10), dtype=bool)
    free[1:10, 5] = False  # a wall with a gap at row 0
    path = astar(free, (9, 0), (9, 9))
    assert path is not None
    assert min(r for r, _ in path) == 0
    assert path_length_cells(path) == pytest.approx(dijkstra_cost(free, (9, 0), (9, 9)))


def test_astar_blocked_goal_and_start_in_blocked_cell():
    free = np.ones((5, 5), dtype=bool)
    free[2, 2] = False
    assert astar(free, (0, 0), (2, 2)) is None
    path = astar(free, (2, 2), (4, 4))  # the start may stand in a blocked cell
    assert path is not None and tuple(path[-1]) == (4, 4)


def test_astar_no_way_through():
    free = np.ones((6, 6), dtype=bool)
    free[:, 3] = False
    assert astar(free, (0, 0), (0, 5)) is None
