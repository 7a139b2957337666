"""Travel-time costs between the vehicle and the viewpoints: real path lengths on the lattice.

The flyable cells of the planning lattice form a graph with the same moves as A*
(:mod:`slam_uav.nav.astar`): 8-connected, straight moves cost one cell, diagonal moves
sqrt(2) cells and need both cells they cut past flyable. One call of
``scipy.sparse.csgraph.dijkstra`` with ``indices=`` all sources gives the distance field of
every source at once (not one A* per pair). The cost of going from node ``i`` to node ``j``
is FUEL's time lower bound ``max(path_ij / v_max, |yaw_j - yaw_i| / yaw_rate_max)``, s; an
unreachable pair costs ``inf``.

Frames: map frame, m; node 0 is the vehicle.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from slam_uav.nav.base import wrap_angle
from slam_uav.nav.planning_grid import PlanningGrid


def lattice_graph(flyable: np.ndarray) -> tuple[sparse.csr_matrix, np.ndarray]:
    """The move graph of ``flyable`` (node = flyable cell, in ``np.flatnonzero`` order) and
    the node index of each lattice cell (-1 when not flyable)."""
    n_rows, n_cols = flyable.shape
    node = np.full(flyable.shape, -1, dtype=np.int64)
    node[flyable] = np.arange(int(flyable.sum()))
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = _shifted(flyable, 0, 0, dr, dc)
        b = _shifted(flyable, dr, dc, dr, dc)
        ok = a & b
        if dr and dc:  # a diagonal needs both orthogonal cells
            ok &= _shifted(flyable, dr, 0, dr, dc) & _shifted(flyable, 0, dc, dr, dc)
        rows, cols = np.nonzero(ok)
        rows, cols = rows + max(0, -dr), cols + max(0, -dc)
        src.append(node[rows, cols])
        dst.append(node[rows + dr, cols + dc])
        w.append(np.full(len(rows), math.sqrt(2.0) if dr and dc else 1.0))
    s, d, ww = np.concatenate(src), np.concatenate(dst), np.concatenate(w)
    n = int(flyable.sum())
    g = sparse.csr_matrix(
        (np.concatenate((ww, ww)), (np.concatenate((s, d)), np.concatenate((d, s)))), shape=(n, n)
    )
    return g, node


def _shifted(mask: np.ndarray, r: int, c: int, dr: int, dc: int) -> np.ndarray:
    """The window of ``mask`` seen from offset ``(r, c)`` for pairs ``(x, x + (dr, dc))``."""
    n_rows, n_cols = mask.shape
    r0 = r + max(0, -dr)
    c0 = c + max(0, -dc)
    return mask[r0 : r0 + n_rows - abs(dr), c0 : c0 + n_cols - abs(dc)]


def coarse_flyable(flyable: np.ndarray, factor: int) -> np.ndarray:
    """``flyable`` pooled by ``factor``: a coarse cell is flyable when all its cells are (the
    lattice edge padded with blocked cells)."""
    if factor <= 1:
        return flyable
    pr, pc = (-flyable.shape[0]) % factor, (-flyable.shape[1]) % factor
    m = np.pad(flyable, ((0, pr), (0, pc)), constant_values=False)
    r, c = m.shape
    return m.reshape(r // factor, factor, c // factor, factor).all(axis=(1, 3))


def path_lengths(
    pg: PlanningGrid, nodes_xy: np.ndarray, start_cell: tuple[int, int], factor: int = 1
) -> np.ndarray:
    """Shortest lattice path lengths (m) between all ``nodes_xy`` (N, 2); node 0 is the
    vehicle, placed at ``start_cell`` (its nearest flyable cell). ``inf`` if unreachable.
    With ``factor`` > 1 on the lattice pooled by it (``factor``-times fewer nodes per side;
    a node falls in the coarse cell of its cell, or a flyable 8-neighbour of it)."""
    fly = coarse_flyable(pg.flyable, factor)
    graph, node = lattice_graph(fly)
    rows, cols = pg.cell_of(nodes_xy)
    rows[0], cols[0] = start_cell
    rows, cols = rows // factor, cols // factor
    idx = np.array([_node_near(node, r, c) for r, c in zip(rows, cols, strict=True)])
    out = np.full((len(nodes_xy), len(nodes_xy)), np.inf)
    ok = idx >= 0
    if ok.sum() == 0:
        return out
    dist = dijkstra(graph, directed=False, indices=idx[ok])
    out[np.ix_(ok, ok)] = dist[:, idx[ok]] * (pg.resolution_m * factor)
    return out


def _node_near(node: np.ndarray, r: int, c: int) -> int:
    """The graph node of cell ``(r, c)``, else of its first flyable 8-neighbour, else -1."""
    for dr, dc in ((0, 0), (0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, 1), (-1, -1)):
        rr, cc = r + dr, c + dc
        if 0 <= rr < node.shape[0] and 0 <= cc < node.shape[1] and node[rr, cc] >= 0:
            return int(node[rr, cc])
    return -1


def travel_costs(
    lengths_m: np.ndarray, yaws: np.ndarray, v_max: float, yaw_rate_max: float
) -> np.ndarray:
    """FUEL's time cost (s) from the path lengths and the headings of the nodes (node 0: the
    vehicle's current heading)."""
    dyaw = np.abs(np.vectorize(wrap_angle)(yaws[None, :] - yaws[:, None]))
    return np.maximum(lengths_m / v_max, dyaw / yaw_rate_max)
