"""First world pose from UWB ranges and odometry (no ground truth, no known heading).

A single trilateration fixes the position but not the heading. So the estimator flies on
odometry for a few metres while it buffers ranges, then solves for the planar transform
``T_world_odom = (x0, y0, theta0)`` that best explains every buffered range:

    r_i ≈ || (T_world_odom ∘ p_odom(t_i)) ⊕ z_tag(t_i) − a_i ||

where ``p_odom(t_i)`` is the tag's position in the odometry frame at the range's time. The
problem is solved from several heading hypotheses; the one with the lowest cost wins and its
spread against the runner-up tells whether the heading is resolved.

Non-line-of-sight ranges only ever read long, and near a building's core most ranges are NLOS
(measured: 83-88 % of the ranges buffered in map2's corridor). A symmetric robust loss then
settles where the long readings pull it (a 10 deg heading error was measured). So the first
pass is one-sided: a range reading longer than predicted weighs ``LONG_WEIGHT`` of one reading
short by as much (short readings are noise, long ones noise or NLOS), which fits the lower
envelope of the ranges; the second pass drops the ranges that read clearly long at that
solution and refits the rest with a symmetric loss.

The range-only initialiser (:func:`range_only_start`, the replay of recorded range-only
datasets, whose radios are uncalibrated) scores the same heading hypotheses with a robust
trilateration of the start against anchors shifted by the rotated odometry path, then solves
the best few as a pose graph over the start window (bias and scale states, robust kernel) and
keeps the lowest graph cost. Both rotate the odometry path by a hypothesis the same way
(:func:`rotate_xy`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from slam_uav.config import FactorGraphConfig, ReplayConfig
from slam_uav.errors import UserError
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.odometry_path import OdometryPath
from slam_uav.slam.range_graph import feed_graph, range_graph
from slam_uav.slam.range_plan import RangePlan
from slam_uav.slam.trilateration import trilaterate

__all__ = [
    "InitialAlignment",
    "RangeOnlyStart",
    "align_odometry_to_anchors",
    "range_only_start",
    "rotate_xy",
]

LONG_WEIGHT = 0.03
"""Weight of a long-reading residual in the first, one-sided pass (see the module docstring)."""


@dataclass(frozen=True)
class InitialAlignment:
    """Result of :func:`align_odometry_to_anchors`."""

    transform: np.ndarray  # (3,) x0, y0 (m), theta0 (rad): world from odometry frame
    covariance: np.ndarray  # (3, 3) from the robust Gauss-Newton Hessian at the optimum
    rms_residual_m: float
    cost_ratio: float  # best cost / second-best distinct minimum (small: unambiguous)
    ranges_used: int


def rotate_xy(xy: np.ndarray, heading_rad: float) -> np.ndarray:
    """Points ``xy`` ``(..., 2)`` rotated by ``heading_rad`` about the origin:
    ``(c x - s y, s x + c y)`` (odometry-frame offsets as world-frame offsets), m."""
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack((c * x - s * y, s * x + c * y), axis=-1)


def _residuals(params, tag_xy_odom, tag_z, anchors, ranges):
    return _predicted(params, tag_xy_odom, tag_z, anchors)[0] - ranges


def _predicted(params, tag_xy_odom, tag_z, anchors):
    """Predicted ranges (N,) and their Jacobian (N, 3) with respect to ``(x0, y0, theta0)``."""
    x0, y0, th = params
    c, s = np.cos(th), np.sin(th)
    px, py = tag_xy_odom[:, 0], tag_xy_odom[:, 1]
    dx = x0 + c * px - s * py - anchors[:, 0]
    dy = y0 + s * px + c * py - anchors[:, 1]
    d = np.sqrt(dx**2 + dy**2 + (tag_z - anchors[:, 2]) ** 2)
    inv = 1.0 / np.maximum(d, 1e-9)
    jac = np.empty((len(d), 3))
    jac[:, 0] = dx * inv
    jac[:, 1] = dy * inv
    jac[:, 2] = (dx * (-s * px - c * py) + dy * (c * px - s * py)) * inv
    return d, jac


def _jacobian(params, tag_xy_odom, tag_z, anchors, ranges):
    return _predicted(params, tag_xy_odom, tag_z, anchors)[1]


def _one_sided_residuals(params, tag_xy_odom, tag_z, anchors, ranges):
    res = _residuals(params, tag_xy_odom, tag_z, anchors, ranges)  # predicted - measured
    return np.where(res < 0.0, LONG_WEIGHT * res, res)


def _one_sided_jacobian(params, tag_xy_odom, tag_z, anchors, ranges):
    d, jac = _predicted(params, tag_xy_odom, tag_z, anchors)
    return np.where((d - ranges < 0.0)[:, None], LONG_WEIGHT * jac, jac)


def align_odometry_to_anchors(
    tag_xy_odom: np.ndarray,
    tag_z_m: np.ndarray,
    anchor_xyz: np.ndarray,
    ranges_m: np.ndarray,
    range_sigma_m: float,
    headings: int = 12,
) -> InitialAlignment:
    """Solve ``T_world_odom`` from ranges taken along an odometry path.

    Args:
        tag_xy_odom: (N, 2) tag position in the odometry frame at each range's time, m.
        tag_z_m: (N,) tag height above the floor at each range's time, m.
        anchor_xyz: (N, 3) position of the anchor each range went to, world frame, m.
        ranges_m: (N,) measured ranges, m.
        range_sigma_m: range noise, sets the robust loss scale.
        headings: number of evenly spaced initial heading hypotheses.
    """
    data = (np.asarray(tag_xy_odom, dtype=float), tag_z_m, anchor_xyz, ranges_m)
    n = len(ranges_m)
    if n < 6:
        raise ValueError(f"need at least 6 ranges to align, got {n}")
    solutions = _one_sided_fits(data, range_sigma_m, headings)
    best, data, n = _refit_without_long_ranges(solutions[0], data, range_sigma_m, n)
    x = best.x.copy()
    x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
    res = _residuals(best.x, *data)
    return InitialAlignment(
        transform=x,
        covariance=_covariance(best.jac, range_sigma_m),
        rms_residual_m=float(np.sqrt(np.mean(res**2))),
        cost_ratio=_cost_ratio(solutions, best),
        ranges_used=n,
    )


def _one_sided_fits(data: tuple, range_sigma_m: float, headings: int) -> list:
    """The one-sided fit from every heading hypothesis, lowest cost first (scipy results)."""
    tag_xy_odom, _, anchor_xyz, _ = data
    centre = anchor_xyz[:, :2].mean(axis=0)
    solutions = []
    for th in np.linspace(-np.pi, np.pi, headings, endpoint=False):
        mean_tag = tag_xy_odom.mean(axis=0)
        start = np.array([*(centre - rotate_xy(mean_tag, th)), th])
        sol = least_squares(
            _one_sided_residuals,
            start,
            jac=_one_sided_jacobian,
            args=data,
            loss="soft_l1",
            f_scale=2.0 * range_sigma_m,
            method="trf",
        )
        solutions.append(sol)
    solutions.sort(key=lambda s: s.cost)
    return solutions


def _refit_without_long_ranges(best, data: tuple, range_sigma_m: float, n: int):
    """Second pass without the ranges the first pass explains worst on the long side (a
    non-line-of-sight range only ever reads long): ``(solution, data used, ranges used)``."""
    res = _residuals(best.x, *data)
    keep = res > -3.0 * range_sigma_m  # residual = predicted - measured
    if keep.sum() >= 6 and not keep.all():
        data = tuple(column[keep] for column in data)
        best = least_squares(
            _residuals,
            best.x,
            jac=_jacobian,
            args=data,
            loss="soft_l1",
            f_scale=range_sigma_m,
            method="trf",
        )
        n = int(keep.sum())
    return best, data, n


def _cost_ratio(solutions: list, best) -> float:
    """Best cost / the best genuinely different minimum's cost (0 when there is none)."""
    other = next(
        (
            s
            for s in solutions[1:]
            if np.hypot(*(s.x[:2] - best.x[:2])) > 0.5
            or abs((s.x[2] - best.x[2] + np.pi) % (2 * np.pi) - np.pi) > 0.2
        ),
        None,
    )
    return float(best.cost / other.cost) if other is not None and other.cost > 0 else 0.0


def _covariance(jac: np.ndarray, range_sigma_m: float) -> np.ndarray:
    """``(J^T J)^-1 sigma^2`` (3, 3), or unit variances when ``J^T J`` is singular."""
    try:
        return np.linalg.inv(jac.T @ jac) * range_sigma_m**2
    except np.linalg.LinAlgError:
        return np.diag([1.0, 1.0, 1.0])


# --------------------------------------------------------------------------- range-only start


@dataclass(frozen=True)
class RangeOnlyStart:
    """The start pose found from ranges + odometry, with the sigmas for its prior."""

    pose: np.ndarray  # (3,) keyframe 0, world frame, m, m, rad
    sigmas: np.ndarray  # (3,) m, m, rad (body axes)
    stationary_xy: np.ndarray | None  # trilaterated from the ranges taken while standing still
    heading_costs: dict[float, float]  # hypothesis (rad) -> window graph cost (refined ones)
    window_keyframes: int
    range_sigma_m: float  # robust std of the window solution's range residuals, m


def range_only_start(
    plan: RangePlan,
    path: OdometryPath,
    anchors: Mapping[int, np.ndarray],
    cfg: FactorGraphConfig,
    opts: ReplayConfig,
) -> RangeOnlyStart:
    """Start pose from the first ranges and the odometry only (never from the ground truth).

    1. The ranges of the start window (first ``init_window_m`` of travel) are scored for every
       heading hypothesis: with heading ``h`` the tag at a range's time is at
       ``s + R(h) q(t)`` (``q`` the odometry path), so the start ``s`` is a robust
       trilateration against anchors shifted by ``-R(h) q(t)``.
    2. The best ``heading_refine`` hypotheses are solved as a full pose graph over the window
       (same back-end: bias/scale states, robust kernel, batch LM) with a loose prior; the
       lowest total cost wins and its solved start pose is returned.
    The prior sigmas are the window solution's marginal sigmas (never below the config's
    prior sigmas), so the main graph trusts the start exactly as much as the window does.
    ``anchors``: beacon id -> ``(3,)`` world position, m.
    """
    t_end = path.time_at_distance(opts.init_window_m)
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
        start = se2.compose(np.array([xy[0], xy[1], heading]), plan.kf_odom[0])
        graph = range_graph(cfg, anchors, opts)
        loose = np.array([10.0 * cfg.prior_sigma_xy_m] * 2 + [np.pi / opts.heading_hypotheses])
        feed_graph(graph, plan, start, loose, last_step=last_step)
        solved = graph.smoothed()
        cost = graph.total_error(smoothed=True)
        costs[float(heading)] = cost
        if best is None or cost < best[0]:
            best = (cost, solved[0], _marginal_sigmas(graph, cfg), _robust_sigma(graph))
    assert best is not None
    return RangeOnlyStart(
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


def _stationary_fix(
    plan: RangePlan, path: OdometryPath, anchors: Mapping[int, np.ndarray], opts: ReplayConfig
) -> np.ndarray | None:
    """Trilaterate the start from per-beacon median ranges taken before moving, if possible."""
    t_move = path.time_at_distance(opts.init_stationary_m)
    sel = plan.range_t <= t_move
    ids = np.unique(plan.range_beacon[sel])
    if len(ids) < 3:
        return None
    r = np.array([np.median(plan.range_m[sel & (plan.range_beacon == j)]) for j in ids])
    return trilaterate(np.array([anchors[j] for j in ids]), r, 0.0).xy


def _score_headings(
    plan: RangePlan,
    path: OdometryPath,
    anchors: Mapping[int, np.ndarray],
    in_window: np.ndarray,
    opts: ReplayConfig,
) -> list[tuple[float, np.ndarray]]:
    """Heading hypotheses sorted by robust misfit: ``[(heading, start xy), ...]``."""
    q = path.xy_at(plan.range_t[in_window])  # tag positions in the odometry frame
    a = np.array([anchors[j] for j in plan.range_beacon[in_window]])
    r = plan.range_m[in_window]
    results = []
    count = opts.heading_hypotheses
    for heading in np.arange(count) * (2.0 * np.pi / count):
        shifted = a.copy()
        shifted[:, :2] -= rotate_xy(q, heading)
        sol = trilaterate(shifted, r, 0.0, loss_scale_m=opts.heading_score_loss_m)
        results.append((sol.rms_residual, float(heading), sol.xy))
    results.sort(key=lambda x: x[0])
    return [(h, xy) for _, h, xy in results]


def _marginal_sigmas(graph: PoseGraph, cfg: FactorGraphConfig) -> np.ndarray:
    """Marginal sigmas of keyframe 0 (body axes), floored at the config's prior sigmas."""
    cov = graph.covariance(0, frame="body")
    floor = np.array([cfg.prior_sigma_xy_m, cfg.prior_sigma_xy_m, cfg.prior_sigma_yaw_rad])
    return np.maximum(np.sqrt(np.diag(cov)), floor)
