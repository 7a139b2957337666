"""Replay a real range-only dataset (Plaza format) through the SLAM back-end.

The pipeline feeds the same :class:`~slam_uav.slam.factor_graph.PoseGraph` that the live
mission uses: odometry increments are integrated into Pose2 keyframes, each range becomes a
range factor on the keyframe nearest in time (the odometry motion between the keyframe and the
range is the lever arm), per-beacon bias (and scale) states absorb the radios' calibration
errors and a robust kernel the multipath. Beacons and tag are at one height (the format is
planar): ``dz = 0``.

Nothing of the ground truth (``GT``) or the dataset's dead-reckoned path (``DRp``, which starts
at the true start pose) reaches the estimator: the start pose comes from the ranges and the
odometry alone (:func:`initial_pose`). Both are used for evaluation only.

Options are the config's ``replay`` section (:class:`~slam_uav.config.ReplayConfig`:
dataset-independent choices, each with its reason; ``replay.graph`` the factor graph's).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.config import FactorGraphConfig, RangeOnlyGraphConfig, ReplayConfig
from slam_uav.errors import UserError
from slam_uav.eval.trajectory_metrics import ate_rmse, position_errors, rpe
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.plaza import PlazaData, read_plaza
from slam_uav.io.tum import write_tum
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.trilateration import trilaterate

__all__ = [
    "ReplayOptions",
    "default_config",
    "initial_pose",
    "integrate_odometry",
    "run_plaza_replay",
]

Progress = Callable[[int, int], None]


ReplayOptions = ReplayConfig
"""The former name of the replay's options (now the config's ``replay`` section)."""


def default_config() -> FactorGraphConfig:
    """The replay's back-end config (``replay.graph``'s defaults; see its docstring)."""
    return RangeOnlyGraphConfig()


# --------------------------------------------------------------------------- odometry


@dataclass(frozen=True)
class OdometryPath:
    """Dense dead-reckoned path in the odometry frame (starts at the origin, heading 0).

    ``t`` ``(N + 1,)`` s, ``pose`` ``(N + 1, 3)`` (m, m, rad), ``distance`` ``(N + 1,)`` m
    travelled. Sample 0 is the start (before the first increment).
    """

    t: np.ndarray
    pose: np.ndarray
    distance: np.ndarray

    def xy_at(self, t: np.ndarray) -> np.ndarray:
        """Positions ``(len(t), 2)`` at times ``t`` (s), linear between samples, clamped."""
        return np.column_stack(
            (np.interp(t, self.t, self.pose[:, 0]), np.interp(t, self.t, self.pose[:, 1]))
        )


def integrate_odometry(
    t: np.ndarray, delta_m: np.ndarray, delta_heading_rad: np.ndarray, t_start: float
) -> OdometryPath:
    """Integrate increments with the midpoint rule (heading halfway through each increment).

    The midpoint rule reproduces the Plaza files' own ``DRp`` to 5 cm over 1.35 km; Euler
    steps (turn after or before moving) differ by ~0.5 m. Vectorised (cumulative sums).
    """
    yaw = np.concatenate(([0.0], np.cumsum(delta_heading_rad)))
    mid = yaw[:-1] + 0.5 * np.asarray(delta_heading_rad)
    x = np.concatenate(([0.0], np.cumsum(delta_m * np.cos(mid))))
    y = np.concatenate(([0.0], np.cumsum(delta_m * np.sin(mid))))
    times = np.concatenate(([min(t_start, float(t[0]))], t))
    dist = np.concatenate(([0.0], np.cumsum(np.abs(delta_m))))
    return OdometryPath(t=times, pose=np.column_stack((x, y, yaw)), distance=dist)


def select_keyframes(path: OdometryPath, opts: ReplayOptions) -> np.ndarray:
    """Indices into ``path`` of the keyframes (sample 0 first, the last sample last)."""
    angle = np.deg2rad(opts.keyframe_angle_deg)
    keep = [0]
    ref = 0
    for i in range(1, len(path.t)):
        moved = path.distance[i] - path.distance[ref]
        turned = abs(path.pose[i, 2] - path.pose[ref, 2])
        waited = path.t[i] - path.t[ref]
        if (
            moved >= opts.keyframe_distance_m
            or turned >= angle
            or waited >= opts.keyframe_max_interval_s
        ):
            keep.append(i)
            ref = i
    if keep[-1] != len(path.t) - 1:
        keep.append(len(path.t) - 1)
    return np.array(keep, dtype=int)


# --------------------------------------------------------------------------- the plan


@dataclass(frozen=True)
class ReplayPlan:
    """Keyframes and range association, all in the odometry frame (no world frame yet)."""

    kf_t: np.ndarray  # (K,) s
    kf_odom: np.ndarray  # (K, 3) keyframe poses in the odometry frame
    range_kf: np.ndarray  # (M,) keyframe each range is associated with
    range_lever: np.ndarray  # (M, 2) tag position at the range time, keyframe body frame, m
    range_beacon: np.ndarray  # (M,) beacon id
    range_m: np.ndarray  # (M,) m
    range_t: np.ndarray  # (M,) s
    range_step: np.ndarray  # (M,) keyframe step at which the range is available


def make_plan(data: PlazaData, path: OdometryPath, opts: ReplayOptions) -> ReplayPlan:
    """Pick keyframes and associate every range with the keyframe nearest in time."""
    kf = select_keyframes(path, opts)
    kf_t, kf_odom = path.t[kf], path.pose[kf]
    rt = data.range_t
    hi = np.clip(np.searchsorted(kf_t, rt), 1, len(kf_t) - 1)
    lo = hi - 1
    nearest = np.where(np.abs(rt - kf_t[lo]) <= np.abs(kf_t[hi] - rt), lo, hi)
    if len(kf_t) == 1:
        nearest = np.zeros_like(rt, dtype=int)
    tag = path.xy_at(rt)
    pose = kf_odom[nearest]
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = tag[:, 0] - pose[:, 0], tag[:, 1] - pose[:, 1]
    lever = np.column_stack((c * dx + s * dy, -s * dx + c * dy))
    # a range is available at the first keyframe at or after its time
    step = np.clip(np.searchsorted(kf_t, rt, side="left"), 0, len(kf_t) - 1)
    return ReplayPlan(
        kf_t=kf_t,
        kf_odom=kf_odom,
        range_kf=nearest.astype(int),
        range_lever=lever,
        range_beacon=data.range_beacon_id.astype(int),
        range_m=data.range_m.astype(float),
        range_t=rt.astype(float),
        range_step=np.maximum(step, nearest).astype(int),
    )


# --------------------------------------------------------------------------- back-end feed


def feed_graph(
    graph: PoseGraph,
    plan: ReplayPlan,
    start_pose: np.ndarray,
    start_sigmas: np.ndarray,
    last_step: int | None = None,
    progress: Progress | None = None,
) -> np.ndarray:
    """Run keyframes ``0..last_step`` through ``graph``, one iSAM2 update per keyframe.

    Returns the online (filtered) estimate of each keyframe right after its own update,
    ``(n, 3)``. Ranges are added at the step they become available.
    """
    last = len(plan.kf_t) - 1 if last_step is None else int(last_step)
    deltas = se2.between(plan.kf_odom[:-1], plan.kf_odom[1:])
    order = np.argsort(plan.range_step, kind="stable")
    bounds = np.searchsorted(plan.range_step[order], np.arange(last + 2))
    online = np.empty((last + 1, 3))
    for k in range(last + 1):
        if k == 0:
            graph.add_first_pose(plan.kf_t[0], start_pose, sigmas=start_sigmas)
        else:
            graph.add_keyframe(k, plan.kf_t[k], deltas[k - 1])
        for m in order[bounds[k] : bounds[k + 1]]:
            graph.add_range(
                int(plan.range_kf[m]),
                int(plan.range_beacon[m]),
                plan.range_m[m],
                0.0,
                plan.range_lever[m],
            )
        graph.update()
        online[k] = graph.pose(k)
        if progress is not None:
            progress(k + 1, last + 1)
    return online


# --------------------------------------------------------------------------- initialisation


@dataclass(frozen=True)
class InitialPose:
    """The start pose found from ranges + odometry, with the sigmas for its prior."""

    pose: np.ndarray  # (3,) world frame
    sigmas: np.ndarray  # (3,) m, m, rad (body axes)
    stationary_xy: np.ndarray | None  # trilaterated from the ranges taken while standing still
    heading_costs: dict[float, float]  # hypothesis (rad) -> window graph cost (refined ones)
    window_keyframes: int
    range_sigma_m: float  # robust std of the window solution's range residuals, m


def initial_pose(
    plan: ReplayPlan,
    path: OdometryPath,
    anchors: dict[int, np.ndarray],
    cfg: FactorGraphConfig,
    opts: ReplayOptions,
) -> InitialPose:
    """Start pose from the first ranges and the odometry only (never from ground truth).

    1. The ranges of the start window (first ``init_window_m`` of travel) are scored for every
       heading hypothesis: with heading ``h`` the tag at a range's time is at
       ``s + R(h) q(t)`` (``q`` the odometry path), so the start ``s`` is a robust
       trilateration against anchors shifted by ``-R(h) q(t)``.
    2. The best ``heading_refine`` hypotheses are solved as a full pose graph over the window
       (same back-end: bias/scale states, robust kernel, batch LM) with a loose prior; the
       lowest total cost wins and its solved start pose is returned.
    The prior sigmas are the window solution's marginal sigmas (never below the config's
    prior sigmas), so the main graph trusts the start exactly as much as the window does.
    """
    t_end = _window_end_time(path, opts.init_window_m)
    in_window = plan.range_t <= t_end
    n_beacons = len(np.unique(plan.range_beacon[in_window]))
    if in_window.sum() < 3 or n_beacons < 2:
        raise UserError("too few ranges in the start window to initialise the pose")
    stationary = _stationary_fix(plan, path, anchors, opts)
    last_step = int(np.searchsorted(plan.kf_t, t_end, side="right")) - 1
    scored = _score_headings(plan, path, anchors, in_window, opts)
    best: tuple[float, np.ndarray, np.ndarray, float] | None = None
    costs: dict[float, float] = {}
    for heading, xy in scored[: opts.heading_refine]:
        start = _start_pose_from_odometry(xy, heading, path, plan)
        graph = _window_graph(cfg, anchors, opts)
        loose = np.array([10.0 * cfg.prior_sigma_xy_m] * 2 + [np.pi / opts.heading_hypotheses])
        feed_graph(graph, plan, start, loose, last_step=last_step)
        solved = graph.smoothed()
        cost = graph.total_error(smoothed=True)
        costs[float(heading)] = cost
        if best is None or cost < best[0]:
            best = (cost, solved[0], _marginal_sigmas(graph, cfg), _robust_sigma(graph))
    assert best is not None
    return InitialPose(
        pose=best[1],
        sigmas=best[2],
        stationary_xy=stationary,
        heading_costs=costs,
        window_keyframes=last_step + 1,
        range_sigma_m=best[3],
    )


def _robust_sigma(graph: PoseGraph) -> float:
    """1.4826 * MAD of the smoothed range residuals (m): a robust standard deviation."""
    r = graph.residuals(smoothed=True).residual_m
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


def _window_end_time(path: OdometryPath, window_m: float) -> float:
    i = int(np.searchsorted(path.distance, window_m))
    return float(path.t[min(i, len(path.t) - 1)])


def _stationary_fix(
    plan: ReplayPlan, path: OdometryPath, anchors: dict[int, np.ndarray], opts: ReplayOptions
) -> np.ndarray | None:
    """Trilaterate the start from per-beacon median ranges taken before moving, if possible."""
    t_move = _window_end_time(path, opts.init_stationary_m)
    sel = plan.range_t <= t_move
    ids = np.unique(plan.range_beacon[sel])
    if len(ids) < 3:
        return None
    r = np.array([np.median(plan.range_m[sel & (plan.range_beacon == j)]) for j in ids])
    return trilaterate(np.array([anchors[j] for j in ids]), r, 0.0).xy


def _score_headings(
    plan: ReplayPlan,
    path: OdometryPath,
    anchors: dict[int, np.ndarray],
    in_window: np.ndarray,
    opts: ReplayOptions,
) -> list[tuple[float, np.ndarray]]:
    """Heading hypotheses sorted by robust misfit: ``[(heading, start xy), ...]``."""
    q = path.xy_at(plan.range_t[in_window])  # tag positions in the odometry frame
    a = np.array([anchors[j] for j in plan.range_beacon[in_window]])
    r = plan.range_m[in_window]
    results = []
    count = opts.heading_hypotheses
    for heading in np.arange(count) * (2.0 * np.pi / count):
        c, s = np.cos(heading), np.sin(heading)
        shifted = a.copy()
        shifted[:, 0] -= c * q[:, 0] - s * q[:, 1]
        shifted[:, 1] -= s * q[:, 0] + c * q[:, 1]
        sol = trilaterate(shifted, r, 0.0, loss_scale_m=opts.heading_score_loss_m)
        results.append((sol.rms_residual, float(heading), sol.xy))
    results.sort(key=lambda x: x[0])
    return [(h, xy) for _, h, xy in results]


def _start_pose_from_odometry(
    xy: np.ndarray, heading: float, path: OdometryPath, plan: ReplayPlan
) -> np.ndarray:
    """World pose of keyframe 0 given the world pose ``(xy, heading)`` of the odometry origin."""
    origin = np.array([xy[0], xy[1], heading])
    return se2.compose(origin, plan.kf_odom[0])


def _window_graph(
    cfg: FactorGraphConfig, anchors: dict[int, np.ndarray], opts: ReplayOptions
) -> PoseGraph:
    return PoseGraph(
        cfg,
        anchors,
        estimate_range_scale=opts.estimate_range_scale,
        range_scale_prior_sigma=opts.range_scale_prior_sigma,
        relinearize_window=opts.relinearize_window,
    )


def _marginal_sigmas(graph: PoseGraph, cfg: FactorGraphConfig) -> np.ndarray:
    """Marginal sigmas of keyframe 0 (body axes), floored at the config's prior sigmas."""
    cov = graph.covariance(0, frame="body")
    floor = np.array([cfg.prior_sigma_xy_m, cfg.prior_sigma_xy_m, cfg.prior_sigma_yaw_rad])
    return np.maximum(np.sqrt(np.diag(cov)), floor)


# --------------------------------------------------------------------------- the pipeline


def run_plaza_replay(
    prefix: str | Path,
    out_dir: str | Path,
    cfg: FactorGraphConfig | None = None,
    progress: Progress | None = None,
    options: ReplayOptions | None = None,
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
    cfg = opts.graph if cfg is None else cfg
    out = _prepare_out_dir(out_dir)
    data = read_plaza(prefix)
    anchors = {j: np.array([xy[0], xy[1], 0.0]) for j, xy in data.beacons.items()}
    path = integrate_odometry(
        data.odometry_t,
        data.odometry_delta_m,
        data.odometry_delta_heading_rad,
        t_start=float(min(data.odometry_t[0], data.range_t[0])),
    )
    plan = make_plan(data, path, opts)

    t0 = time.perf_counter()
    init = initial_pose(plan, path, anchors, cfg, opts)
    init_ms = (time.perf_counter() - t0) * 1e3

    if opts.calibrate_range_sigma:
        sigma = max(cfg.range_sigma_m, init.range_sigma_m)
        cfg = cfg.model_copy(update={"range_sigma_m": sigma})
    graph = _window_graph(cfg, anchors, opts)
    t0 = time.perf_counter()
    online = feed_graph(graph, plan, init.pose, init.sigmas, progress=progress)
    online_s = time.perf_counter() - t0
    final_isam = graph.poses()
    t0 = time.perf_counter()
    smoothed = graph.smoothed()
    smooth_ms = (time.perf_counter() - t0) * 1e3

    results = _results(data, plan, path, init, graph, online, final_isam, smoothed, cfg, opts)
    results["timing"] = _timing(graph, init_ms, online_s, smooth_ms, wall0)
    _write_outputs(out, plan, smoothed, data, results)
    return results


def _prepare_out_dir(out_dir: str | Path) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create output folder {out}: {exc.strerror or exc}") from None
    return out


def _results(
    data: PlazaData,
    plan: ReplayPlan,
    path: OdometryPath,
    init: InitialPose,
    graph: PoseGraph,
    online: np.ndarray,
    final_isam: np.ndarray,
    smoothed: np.ndarray,
    cfg: FactorGraphConfig,
    opts: ReplayOptions,
) -> dict[str, Any]:
    gt = data.ground_truth
    t_gt, xy_gt = gt[:, 0], gt[:, 1:3]
    drp = data.dead_reckoning
    own_dr = se2.compose(_odometry_origin(init.pose, plan), path.pose)  # from our start estimate
    res = graph.residuals(smoothed=True)
    err_s, _ = position_errors(plan.kf_t, smoothed, t_gt, xy_gt)
    t0 = float(plan.kf_t[0])
    start_err = _error_at(init.pose[:2], t0, t_gt, xy_gt)
    beacons = sorted(data.beacons)
    return {
        "dataset": str(data.prefix),
        "ate_rmse_m": ate_rmse(plan.kf_t, smoothed, t_gt, xy_gt),
        "ate_online_rmse_m": ate_rmse(plan.kf_t, online, t_gt, xy_gt),
        "ate_isam_final_rmse_m": ate_rmse(plan.kf_t, final_isam, t_gt, xy_gt),
        "ate_dead_reckoning_rmse_m": ate_rmse(drp[:, 0], drp[:, 1:3], t_gt, xy_gt),
        "ate_dead_reckoning_source": "DRp: the dataset's dead-reckoned path, started at the "
        "true start pose (from its own file, not integrated here)",
        "ate_dead_reckoning_own_start_rmse_m": ate_rmse(path.t, own_dr, t_gt, xy_gt),
        "position_error_smoothed_mean_m": float(err_s.mean()),
        "position_error_smoothed_max_m": float(err_s.max()),
        "rpe_10m": rpe(plan.kf_t, smoothed, t_gt, xy_gt, 10.0, by="distance"),
        "start_position_error_m": start_err,
        "start_pose_estimate": init.pose.tolist(),
        "start_prior_sigmas": init.sigmas.tolist(),
        "start_stationary_trilateration_xy": (
            None if init.stationary_xy is None else init.stationary_xy.tolist()
        ),
        "start_stationary_trilateration_error_m": (
            None if init.stationary_xy is None else _error_at(init.stationary_xy, t0, t_gt, xy_gt)
        ),
        "heading_hypothesis_costs": {f"{h:.4f}": c for h, c in init.heading_costs.items()},
        "init_window_keyframes": init.window_keyframes,
        "init_window_range_sigma_m": init.range_sigma_m,
        "num_keyframes": int(graph.num_keyframes),
        "num_ranges": int(graph.num_ranges),
        "num_odometry_increments": int(data.odometry_t.size),
        "distance_m": float(path.distance[-1]),
        "outliers_downweighted": res.downweighted(),
        "range_residual_rms_m": float(np.sqrt(np.mean(res.residual_m**2))),
        "range_residual_mad_m": float(
            np.median(np.abs(res.residual_m - np.median(res.residual_m)))
        ),
        "range_bias_m": {str(j): graph.range_bias(j, smoothed=True) for j in beacons},
        "range_scale_error": {str(j): graph.range_scale_error(j, smoothed=True) for j in beacons},
        "config": cfg.model_dump(),
        "options": opts.options(),
        "evaluation": "planar position RMSE against GT interpolated at the keyframe times, "
        "no alignment; online = each keyframe's iSAM2 estimate right after its own update "
        "(the start prior comes from the init window's solve: an initialisation delay of "
        "init_window_m of travel)",
        "trajectory_gt_heading": "GT's own heading convention (differs from the estimate's)",
    }


def _error_at(xy: np.ndarray, t: float, t_gt: np.ndarray, xy_gt: np.ndarray) -> float:
    """Planar distance (m) from ``xy`` to the ground truth interpolated at time ``t``."""
    truth = np.array([np.interp(t, t_gt, xy_gt[:, 0]), np.interp(t, t_gt, xy_gt[:, 1])])
    return float(np.hypot(*(np.asarray(xy)[:2] - truth)))


def _odometry_origin(start_pose: np.ndarray, plan: ReplayPlan) -> np.ndarray:
    """World pose of the odometry frame's origin given keyframe 0's world pose."""
    return se2.compose(start_pose, se2.inverse(plan.kf_odom[0]))


def _timing(
    graph: PoseGraph, init_ms: float, online_s: float, smooth_ms: float, wall0: float
) -> dict[str, float]:
    ms = np.array(graph.update_ms)
    return {
        "isam_update_ms_median": float(np.median(ms)),
        "isam_update_ms_p95": float(np.percentile(ms, 95)),
        "isam_update_ms_max": float(ms.max()),
        "isam_update_ms_mean": float(ms.mean()),
        "online_wall_s": online_s,
        "init_ms": init_ms,
        "smoothing_ms": smooth_ms,
        "wall_time_s": time.perf_counter() - wall0,
    }


def _write_outputs(
    out: Path, plan: ReplayPlan, smoothed: np.ndarray, data: PlazaData, results: dict
) -> None:
    write_tum(out / "trajectory_est.tum", plan.kf_t, _xyz(smoothed), _quat(smoothed[:, 2]))
    gt = data.ground_truth
    write_tum(out / "trajectory_gt.tum", gt[:, 0], _xyz(gt[:, 1:3]), _quat(gt[:, 3]))
    atomic_write_text(out / "results.json", json.dumps(results, indent=2, sort_keys=True) + "\n")


def _xyz(xy: np.ndarray) -> np.ndarray:
    return np.column_stack((xy[:, 0], xy[:, 1], np.zeros(len(xy))))


def _quat(yaw: np.ndarray) -> np.ndarray:
    """Quaternions ``(x, y, z, w)`` of rotations by ``yaw`` about +z."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zeros = np.zeros_like(half)
    return np.column_stack((zeros, zeros, np.sin(half), np.cos(half)))
