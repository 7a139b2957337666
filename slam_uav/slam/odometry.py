"""2D scan odometry with KISS-ICP on levelled scans, and keyframe selection.

This is the only module that imports ``kiss_icp`` (DESIGN.md). KISS-ICP 1.3.0 tracks N x 3
clouds; a levelled 2D scan (z = 0, see :func:`slam_uav.slam.scan_filter.level_scan`) keeps
z, roll and pitch at 0, so its pose is planar up to rounding and is reported as
``(x, y, yaw)``.

Frames. The odometry pose is that of the *level sensor frame* (origin at the LIDAR, z up,
x along the sensor's heading) in the *odometry frame* (the level sensor frame of the first
registered scan). To get the body, compose with the fixed mount: the LIDAR's axes are the body
axes and its origin sits at ``m`` (3,) in the body frame (here ``(0, 0, -0.095)``: under the
body centre). The body's level frame is then at ``-R_level @ m`` from the sensor's, so, with
``R_level`` from the attitude filter::

    o = -(R_level @ m)[:2]                      # body origin in the level sensor frame, m
    T_odom_body = se2.compose(T_odom_sensor, (o[0], o[1], 0.0))

For a purely vertical offset ``o`` is only ``|m_z| sin(tilt)`` (≈ 8 mm at 5°), so a 2D caller
may use ``o = -m[:2]`` (zero here) and treat the sensor track as the body track. Relative
motions (keyframe steps) are frame-invariant only up to that tilt term.

Why not plain ``KissICP.register_frame``. KISS-ICP is point-to-point ICP. A 2D scanner's beams
hit a wall at the same places *in the sensor frame* scan after scan, so when the vehicle moves
along a wall (a corridor) the new scan's wall points land on "twins" from the previous scans in
the map and pull the estimate back towards no motion; at 40 Hz and 1 m/s the motion per scan
(2.5 cm) is below the map's point spacing (5 cm). On the path of ``tests/slam/test_odometry.py``
(11.2 m from rest through map1's corridor, levelled, 3 noise seeds) plain KISS ended 24-38 cm
off (2.2-3.4 %); with two changes it ends 4-8 cm off (0.4-0.7 %; 0.1-0.25 % with
``max_points_per_voxel = 10``): (1) the map is fed the scan *polyline*, resampled every
``voxel / 5`` across gaps of up to 3 voxels, so walls in the map are continuous and give no
pull along themselves; (2) the registered points exclude returns whose beam neighbour is
further than 1.5 voxels (grazing hits, edges), whose sparse sampling is where twins survive.
Points must therefore come in beam order (as ``level_scan`` returns them). Everything else
is KISS-ICP's own machinery (its voxel subsampling, adaptive threshold, registration,
voxel-hash map and constant-velocity prediction), driven step for step as
``KissICP.register_frame`` drives it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from kiss_icp.config import KISSConfig, load_config
from kiss_icp.kiss_icp import KissICP

from slam_uav.config import KeyframeConfig, OdometryConfig
from slam_uav.slam import se2
from slam_uav.slam.scan_filter import densify_polyline, neighbour_spacing

MIN_POINTS = 60
"""A levelled scan with fewer points than this is degenerate and is not registered."""
MAX_PREDICTED_SCANS = 8
"""Consecutive degenerate scans bridged with the constant-velocity prediction (0.2 s at 40 Hz);
after that the pose is held (a prediction that long is worth less than no motion)."""
ADAPTIVE_MIN_MOTION_M = 0.1
"""KISS-ICP's adaptive threshold only learns from model deviations above this, m (KISS's own
default ``min_motion_th``); until then it uses ``INITIAL_THRESHOLD_M``."""
INITIAL_THRESHOLD_M = 2.0
"""KISS-ICP's initial correspondence sigma, m (its default)."""
REGISTRATION_THREADS = 1
"""KISS-ICP's TBB threads: a ~1000-point 2D scan gains nothing from more (0 = all cores)."""
SOURCE_MAX_SPACING_VOXELS = 1.5
"""Registered points must have a beam neighbour within this many voxels (drops grazing hits)."""
MAP_STEP_VOXELS = 0.2
"""The map is fed the scan polyline resampled every this many voxels..."""
MAP_MAX_GAP_VOXELS = 3.0
"""...across polyline segments no longer than this many voxels (openings are not bridged)."""


def kiss_config(cfg: OdometryConfig) -> KISSConfig:
    """The KISS-ICP 1.3.0 config for ``cfg`` (``load_config(None)``, then fields set)."""
    kc = load_config(None)
    kc.data.max_range = float(cfg.max_range_m)
    kc.data.min_range = float(cfg.min_range_m)
    kc.data.deskew = False
    kc.mapping.voxel_size = float(cfg.voxel_size_m)
    kc.mapping.max_points_per_voxel = int(cfg.max_points_per_voxel)
    kc.adaptive_threshold.initial_threshold = INITIAL_THRESHOLD_M
    kc.adaptive_threshold.min_motion_th = ADAPTIVE_MIN_MOTION_M
    kc.registration.max_num_threads = REGISTRATION_THREADS
    return kc


def _planar(transform: np.ndarray) -> np.ndarray:
    """The 4x4 of an SE(3) transform's planar part (z, roll, pitch dropped)."""
    return se2.to_matrix(se2.from_matrix(transform), dim=4)


class ScanOdometry:
    """KISS-ICP scan-to-map odometry on levelled 2D scans.

    Call :meth:`register` once per scan, in time order. Attributes after each call:
    ``num_points_last`` (input points), ``num_source_last`` (points registered after KISS's
    voxel subsampling), ``degenerate_last`` (the scan had fewer than :data:`MIN_POINTS`
    points and was not registered), ``duration_s_last`` (wall time of the call, s);
    ``num_scans`` / ``num_degenerate`` count calls.

    Args:
        cfg: voxel size, ranges and map density.
    """

    def __init__(self, cfg: OdometryConfig) -> None:
        self.cfg = cfg
        self.kiss_config = kiss_config(cfg)
        self.reset()

    def reset(self) -> None:
        """Forget the map and the pose; the next scan defines the odometry frame again."""
        self._kiss = KissICP(self.kiss_config)
        self._pose = np.zeros(3)
        self._initialised = False
        self._predicted = 0
        self.num_points_last = 0
        self.num_source_last = 0
        self.degenerate_last = False
        self.duration_s_last = 0.0
        self.num_scans = 0
        self.num_degenerate = 0
        self._durations: list[float] = []

    @property
    def pose(self) -> np.ndarray:
        """Latest ``(x, y, yaw)`` of the level sensor frame in the odometry frame (a copy)."""
        return self._pose.copy()

    def register(
        self, points_level: np.ndarray, predicted_delta: np.ndarray | None = None
    ) -> np.ndarray:
        """Register one levelled scan ``(N, 3)`` (level sensor frame, z = 0, m), its points
        in beam order (as :func:`~slam_uav.slam.scan_filter.level_scan` returns them).

        ``predicted_delta`` (x, y, yaw; m, rad), if given, is the motion of the level sensor
        frame since the previous scan as another source predicts it (the IMU-driven motion
        filter), in that previous frame: ICP starts from it instead of KISS-ICP's constant-
        velocity guess. In a corridor ICP is weak along the walls, and a wrong constant-
        velocity guess there is what it may converge to.

        Returns the new pose ``(x, y, yaw)`` (m, m, rad) of the level sensor frame in the
        odometry frame. A degenerate scan (too few points) is not registered: the pose follows
        the constant-velocity prediction for up to :data:`MAX_PREDICTED_SCANS` scans in a row,
        then holds; ``degenerate_last`` says so.
        """
        start = time.perf_counter()
        pts = np.ascontiguousarray(points_level, dtype=np.float64).reshape(-1, 3)
        self.num_scans += 1
        self.num_points_last = len(pts)
        self.degenerate_last = len(pts) < MIN_POINTS
        if self.degenerate_last:
            self.num_degenerate += 1
            self.num_source_last = 0
            self._coast()
        else:
            self._predicted = 0
            self._register(pts, predicted_delta)
            self._initialised = True
        self._pose = se2.from_matrix(self._kiss.last_pose)
        self.duration_s_last = time.perf_counter() - start
        self._durations.append(self.duration_s_last)
        return self._pose.copy()

    def _register(self, pts: np.ndarray, predicted_delta: np.ndarray | None = None) -> None:
        """One KISS-ICP step (as ``KissICP.register_frame``, see the module docstring)."""
        kiss, voxel = self._kiss, self.cfg.voxel_size_m
        selected = pts[neighbour_spacing(pts) <= SOURCE_MAX_SPACING_VOXELS * voxel]
        if len(selected) < MIN_POINTS:
            selected = pts
        source, _ = kiss.voxelize(selected)
        sigma = kiss.adaptive_threshold.get_threshold()
        delta = kiss.last_delta if predicted_delta is None else se2.to_matrix(predicted_delta, 4)
        guess = kiss.last_pose @ delta
        new_pose = kiss.registration.align_points_to_map(
            points=source,
            voxel_map=kiss.local_map,
            initial_guess=guess,
            max_correspondance_distance=3.0 * sigma,
            kernel=sigma,
        )
        new_pose = _planar(new_pose)
        kiss.adaptive_threshold.update_model_deviation(np.linalg.inv(guess) @ new_pose)
        dense = densify_polyline(pts, MAP_STEP_VOXELS * voxel, MAP_MAX_GAP_VOXELS * voxel)
        kiss.local_map.update(dense, new_pose)
        kiss.last_delta = np.linalg.inv(kiss.last_pose) @ new_pose
        kiss.last_pose = new_pose
        self.num_source_last = len(source)

    def _coast(self) -> None:
        """Advance KISS's pose by its last delta (constant velocity) or hold it."""
        kiss = self._kiss
        if not self._initialised:
            return
        self._predicted += 1
        if self._predicted > MAX_PREDICTED_SCANS:
            kiss.last_delta = np.eye(4)
        kiss.last_pose = _planar(kiss.last_pose @ kiss.last_delta)

    def map_points_xy(self) -> np.ndarray:
        """The local map KISS-ICP registers against: (M, 2) points, odometry frame, m."""
        return np.asarray(self._kiss.local_map.point_cloud()).reshape(-1, 3)[:, :2].copy()

    def durations_s(self) -> np.ndarray:
        """Wall time of every :meth:`register` call so far, s."""
        return np.array(self._durations)

    def timing_ms(self) -> dict[str, float]:
        """``{"median": ms, "p95": ms, "max": ms}`` of the per-scan cost (NaN before a scan)."""
        d = self.durations_s() * 1e3
        if d.size == 0:
            return {"median": math.nan, "p95": math.nan, "max": math.nan}
        return {
            "median": float(np.median(d)),
            "p95": float(np.percentile(d, 95)),
            "max": float(d.max()),
        }


_THRESHOLD_EPS = 1e-9
"""Thresholds are met within rounding (m, rad, s): 30 steps of 1 cm make 0.3 m."""


@dataclass(frozen=True, slots=True)
class Keyframe:
    """A keyframe decision.

    ``pose`` is the odometry pose ``(x, y, yaw)`` at time ``t`` (s); ``relative`` is the motion
    ``(dx, dy, dyaw)`` from the previous keyframe, expressed in the previous keyframe's frame
    (``inv(T_prev) ∘ T_now``), ``None`` for the first keyframe. ``reason`` is ``"first"``,
    ``"distance"``, ``"angle"`` or ``"interval"``.
    """

    index: int
    t: float
    pose: np.ndarray
    relative: np.ndarray | None
    reason: str


class KeyframeSelector:
    """Makes a keyframe when the odometry has moved ``>= distance_m``, turned ``>= angle_deg``
    or ``>= max_interval_s`` has passed since the last keyframe (the first pose is one).

    Args:
        cfg: the thresholds.
    """

    def __init__(self, cfg: KeyframeConfig) -> None:
        self.cfg = cfg
        self._angle_rad = math.radians(cfg.angle_deg)
        self.last: Keyframe | None = None

    @property
    def count(self) -> int:
        """Keyframes made so far."""
        return 0 if self.last is None else self.last.index + 1

    def update(self, t: float, pose: np.ndarray) -> Keyframe | None:
        """Offer the odometry pose ``(x, y, yaw)`` at time ``t`` (s); a :class:`Keyframe` or
        ``None``."""
        pose = np.array(pose, dtype=float).reshape(3)
        last = self.last
        if last is None:
            self.last = Keyframe(0, float(t), pose, None, "first")
            return self.last
        rel = se2.between(last.pose, pose)
        reason = self._reason(rel, float(t) - last.t)
        if reason is None:
            return None
        self.last = Keyframe(last.index + 1, float(t), pose, rel, reason)
        return self.last

    @classmethod
    def select_indices(cls, cfg: KeyframeConfig, t: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Keyframes of a whole recorded path: indices into ``t`` ``(N,)`` (s) and ``poses``
        ``(N, 3)`` (odometry frame, m, m, rad), offered in order to a fresh selector (the
        rule of :meth:`update`; index 0 is always one)."""
        selector = cls(cfg)
        chosen = [i for i in range(len(t)) if selector.update(t[i], poses[i]) is not None]
        return np.array(chosen, dtype=int)

    def _reason(self, rel: np.ndarray, dt_s: float) -> str | None:
        if math.hypot(rel[0], rel[1]) >= self.cfg.distance_m - _THRESHOLD_EPS:
            return "distance"
        if abs(rel[2]) >= self._angle_rad - _THRESHOLD_EPS:
            return "angle"
        if dt_s >= self.cfg.max_interval_s - _THRESHOLD_EPS:
            return "interval"
        return None
