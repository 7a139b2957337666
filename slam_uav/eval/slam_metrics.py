"""SLAM figures of a mission against ground truth (evaluation only).

All ATEs are RMSEs of planar position in the world frame with **no alignment**: the estimator
works in the anchors' (world) frame, so any offset is an error it made.

* fused: the final iSAM2 keyframe poses;
* online: each keyframe's estimate right after its own update (what the planner had);
* odometry: KISS-ICP's body poses mapped into the world by the estimator's own initial
  alignment (the same start as fused, then odometry only);
* trilateration: the tag position from one epoch's ranges (the paper's localisation), against
  the true tag position (body centre + rotated mount offset).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from slam_uav.eval.map_quality import coverage, map_precision_recall
from slam_uav.eval.trajectory import TrajectoryLog
from slam_uav.eval.trajectory_metrics import ate_rmse, position_errors, rpe
from slam_uav.slam import se2
from slam_uav.slam.estimator import Estimator
from slam_uav.world.truth_map import TruthRaster

RPE_DELTA_M = 1.0
"""RPE is the RMSE of the displacement error over every 1 m of true travel."""


def _round(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not np.isfinite(x) else round(float(x), digits)


def true_tag_xy(truth: TrajectoryLog, tag_offset_body_m: np.ndarray) -> np.ndarray:
    """(N, 2) true tag positions at the truth samples."""
    rot = Rotation.from_quat(truth.quat_xyzw).as_matrix()
    return truth.xyz[:, :2] + (rot @ np.asarray(tag_offset_body_m, dtype=float))[:, :2]


def _errors(t_est: np.ndarray, xy_est: np.ndarray, t_gt: np.ndarray, xy_gt: np.ndarray):
    """Times and planar position errors (m) of the estimate samples within the truth's span."""
    err, mask = position_errors(t_est, xy_est, t_gt, xy_gt)
    return np.asarray(t_est)[mask], err


def error_series(
    est: Estimator, truth: TrajectoryLog, tag_offset_body_m: np.ndarray
) -> dict[str, tuple[list[float], list[float]]]:
    """Position error over time of each estimate kind (for plots): name -> (t, error)."""
    t_gt, xy_gt = truth.t, truth.xyz[:, :2]
    out: dict[str, tuple[list[float], list[float]]] = {}
    fused = est.trajectory()
    if est.initialised and len(fused):
        t, e = _errors(fused.times_s, fused.poses[:, :2], t_gt, xy_gt)
        out["fused"] = (t.tolist(), e.tolist())
        online = est.online_track()
        t, e = _errors(online.times_s, online.poses[:, :2], t_gt, xy_gt)
        out["online"] = (t.tolist(), e.tolist())
        track = est.odometry_track()
        odom = se2.compose(est.world_from_odometry, track.poses)
        t, e = _errors(track.times_s[::10], odom[::10, :2], t_gt, xy_gt)
        out["odometry"] = (t.tolist(), e.tolist())
    fixes = est.tag_fixes()
    if len(fixes.times_s):
        t, e = _errors(fixes.times_s, fixes.xy_m, t_gt, true_tag_xy(truth, tag_offset_body_m))
        out["trilateration"] = (t.tolist(), e.tolist())
    return out


def _map_quality(
    est: Estimator, raster: TruthRaster, start_xy: tuple[float, float]
) -> tuple[float | None, float | None, float | None]:
    """(precision, recall, coverage) of the estimated map; None for a map in the odometry
    frame, which cannot be laid on the truth."""
    if est.map_frame != "world":
        return None, None, None
    grid = est.grid
    values = grid.values()
    precision, recall = map_precision_recall(
        values, grid.origin_xy_m, grid.resolution_m, raster, start_xy
    )
    cov = coverage(values, grid.origin_xy_m, grid.resolution_m, raster, start_xy)
    return precision, recall, cov


def slam_block(
    est: Estimator,
    truth: TrajectoryLog,
    tag_offset_body_m: np.ndarray,
    raster: TruthRaster,
    start_xy: tuple[float, float],
) -> tuple[dict[str, Any], float | None]:
    """The ``slam`` block of results.json and the mission's coverage."""
    ates = _ates(est, truth, tag_offset_body_m)
    precision, recall, cov = _map_quality(est, raster, start_xy)
    stats = est.stats()
    online_t = est.online_track().times_s
    upd = np.array(stats.isam_update_ms) if stats.isam_update_ms else np.array([np.nan])
    scan = np.array(stats.scan_ms) if stats.scan_ms else np.array([np.nan])
    block = {
        **ates,
        "loop_closures": {
            "accepted": stats.loop_closures_accepted,
            "rejected": stats.loop_closures_rejected,
        },
        "map_precision": _round(precision),
        "map_recall": _round(recall),
        "isam_update_ms_median": _round(float(np.median(upd)), 3),
        "isam_update_ms_p95": _round(float(np.percentile(upd, 95)), 3),
        "scan_ms_median": _round(float(np.median(scan)), 3),
        "scan_ms_p95": _round(float(np.percentile(scan, 95)), 3),
        "keyframes": stats.keyframes,
        "ranges": stats.ranges,
        "grid_rebuilds": stats.grid_rebuilds,
        "ranges_rejected_nlos": est.range_stats().rejected_nlos,
        "ranges_rejected_gate": est.range_stats().rejected_gate,
        "initialised_at_s": _round(float(online_t[0]) if len(online_t) else None, 3),
        "init_yaw_sigma_deg": _round(float(np.degrees(stats.init_yaw_sigma_rad)), 4),
    }
    return block, _round(cov)


def _ates(
    est: Estimator, truth: TrajectoryLog, tag_offset_body_m: np.ndarray
) -> dict[str, float | None]:
    """The ATE and RPE entries of the ``slam`` block (None where there is no estimate)."""
    t_gt, xy_gt = truth.t, truth.xyz[:, :2]
    fused = online = odom = None
    rpe_m = None
    kf = est.trajectory()
    if est.initialised and len(kf):
        fused = ate_rmse(kf.times_s, kf.poses[:, :2], t_gt, xy_gt)
        track = est.online_track()
        online = ate_rmse(track.times_s, track.poses[:, :2], t_gt, xy_gt)
        rpe_m = rpe(kf.times_s, kf.poses[:, :2], t_gt, xy_gt, delta=RPE_DELTA_M)["rmse"]
        odometry = est.odometry_track()
        odom_world = se2.compose(est.world_from_odometry, odometry.poses)
        odom = ate_rmse(odometry.times_s, odom_world[:, :2], t_gt, xy_gt)
    trilat = None
    fixes = est.tag_fixes()
    if len(fixes.times_s):
        trilat = ate_rmse(fixes.times_s, fixes.xy_m, t_gt, true_tag_xy(truth, tag_offset_body_m))
    return {
        "ate_odometry_m": _round(odom),
        "ate_trilateration_m": _round(trilat),
        "ate_fused_m": _round(fused),
        "ate_online_m": _round(online),
        "rpe_m": _round(rpe_m),  # over RPE_DELTA_M of travel
    }
