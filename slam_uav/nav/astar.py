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
    # a one-cell blocked border: neighbours of any interior cell are valid flat indices
    width = n_cols + 2
    padded = np.zeros((n_rows + 2, width), dtype=np.uint8)
    padded[1:-1, 1:-1] = traversable
    free = bytearray(padded.tobytes())
    start_i, goal_i = (sr + 1) * width + sc + 1, (gr + 1) * width + gc + 1
    free[start_i] = 1
    g = {start_i: 0.0}
    parent = {start_i: -1}
    closed = bytearray(len(free))
    hypot = math.hypot
    heap = [(hypot(sr - gr, sc - gc), 0.0, start_i)]
    straight = [(-width, 1.0), (width, 1.0), (-1, 1.0), (1, 1.0)]
    diagonal = [(-width - 1, -width, -1), (-width + 1, -width, 1),
                (width - 1, width, -1), (width + 1, width, 1)]  # fmt: skip
    goal_r, goal_c = gr + 1, gc + 1
    push, pop = heapq.heappush, heapq.heappop
    inf = math.inf
    while heap:
        _, g_here, i = pop(heap)
        if closed[i]:
            continue
        if i == goal_i:
            return _unwind(parent, i, width)
        closed[i] = 1
        for step, cost in straight:
            j = i + step
            if free[j] and not closed[j]:
                g_new = g_here + cost
                if g_new < g.get(j, inf):
                    g[j] = g_new
                    parent[j] = i
                    r, c = divmod(j, width)
                    push(heap, (g_new + hypot(r - goal_r, c - goal_c), g_new, j))
        for step, vertical, horizontal in diagonal:
            j = i + step
            if free[j] and not closed[j] and free[i + vertical] and free[i + horizontal]:
                g_new = g_here + SQRT2
                if g_new < g.get(j, inf):
                    g[j] = g_new
                    parent[j] = i
                    r, c = divmod(j, width)
                    push(heap, (g_new + hypot(r - goal_r, c - goal_c), g_new, j))
    return None


def _unwind(parent: dict[int, int], i: int, width: int) -> list[tuple[int, int]]:
    """The path to flat index ``i`` of the padded lattice, as unpadded ``(row, col)``."""
    out = []
    while i != -1:
        r, c = divmod(i, width)
        out.append((r - 1, c - 1))
        i = parent[i]
    out.reverse()
    return out


def path_length_cells(path: list[tuple[int, int]]) -> float:
    """Length of a cell path in cells (1 per straight step, sqrt(2) per diagonal)."""
    p = np.asarray(path, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())
