"""Re-localisation after a long LIDAR blackout: locate a scan in the map before odometry resumes.

Through a blackout the motion filter flies on IMU + UWB (:mod:`slam_uav.slam.uwb_aid`,
:mod:`slam_uav.slam.drag_velocity`); when the scans come back, the scan odometry registers
the first one from that prediction. After a few seconds the prediction is centimetres off
and that is right; after a long blackout it may be decimetres off in position and degrees
in heading, beyond what one ICP from it is sure to converge from (a wrong registration puts
double walls in the map and a wrong step in the pose graph). So after a blackout longer than
``slam.relocalise.after_blackout_s`` the scan is first located in the odometry map
(:func:`relocalise`):

1. a correlative search (Olson 2009; Cartographer's real-time correlative matcher): every
   pose of a grid of positions (``step_m``) and headings (``step_deg``) within a window
   around the prediction — ``window_sigmas`` times its sigmas, clamped to the configured
   minimum and maximum — is scored by the mean likelihood of the scan's points in a field
   ``exp(-d^2 / 2 sigma^2)`` of their distance ``d`` to the nearest map point (a distance
   transform of the rasterised map; vectorised over positions, one heading at a time);
2. the ``candidates`` best local maxima, at least 0.3 m or 5 degrees apart, are refined by
   point-to-plane ICP (:func:`~slam_uav.slam.loop_closure.register_scans`, the loop
   closure's), which must converge (fitness, RMS gates) inside the window;
3. each refined pose is scored by its inlier fraction (scan points within ``inlier_m`` of
   the map); the best is accepted if it reaches ``min_score`` and no refined pose at least
   0.2 m or 3 degrees away from it scores within ``ambiguity_margin`` of it (a corridor, a
   symmetric room: then none is trusted).

:class:`Relocaliser` is the process around it in the front end: pending from the first scan
after the blackout, an attempt every ``interval_s`` (scans before the accepted one are not
registered), failed after ``timeout_s``; each blackout leaves a record for ``results.json``.

Frames: scan points are in the level sensor frame (m); map points and poses ``(x m, y m,
yaw rad)`` in the odometry frame (KISS-ICP's); times sim seconds. No ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage

from slam_uav.config import LoopClosureConfig, RelocaliseConfig
from slam_uav.slam import se2
from slam_uav.slam.loop_closure import register_scans, voxel_downsample_xy

FIELD_RESOLUTION_M = 0.05
"""Cell of the distance field the search scores in, m."""
SEARCH_VOXEL_M = 0.1
"""The scan is thinned to one point per this square for the search, m."""
ICP_VOXEL_M = 0.05
"""Scan and map are thinned to one point per this square for the ICP, m."""
PEAK_SEPARATION_M = 0.3
PEAK_SEPARATION_RAD = math.radians(5.0)
"""Search peaks refined are at least this far apart (either), m and rad."""
DISTINCT_M = 0.2
DISTINCT_RAD = math.radians(3.0)
"""Refined poses this far apart (either) are distinct hypotheses, m and rad."""
MIN_SCAN_POINTS = 30
"""A scan with fewer points is not located."""
MAX_PEAKS_SCANNED = 2000
"""Local maxima looked at for the separated peaks at most (a corridor has a plateau)."""


@dataclass(frozen=True)
class RelocaliseResult:
    """What :func:`relocalise` found: ``pose`` (3,) the scan's sensor pose in the map's frame
    (the prediction when refused), its ``score`` (inlier fraction), the best other distinct
    hypothesis' ``runner_up`` score (0 without one), ``correction_m`` / ``correction_rad``
    from the prediction, the window's half-widths, and ``reason`` (``"ok"`` or why not)."""

    accepted: bool
    pose: np.ndarray
    score: float
    runner_up: float
    correction_m: float
    correction_rad: float
    window_m: float
    window_rad: float
    reason: str


class _Field:
    """The map on a square raster of half-width ``half_width_m`` around ``center_xy`` (odometry
    frame, m): each cell's distance to the nearest map point (m) and the search's likelihood
    ``exp(-d^2 / 2 sigma^2)`` (float32)."""

    def __init__(
        self, map_xy: np.ndarray, center_xy: np.ndarray, half_width_m: float, sigma_m: float
    ) -> None:
        res = FIELD_RESOLUTION_M
        self.origin = np.asarray(center_xy, dtype=float) - half_width_m
        self.n = int(math.ceil(2.0 * half_width_m / res)) + 1
        cells = np.floor((map_xy - self.origin) / res).astype(np.int64)
        cells = cells[np.all((cells >= 0) & (cells < self.n), axis=1)]
        occupied = np.zeros((self.n, self.n), dtype=bool)
        occupied[cells[:, 0], cells[:, 1]] = True
        self.distance_m = ndimage.distance_transform_edt(~occupied) * res
        self.likelihood = np.exp(-(self.distance_m**2) / (2.0 * sigma_m**2)).astype(np.float32)

    def cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat cell index of points ``xy`` (..., 2), clipped to the raster."""
        c = np.clip(
            np.floor((xy - self.origin) / FIELD_RESOLUTION_M).astype(np.int64), 0, self.n - 1
        )
        return c[..., 0] * self.n + c[..., 1]

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance of points ``xy`` (..., 2) to the map, m (``inf`` off the raster)."""
        cells = np.floor((xy - self.origin) / FIELD_RESOLUTION_M).astype(np.int64)
        inside = np.all((cells >= 0) & (cells < self.n), axis=-1)
        out = np.full(xy.shape[:-1], np.inf)
        c = cells[inside]
        out[inside] = self.distance_m[c[:, 0], c[:, 1]]
        return out


def search_window(
    sigma_xy_m: float, sigma_yaw_rad: float, cfg: RelocaliseConfig
) -> tuple[float, float]:
    """The search's half-widths (m, rad): ``window_sigmas`` sigmas, clamped (a non-finite
    sigma gives the maximum)."""

    def clamp(v: float, lo: float, hi: float) -> float:
        return hi if not math.isfinite(v) else min(hi, max(lo, v))

    k = cfg.window_sigmas
    w_m = clamp(k * sigma_xy_m, cfg.min_window_m, cfg.max_window_m)
    lo, hi = math.radians(cfg.min_window_deg), math.radians(cfg.max_window_deg)
    return w_m, clamp(k * sigma_yaw_rad, lo, hi)


def correlative_search(
    scan_xy: np.ndarray,
    field: _Field,
    predicted: np.ndarray,
    window: tuple[float, float],
    cfg: RelocaliseConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """Score every pose of the grid around ``predicted`` (x, y, yaw) within ``window``
    (half-widths m, rad): ``(poses (Y, N, N, 3), scores (Y, N, N))``, headings first. The
    positions step by whole field cells (``step_m`` rounded to them), so a heading's scan is
    placed in the field once and shifted by cell offsets (Olson's correlative matcher)."""
    w_m, w_rad = window
    step_cells = max(1, int(round(cfg.step_m / FIELD_RESOLUTION_M)))
    n = int(round(w_m / (step_cells * FIELD_RESOLUTION_M)))
    m = int(round(w_rad / math.radians(cfg.step_deg)))
    k = np.arange(-n, n + 1) * step_cells  # cell offsets
    yaws = predicted[2] + np.arange(-m, m + 1) * math.radians(cfg.step_deg)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    flat_shift = (kx * field.n + ky).ravel()  # (T,)
    likelihood = field.likelihood.ravel()
    scores = np.empty((len(yaws), flat_shift.size))
    for i, yaw in enumerate(yaws):
        c, s = math.cos(yaw), math.sin(yaw)
        placed = predicted[:2] + scan_xy @ np.array([[c, s], [-s, c]])  # (P, 2) at the prediction
        cells = field.cells(placed)  # the raster reaches beyond the scan and the window
        scores[i] = likelihood[flat_shift[:, None] + cells[None, :]].mean(axis=1)
    offsets = k * FIELD_RESOLUTION_M
    poses = np.empty((len(yaws), len(k), len(k), 3))
    poses[..., 0] = predicted[0] + offsets[None, :, None]
    poses[..., 1] = predicted[1] + offsets[None, None, :]
    poses[..., 2] = yaws[:, None, None]
    return poses, scores.reshape(len(yaws), len(k), len(k))


def search_peaks(poses: np.ndarray, scores: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` best local maxima of the search (``correlative_search``'s output) at least
    :data:`PEAK_SEPARATION_M` or :data:`PEAK_SEPARATION_RAD` apart, best first: (<=k, 3)."""
    local = scores >= ndimage.maximum_filter(scores, size=3, mode="nearest")
    flat_poses, flat = poses[local], scores[local]
    order = np.argsort(-flat, kind="stable")[:MAX_PEAKS_SCANNED]
    chosen: list[np.ndarray] = []
    for i in order:
        p = flat_poses[i]
        if all(not _same(p, q, PEAK_SEPARATION_M, PEAK_SEPARATION_RAD) for q in chosen):
            chosen.append(p)
            if len(chosen) == k:
                break
    return np.array(chosen).reshape(-1, 3)


def _same(a: np.ndarray, b: np.ndarray, dist_m: float, angle_rad: float) -> bool:
    """Poses ``a`` and ``b`` closer than both ``dist_m`` and ``angle_rad``."""
    near = math.hypot(a[0] - b[0], a[1] - b[1]) < dist_m
    return near and abs(se2.wrap_angle(float(a[2] - b[2]))) < angle_rad


def inlier_fraction(scan_xy: np.ndarray, field: _Field, pose: np.ndarray, inlier_m: float) -> float:
    """Fraction of the scan's points within ``inlier_m`` of the map at ``pose``."""
    return float(np.mean(field.distance(se2.transform_points(pose, scan_xy)) <= inlier_m))


def _icp_config(cfg: RelocaliseConfig) -> LoopClosureConfig:
    """The loop closure's ICP gates for refining a search peak (from at most a grid step)."""
    return LoopClosureConfig(
        min_fitness=cfg.min_score,
        max_inlier_rmse_m=cfg.max_inlier_rmse_m,
        max_correction_m=max(cfg.max_correspondence_m, 2.0 * cfg.step_m),
        max_correspondence_m=cfg.max_correspondence_m,
    )


def _refined(
    scan_xy: np.ndarray,
    map_xy: np.ndarray,
    field: _Field,
    peaks: np.ndarray,
    predicted: np.ndarray,
    window: tuple[float, float],
    cfg: RelocaliseConfig,
) -> list[tuple[float, np.ndarray]]:
    """``(score, pose)`` of each peak's ICP that converged inside the window, best first."""
    icp_cfg = _icp_config(cfg)
    src = voxel_downsample_xy(scan_xy, ICP_VOXEL_M)
    out = []
    for peak in peaks:
        res = register_scans(src, map_xy, peak, icp_cfg)
        if not res.accepted:
            continue
        pose = res.delta.copy()
        pose[2] = se2.wrap_angle(float(pose[2]))
        slack_m, slack_rad = 2.0 * cfg.step_m, 2.0 * math.radians(cfg.step_deg)
        off_m = float(np.abs(pose[:2] - predicted[:2]).max())  # the grid is map-axis aligned
        off_rad = abs(se2.wrap_angle(float(pose[2] - predicted[2])))
        if off_m > window[0] + slack_m or off_rad > window[1] + slack_rad:
            continue
        out.append((inlier_fraction(src, field, pose, cfg.inlier_m), pose))
    out.sort(key=lambda sp: -sp[0])
    return out


def relocalise(
    scan_xy: np.ndarray,
    map_xy: np.ndarray,
    predicted: np.ndarray,
    sigma_xy_m: float,
    sigma_yaw_rad: float,
    cfg: RelocaliseConfig,
) -> RelocaliseResult:
    """Locate the scan ``scan_xy`` (N, 2, sensor frame, m) in the map ``map_xy`` (M, 2, its
    frame, m) around the ``predicted`` sensor pose (x m, y m, yaw rad; map frame) whose 1-sigma
    is ``sigma_xy_m`` per axis and ``sigma_yaw_rad`` (see the module docstring)."""
    predicted = np.asarray(predicted, dtype=float).reshape(3).copy()
    window = search_window(sigma_xy_m, sigma_yaw_rad, cfg)

    def refuse(reason: str, runner_up: float = 0.0, score: float = 0.0) -> RelocaliseResult:
        return RelocaliseResult(False, predicted, score, runner_up, 0.0, 0.0, *window, reason)

    scan = np.asarray(scan_xy, dtype=float).reshape(-1, 2)
    scan = scan[np.isfinite(scan).all(axis=1)]
    reach = float(np.hypot(*scan.T).max()) + window[0] + 1.0 if len(scan) else 0.0
    pts = np.asarray(map_xy, dtype=float).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    pts = voxel_downsample_xy(pts[np.hypot(*(pts - predicted[:2]).T) <= reach], ICP_VOXEL_M)
    if len(scan) < MIN_SCAN_POINTS or len(pts) < MIN_SCAN_POINTS:
        return refuse(f"too few points (scan {len(scan)}, map {len(pts)})")
    field = _Field(pts, predicted[:2], reach + window[0] + 1.0, cfg.field_sigma_m)
    coarse = voxel_downsample_xy(scan, SEARCH_VOXEL_M)
    poses, scores = correlative_search(coarse, field, predicted, window, cfg)
    peaks = search_peaks(poses, scores, cfg.candidates)
    fits = _refined(scan, pts, field, peaks, predicted, window, cfg)
    if not fits:
        return refuse("no peak converged")
    best_score, best = fits[0]
    others = [s for s, p in fits[1:] if not _same(p, best, DISTINCT_M, DISTINCT_RAD)]
    runner_up = max(others, default=0.0)
    if best_score < cfg.min_score:
        return refuse(f"score {best_score:.2f} < {cfg.min_score:.2f}", runner_up, best_score)
    if runner_up >= best_score - cfg.ambiguity_margin:
        return refuse(f"ambiguous ({best_score:.2f} vs {runner_up:.2f})", runner_up, best_score)
    moved_m = float(math.hypot(best[0] - predicted[0], best[1] - predicted[1]))
    turned = abs(se2.wrap_angle(float(best[2] - predicted[2])))
    return RelocaliseResult(True, best, best_score, runner_up, moved_m, turned, *window, "ok")


class Relocaliser:
    """The re-localisation of the front end: pending from the first scan after a blackout of
    more than ``cfg.after_blackout_s``, an attempt at most every ``cfg.interval_s``, failed
    after ``cfg.timeout_s`` (sim s). :attr:`records` holds one dict per blackout for
    ``results.json``; :attr:`status` is what the health monitor reads."""

    def __init__(self, cfg: RelocaliseConfig) -> None:
        self.cfg = cfg
        self.records: list[dict[str, Any]] = []
        self._pending: dict[str, Any] | None = None
        self._next_t = -math.inf

    @property
    def status(self) -> str | None:
        """``"pending"`` (scans are back, not located yet), ``"failed"`` (timed out; scans
        are no longer registered) or None (nothing to do)."""
        if self._pending is None:
            return None
        return "failed" if self._pending["relocalised"] is False else "pending"

    def needed(self, t: float, last_registered_t: float | None) -> bool:
        """Whether the scan of time ``t`` must be located before it is registered (the
        newest registered scan is of ``last_registered_t``); opens a record when a long
        blackout just ended."""
        if self._pending is not None:
            return True
        if not self.cfg.enabled or last_registered_t is None:
            return False
        blackout_s = t - last_registered_t
        if blackout_s <= self.cfg.after_blackout_s:
            return False
        self._pending = {"t": round(t, 4), "blackout_s": round(blackout_s, 4)}
        self._pending.update(relocalised=None, relocalise_s=None, attempts=0, reason=None)
        self.records.append(self._pending)
        self._next_t = -math.inf
        return True

    def attempt(
        self,
        t: float,
        scan_xy: np.ndarray,
        map_xy: np.ndarray,
        predicted: np.ndarray,
        sigma_xy_m: float,
    ) -> np.ndarray | None:
        """Try to locate the scan of time ``t`` (see :func:`relocalise`; the heading's sigma
        grows with the blackout): the sensor pose (odometry frame) when accepted, else None
        (not due, refused, or failed)."""
        rec = self._pending
        if rec is None or rec["relocalised"] is False:
            return None
        if t - rec["t"] > self.cfg.timeout_s:
            rec.update(relocalised=False, relocalise_s=round(t - rec["t"], 4))
            return None
        if t < self._next_t:
            return None
        self._next_t = t + self.cfg.interval_s
        sigma_yaw = self.cfg.yaw_drift_rad_per_s * rec["blackout_s"]
        res = relocalise(scan_xy, map_xy, predicted, sigma_xy_m, sigma_yaw, self.cfg)
        rec["attempts"] += 1
        rec["reason"] = res.reason
        if not res.accepted:
            return None
        rec.update(
            relocalised=True,
            relocalise_s=round(t - rec["t"], 4),
            correction_m=round(res.correction_m, 4),
            correction_deg=round(math.degrees(res.correction_rad), 3),
            score=round(res.score, 4),
            runner_up=round(res.runner_up, 4),
            window_m=round(res.window_m, 3),
            window_deg=round(math.degrees(res.window_rad), 2),
        )
        self._pending = None
        return res.pose
