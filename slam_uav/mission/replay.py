"""Replay a real range-only dataset (Plaza format) through the SLAM back end.

A thin driver: read the dataset (:mod:`slam_uav.io.plaza`), run the range-only back end
(:func:`slam_uav.slam.range_only.estimate_range_only`: the shared keyframe selector, the
range-only initialiser of :mod:`slam_uav.slam.initializer` and the live
:class:`~slam_uav.slam.factor_graph.PoseGraph`), evaluate, write the outputs (atomically).

Nothing of the ground truth (``GT``) or the dataset's dead-reckoned path (``DRp``, which starts
at the true start pose) reaches the back end: it gets the odometry, the ranges and the beacons
only (:class:`~slam_uav.slam.range_only.RangeOnlyInputs`). Both are used for evaluation only.

Options are the config's ``replay`` section (:class:`~slam_uav.config.ReplayConfig`:
dataset-independent choices, each with its reason; ``replay.graph`` the factor graph's).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.config import FactorGraphConfig, RangeOnlyGraphConfig, ReplayConfig
from slam_uav.errors import UserError
from slam_uav.eval.trajectory_metrics import ate_rmse, position_errors, rpe
from slam_uav.io.atomic import atomic_write_text, remove_quietly, temp_path_for
from slam_uav.io.plaza import PlazaData, read_plaza
from slam_uav.io.tum import write_tum
from slam_uav.slam import se2
from slam_uav.slam.odometry_path import integrate_odometry
from slam_uav.slam.range_graph import Progress
from slam_uav.slam.range_only import RangeOnlyEstimate, RangeOnlyInputs, estimate_range_only

__all__ = ["ReplayOptions", "default_config", "integrate_odometry", "run_plaza_replay"]

ReplayOptions = ReplayConfig
"""The former name of the replay's options (now the config's ``replay`` section)."""


def default_config() -> FactorGraphConfig:
    """The replay's back-end config (``replay.graph``'s defaults; see its docstring)."""
    return RangeOnlyGraphConfig()


def run_plaza_replay(
    prefix: str | Path,
    out_dir: str | Path,
    cfg: FactorGraphConfig | None = None,
    progress: Progress | None = None,
    options: ReplayConfig | None = None,
) -> dict[str, Any]:
    """Replay dataset ``prefix`` (``PREFIX_DR.txt``, ``PREFIX_TD.txt``, ``PREFIX_.mat``).

    Writes ``results.json``, ``trajectory_est.tum`` (smoothed keyframes) and
    ``trajectory_gt.tum`` into ``out_dir`` and returns the results. ``options`` defaults to
    the config's ``replay`` defaults, ``cfg`` (the factor graph's) to ``options.graph``;
    ``progress(done, total)`` is called once per keyframe.
    ATEs are planar RMSEs against the ground truth interpolated at the keyframe times, without
    any alignment.
    """
    wall0 = time.perf_counter()
    opts = ReplayConfig() if options is None else options
    data = read_plaza(prefix)  # first: a bad dataset leaves no output folder behind
    out = _prepare_out_dir(out_dir)
    est = estimate_range_only(_inputs(data), opts, cfg, progress)
    results = _results(data, est, opts)
    results["timing"] = _timing(est, wall0)
    _write_outputs(out, est, data, results)
    return results


def _inputs(data: PlazaData) -> RangeOnlyInputs:
    """What the back end may see of ``data``: odometry, ranges, beacons (no GT, no DRp)."""
    return RangeOnlyInputs(
        odometry_t=data.odometry_t,
        odometry_delta_m=data.odometry_delta_m,
        odometry_delta_heading_rad=data.odometry_delta_heading_rad,
        range_t=data.range_t,
        range_beacon_id=data.range_beacon_id,
        range_m=data.range_m,
        beacons=data.beacons,
    )


def _prepare_out_dir(out_dir: str | Path) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create output folder {out}: {exc.strerror or exc}") from None
    remove_quietly(temp_path_for(out / "results.json"))  # writable now, not after the work
    return out


# --------------------------------------------------------------------------- evaluation


def _results(data: PlazaData, est: RangeOnlyEstimate, opts: ReplayConfig) -> dict[str, Any]:
    """``results.json``'s content (timing aside): accuracy, start, calibration, settings."""
    return {
        "dataset": str(data.prefix),
        **_accuracy(data, est),
        **_start(data, est),
        **_back_end(data, est),
        "config": est.graph_config.model_dump(),
        "options": opts.options(),
        "evaluation": "planar position RMSE against GT interpolated at the keyframe times, "
        "no alignment; online = each keyframe's iSAM2 estimate right after its own update "
        "(the start prior comes from the init window's solve: an initialisation delay of "
        "init_window_m of travel)",
        "trajectory_gt_heading": "GT's own heading convention (differs from the estimate's)",
    }


def _accuracy(data: PlazaData, est: RangeOnlyEstimate) -> dict[str, Any]:
    """ATEs (smoothed, online, iSAM2 final, dead reckoning), position errors, RPE over 10 m."""
    t_gt, xy_gt = data.ground_truth[:, 0], data.ground_truth[:, 1:3]
    drp = data.dead_reckoning
    kf_t, smoothed = est.plan.kf_t, est.smoothed
    origin = _odometry_origin(est.start.pose, est.plan.kf_odom[0])
    own_dr = se2.compose(origin, est.path.pose)  # from our start estimate
    err_s, _ = position_errors(kf_t, smoothed, t_gt, xy_gt)
    return {
        "ate_rmse_m": ate_rmse(kf_t, smoothed, t_gt, xy_gt),
        "ate_online_rmse_m": ate_rmse(kf_t, est.online, t_gt, xy_gt),
        "ate_isam_final_rmse_m": ate_rmse(kf_t, est.final_isam, t_gt, xy_gt),
        "ate_dead_reckoning_rmse_m": ate_rmse(drp[:, 0], drp[:, 1:3], t_gt, xy_gt),
        "ate_dead_reckoning_source": "DRp: the dataset's dead-reckoned path, started at the "
        "true start pose (from its own file, not integrated here)",
        "ate_dead_reckoning_own_start_rmse_m": ate_rmse(est.path.t, own_dr, t_gt, xy_gt),
        "position_error_smoothed_mean_m": float(err_s.mean()),
        "position_error_smoothed_max_m": float(err_s.max()),
        "rpe_10m": rpe(kf_t, smoothed, t_gt, xy_gt, 10.0, by="distance"),
    }


def _start(data: PlazaData, est: RangeOnlyEstimate) -> dict[str, Any]:
    """The start pose estimate, its errors against GT and the initialisation's diagnostics."""
    t_gt, xy_gt = data.ground_truth[:, 0], data.ground_truth[:, 1:3]
    init, t0 = est.start, float(est.plan.kf_t[0])
    fix = init.stationary_xy
    return {
        "start_position_error_m": _error_at(init.pose[:2], t0, t_gt, xy_gt),
        "start_pose_estimate": init.pose.tolist(),
        "start_prior_sigmas": init.sigmas.tolist(),
        "start_stationary_trilateration_xy": None if fix is None else fix.tolist(),
        "start_stationary_trilateration_error_m": (
            None if fix is None else _error_at(fix, t0, t_gt, xy_gt)
        ),
        "heading_hypothesis_costs": {f"{h:.4f}": c for h, c in init.heading_costs.items()},
        "init_window_keyframes": init.window_keyframes,
        "init_window_range_sigma_m": init.range_sigma_m,
    }


def _back_end(data: PlazaData, est: RangeOnlyEstimate) -> dict[str, Any]:
    """Sizes, range residuals and the per-beacon calibration of the smoothed solution."""
    graph = est.graph
    res = graph.residuals(smoothed=True)
    beacons = sorted(data.beacons)
    return {
        "num_keyframes": int(graph.num_keyframes),
        "num_ranges": int(graph.num_ranges),
        "num_odometry_increments": int(data.odometry_t.size),
        "distance_m": float(est.path.distance[-1]),
        "outliers_downweighted": res.downweighted(),
        "range_residual_rms_m": float(np.sqrt(np.mean(res.residual_m**2))),
        "range_residual_mad_m": float(
            np.median(np.abs(res.residual_m - np.median(res.residual_m)))
        ),
        "range_bias_m": {str(j): graph.range_bias(j, smoothed=True) for j in beacons},
        "range_scale_error": {str(j): graph.range_scale_error(j, smoothed=True) for j in beacons},
    }


def _error_at(xy: np.ndarray, t: float, t_gt: np.ndarray, xy_gt: np.ndarray) -> float:
    """Planar distance (m) from ``xy`` to the ground truth interpolated at time ``t``."""
    truth = np.array([np.interp(t, t_gt, xy_gt[:, 0]), np.interp(t, t_gt, xy_gt[:, 1])])
    return float(np.hypot(*(np.asarray(xy)[:2] - truth)))


def _odometry_origin(start_pose: np.ndarray, kf0_odom: np.ndarray) -> np.ndarray:
    """World pose of the odometry frame's origin given keyframe 0's world pose and its
    odometry-frame pose ``kf0_odom``."""
    return se2.compose(start_pose, se2.inverse(kf0_odom))


def _timing(est: RangeOnlyEstimate, wall0: float) -> dict[str, float]:
    """Machine measurements (ms unless named _s); ``wall0`` the run's start (perf_counter)."""
    ms = np.array(est.graph.update_ms)
    return {
        "isam_update_ms_median": float(np.median(ms)),
        "isam_update_ms_p95": float(np.percentile(ms, 95)),
        "isam_update_ms_max": float(ms.max()),
        "isam_update_ms_mean": float(ms.mean()),
        "online_wall_s": est.timing_s["online"],
        "init_ms": est.timing_s["init"] * 1e3,
        "smoothing_ms": est.timing_s["smoothing"] * 1e3,
        "wall_time_s": time.perf_counter() - wall0,
    }


# --------------------------------------------------------------------------- outputs


def _write_outputs(
    out: Path, est: RangeOnlyEstimate, data: PlazaData, results: dict[str, Any]
) -> None:
    """``trajectory_est.tum`` (smoothed keyframes), ``trajectory_gt.tum``, ``results.json``;
    each written atomically (a temporary file renamed into place)."""
    smoothed = est.smoothed
    write_tum(out / "trajectory_est.tum", est.plan.kf_t, _xyz(smoothed), _quat(smoothed[:, 2]))
    gt = data.ground_truth
    write_tum(out / "trajectory_gt.tum", gt[:, 0], _xyz(gt[:, 1:3]), _quat(gt[:, 3]))
    atomic_write_text(out / "results.json", json.dumps(results, indent=2, sort_keys=True) + "\n")


def _xyz(xy: np.ndarray) -> np.ndarray:
    """``(N, 3)`` positions at z = 0 from ``(N, >=2)`` planar ones, m."""
    return np.column_stack((xy[:, 0], xy[:, 1], np.zeros(len(xy))))


def _quat(yaw: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotations by ``yaw`` about +z."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zeros = np.zeros_like(half)
    return np.column_stack((zeros, zeros, np.sin(half), np.cos(half)))
