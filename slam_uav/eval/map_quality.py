"""Quality of an estimated occupancy map against the world's ground-truth raster.

Both maps are ``[row = y, col = x]`` with the world position (m) of cell (0, 0)'s lower-left
corner as origin; they may differ in origin, extent and resolution. Cells are compared by
world position: a cell of one map is looked up in the other at the cell holding its centre
(nearest-cell resampling; exact one-to-one when both share a lattice, as grids from
:mod:`slam_uav.grid` and :func:`~slam_uav.world.truth_map.truth_raster` at 0.05 m do). A cell
that falls outside the other map counts as unknown / not occupied there.

Estimated values are ROS values: -1 unknown, 0..100 occupancy. A cell is *occupied* at
``value >= occupied_min`` and *known free* at ``0 <= value <= free_max``; the defaults come
from :class:`~slam_uav.config.GridConfig` (65 and 35).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from slam_uav.config import GridConfig
from slam_uav.world.truth_map import TruthRaster, reachable_free

_GRID_DEFAULTS = GridConfig()
OCCUPIED_MIN = round(100 * _GRID_DEFAULTS.occupied_threshold)
FREE_MAX = round(100 * _GRID_DEFAULTS.free_threshold)


def map_precision_recall(
    grid_values: np.ndarray,
    grid_origin: tuple[float, float],
    grid_res: float,
    truth: TruthRaster,
    start_xy: tuple[float, float],
    tolerance_cells: int = 1,
    occupied_min: int = OCCUPIED_MIN,
    reachable: np.ndarray | None = None,
) -> tuple[float, float]:
    """Precision and recall of the estimated occupied cells against the truth walls.

    - **Precision**: the fraction of estimated occupied cells (``value >= occupied_min``)
      lying within ``tolerance_cells`` (Chebyshev distance, in truth cells) of a true
      occupied cell. 0.0 when the map has no occupied cell.
    - **Recall**: the fraction of *observable* true occupied cells lying within
      ``tolerance_cells`` (in estimated-map cells) of an estimated occupied cell. Observable
      means a wall surface a LIDAR in the reachable space could see: a true occupied cell
      with an 8-neighbour in the free space reachable (4-connected) from ``start_xy`` (world
      m), not a wall's interior nor its outside face. 0.0 when nothing is observable.

    ``grid_values`` int8 ``[row = y, col = x]``, ``grid_origin`` world m of its cell (0, 0)'s
    lower-left corner, ``grid_res`` m per cell. ``reachable`` may pass a precomputed
    :func:`~slam_uav.world.truth_map.reachable_free` mask of ``truth`` for ``start_xy``.
    """
    values = np.asarray(grid_values)
    est_occupied = values >= occupied_min
    precision = _precision(est_occupied, grid_origin, grid_res, truth, tolerance_cells)
    free = reachable if reachable is not None else reachable_free(truth, start_xy)
    observable = observable_walls(truth, free)
    rows, cols = np.nonzero(observable)
    if len(rows) == 0:
        return precision, 0.0
    near_est = _dilate(est_occupied, tolerance_cells)
    centres = truth.cell_to_world(np.stack((rows, cols), axis=-1))
    seen = _lookup(near_est, grid_origin, grid_res, centres, fill=False)
    return precision, float(seen.mean())


def observable_walls(truth: TruthRaster, reachable: np.ndarray) -> np.ndarray:
    """True occupied cells with an 8-neighbour in the ``reachable`` free mask (same raster)."""
    touching = ndimage.binary_dilation(reachable, structure=np.ones((3, 3), dtype=bool))
    return truth.occupied & touching


def coverage(
    grid_values: np.ndarray,
    grid_origin: tuple[float, float],
    grid_res: float,
    truth: TruthRaster,
    start_xy: tuple[float, float],
    free_max: int = FREE_MAX,
    reachable: np.ndarray | None = None,
) -> float:
    """Fraction of the truly free cells reachable from ``start_xy`` that the map knows free.

    A reachable free truth cell (4-connected to the cell of ``start_xy``, world m) counts when
    the estimated map's cell at its centre has ``0 <= value <= free_max``. Frames and units as
    in :func:`map_precision_recall`; ``reachable`` may pass the precomputed mask. 0.0 when
    nothing is reachable.
    """
    free = reachable if reachable is not None else reachable_free(truth, start_xy)
    rows, cols = np.nonzero(free)
    if len(rows) == 0:
        return 0.0
    values = np.asarray(grid_values)
    known_free = (values >= 0) & (values <= free_max)
    centres = truth.cell_to_world(np.stack((rows, cols), axis=-1))
    return float(_lookup(known_free, grid_origin, grid_res, centres, fill=False).mean())


def known_free_at(
    grid_values: np.ndarray,
    grid_origin: tuple[float, float],
    grid_res: float,
    points_xy: np.ndarray,
    free_max: int = FREE_MAX,
) -> np.ndarray:
    """(N,) bool: the estimated map knows the cell at each world point (N, 2), m, free."""
    values = np.asarray(grid_values)
    known_free = (values >= 0) & (values <= free_max)
    return _lookup(known_free, grid_origin, grid_res, np.asarray(points_xy), fill=False)


def _precision(
    est_occupied: np.ndarray,
    grid_origin: tuple[float, float],
    grid_res: float,
    truth: TruthRaster,
    tolerance_cells: int,
) -> float:
    rows, cols = np.nonzero(est_occupied)
    if len(rows) == 0:
        return 0.0
    near_truth = _dilate(truth.occupied, tolerance_cells)
    centres = _cell_centres(rows, cols, grid_origin, grid_res)
    hits = _lookup(near_truth, truth.origin_xy_m, truth.resolution_m, centres, fill=False)
    return float(hits.mean())


def _dilate(mask: np.ndarray, tolerance_cells: int) -> np.ndarray:
    """``mask`` grown by ``tolerance_cells`` in Chebyshev distance (a square structure)."""
    if tolerance_cells < 0:
        raise ValueError(f"tolerance_cells must be >= 0, got {tolerance_cells}")
    if tolerance_cells == 0 or not mask.any():
        return mask.astype(bool)
    size = 2 * int(tolerance_cells) + 1
    return ndimage.binary_dilation(mask, structure=np.ones((size, size), dtype=bool))


def _cell_centres(
    rows: np.ndarray, cols: np.ndarray, origin: tuple[float, float], res: float
) -> np.ndarray:
    """World xy (m) of the centres of cells ``(rows, cols)`` of a map at ``origin``/``res``."""
    return np.stack((origin[0] + (cols + 0.5) * res, origin[1] + (rows + 0.5) * res), axis=-1)


def _lookup(
    mask: np.ndarray,
    origin: tuple[float, float],
    res: float,
    xy: np.ndarray,
    fill: bool,
) -> np.ndarray:
    """Values of ``mask`` (a map at ``origin``/``res``) at world points ``xy``; ``fill`` off it."""
    cols = np.floor((xy[:, 0] - origin[0]) / res).astype(np.int64)
    rows = np.floor((xy[:, 1] - origin[1]) / res).astype(np.int64)
    inside = (rows >= 0) & (rows < mask.shape[0]) & (cols >= 0) & (cols < mask.shape[1])
    out = np.full(len(xy), fill, dtype=bool)
    out[inside] = mask[rows[inside], cols[inside]]
    return out
