"""Loop closure: find old keyframes near the estimate and register scans against them.

This is the only module that imports open3d, and it does so lazily (:func:`import_open3d`),
so importing :mod:`slam_uav.slam` costs nothing until a registration actually runs. open3d
estimates the target's normals; the ICP itself is :mod:`slam_uav.slam.point_to_plane`
(open3d's iteration, but repeatable).

Frames and units: a keyframe scan is a levelled 2D point set in that keyframe's body frame
(x forward, y left, m). A planar pose or relative pose is ``(x_m, y_m, yaw_rad)``; a "delta"
is the pose of the *source* keyframe's body frame expressed in the *target* keyframe's body
frame (``T_target_source``), the measurement of a GTSAM ``BetweenFactorPose2(target, source)``.

Global registration fails in symmetric rooms (DESIGN.md), so there is none: candidates are
gated by the estimate (:func:`find_candidates`) and ICP starts from the estimate's relative
pose (:func:`register_scans`), whose answer must agree with it.
"""

from __future__ import annotations

import ctypes
import functools
import math
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from slam_uav.config import LoopClosureConfig
from slam_uav.slam import se2
from slam_uav.slam.point_to_plane import IcpResult, icp_point_to_plane

SCAN_VOXEL_M = 0.05
"""Default voxel edge for stored keyframe scans, m (bounds memory, keeps wall detail)."""

EXTRUDE_Z_M = (-0.2, 0.0, 0.2)
"""z layers a 2D scan is copied to so that point-to-plane ICP sees vertical wall planes, m."""

NORMAL_RADIUS_M = 0.3
"""Neighbourhood radius of the target's normal estimation, m (spans adjacent z layers)."""

NORMAL_MAX_NN = 30
"""At most this many neighbours per normal estimate."""

ICP_MAX_ITERATIONS = 50
"""Gauss-Newton iterations of one ICP run at most."""

MAX_TILT_RAD = math.radians(1.0)
"""ICP result rejected when its roll/pitch (tilt of its z axis) exceeds this, rad."""

MAX_DZ_M = 0.05
"""ICP result rejected when its z translation exceeds this, m."""

MIN_POINTS = 30
"""Fewer 2D points than this in either scan: no registration is attempted."""


ROUND_DECIMALS = 9
"""ICP results are rounded to this many decimals (m, rad, fitness): see :func:`_settled`."""


def _settled(values: np.ndarray, decimals: int) -> np.ndarray:
    """``values`` rounded to ``decimals`` places, with -0.0 made 0.0 (bit-stable)."""
    return np.round(np.asarray(values, dtype=np.float64), decimals) + 0.0


# --------------------------------------------------------------------------- open3d


@functools.cache
def import_open3d() -> ModuleType:
    """Import and return ``open3d`` after preloading ``libusb-1.0.so.0`` (once per process).

    open3d 0.20 links against libusb-1.0, which the PyPI package ``libusb-package`` ships;
    it must be loaded with ``RTLD_GLOBAL`` before ``import open3d`` (DESIGN.md).
    """
    import libusb_package

    ctypes.CDLL(libusb_package.get_library_path(), mode=ctypes.RTLD_GLOBAL)
    import open3d

    return open3d


# --------------------------------------------------------------------------- scan storage


def voxel_downsample_xy(points_xy: np.ndarray, voxel_m: float) -> np.ndarray:
    """Centroids of the occupied ``voxel_m`` squares of ``points_xy`` (N, 2), m.

    Non-finite rows are dropped. Output order is by voxel key (deterministic).
    """
    pts = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if pts.shape[0] == 0 or voxel_m <= 0.0:
        return pts
    cells = np.floor(pts / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    # one integer per cell, ordered as the (x, y) cell pairs are: np.unique on them is the
    # lexicographic unique of the pairs, several times faster than np.unique(axis=0)
    keys = cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.column_stack(
        [np.bincount(inverse, weights=pts[:, k], minlength=counts.size) for k in range(2)]
    )
    return sums / counts[:, None]


@dataclass(frozen=True, slots=True)
class KeyframeScan:
    """One keyframe's downsampled scan: ``points_xy`` (N, 2) float32, m, in its body frame."""

    index: int
    points_xy: np.ndarray


@dataclass
class ScanStore:
    """Keyframe scans by keyframe index, voxel-downsampled on insertion to bound memory.

    About 1000 points per indoor keyframe at 0.05 m voxels, 8 kB each as float32.
    """

    voxel_m: float = SCAN_VOXEL_M
    _scans: dict[int, KeyframeScan] = field(default_factory=dict, repr=False)

    def add(self, index: int, points_xy: np.ndarray) -> KeyframeScan:
        """Store keyframe ``index``'s levelled scan ``points_xy`` (N, 2 or more columns; only
        x, y are kept), m, in the keyframe's body frame; replaces an earlier one."""
        pts = np.asarray(points_xy, dtype=np.float64)
        pts = pts.reshape(pts.shape[0], -1)[:, :2]
        down = voxel_downsample_xy(pts, self.voxel_m).astype(np.float32)
        down.setflags(write=False)
        scan = KeyframeScan(index=int(index), points_xy=down)
        self._scans[int(index)] = scan
        return scan

    def get(self, index: int) -> KeyframeScan:
        """The stored scan of keyframe ``index``; ``KeyError`` when there is none."""
        return self._scans[int(index)]

    def __contains__(self, index: object) -> bool:
        return index in self._scans

    def discard(self, index: int) -> None:
        """Forget keyframe ``index``'s scan (no error when there is none)."""
        self._scans.pop(int(index), None)

    def stored(self, indices: np.ndarray) -> np.ndarray:
        """Boolean mask: which of keyframe ``indices`` have a stored scan."""
        keys = np.fromiter(self._scans, dtype=np.int64, count=len(self._scans))
        return np.isin(np.asarray(indices, dtype=np.int64), keys)

    def __len__(self) -> int:
        return len(self._scans)


# --------------------------------------------------------------------------- candidates


def position_sigma_m(cov: np.ndarray) -> float:
    """Worst-direction position standard deviation, m: sqrt of the largest eigenvalue of the
    xy block of a (3, 3) ``(x, y, yaw)`` covariance; ``inf`` when it is not finite."""
    c = np.asarray(cov, dtype=np.float64)[:2, :2]
    if not np.isfinite(c).all():
        return math.inf
    c = 0.5 * (c + c.T)
    return math.sqrt(max(float(np.linalg.eigvalsh(c)[-1]), 0.0))


def find_candidates(
    current_index: int,
    current_pose: np.ndarray,
    current_cov: np.ndarray,
    keyframe_poses: np.ndarray,
    cfg: LoopClosureConfig,
) -> list[int]:
    """Old keyframes worth registering against, nearest first.

    Args:
        current_index: index of the current keyframe.
        current_pose: its estimated world pose ``(x_m, y_m, yaw_rad)``.
        current_cov: its (3, 3) ``(x, y, yaw)`` covariance; when the position sigma
            (:func:`position_sigma_m`) exceeds ``cfg.max_position_sigma_m`` (or it is NaN)
            the estimate cannot gate a match and there are no candidates.
        keyframe_poses: (K, 3) estimated world poses, row ``i`` is keyframe ``i``.
        cfg: gates (``enabled``, ``search_radius_m``, ``min_keyframe_gap``,
            ``max_position_sigma_m``).

    Returns:
        Keyframe indices ``i <= current_index - cfg.min_keyframe_gap`` whose position lies
        within ``cfg.search_radius_m`` of the current one, sorted by distance.
    """
    if not cfg.enabled or position_sigma_m(current_cov) > cfg.max_position_sigma_m:
        return []
    poses = np.asarray(keyframe_poses, dtype=np.float64).reshape(-1, 3)
    last = min(int(current_index) - cfg.min_keyframe_gap, poses.shape[0] - 1)
    if last < 0:
        return []
    xy = np.asarray(current_pose, dtype=np.float64)[:2]
    d = np.hypot(*(poses[: last + 1, :2] - xy).T)
    near = np.flatnonzero(d <= cfg.search_radius_m)
    return near[np.argsort(d[near], kind="stable")].tolist()


# --------------------------------------------------------------------------- SE(2) <-> 4x4


def matrix_from_se2(delta: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform of the planar pose ``(x_m, y_m, yaw_rad)`` (z = 0, level)."""
    return se2.to_matrix(np.asarray(delta, dtype=np.float64).reshape(3), dim=4)


def project_se2(transform: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Project a 4x4 rigid transform onto SE(2).

    Returns:
        ``(delta, tilt_rad, dz_m)``: the planar pose ``(x_m, y_m, yaw_rad)`` (yaw of the
        rotated x axis about world z), the angle between the rotated z axis and z (roll and
        pitch together), and the z translation.
    """
    t = np.asarray(transform, dtype=np.float64).reshape(4, 4)
    r = t[:3, :3]
    yaw = math.atan2(r[1, 0], r[0, 0])
    tilt = math.acos(min(1.0, max(-1.0, r[2, 2])))
    return np.array([t[0, 3], t[1, 3], yaw]), tilt, float(t[2, 3])


# --------------------------------------------------------------------------- registration


@dataclass(frozen=True, slots=True)
class LoopClosureResult:
    """Outcome of one scan-to-scan registration.

    ``delta`` is the registered pose of the source frame in the target frame
    ``(x_m, y_m, yaw_rad)`` (the initial guess when registration could not run).
    ``fitness`` is the fraction of source points with a target point within
    ``max_correspondence_m``; ``inlier_rmse`` their RMS distance, m; ``correction_m`` how far
    ICP moved the source origin from the initial guess, m. ``reason`` is ``"ok"`` when
    accepted, otherwise why not.
    """

    accepted: bool
    delta: np.ndarray
    fitness: float
    inlier_rmse: float
    reason: str
    correction_m: float = math.nan


def _extruded(points_xy: np.ndarray) -> np.ndarray:
    """``points_xy`` (N, 2) copied to every z in :data:`EXTRUDE_Z_M`: (N * layers, 3), m."""
    xy = np.asarray(points_xy, dtype=np.float64)
    layers = [np.column_stack((xy, np.full(xy.shape[0], z))) for z in EXTRUDE_Z_M]
    return np.vstack(layers)


def _extruded_cloud(o3d: ModuleType, points_xy: np.ndarray):
    """open3d PointCloud of :func:`_extruded` ``points_xy``."""
    return o3d.geometry.PointCloud(o3d.utility.Vector3dVector(_extruded(points_xy)))


def _with_wall_normals(o3d: ModuleType, cloud):
    """Estimate ``cloud``'s normals (hybrid KD-tree search) and make them horizontal.

    The cloud is an extrusion, so every true surface normal is horizontal; zeroing the z
    components removes the noise that would otherwise let ICP drift in z (z is unobservable
    from vertical planes and stays at its initial value).
    """
    param = o3d.geometry.KDTreeSearchParamHybrid(radius=NORMAL_RADIUS_M, max_nn=NORMAL_MAX_NN)
    cloud.estimate_normals(param)
    n = np.asarray(cloud.normals)
    n[:, 2] = 0.0
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    n /= np.where(norm > 1e-9, norm, 1.0)
    cloud.normals = o3d.utility.Vector3dVector(n)
    return cloud


def _run_icp(
    o3d: ModuleType, source_xy, target_xy, init: np.ndarray, max_corr_m: float
) -> IcpResult:
    """Point-to-plane ICP of the extruded clouds from ``init`` (4x4): open3d's normals of the
    target, then :func:`~slam_uav.slam.point_to_plane.icp_point_to_plane` (open3d's iteration,
    repeatable)."""
    target = _with_wall_normals(o3d, _extruded_cloud(o3d, target_xy))
    return icp_point_to_plane(
        _extruded(source_xy),
        np.asarray(target.points),
        np.asarray(target.normals),
        max_corr_m,
        init,
        relative_fitness=1e-6,
        relative_rmse=1e-6,
        max_iterations=ICP_MAX_ITERATIONS,
    )


def _rejection(
    fitness: float,
    rmse: float,
    correction_m: float,
    tilt_rad: float,
    dz_m: float,
    cfg: LoopClosureConfig,
) -> str:
    """Why a registration is rejected, or ``""`` when every gate passes."""
    if fitness < cfg.min_fitness:
        return f"fitness {fitness:.2f} < {cfg.min_fitness:.2f}"
    if not rmse <= cfg.max_inlier_rmse_m:
        return f"inlier rmse {rmse:.3f} m > {cfg.max_inlier_rmse_m:.3f} m"
    if tilt_rad > MAX_TILT_RAD or abs(dz_m) > MAX_DZ_M:
        return f"out of plane: tilt {math.degrees(tilt_rad):.2f} deg, dz {dz_m:.3f} m"
    if correction_m > cfg.max_correction_m:
        return f"correction {correction_m:.2f} m > {cfg.max_correction_m:.2f} m"
    return ""


def register_scans(
    source_xy: np.ndarray,
    target_xy: np.ndarray,
    initial_delta: np.ndarray,
    cfg: LoopClosureConfig,
) -> LoopClosureResult:
    """Register the source keyframe's scan to the target keyframe's scan.

    Args:
        source_xy: (N, 2) source scan in the source body frame, m (e.g. the current keyframe).
        target_xy: (M, 2) target scan in the target body frame, m (e.g. the old keyframe).
        initial_delta: estimated pose of the source frame in the target frame
            ``(x_m, y_m, yaw_rad)``, from the current estimate; ICP starts here.
        cfg: ``max_correspondence_m`` and the acceptance gates ``min_fitness``,
            ``max_inlier_rmse_m``, ``max_correction_m``.

    Returns:
        A :class:`LoopClosureResult`; accepted only when the result is planar (tilt
        <= :data:`MAX_TILT_RAD`, ``|z|`` <= :data:`MAX_DZ_M`), fits well and agrees with the
        initial guess to within ``cfg.max_correction_m``.
    """
    init = np.asarray(initial_delta, dtype=np.float64).reshape(3)
    src = np.asarray(source_xy, dtype=np.float64).reshape(-1, 2)
    tgt = np.asarray(target_xy, dtype=np.float64).reshape(-1, 2)
    if min(src.shape[0], tgt.shape[0]) < MIN_POINTS:
        n = min(src.shape[0], tgt.shape[0])
        return LoopClosureResult(False, init.copy(), 0.0, math.nan, f"too few points ({n})")
    o3d = import_open3d()
    res = _run_icp(o3d, src, tgt, matrix_from_se2(init), cfg.max_correspondence_m)
    # the ICP repeats bit for bit; the rounding (once there against open3d's own ICP, whose
    # last bits varied) stays so that the results equal those of before on every input where
    # the two ICPs agree (to ~1e-12)
    transform = _settled(res.transformation, ROUND_DECIMALS)
    delta, tilt, dz = project_se2(transform)
    delta[2] = init[2] + se2.wrap_angle(delta[2] - init[2])  # continuous with the guess
    correction = float(np.hypot(*(delta[:2] - init[:2])))
    fitness = float(_settled(np.asarray(res.fitness), ROUND_DECIMALS))
    rmse_m = float(_settled(np.asarray(res.inlier_rmse_m), ROUND_DECIMALS))
    rmse = rmse_m if fitness > 0.0 else math.nan  # 0 without inliers
    why = _rejection(fitness, rmse, correction, tilt, dz, cfg)
    return LoopClosureResult(not why, delta, fitness, rmse, why or "ok", correction)
