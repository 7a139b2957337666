"""A* on an 8-connected occupancy lattice (the paper's Eq. 6: F = G + H, H Euclidean).

Cells are ``(row, col)`` of a boolean ``traversable`` array. A move goes to one of the eight
neighbours at cost 1 (straight) or sqrt(2) (diagonal) cells; a diagonal move needs both cells
it cuts past to be traversable (no squeezing between two blocked corners). The heuristic is
the straight-line distance in cells, admissible and consistent for these costs, so the path
found is a shortest one. The start cell is always allowed (the vehicle may stand in a cell
the inflation marks blocked); the goal must be traversable.

Pure Python on flat indices with a binary heap: the search touches only the cells it expands,
never the whole array, apart from one conversion of the mask to a ``bytes`` object.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

SQRT2 = math.sqrt(2.0)
_MOVES = ((-1, -1, SQRT2), (-1, 0, 1.0), (-1, 1, SQRT2), (0, -1, 1.0), (0, 1, 1.0),
          (1, -1, SQRT2), (1, 0, 1.0), (1, 1, SQRT2))  # fmt: skip


def astar(
    traversable: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> list[tuple[int, int]] | None:
    """Shortest 8-connected path from ``start`` to ``goal`` (both included), or None.

    Length is in cells; see the module docstring for the move rules.
    """
    n_rows, n_cols = traversable.shape
    sr, sc = int(start[0]), int(start[1])
    gr, gc = int(goal[0]), int(goal[1])
    if not (0 <= sr < n_rows and 0 <= sc < n_cols and 0 <= gr < n_rows and 0 <= gc < n_cols):
        return None
    if not traversable[gr, gc]:
        return None
    free = bytearray(np.ascontiguousarray(traversable, dtype=np.uint8).tobytes())
    start_i, goal_i = sr * n_cols + sc, gr * n_cols + gc
    free[start_i] = 1
    g = {start_i: 0.0}
    parent = {start_i: -1}
    closed = bytearray(n_rows * n_cols)
    hypot = math.hypot
    heap = [(hypot(sr - gr, sc - gc), 0.0, start_i)]
    moves = [(dr * n_cols + dc, dr, dc, cost) for dr, dc, cost in _MOVES]
    while heap:
        _, g_here, i = heapq.heappop(heap)
        if closed[i]:
            continue
        if i == goal_i:
            return _unwind(parent, i, n_cols)
        closed[i] = 1
        r, c = divmod(i, n_cols)
        for step, dr, dc, cost in moves:
            nr, nc = r + dr, c + dc
            if nr < 0 or nr >= n_rows or nc < 0 or nc >= n_cols:
                continue
            j = i + step
            if not free[j] or closed[j]:
                continue
            if dr and dc and not (free[i + dr * n_cols] and free[i + dc]):
                continue
            g_new = g_here + cost
            if g_new < g.get(j, math.inf):
                g[j] = g_new
                parent[j] = i
                heapq.heappush(heap, (g_new + hypot(nr - gr, nc - gc), g_new, j))
    return None


def _unwind(parent: dict[int, int], i: int, n_cols: int) -> list[tuple[int, int]]:
    out = []
    while i != -1:
        out.append(divmod(i, n_cols))
        i = parent[i]
    out.reverse()
    return out


def path_length_cells(path: list[tuple[int, int]]) -> float:
    """Length of a cell path in cells (1 per straight step, sqrt(2) per diagonal)."""
    p = np.asarray(path, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())
