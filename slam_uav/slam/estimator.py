"""The live estimator: sensor messages in, pose estimate and occupancy grid out.

Pipeline per message (times are sim seconds, frames REP-103, poses ``(x, y, yaw)``):

* IMU -> :class:`AttitudeFilter` (roll/pitch used to level scans and to place the tag's height).
* Sonar -> height of the body centre above the floor: ``range * R22 - (R @ sonar_offset)_z``.
* LIDAR -> levelled, floor/ceiling-filtered points -> KISS-ICP odometry (every scan) ->
  keyframes (distance/angle/interval) -> a Pose2 node with an odometry between factor.
* UWB -> buffered; when the keyframe after a range exists, the range is attached to the
  keyframe nearest in time, with a lever arm = the tag offset plus the odometry motion between
  that keyframe and the range's time (so a range taken between keyframes is modelled where it
  was taken).
* Before the graph exists the estimator flies on odometry and buffers ranges; once it has moved
  ``INIT_DISTANCE_M`` the world-from-odometry transform is solved from the buffered ranges
  (:mod:`slam_uav.slam.initializer`), never from ground truth.
* The *map frame* is what planning and control work in: the odometry frame until the
  alignment is solved, the world frame after (``map_frame_version`` goes 0 -> 1 and
  ``map_from_previous_frame`` says how to carry points across). The grid is mapped in the map
  frame all along and rebuilt in the world frame at the switch, so a planner can explore from
  take-off on.
* IMU + odometry -> :class:`PlanarMotionFilter`: the horizontal position and velocity the
  flight controller needs (:meth:`Estimator.flight_estimate`).
* Scans may arrive late (stamped with the time they were taken, after IMU samples of later
  times: the scanner's latency). Each IMU sample leaves a snapshot (levelling rotation, yaw,
  height, the motion filter's state); a scan is levelled with the snapshot of its own time,
  the motion filter goes back to that snapshot, takes the odometry position and replays the
  IMU samples since; a UWB epoch newer than the odometry waits for the scan of its time. With
  no latency this is exactly the on-time processing.
* After each keyframe: iSAM2 update, a rate-limited loop-closure attempt (open3d ICP against old
  keyframes near the estimate), the grid rebuilt if the correction moved past keyframes.

The estimator never reads the ``los`` flag of a range (that is the simulator's secret).
"""

from __future__ import annotations

import bisect
import itertools
import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from slam_uav.config import Config
from slam_uav.slam import se2
from slam_uav.slam.attitude import AttitudeFilter
from slam_uav.slam.factor_graph import PoseGraph, range_model
from slam_uav.slam.initializer import align_odometry_to_anchors
from slam_uav.slam.loop_closure import ScanStore, find_candidates, register_scans
from slam_uav.slam.mapping import MapBuilder
from slam_uav.slam.motion_filter import PlanarMotionFilter, rotate_xy
from slam_uav.slam.nlos import bearing_sigma, blocked_by_grid, blocked_by_scan
from slam_uav.slam.odometry import KeyframeSelector, ScanOdometry
from slam_uav.slam.scan_filter import level_scan
from slam_uav.slam.trilateration import trilaterate
from slam_uav.types import Altitude, ImuSample, LidarScan, Pose2, PoseEstimate, UwbEpoch

INIT_DISTANCE_M = 2.0
"""Odometry path length flown before the world alignment is solved."""
INIT_MIN_RANGES = 30
INIT_RETRY_M = 0.5
INIT_MAX_RANGES = 800
"""At most about this many buffered ranges enter one alignment attempt."""
"""Path flown between two alignment attempts."""
INIT_MAX_YAW_SIGMA_RAD = 0.005
"""The alignment is accepted once its heading sigma is below this (a turn or a longer path),"""
INIT_MAX_DISTANCE_M = 8.0
"""or, failing that, after this much odometry path."""
FINAL_MAX_YAW_SIGMA_RAD = math.radians(1.0)
"""A run that ends before the in-flight alignment is aligned at the end only if the ranges
pin its heading this well (1 deg: 17 cm at 10 m); otherwise its map stays in the odometry
frame and says so, rather than sitting in the world at a guessed heading. Measured: 3 m of
path in the small world gives 0.67-0.68 deg (true errors 0.3-1.1 deg); 0.3-0.5 m after
take-off in an open room 18-40 deg (true error 11 deg, the map visibly rotated)."""
COVARIANCE_EVERY = 5
"""Keyframes between marginal covariance refreshes (for the range gate and the planner)."""


@dataclass(frozen=True)
class FlightEstimate:
    """What the flight controller needs now, map frame."""

    xy_m: np.ndarray  # body position (x, y), m
    yaw_rad: float  # heading, gyro-propagated since the last scan
    velocity_mps: np.ndarray  # horizontal velocity (vx, vy), m/s


@dataclass(frozen=True)
class KeyframeTrajectory:
    """Every keyframe in the map frame: the graph's estimates once aligned, the odometry
    poses before (:attr:`Estimator.map_frame` says which)."""

    indices: np.ndarray  # (K,) int keyframe indices
    times_s: np.ndarray  # (K,) sim time the keyframe's scan was taken, s
    poses: np.ndarray  # (K, 3) body pose (x m, y m, yaw rad)
    heights_m: np.ndarray  # (K,) sonar height of the body centre, m (0 where unknown)

    def __len__(self) -> int:
        return len(self.indices)


@dataclass(frozen=True)
class RangeStats:
    """How the UWB ranges fared so far."""

    innovations_m: tuple[float, ...]  # accepted ranges' innovations, oldest first, m
    rejected_nlos: int  # ranges dropped as not in line of sight
    rejected_gate: int  # ranges dropped by the innovation gate


@dataclass
class _PendingRange:
    t: float
    anchor_id: int
    range_m: float
    tag_height_m: float
    scan: LidarScan | None  # the latest scan when the range came (for the NLOS check)
    odom: np.ndarray | None  # body pose in the odometry frame at the range's time


@dataclass(slots=True)
class _ImuSnapshot:
    """The estimator's state as of an IMU sample (until the next one), for late scans."""

    t: float
    rotation_level: np.ndarray  # level frame from body, from the attitude filter
    yaw: float  # attitude filter yaw, rad
    height_m: float  # body centre above the floor (updated by a sonar reading of that time)
    level_xy: np.ndarray  # levelled specific force, x-y, m/s^2 (what the motion filter took)
    dt: float  # s since the previous sample
    motion: tuple  # PlanarMotionFilter.state() after this sample's prediction


@dataclass
class EstimatorLog:
    """What the estimator did, for evaluation and the recording (no ground truth in here)."""

    odom_t: list[float] = field(default_factory=list)
    odom_pose: list[np.ndarray] = field(default_factory=list)  # body pose in the odometry frame
    trilat_t: list[float] = field(default_factory=list)
    trilat_xy: list[np.ndarray] = field(default_factory=list)  # tag position, world frame
    online_t: list[float] = field(default_factory=list)
    online_pose: list[np.ndarray] = field(default_factory=list)  # keyframe right after its update
    scan_ms: list[float] = field(default_factory=list)
    loop_closures_accepted: int = 0
    loop_closures_rejected: int = 0
    loop_edges: list[tuple[int, int]] = field(default_factory=list)


class Estimator:
    """Fuses KISS-ICP odometry and UWB ranges in GTSAM iSAM2; keeps the occupancy grid."""

    def __init__(
        self,
        cfg: Config,
        anchors: dict[int, np.ndarray],
        lidar_offset_body_m: np.ndarray,
        sonar_offset_body_m: np.ndarray,
        tag_offset_body_m: np.ndarray,
        use_uwb: bool = True,
        use_loop_closure: bool | None = None,
    ) -> None:
        self.cfg = cfg
        s = cfg.slam
        self.anchors = {int(k): np.asarray(v, dtype=float) for k, v in anchors.items()}
        self._lidar_off = np.asarray(lidar_offset_body_m, dtype=float)
        self._sonar_off = np.asarray(sonar_offset_body_m, dtype=float)
        self._tag_off = np.asarray(tag_offset_body_m, dtype=float)
        self._mount = np.array([self._lidar_off[0], self._lidar_off[1], 0.0])  # body->sensor
        self.use_uwb = use_uwb
        self.use_loop_closure = (
            s.loop_closure.enabled if use_loop_closure is None else use_loop_closure
        )
        self.attitude = AttitudeFilter(gravity_mps2=cfg.physics.gravity_mps2)
        self.odometry = ScanOdometry(s.odometry)
        self.keyframes = KeyframeSelector(s.keyframes)
        window = s.graph.relinearize_window_keyframes
        self.graph = PoseGraph(s.graph, self.anchors, relinearize_window=window or None)
        self.mapper = MapBuilder(cfg.grid)
        self.scans = ScanStore()
        self.log = EstimatorLog()
        self.height_m = math.nan  # body centre above the floor, from the sonar
        self.odom_to_world: np.ndarray | None = None  # (3,) once initialised
        self._kf_odom: dict[int, np.ndarray] = {}  # keyframe index -> body pose, odometry frame
        self._kf_t: dict[int, float] = {}
        self._kf_height: dict[int, float] = {}
        self._pending: list[_PendingRange] = []
        self._init_ranges: list[tuple[float, np.ndarray, int, float, float]] = []
        self._path_m = 0.0
        self._last_odom: np.ndarray | None = None
        self._last_lc_t = -math.inf
        self._scan_count = 0
        self._latest_t = 0.0
        self._cov_cache: tuple[int, np.ndarray] = (-1, np.full((3, 3), np.nan))
        self._init_sigma_m = 0.3
        self.ranges_gated = 0
        self.init_yaw_sigma_rad = math.nan
        self._next_init_try_m = INIT_DISTANCE_M
        self.ranges_nlos = 0
        #: measured minus predicted range of every range that passed the NLOS check, m
        self.innovations_m: list[float] = []
        self._last_scan: LidarScan | None = None
        self.motion = PlanarMotionFilter()
        self._last_imu_t: float | None = None
        self._att_yaw_at_scan = 0.0
        self._motion_xy_at_scan = np.zeros(2)
        self._snapshots: deque[_ImuSnapshot] = deque()  # IMU samples since the last scan's
        self._uwb_waiting: list[tuple[UwbEpoch, float]] = []  # (epoch, tag height) > odometry
        self.map_frame_version = 0
        #: pose (x, y, yaw) of the previous map frame in the current one (identity at first)
        self.map_from_previous_frame = np.zeros(3)

    # ------------------------------------------------------------------ message handlers

    def on_imu(self, imu: ImuSample) -> None:
        self.attitude.update(imu)
        dt = 0.0 if self._last_imu_t is None else imu.t - self._last_imu_t
        self._last_imu_t = imu.t
        rot = self.attitude.rotation_level()
        yaw = self.attitude.yaw()
        level_xy = (rot @ np.asarray(imu.specific_force_mps2))[:2]
        if self._last_odom is not None:
            self.motion.predict(self._accel_odom(yaw, level_xy), dt)
        self._snapshots.append(
            _ImuSnapshot(imu.t, rot, yaw, self.height_m, level_xy, dt, self.motion.state())
        )

    def _accel_odom(self, yaw: float, level_xy: np.ndarray) -> np.ndarray:
        """A levelled specific force (x-y) turned into the odometry frame, with the heading
        the last scan's odometry gave plus the gyro's turn since that scan was taken."""
        assert self._last_odom is not None
        return rotate_xy(self._last_odom[2] + (yaw - self._att_yaw_at_scan), level_xy)

    def on_altitude(self, msg: Altitude) -> None:
        if not math.isfinite(msg.range_m):
            return
        rot = self.attitude.rotation_level()
        if rot[2, 2] < 0.5:
            return
        self.height_m = msg.range_m * rot[2, 2] - float(rot[2] @ self._sonar_off)
        if self._snapshots and self._snapshots[-1].t <= msg.t:
            self._snapshots[-1].height_m = self.height_m

    def on_uwb(self, epoch: UwbEpoch) -> None:
        if not self.use_uwb or not epoch.ranges or not math.isfinite(self.height_m):
            return
        tag_z = self.height_m + float(self.attitude.rotation_level()[2] @ self._tag_off)
        if self.log.odom_t and epoch.t > self.log.odom_t[-1]:
            self._uwb_waiting.append((epoch, tag_z))  # for the scan of its time
            return
        self._take_uwb(epoch, tag_z)

    def _take_uwb(self, epoch: UwbEpoch, tag_z: float) -> None:
        odom = self._odom_at(epoch.t) if self.log.odom_t else None
        for r in epoch.ranges:
            if r.anchor_id in self.anchors:
                self._pending.append(
                    _PendingRange(epoch.t, r.anchor_id, r.range_m, tag_z, self._last_scan, odom)
                )
        if len(epoch.ranges) >= 3:
            ids = [r.anchor_id for r in epoch.ranges if r.anchor_id in self.anchors]
            if len(ids) >= 3:
                pos = np.array([self.anchors[i] for i in ids])
                rng = np.array([r.range_m for r in epoch.ranges if r.anchor_id in self.anchors])
                # the previous fix seeds the next one (one Gauss-Newton run instead of the
                # multi-start search); a stale or missing one falls back to the search
                last = self.log.trilat_xy[-1] if self.log.trilat_t else None
                fresh = last is not None and epoch.t - self.log.trilat_t[-1] < 0.5
                xy, _, _ = trilaterate(pos, rng, tag_z, initial_xy=last if fresh else None)
                self.log.trilat_t.append(epoch.t)
                self.log.trilat_xy.append(xy)

    def _snapshot_at(self, t: float) -> _ImuSnapshot | None:
        """The newest IMU snapshot at or before ``t`` (None: no IMU sample yet, or none that
        old any more); older snapshots are dropped (scans arrive in time order)."""
        snaps = self._snapshots
        while len(snaps) > 1 and snaps[1].t <= t:
            snaps.popleft()
        if snaps and snaps[0].t <= t:
            return snaps[0]
        return None

    def on_scan(self, scan: LidarScan) -> None:
        t0 = time.perf_counter()
        self._latest_t = scan.t
        self._last_scan = scan
        snap = self._snapshot_at(scan.t)
        if snap is None:  # no IMU: the state now is all there is
            rot, height, yaw = self.attitude.rotation_level(), self.height_m, self.attitude.yaw()
            motion_xy = self.motion.position_m
        else:
            rot, height, yaw = snap.rotation_level, snap.height_m, snap.yaw
            motion_xy = snap.motion[0][:, 0].copy()
        lidar_h = height + float(rot[2] @ self._lidar_off) if math.isfinite(height) else None
        pts = level_scan(scan, rot, lidar_h, self.cfg.slam.odometry)
        sensor_pose = self.odometry.register(pts, self._predicted_sensor_delta(motion_xy, yaw))
        body = se2.compose(sensor_pose, se2.inverse(self._mount))
        self.log.odom_t.append(scan.t)
        self.log.odom_pose.append(body)
        if self._last_odom is not None:
            self._path_m += float(np.hypot(*(body[:2] - self._last_odom[:2])))
        self._last_odom = body
        self._att_yaw_at_scan = yaw
        self._correct_motion(snap, body[:2])
        points_body = se2.transform_points(self._mount, pts[:, :2]) if len(pts) else pts[:, :2]

        kf = self.keyframes.update(scan.t, body)
        if kf is not None:
            self._kf_odom[kf.index] = body
            self._kf_t[kf.index] = scan.t
            self._kf_height[kf.index] = height
            self.scans.add(kf.index, points_body)
            self._on_keyframe(kf.index, kf.relative)
        self._scan_count += 1
        every = max(1, self.cfg.slam.grid_every_n_scans)
        if kf is not None or self._scan_count % every == 0:
            pose = self.current_pose()  # map frame: the odometry frame until initialised
            self.mapper.integrate(pose, points_body)
            if kf is not None:
                self.mapper.note_keyframe(kf.index, pose)
        self.log.scan_ms.append((time.perf_counter() - t0) * 1e3)
        while self._uwb_waiting and self._uwb_waiting[0][0].t <= scan.t:
            self._take_uwb(*self._uwb_waiting.pop(0))

    def _correct_motion(self, snap: _ImuSnapshot | None, odom_xy: np.ndarray) -> None:
        """Correct the motion filter with the odometry position of a scan taken at ``snap``'s
        time: back to that state, update, replay the IMU samples since (refreshing their
        snapshots, which a later scan may go back to)."""
        if snap is not None:
            self.motion.restore(snap.motion)
        self.motion.update(odom_xy)
        self._motion_xy_at_scan = self.motion.position_m
        if snap is None:
            return
        snap.motion = self.motion.state()
        for later in itertools.islice(self._snapshots, 1, None):
            self.motion.predict(self._accel_odom(later.yaw, later.level_xy), later.dt)
            later.motion = self.motion.state()

    def _predicted_sensor_delta(self, motion_xy: np.ndarray, yaw: float) -> np.ndarray | None:
        """The level sensor frame's motion since the last scan as the IMU-driven motion filter
        (its position ``motion_xy`` and the gyro's ``yaw`` at the new scan's time) predicts it
        (previous sensor frame), or None before there is one."""
        if self._last_odom is None or not self.motion.initialised:
            return None
        moved = motion_xy - self._motion_xy_at_scan
        predicted_body = np.array(
            [
                self._last_odom[0] + moved[0],
                self._last_odom[1] + moved[1],
                self._last_odom[2] + (yaw - self._att_yaw_at_scan),
            ]
        )
        before = se2.compose(self._last_odom, self._mount)
        after = se2.compose(predicted_body, self._mount)
        return se2.between(before, after)

    # ------------------------------------------------------------------ keyframes and graph

    @property
    def initialised(self) -> bool:
        return self.odom_to_world is not None

    @property
    def map_frame_settled(self) -> bool:
        """The map frame will not change any more: aligned with the world, or never to be
        (no UWB, no anchors, or ``INIT_MAX_DISTANCE_M`` flown with too few ranges to try)."""
        return (
            self.initialised
            or not self.use_uwb
            or not self.anchors
            or self._path_m >= INIT_MAX_DISTANCE_M
        )

    def _odom_at(self, t: float) -> np.ndarray:
        """Body pose in the odometry frame at time ``t``, interpolated between scans."""
        ts = self.log.odom_t
        i = bisect.bisect_left(ts, t)  # a list: np.searchsorted would copy it every call
        if i <= 0:
            return self.log.odom_pose[0]
        if i >= len(ts):
            return self.log.odom_pose[-1]
        a, b = self.log.odom_pose[i - 1], self.log.odom_pose[i]
        w = (t - ts[i - 1]) / max(ts[i] - ts[i - 1], 1e-9)
        d = se2.between(a, b)
        return se2.compose(a, w * d)

    def _tag_xy_in(self, kf_index: int, odom_at_range: np.ndarray) -> np.ndarray:
        """The tag's position, when the body was at ``odom_at_range`` (odometry frame), in
        keyframe ``kf_index``'s body frame."""
        rel = se2.between(self._kf_odom[kf_index], odom_at_range)
        c, s = math.cos(rel[2]), math.sin(rel[2])
        tx, ty = self._tag_off[0], self._tag_off[1]
        return np.array([rel[0] + c * tx - s * ty, rel[1] + s * tx + c * ty])

    def _on_keyframe(self, index: int, relative: np.ndarray | None) -> None:
        if not self.initialised:
            self._try_initialise(index)
            return
        self.graph.add_keyframe(index, self._kf_t[index], relative)
        self._attach_ranges(index)
        self.graph.update()
        if index % COVARIANCE_EVERY == 0:
            self._cov_cache = (index, self.graph.covariance(index))
        pose = self.graph.pose(index)
        self.log.online_t.append(self._kf_t[index])
        self.log.online_pose.append(pose)
        if self.use_loop_closure:
            self._try_loop_closure(index)
        self._maybe_rebuild(index)

    def _attach_ranges(self, newest: int) -> None:
        """Attach buffered ranges taken up to keyframe ``newest`` to the nearest keyframe.

        Each range is first gated on its innovation against the current estimate (the newest
        keyframe's odometry-predicted guess): a non-line-of-sight range reads long by 0.2–1.5 m
        and would drag the estimate even through a robust kernel when a room sees many
        anchors through walls, so ranges reading more than ``range_gate_sigmas`` combined
        sigmas (range noise and the current position uncertainty) LONGER than predicted are
        dropped. The gate is one-sided on purpose: nothing makes a radio read short, so a
        short range always carries information, and an estimate that is off can still be
        pulled back by the ranges that disagree with it (a two-sided gate would lock it out).
        """
        t_new = self._kf_t[newest]
        prev = newest - 1 if (newest - 1) in self._kf_t else newest
        gate = self.cfg.slam.range_gate_sigmas
        sigma = math.hypot(self.cfg.slam.graph.range_sigma_m, self._position_sigma())
        keep: list[_PendingRange] = []
        guesses = {k: self.graph.pose(k) for k in {prev, newest}}
        sigmas = self._pose_sigmas()
        for r in self._pending:
            if r.t > t_new:
                keep.append(r)
                continue
            if r.odom is None:
                continue
            k = prev if abs(r.t - self._kf_t[prev]) < abs(r.t - t_new) else newest
            lever = self._tag_xy_in(k, r.odom)
            body = se2.compose(guesses[k], se2.between(self._kf_odom[k], r.odom))
            if self._seen_blocked(r, body, sigmas):
                self.ranges_nlos += 1
                continue
            if gate > 0:
                predicted = range_model(
                    guesses[k], self.anchors[r.anchor_id], r.tag_height_m, lever
                )[0]
                self.innovations_m.append(r.range_m - predicted)
                if r.range_m - predicted > gate * sigma:  # one-sided: see the docstring
                    self.ranges_gated += 1
                    continue
            self.graph.add_range(k, r.anchor_id, r.range_m, r.tag_height_m, lever)
        self._pending = keep

    def _seen_blocked(
        self, r: _PendingRange, body_world: np.ndarray, sigmas: tuple[float, float]
    ) -> bool:
        """Whether the LIDAR scan, or in its blind zone the map, shows a wall between the
        vehicle (at ``body_world``) and the anchor; ``sigmas`` = (yaw rad, position m) of
        ``body_world``, which widen the scan window (:func:`blocked_by_scan`)."""
        a = self.anchors[r.anchor_id]
        d = a[:2] - body_world[:2]
        verdict = None
        if r.scan is not None:
            bearing = math.atan2(d[1], d[0]) - body_world[2]
            distance = math.hypot(d[0], d[1])
            spread = bearing_sigma(sigmas[0], sigmas[1], distance)
            verdict = blocked_by_scan(r.scan, bearing, distance, spread)
        if verdict is None and self.initialised:
            verdict = blocked_by_grid(self.grid, body_world[:2], a[:2])
        return bool(verdict)

    def _pose_sigmas(self) -> tuple[float, float]:
        """(yaw rad, horizontal position m) sigmas of the current estimate: the graph's last
        marginal, or the initial alignment's until there is one."""
        cov = self._cov_cache[1]
        if not np.all(np.isfinite(cov)):
            yaw = self.init_yaw_sigma_rad if math.isfinite(self.init_yaw_sigma_rad) else 0.0
            return yaw, self._init_sigma_m
        return float(np.sqrt(max(cov[2, 2], 0.0))), self._position_sigma()

    def _position_sigma(self) -> float:
        """Current horizontal position sigma (largest eigenvalue), m; from the last marginal."""
        cov = self._cov_cache[1]
        if not np.all(np.isfinite(cov)):
            return self._init_sigma_m
        return _horizontal_sigma(cov)

    def _try_initialise(
        self, index: int, force: bool = False, max_yaw_sigma_rad: float = math.inf
    ) -> None:
        """Solve the world alignment once the odometry has flown far enough (``force``: now,
        with whatever ranges there are, accepted if its heading sigma is at most
        ``max_yaw_sigma_rad``)."""
        for r in self._pending:
            if r.odom is None:
                continue
            tag = se2.transform_points(r.odom, self._tag_off[None, :2])[0]
            self._init_ranges.append((r.t, tag, r.anchor_id, r.range_m, r.tag_height_m, r, r.odom))
        self._pending = []
        if len(self._init_ranges) < INIT_MIN_RANGES:
            return
        if self._path_m < self._next_init_try_m and not force:
            return
        self._next_init_try_m = self._path_m + INIT_RETRY_M
        # an even subsample bounds the cost of each attempt (12 headings x 3 robust solves)
        used = self._init_ranges[:: max(1, len(self._init_ranges) // INIT_MAX_RANGES)]
        tag_xy = np.array([x[1] for x in used])
        anchors = np.array([self.anchors[x[2]] for x in used])
        ranges = np.array([x[3] for x in used])
        heights = np.array([x[4] for x in used])
        sigma = self.cfg.slam.graph.range_sigma_m
        fit = align_odometry_to_anchors(tag_xy, heights, anchors, ranges, sigma)
        # re-solve on the ranges the LIDAR does not see blocked at that alignment (twice: a
        # better alignment classifies better)
        odom_at_range = np.array([x[6] for x in used])
        for _ in range(2):
            world = se2.compose(fit.transform, odom_at_range)
            sigmas = _fit_sigmas(fit)
            los = np.array(
                [not self._seen_blocked(x[5], w, sigmas) for x, w in zip(used, world, strict=True)]
            )
            if los.sum() < INIT_MIN_RANGES // 2:
                break
            fit = align_odometry_to_anchors(
                tag_xy[los], heights[los], anchors[los], ranges[los], sigma
            )
        yaw_sigma, position_sigma = _fit_sigmas(fit)
        if yaw_sigma > INIT_MAX_YAW_SIGMA_RAD and self._path_m < INIT_MAX_DISTANCE_M and not force:
            return  # heading not pinned down yet (straight path): keep flying on odometry
        if force and yaw_sigma > max_yaw_sigma_rad:
            return  # the ranges do not pin the heading: no alignment is better than a guess
        self.init_yaw_sigma_rad = yaw_sigma
        self.odom_to_world = fit.transform
        self._init_sigma_m = max(3.0 * position_sigma, 0.2)
        self._seed_graph(fit)

    def _seed_graph(self, fit) -> None:
        """Put the keyframes flown so far into the graph, in the world frame, with their ranges."""
        indices = sorted(self._kf_odom)
        first = indices[0]
        world = se2.compose(self.odom_to_world, self._kf_odom[first])
        # the alignment's own covariance assumes Gaussian ranges; NLOS makes it optimistic, so
        # the prior is kept loose and later ranges may still move the start
        sig = 3.0 * np.sqrt(np.clip(np.diag(fit.covariance), 1e-6, None))
        sig = np.maximum(sig, [1.0, 1.0, 0.3])
        self.graph.add_first_pose(self._kf_t[first], world, sig, index=first)
        for a, b in zip(indices[:-1], indices[1:], strict=True):
            self.graph.add_keyframe(
                b, self._kf_t[b], se2.between(self._kf_odom[a], self._kf_odom[b])
            )
        # re-map the keyframes flown so far at the aligned poses first (the grid was in the
        # odometry frame): the NLOS test of the buffered ranges can then use the map for the
        # scanner's blind zone
        self.mapper.grid.clear()
        self.map_frame_version += 1
        self.map_from_previous_frame = self.odom_to_world.copy()
        for i in indices:
            pose = se2.compose(self.odom_to_world, self._kf_odom[i])
            self.mapper.integrate(pose, self.scans.get(i).points_xy)
            self.mapper.note_keyframe(i, pose)
        gate = self.cfg.slam.range_gate_sigmas
        sigma = math.hypot(self.cfg.slam.graph.range_sigma_m, self._init_sigma_m)
        sigmas = _fit_sigmas(fit)
        for t, _, anchor, rng, h, pending, odom in self._init_ranges:
            k = min(indices, key=lambda i: abs(self._kf_t[i] - t))
            if self._seen_blocked(pending, se2.compose(self.odom_to_world, odom), sigmas):
                self.ranges_nlos += 1
                continue
            lever = self._tag_xy_in(k, odom)
            guess = se2.compose(self.odom_to_world, self._kf_odom[k])
            if (
                gate > 0
                and rng - range_model(guess, self.anchors[anchor], h, lever)[0] > gate * sigma
            ):
                self.ranges_gated += 1
                continue
            self.graph.add_range(k, anchor, rng, h, lever)
        self._init_ranges = []
        self.graph.update()
        poses = self.graph.poses()
        for i, pose in zip(indices, poses, strict=True):
            self.log.online_t.append(self._kf_t[i])
            self.log.online_pose.append(pose)
        # what the map frame actually moved by: the first update also moves the poses away
        # from the alignment's guess
        if self._last_odom is not None:
            self.map_from_previous_frame = se2.compose(
                self.current_pose(), se2.inverse(self._last_odom)
            )
        self._maybe_rebuild(indices[-1], force_check=True)

    def _try_loop_closure(self, index: int) -> None:
        lc = self.cfg.slam.loop_closure
        t = self._kf_t[index]
        if t - self._last_lc_t < lc.min_interval_s or index < lc.min_keyframe_gap:
            return
        indices = self.graph.indices
        poses = self.graph.poses()
        current = poses[-1]
        old = indices <= index - lc.min_keyframe_gap
        if not old.any():
            return
        near = np.hypot(*(poses[old, :2] - current[:2]).T) <= lc.search_radius_m
        if not near.any():
            return
        cov = self.graph.covariance(index)
        candidates = find_candidates(index, current, cov, poses, lc)
        if not candidates:
            return
        self._last_lc_t = t
        target = candidates[0]
        guess = se2.between(poses[int(np.flatnonzero(indices == target)[0])], current)
        res = register_scans(
            self.scans.get(index).points_xy, self.scans.get(target).points_xy, guess, lc
        )
        if not res.accepted:
            self.log.loop_closures_rejected += 1
            return
        self.graph.add_loop_closure(
            target, index, res.delta, np.array([lc.sigma_xy_m, lc.sigma_xy_m, lc.sigma_yaw_rad])
        )
        self.graph.update()
        self.log.loop_closures_accepted += 1
        self.log.loop_edges.append((target, index))
        self._maybe_rebuild(index, force_check=True)

    def _maybe_rebuild(
        self, index: int, force_check: bool = False, threshold_m: float | None = None
    ) -> None:
        if not force_check and index % 10:
            return
        if threshold_m is None:
            threshold_m = self.cfg.slam.rebuild_threshold_m
        indices, poses = self.graph.indices, self.graph.poses()
        if self.mapper.max_shift_m(indices, poses) > threshold_m:
            self.mapper.rebuild(indices, poses, self.scans)

    def finish(self) -> None:
        """End of the run: align with the world now if that has not happened yet (a short run)
        and the ranges pin the heading to ``FINAL_MAX_YAW_SIGMA_RAD`` — the keyframes are then
        re-mapped in the world frame, as the in-flight alignment does — then
        :meth:`settle_map`. Without an alignment the map and the trajectory stay in the
        odometry frame (:attr:`map_frame` says which)."""
        if not self.initialised and self._kf_odom:
            self._try_initialise(
                max(self._kf_odom), force=True, max_yaw_sigma_rad=FINAL_MAX_YAW_SIGMA_RAD
            )
        self.settle_map()

    @property
    def map_frame(self) -> str:
        """``"world"`` once aligned with the anchors, ``"odometry"`` before."""
        return "world" if self.initialised else "odometry"

    def keyframe_poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(indices, times s, poses (K, 3))`` of every keyframe in the map frame: the
        graph's estimates once aligned, the odometry poses before."""
        if self.initialised:
            return self.graph.indices, self.graph.times(), self.graph.poses()
        idx = np.array(sorted(self._kf_odom), dtype=np.int64)
        times = np.array([self._kf_t[int(i)] for i in idx])
        poses = np.array([self._kf_odom[int(i)] for i in idx]).reshape(-1, 3)
        return idx, times, poses

    def settle_map(self) -> None:
        """Rebuild the map from the keyframe scans at the current (smoothed) estimates when any
        keyframe moved more than ``final_rebuild_threshold_m`` from where its scan was
        integrated: the map a run writes. During the flight scans are integrated at the
        online pose; the smoothed poses are better, and a few centimetres matter on a 5 cm
        grid. The rebuilt map keeps only keyframe scans, so it can know a little less floor
        than the live one; the mission settles the map before it accepts a coverage-complete
        verdict."""
        if self.initialised and self.graph.num_keyframes:
            self._maybe_rebuild(
                max(self._kf_odom),
                force_check=True,
                threshold_m=self.cfg.slam.final_rebuild_threshold_m,
            )

    # ------------------------------------------------------------------ outputs

    def current_pose(self) -> np.ndarray:
        """Body pose (x, y, yaw) now: the newest keyframe's estimate plus odometry since."""
        if self._last_odom is None:
            return np.zeros(3)
        if not self.initialised:
            return self._last_odom.copy()
        last = max(self._kf_odom)  # after initialisation every keyframe is in the graph
        kf_pose = self.graph.pose(last)
        return se2.compose(kf_pose, se2.between(self._kf_odom[last], self._last_odom))

    def flight_estimate(self) -> FlightEstimate:
        """What the flight controller needs now (map frame)."""
        pose = self.current_pose()
        if self._last_odom is None or not self.motion.initialised:
            return FlightEstimate(pose[:2].copy(), float(pose[2]), np.zeros(2))
        map_from_odom = se2.compose(pose, se2.inverse(self._last_odom))
        xy = se2.transform_points(map_from_odom, self.motion.position_m[None, :])[0]
        velocity = rotate_xy(float(map_from_odom[2]), self.motion.velocity_mps)
        yaw = float(pose[2]) + (self.attitude.yaw() - self._att_yaw_at_scan)
        return FlightEstimate(xy, yaw, velocity)

    def trajectory(self) -> KeyframeTrajectory:
        """Every keyframe's pose and height in the map frame (what the run writes)."""
        indices, times, poses = self.keyframe_poses()
        heights = np.array([self.keyframe_height(int(i)) for i in indices], dtype=float)
        return KeyframeTrajectory(indices, times, poses, heights)

    def loop_edges(self) -> list[tuple[int, int]]:
        """Accepted loop closures as (keyframe, older keyframe) index pairs."""
        return list(self.log.loop_edges)

    def range_stats(self) -> RangeStats:
        """The UWB ranges' innovations and rejection counts so far."""
        return RangeStats(tuple(self.innovations_m), self.ranges_nlos, self.ranges_gated)

    @property
    def has_odometry(self) -> bool:
        """At least one scan has been registered (the pose estimate exists)."""
        return self._last_odom is not None

    def estimate(self) -> PoseEstimate:
        """What planning may know: the current planar pose, its covariance, the altitude."""
        pose = self.current_pose()
        cov = np.full((3, 3), np.nan)
        if self.initialised and self.graph.num_keyframes:
            last = max(self._kf_odom)
            if self._cov_cache[0] != last:  # marginals are not free: once per keyframe
                self._cov_cache = (last, self.graph.covariance(last))
            cov = self._cov_cache[1]
        return PoseEstimate(
            t=self._latest_t,
            pose=Pose2(float(pose[0]), float(pose[1]), float(pose[2])),
            covariance=cov,
            altitude_m=self.height_m,
        )

    def keyframe_height(self, index: int) -> float:
        """Sonar height of the body centre when keyframe ``index`` was made, m (nan unknown)."""
        h = self._kf_height.get(index, math.nan)
        return h if math.isfinite(h) else 0.0

    @property
    def grid(self):
        return self.mapper.grid


def _horizontal_sigma(cov: np.ndarray) -> float:
    """Horizontal position sigma (largest eigenvalue of the xy block), m, of a (3, 3) pose
    covariance."""
    return float(np.sqrt(max(np.linalg.eigvalsh(cov[:2, :2]).max(), 0.0)))


def _fit_sigmas(fit) -> tuple[float, float]:
    """(yaw rad, horizontal position m) sigmas of an initial alignment."""
    return float(np.sqrt(max(fit.covariance[2, 2], 0.0))), _horizontal_sigma(fit.covariance)
