"""Ground-truth occupancy raster of a world, computed from its spec (not from pybullet).

Raster frame: ``occupied[row, col]`` with rows along world +y and columns along world +x;
cell ``(0, 0)`` has its lower-left corner at ``origin_xy_m`` (world, m) and cells are
``resolution_m`` squares. A cell is occupied when its centre lies inside a solid that the
horizontal plane at ``z_m`` cuts (walls, obstacles; never the floor or the ceiling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from slam_uav.world.world_spec import LIDAR_PLANE_Z_M, WorldSpec, rasterize_solids


@dataclass(frozen=True)
class TruthRaster:
    """Boolean occupancy ``[row = y, col = x]`` with its placement in the world frame (m)."""

    occupied: np.ndarray
    origin_xy_m: tuple[float, float]
    resolution_m: float

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # type: ignore[return-value]

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Integer ``(row, col)`` of the cells holding world points ``xy`` (``(..., 2)``, m)."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin_xy_m[0]) / self.resolution_m)
        row = np.floor((xy[..., 1] - self.origin_xy_m[1]) / self.resolution_m)
        return np.stack((row, col), axis=-1).astype(np.int64)

    def cell_to_world(self, rc: np.ndarray) -> np.ndarray:
        """World xy (m) of the centres of cells ``rc`` (``(..., 2)`` as row, col)."""
        rc = np.asarray(rc, dtype=float)
        x = self.origin_xy_m[0] + (rc[..., 1] + 0.5) * self.resolution_m
        y = self.origin_xy_m[1] + (rc[..., 0] + 0.5) * self.resolution_m
        return np.stack((x, y), axis=-1)

    def in_bounds(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc)
        rows, cols = self.shape
        return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)


def truth_raster(
    spec: WorldSpec,
    z_m: float = LIDAR_PLANE_Z_M,
    resolution_m: float = 0.05,
    margin_m: float = 1.0,
) -> TruthRaster:
    """Rasterise the solids that cut the plane ``z_m`` (m) at ``resolution_m`` (m per cell).

    The raster covers the solids' footprint plus ``margin_m`` on every side; its origin is
    snapped to a multiple of the resolution, so the result does not depend on float noise.
    """
    occupied, origin = rasterize_solids(spec, z_m, resolution_m, margin_m)
    return TruthRaster(occupied=occupied, origin_xy_m=origin, resolution_m=float(resolution_m))


def reachable_free(raster: TruthRaster, xy: tuple[float, float]) -> np.ndarray:
    """Mask of the free cells 4-connected to the cell holding world point ``xy`` (m).

    All false when that cell is occupied; ``ValueError`` when ``xy`` is off the raster.
    """
    rc = raster.world_to_cell(np.asarray(xy, dtype=float))
    if not raster.in_bounds(rc):
        raise ValueError(f"point {tuple(xy)} is outside the raster")
    labels, _ = ndimage.label(~raster.occupied)
    label = labels[rc[0], rc[1]]
    if label == 0:
        return np.zeros_like(raster.occupied)
    return labels == label


def free_area_m2(
    spec: WorldSpec, resolution_m: float = 0.05, z_m: float = LIDAR_PLANE_Z_M
) -> float:
    """Area (m^2) of the free floor reachable from start 0, measured in the plane ``z_m``."""
    raster = truth_raster(spec, z_m=z_m, resolution_m=resolution_m)
    return float(reachable_free(raster, spec.starts[0].xy).sum()) * resolution_m**2


def clearance_field(raster: TruthRaster) -> np.ndarray:
    """Distance (m) from every cell centre to the nearest occupied cell centre (0 when occupied).

    ``inf`` everywhere when the raster has no occupied cell.
    """
    if not raster.occupied.any():
        return np.full(raster.shape, np.inf)
    return ndimage.distance_transform_edt(~raster.occupied) * raster.resolution_m


def sample_polyline(polyline_xy: np.ndarray, step_m: float = 0.05) -> np.ndarray:
    """Points (``(N, 2)``, m) along a polyline, at most ``step_m`` apart, endpoints included."""
    pts = np.atleast_2d(np.asarray(polyline_xy, dtype=float))
    if len(pts) == 1:
        return pts
    seg = np.diff(pts, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step_m)).astype(int)
    seg_idx = np.repeat(np.arange(len(seg)), n)
    frac = np.concatenate([np.arange(k) / k for k in n])
    samples = pts[seg_idx] + seg[seg_idx] * frac[:, None]
    return np.vstack((samples, pts[-1:]))


def min_clearance_along(
    raster: TruthRaster,
    polyline_xy: np.ndarray,
    step_m: float = 0.05,
    field: np.ndarray | None = None,
) -> np.ndarray:
    """Lower bound (m) on the distance from each sample of a polyline to the nearest solid.

    The polyline (``(K, 2)`` world xy, one point allowed) is sampled every ``step_m``. Each
    sample's value is the clearance of its cell centre minus the offset to that centre and
    half a cell diagonal (a solid's boundary lies within that of an occupied centre for
    solids at least one cell thick), so ``min(...) >= d`` proves a clearance of ``d``
    (between samples, up to ``step_m / 2`` less). ``field`` reuses :func:`clearance_field`.
    """
    samples = sample_polyline(polyline_xy, step_m)
    rc = raster.world_to_cell(samples)
    if not raster.in_bounds(rc).all():
        raise ValueError("polyline leaves the raster")
    dist = clearance_field(raster) if field is None else field
    offset = np.hypot(*(samples - raster.cell_to_world(rc)).T)
    half_diag = raster.resolution_m * math.sqrt(0.5)
    return np.maximum(dist[rc[:, 0], rc[:, 1]] - offset - half_diag, 0.0)
