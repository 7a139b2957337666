"""Scan-to-submap matching for 2D LIDAR logs: point-to-line ICP with a motion prior.

The front end of the laser replay (:mod:`slam_uav.slam.laser_slam`). A scan's points are
aligned to a *submap* (the last few keyframes' scans, in the odometry frame) by Gauss-Newton
on point-to-line distances (each submap point carries the normal of its local line, from the
PCA of its neighbours), robust (Huber), with a Gaussian prior that pulls the pose toward the
predicted one (the wheel odometry's, or the constant-velocity guess without it), as
Cartographer's Ceres scan matcher weighs its translation and rotation toward the pose
extrapolator. In a corridor the points fix only the across-corridor direction and the prior
fixes the rest; a point-to-point matcher slides there instead.

Why not KISS-ICP here (it remains the simulated vehicle's odometry and the log replay's
``--scan-matcher kiss``): on the first 600 s of the Intel log (180 beams, 1 deg apart) KISS-ICP
from the wheel odometry's guess drifted ~40 deg in heading (relations 1.72 m / 11.6 deg), this
matcher 0.15 m / 0.25 deg (both without loop closure; benchmarks/RESULTS.md). Point-to-point
ICP on a voxel map of a sparse 180-beam scan is weak in rotation.

Frames and units: planar poses ``(x, y, yaw)`` (m, m, rad) of the laser frame in the
odometry frame; points ``(N, 2)`` m, in the frame the docstring names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from slam_uav.slam import se2
from slam_uav.slam.loop_closure import voxel_downsample_xy

NORMAL_NEIGHBOURS = 6
"""Submap points whose line is fitted to estimate one normal (the point included)."""
MAX_LINE_CURVATURE = 0.1
"""A submap point is a line point when its neighbours' smallest PCA eigenvalue is below this
fraction of the eigenvalues' sum (0 = a perfect line, 0.5 = a blob)."""
MAX_NEIGHBOUR_SPAN_M = 0.5
"""...and its farthest neighbour is within this distance, m (no normals across gaps)."""
CONVERGED_M = 1e-5
CONVERGED_RAD = 1e-6
"""A Gauss-Newton step smaller than these (m, rad) ends a stage of the iteration."""
MIN_MATCHED_POINTS = 10
"""Fewer matched points than this: the match fails and the prior pose is returned."""


@dataclass(frozen=True)
class MatcherConfig:
    """The matcher's parameters (units in the names); the defaults serve every log.

    ``point_sigma_m`` is a point-to-line residual's standard deviation and the Huber kernel's
    width; ``prior_sigma_xy_m`` / ``prior_sigma_yaw_rad`` the prediction's per scan. The
    translation prior (0.02 m a scan) holds the scan to the wheel odometry where the walls do
    not (a corridor's axis; a person walking by once pulled ACES's match 0.27 m backwards while
    the wheels rolled 6 cm forwards); the wheels are the weak part in heading, so that prior
    stays loose. ``submap_voxel_m`` thins the submap before its normals are fitted.
    """

    max_correspondence_m: float = 0.5
    final_correspondence_m: float = 0.2
    point_sigma_m: float = 0.03
    prior_sigma_xy_m: float = 0.02
    prior_sigma_yaw_rad: float = 0.02
    max_iterations: int = 30
    coarse_iterations: int = 10
    submap_voxel_m: float = 0.05


@dataclass(frozen=True)
class MatchResult:
    """A match: the pose found (``pose``, odometry frame), the fraction of the scan's points
    matched to a line (``fitness``), the matched residuals' RMS (``rmse_m``), ``ok`` (enough
    points matched; otherwise ``pose`` is the prior) and ``weakest_points``: the smallest
    eigenvalue of the matched normals' scatter ``sum(n n^T)``, i.e. how many points' worth
    constrain the worst-constrained direction of translation (a corridor: few)."""

    pose: np.ndarray
    fitness: float
    rmse_m: float
    ok: bool
    weakest_points: float = 0.0


class LineMap:
    """Points with line normals and a KD-tree: the target of :func:`match`.

    Args:
        points_xy: ``(N, 2)`` points, m (already in the matching frame).
        voxel_m: points are voxel-averaged at this edge first (0: not).
    """

    def __init__(self, points_xy: np.ndarray, voxel_m: float = 0.0) -> None:
        pts = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if voxel_m > 0.0 and len(pts):
            pts = voxel_downsample_xy(pts, voxel_m)
        self.points = pts
        self.normals = np.zeros_like(pts)
        self.is_line = np.zeros(len(pts), dtype=bool)
        self.tree = cKDTree(pts) if len(pts) else None
        if len(pts) >= NORMAL_NEIGHBOURS:
            self.normals, self.is_line = _line_normals(pts, self.tree)

    def __len__(self) -> int:
        return len(self.points)


def _pca_lines(nb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals ``(N, 2)`` and curvatures ``(N,)`` of neighbourhoods ``(N, k, 2)`` (closed-form
    PCA of each 2x2 scatter)."""
    centred = nb - nb.mean(axis=1, keepdims=True)
    sxx = np.einsum("nk,nk->n", centred[..., 0], centred[..., 0])
    syy = np.einsum("nk,nk->n", centred[..., 1], centred[..., 1])
    sxy = np.einsum("nk,nk->n", centred[..., 0], centred[..., 1])
    theta = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # the line's direction
    half_trace, root = 0.5 * (sxx + syy), np.hypot(0.5 * (sxx - syy), sxy)
    curvature = (half_trace - root) / np.maximum(sxx + syy, 1e-12)
    return np.column_stack((-np.sin(theta), np.cos(theta))), curvature


def _line_normals(pts: np.ndarray, tree: cKDTree) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``(N, 2)`` of each point's local line and whether it is one: the PCA of
    its KD-tree neighbours."""
    dist, idx = tree.query(pts, k=NORMAL_NEIGHBOURS)
    normals, curvature = _pca_lines(pts[idx])
    is_line = (curvature < MAX_LINE_CURVATURE) & (dist[:, -1] <= MAX_NEIGHBOUR_SPAN_M)
    return normals, is_line


def _smallest_eigenvalue_2x2(m: np.ndarray) -> float:
    """The smaller eigenvalue of a symmetric 2x2 matrix (closed form)."""
    half_trace = 0.5 * (m[0, 0] + m[1, 1])
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    return float(half_trace - math.sqrt(max(half_trace**2 - det, 0.0)))


def _huber_weights(r: np.ndarray, k: float) -> np.ndarray:
    a = np.abs(r)
    return np.where(a <= k, 1.0, k / np.maximum(a, 1e-12))


def _left_update(pose: np.ndarray, step: np.ndarray) -> np.ndarray:
    """``exp(step) ∘ pose`` for a small ``step`` (rotation about the frame's origin)."""
    c, s = math.cos(step[2]), math.sin(step[2])
    x, y = pose[0], pose[1]
    return np.array([c * x - s * y + step[0], s * x + c * y + step[1], pose[2] + step[2]])


def _normal_equations(src, target: LineMap, pose, max_d, cfg):
    """One Gauss-Newton system of the point-to-line residuals at ``pose``:
    ``(H, g, matched points, residual rms m, weakest direction's points)``."""
    p = se2.transform_points(pose, src)
    dist, j = target.tree.query(p, distance_upper_bound=max_d)
    ok = np.isfinite(dist)
    ok[ok] = target.is_line[j[ok]]
    n_ok = int(ok.sum())
    if n_ok < MIN_MATCHED_POINTS:
        return None, None, n_ok, math.nan, 0.0
    nn, q, ps = target.normals[j[ok]], target.points[j[ok]], p[ok]
    r = np.einsum("ij,ij->i", nn, ps - q)
    jac = np.column_stack((nn[:, 0], nn[:, 1], nn[:, 1] * ps[:, 0] - nn[:, 0] * ps[:, 1]))
    w = _huber_weights(r, cfg.point_sigma_m) / cfg.point_sigma_m**2
    weakest = _smallest_eigenvalue_2x2(nn.T @ nn)
    rms = float(np.sqrt(np.mean(r**2)))
    return jac.T @ (jac * w[:, None]), jac.T @ (w * r), n_ok, rms, weakest


def _prior_terms(pose, prior, cfg):
    """The prior's Gauss-Newton terms at ``pose`` (world-frame error, left perturbation)."""
    e = pose - prior
    e[2] = se2.wrap_angle(e[2])
    jp = np.array([[1.0, 0.0, -pose[1]], [0.0, 1.0, pose[0]], [0.0, 0.0, 1.0]])
    info = np.diag(
        [cfg.prior_sigma_xy_m**-2, cfg.prior_sigma_xy_m**-2, cfg.prior_sigma_yaw_rad**-2]
    )
    return jp.T @ info @ jp, jp.T @ info @ e


def match(
    scan_xy: np.ndarray,
    target: LineMap,
    initial: np.ndarray,
    prior: np.ndarray | None,
    cfg: MatcherConfig,
) -> MatchResult:
    """Align ``scan_xy`` (``(N, 2)``, laser frame, m) to ``target`` (odometry frame) from
    ``initial`` (x, y, yaw); ``prior`` (the same frame, or None for none) pulls toward the
    predicted pose with ``cfg``'s sigmas. See the module docstring."""
    pose = np.asarray(initial, dtype=np.float64).copy()
    src = np.asarray(scan_xy, dtype=np.float64).reshape(-1, 2)
    fallback = pose.copy() if prior is None else np.asarray(prior, dtype=np.float64).copy()
    if target.tree is None or len(src) < MIN_MATCHED_POINTS:
        return MatchResult(fallback, 0.0, math.nan, False)
    n_ok, rms, weakest, stage_start = 0, math.nan, 0.0, 0
    max_d = cfg.max_correspondence_m
    for it in range(cfg.max_iterations):
        h, g, n_ok, rms, weakest = _normal_equations(src, target, pose, max_d, cfg)
        if h is None:
            return MatchResult(fallback, n_ok / len(src), math.nan, False)
        if prior is not None:
            hp, gp = _prior_terms(pose, np.asarray(prior, dtype=np.float64), cfg)
            h, g = h + hp, g + gp
        step = -np.linalg.solve(h + 1e-9 * np.eye(3), g)
        pose = _left_update(pose, step)
        converged = np.abs(step[:2]).max() < CONVERGED_M and abs(step[2]) < CONVERGED_RAD
        coarse = max_d > cfg.final_correspondence_m
        if coarse and (converged or it - stage_start + 1 >= cfg.coarse_iterations):
            max_d, stage_start = cfg.final_correspondence_m, it + 1  # then the fine stage
        elif converged:
            break
    pose[2] = se2.wrap_angle(pose[2])
    return MatchResult(pose, n_ok / len(src), rms, True, weakest)
