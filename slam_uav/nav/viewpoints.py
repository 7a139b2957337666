"""Viewpoints of a frontier cluster: free spots with clearance, reachable, that see it.

Candidates are sampled on rings around the cluster's centre (the planner's
``view_radii_m`` x ``VIEW_ANGLES`` positions, as FUEL samples a cylinder around each
cluster), kept when the
lattice cell is flyable (free with the vehicle's clearance), in the vehicle's 4-connected
flyable region (:meth:`~slam_uav.nav.planning_grid.PlanningGrid.reachable_from`) and in line
of sight of the centre; the cluster's own flyable cells nearest its centre are candidates
too (a cluster in the open). Each is scored with :func:`~slam_uav.nav.info_gain.best_yaw_gain`
(through :class:`~slam_uav.nav.gain_cache.GainCache`) and the ``keep`` best (gain at least
``min_gain``) are the cluster's viewpoints.

Frames: map frame, m / rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slam_uav.nav.planning_grid import PlanningGrid

VIEW_ANGLES = 8


@dataclass(frozen=True)
class Viewpoints:
    """One cluster's viewpoints, best gain first: ``xy`` (K, 2), ``yaw`` (K,), ``gain`` (K,)."""

    xy: np.ndarray
    yaw: np.ndarray
    gain: np.ndarray

    def __len__(self) -> int:
        return len(self.gain)


def ring_samples(centre_xy: np.ndarray, radii_m: tuple[float, ...]) -> np.ndarray:
    """The ring positions around a cluster centre, ring ``i`` turned by ``0.5 i`` rad (fixed
    order: deterministic)."""
    ang = np.arange(VIEW_ANGLES) * (2.0 * math.pi / VIEW_ANGLES)
    pts = [
        centre_xy + r * np.column_stack((np.cos(ang + 0.5 * i), np.sin(ang + 0.5 * i)))
        for i, r in enumerate(radii_m)
    ]
    return np.vstack(pts)


def candidate_spots(
    pg: PlanningGrid,
    here_xy: np.ndarray,
    cells_xy: np.ndarray,
    excluded: np.ndarray,
    radius: float,
    radii_m: tuple[float, ...],
) -> tuple[np.ndarray, bool]:
    """Flyable, reachable, seeing positions around a cluster (its cells ``cells_xy``) on the
    rings ``radii_m``, not within ``radius`` of an ``excluded`` point; and whether flyable
    spots were dropped only for lying outside the vehicle's region (out of reach)."""
    centre = cells_xy.mean(axis=0)
    near = cells_xy[np.argsort(np.hypot(*(cells_xy - centre).T), kind="stable")[:3]]
    pts = np.vstack([ring_samples(centre, radii_m), near])
    rows, cols = pg.cell_of(pts)
    ok = pg.inside(rows, cols)
    ok[ok] = pg.flyable[rows[ok], cols[ok]]
    pts = pg.centre_of(rows[ok], cols[ok])  # snap to the lattice: stable positions
    if len(pts):
        pts = np.unique(pts.round(6), axis=0)
    if len(pts) and len(excluded):
        d2 = ((pts[:, None, :] - excluded[None, :, :]) ** 2).sum(axis=-1)
        pts = pts[(d2 > radius * radius).all(axis=1)]
    if len(pts) == 0:
        return pts.reshape(0, 2), False
    reach = pg.reachable_from(here_xy, pts)
    target = near[0]
    candidates = pts[reach]
    return candidates[pg.sees_all(candidates, target)], not reach.any()


def cluster_viewpoints(
    spots: np.ndarray, yaws: np.ndarray, gains: np.ndarray, min_gain: int, keep: int
) -> Viewpoints:
    """The ``keep`` best of ``spots`` (scored: best headings ``yaws``, ``gains``, as
    :func:`~slam_uav.nav.info_gain.best_yaw_gain` gives them) with gain >= ``min_gain``."""
    if len(spots) == 0:
        return Viewpoints(np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=np.int64))
    order = np.argsort(-gains, kind="stable")[:keep]
    order = order[gains[order] >= min_gain]
    return Viewpoints(spots[order], yaws[order], gains[order])
