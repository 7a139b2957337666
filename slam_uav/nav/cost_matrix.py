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
    return _both_ways(src, dst, w, int(flyable.sum())), node


def _shifted(mask: np.ndarray, r: int, c: int, dr: int, dc: int) -> np.ndarray:
    """The window of ``mask`` seen from offset ``(r, c)`` for pairs ``(x, x + (dr, dc))``."""
    n_rows, n_cols = mask.shape
    r0 = r + max(0, -dr)
    c0 = c + max(0, -dc)
    return mask[r0 : r0 + n_rows - abs(dr), c0 : c0 + n_cols - abs(dc)]


def coarse_graph(flyable: np.ndarray, factor: int) -> tuple[sparse.csr_matrix, np.ndarray]:
    """The move graph of the lattice pooled by ``factor``: a coarse cell is a node when any
    of its cells is flyable, and two neighbouring coarse cells are joined when some move of
    the fine graph (:func:`lattice_graph`'s moves) goes from one to the other. So it never
    cuts a connection of the fine graph (pooling that asks all cells to be flyable cuts
    doorways and corridors a few cells wide: map2's tours met unreachable pairs in 42 of 59
    cost matrices); it may join flyable cells that a gap narrower than a coarse cell parts
    (never a wall: flyable cells keep the clearance from it), and its lengths differ from
    the fine ones by about a coarse cell per end. Returns the graph (edge lengths in coarse
    cells: 1 or sqrt 2) and the node index of each coarse cell (-1: none)."""
    f = factor
    fly = np.pad(flyable, ((0, (-flyable.shape[0]) % f), (0, (-flyable.shape[1]) % f)))
    n_rows, n_cols = fly.shape[0] // f, fly.shape[1] // f
    used = fly.reshape(n_rows, f, n_cols, f).any(axis=(1, 3))
    # a fine move across the boundary between two coarse cells (a fine diagonal move across
    # a side implies a straight one: it needs both cells it cuts past flyable)
    across_cols = fly[:, f - 1 : -1 : f] & fly[:, f::f]  # (rows, n_cols - 1)
    across_rows = fly[f - 1 : -1 : f, :] & fly[f::f, :]  # (n_rows - 1, cols)
    right = across_cols.reshape(n_rows, f, n_cols - 1).any(axis=1)
    down = across_rows.reshape(n_rows - 1, n_cols, f).any(axis=2)
    # fine diagonal moves through a corner of four coarse cells
    a, b = fly[f - 1 : -1 : f, f - 1 : -1 : f], fly[f::f, f::f]
    down_right = a & b & fly[f::f, f - 1 : -1 : f] & fly[f - 1 : -1 : f, f::f]
    a, b = fly[f - 1 : -1 : f, f::f], fly[f::f, f - 1 : -1 : f]
    down_left = a & b & fly[f::f, f::f] & fly[f - 1 : -1 : f, f - 1 : -1 : f]
    node = np.full((n_rows, n_cols), -1, dtype=np.int64)
    node[used] = np.arange(int(used.sum()))
    src, dst, w = [], [], []
    for mask, (dr, dc), length in (
        (right, (0, 1), 1.0),
        (down, (1, 0), 1.0),
        (down_right, (1, 1), math.sqrt(2.0)),
        (down_left, (1, -1), math.sqrt(2.0)),
    ):
        rows, cols = np.nonzero(mask)
        c0 = cols + (1 if dc < 0 else 0)  # down_left's column j is the upper cell's j + 1
        src.append(node[rows, c0])
        dst.append(node[rows + dr, c0 + dc])
        w.append(np.full(len(rows), length))
    return _both_ways(src, dst, w, int(used.sum())), node


def _both_ways(src: list, dst: list, w: list, n: int) -> sparse.csr_matrix:
    """The (n, n) graph holding every move of the lists in both directions."""
    s, d, ww = np.concatenate(src), np.concatenate(dst), np.concatenate(w)
    return sparse.csr_matrix(
        (np.concatenate((ww, ww)), (np.concatenate((s, d)), np.concatenate((d, s)))), shape=(n, n)
    )


def path_lengths(
    pg: PlanningGrid, nodes_xy: np.ndarray, start_cell: tuple[int, int], factor: int = 1
) -> np.ndarray:
    """Shortest lattice path lengths (m) between all ``nodes_xy`` (N, 2); node 0 is the
    vehicle, placed at ``start_cell`` (its nearest flyable cell). ``inf`` if unreachable.
    With ``factor`` > 1 on :func:`coarse_graph` (``factor``-times fewer nodes per side; a
    node falls in the coarse cell of its cell, or a neighbouring coarse node)."""
    if factor <= 1:
        graph, node = lattice_graph(pg.flyable)
    else:
        graph, node = coarse_graph(pg.flyable, factor)
    rows, cols = pg.cell_of(nodes_xy)
    rows[0], cols[0] = start_cell
    rows, cols = rows // factor, cols // factor
    idx = np.array([_node_near(node, r, c) for r, c in zip(rows, cols, strict=True)])
    out = np.full((len(nodes_xy), len(nodes_xy)), np.inf)
    ok = idx >= 0
    if ok.sum() == 0:
        return out
    # the graph holds both directions of every move: the directed search is the same, faster
    dist = dijkstra(graph, directed=True, indices=idx[ok])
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
