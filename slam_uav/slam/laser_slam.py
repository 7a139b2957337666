"""2D LIDAR SLAM of a wheeled robot's log from the estimator's parts (issue 19).

Per scan: the front end registers the scan to a submap of the last keyframes
(:mod:`slam_uav.slam.scan_matcher`, point-to-line with the wheel odometry's prediction as a
prior; or KISS-ICP with it as the initial guess, ``scan_matcher="kiss"``); a scan that moved
``keyframe_distance_m`` or turned ``keyframe_angle_rad`` since the last keyframe becomes one:
a between factor in the GTSAM graph (:class:`~slam_uav.slam.factor_graph.PoseGraph`, iSAM2)
and a loop-closure attempt (:mod:`slam_uav.slam.laser_loops`). At the end the graph is
smoothed (Levenberg-Marquardt) and every scan's pose is its keyframe's optimised pose composed
with the front end's motion since that keyframe.

Frames: the laser frame's planar pose ``(x, y, yaw)`` (m, m, rad) in the map frame (the first
scan's laser frame). Scans are ``(N, 2)`` points in the laser frame, m, in beam order.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from slam_uav.config import FactorGraphConfig
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.laser_loops import LaserLoopCloser, LoopConfig
from slam_uav.slam.loop_closure import ScanStore
from slam_uav.slam.scan_matcher import LineMap, MatcherConfig, match


@dataclass(frozen=True)
class LaserSlamConfig:
    """One configuration for every log (no per-dataset values; units in the names).

    ``odom_sigma_*`` are the keyframe steps' between-factor sigmas (front end's motion):
    a base per step plus a part growing with the step's length. ``robust_kernel`` is the loop
    closures' (GTSAM's ``huber`` by default: convex, so a verified closure that meets a
    drifted estimate metres away still pulls; a redescending Cauchy kernel, the UAV graph's,
    would switch it off exactly when it is needed).
    """

    scan_matcher: str = "line"
    keyframe_distance_m: float = 0.2
    keyframe_angle_rad: float = 0.1
    submap_keyframes: int = 10
    no_odometry_prior_scale: float = 2.0
    odom_sigma_xy_m: float = 0.01
    odom_sigma_per_m: float = 0.02
    odom_sigma_yaw_rad: float = 0.003
    robust_kernel: str = "huber"
    matcher: MatcherConfig = field(default_factory=MatcherConfig)
    loops: LoopConfig = field(default_factory=LoopConfig)


@dataclass
class _ScanRecord:
    t: float
    keyframe: int
    relative: np.ndarray  # the scan's pose in its keyframe's frame (front end)


class LaserSlam:
    """Feed scans in time order with :meth:`add_scan`; :meth:`finish` smooths and returns
    every scan's pose. ``odometry`` says whether predictions come from wheel odometry."""

    def __init__(self, cfg: LaserSlamConfig, odometry: bool) -> None:
        self.cfg = cfg
        self._use_odometry = odometry
        graph_cfg = FactorGraphConfig(
            odom_sigma_xy_m=cfg.odom_sigma_xy_m,
            odom_sigma_per_m=cfg.odom_sigma_per_m,
            odom_sigma_yaw_rad=cfg.odom_sigma_yaw_rad,
            relinearize_window_keyframes=0,
            robust_kernel=cfg.robust_kernel,
        )
        self.graph = PoseGraph(graph_cfg, {})
        self.scans = ScanStore(voxel_m=cfg.loops.scan_voxel_m)
        self.loops = LaserLoopCloser(cfg.loops)
        self._records: list[_ScanRecord] = []
        self._kf_odom: list[np.ndarray] = []  # keyframe poses in the front end's frame
        self._submap: list[np.ndarray] = []  # the last keyframes' points, front-end frame
        self._target: LineMap | None = None
        self._pose = np.zeros(3)
        self._last_delta = np.zeros(3)
        self._prev_odom: np.ndarray | None = None
        self._kiss = _kiss_odometry() if cfg.scan_matcher == "kiss" else None
        self._matcher_cfg = _prior_widened(cfg) if not odometry else cfg.matcher
        self.failed_matches = 0

    @property
    def num_keyframes(self) -> int:
        return len(self._kf_odom)

    def add_scan(self, t: float, points_xy: np.ndarray, odom_xy_yaw: np.ndarray | None) -> None:
        """One scan at ``t`` (s): points ``(N, 2)`` in the laser frame (m, beam order) and the
        laser's wheel-odometry pose then (odometry frame; None without odometry)."""
        pts = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        prior = self._predict(odom_xy_yaw)
        if self._target is None:
            pose = np.zeros(3)
        elif self._kiss is not None:
            pose = self._kiss_step(pts, prior)
        else:
            pose = self._line_step(pts, prior)
        self._last_delta = se2.between(self._pose, pose)
        self._pose = pose
        if self._is_keyframe(pose):
            self._add_keyframe(t, pose, pts)
        kf = len(self._kf_odom) - 1
        self._records.append(_ScanRecord(float(t), kf, se2.between(self._kf_odom[kf], pose)))

    def _predict(self, odom: np.ndarray | None) -> np.ndarray:
        """The pose this scan is predicted at: wheel odometry's motion, else constant velocity."""
        if odom is None or self._prev_odom is None:
            if odom is not None:
                self._prev_odom = np.asarray(odom, dtype=np.float64)
            return se2.compose(self._pose, self._last_delta)
        odom = np.asarray(odom, dtype=np.float64)
        step = se2.between(self._prev_odom, odom)
        self._prev_odom = odom
        return se2.compose(self._pose, step)

    def _line_step(self, pts: np.ndarray, prior: np.ndarray) -> np.ndarray:
        res = match(pts, self._target, prior, prior, self._matcher_cfg)
        if not res.ok:
            self.failed_matches += 1
        return res.pose

    def _kiss_step(self, pts: np.ndarray, prior: np.ndarray) -> np.ndarray:
        delta = se2.between(self._pose, prior)
        pts3 = np.column_stack((pts, np.zeros(len(pts))))
        before = self._kiss.pose
        after = self._kiss.register(pts3, delta if self._use_odometry else None)
        return se2.compose(self._pose, se2.between(before, after))

    def _is_keyframe(self, pose: np.ndarray) -> bool:
        if not self._kf_odom:
            return True
        rel = se2.between(self._kf_odom[-1], pose)
        return bool(
            np.hypot(rel[0], rel[1]) >= self.cfg.keyframe_distance_m
            or abs(rel[2]) >= self.cfg.keyframe_angle_rad
        )

    def _add_keyframe(self, t: float, pose: np.ndarray, pts: np.ndarray) -> None:
        k = len(self._kf_odom)
        if k == 0:
            self.graph.add_first_pose(t, np.zeros(3))
        else:
            step = se2.between(self._kf_odom[-1], pose)
            self.graph.add_keyframe(k, t, step)
            self.loops.add_step(k, step)
        self.graph.update()
        self._kf_odom.append(pose.copy())
        self.scans.add(k, pts)
        self._add_to_submap(pose, pts)
        self.loops.try_close(k, self.graph, self.scans)

    def _add_to_submap(self, pose: np.ndarray, pts: np.ndarray) -> None:
        """Keep the last ``submap_keyframes`` scans (front-end frame) as the match target."""
        part = se2.transform_points(pose, pts)
        self._submap = [*self._submap, part][-self.cfg.submap_keyframes :]
        self._target = LineMap(np.vstack(self._submap), self.cfg.matcher.submap_voxel_m)

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        """Smooth the graph; every scan's ``(t (N,), pose (N, 3))`` in the map frame."""
        kf_poses = self.graph.smoothed() if self._kf_odom else np.zeros((0, 3))
        self.keyframe_poses = kf_poses
        t = np.array([r.t for r in self._records])
        poses = np.array([se2.compose(kf_poses[r.keyframe], r.relative) for r in self._records])
        return t, poses.reshape(-1, 3)

    def front_end_track(self) -> tuple[np.ndarray, np.ndarray]:
        """Every scan's front-end pose (no graph): ``(t (N,), pose (N, 3))``."""
        t = np.array([r.t for r in self._records])
        poses = [se2.compose(self._kf_odom[r.keyframe], r.relative) for r in self._records]
        return t, np.array(poses).reshape(-1, 3)


def _prior_widened(cfg: LaserSlamConfig) -> MatcherConfig:
    """The matcher's config with its prior sigmas scaled by ``no_odometry_prior_scale``: a
    constant-velocity guess is worth less than wheel odometry."""
    k, m = cfg.no_odometry_prior_scale, cfg.matcher
    return replace(
        m, prior_sigma_xy_m=m.prior_sigma_xy_m * k, prior_sigma_yaw_rad=m.prior_sigma_yaw_rad * k
    )


def _kiss_odometry():
    """KISS-ICP odometry for 2D logs: the simulated vehicle's settings, 0.1 m voxels."""
    from slam_uav.config import OdometryConfig
    from slam_uav.slam.odometry import ScanOdometry

    return ScanOdometry(OdometryConfig(voxel_size_m=0.1, max_range_m=30.0, min_range_m=0.1))
