"""The estimator's front end: IMU, sonar and LIDAR in; odometry poses and keyframes out.

* IMU -> :class:`AttitudeFilter` (roll/pitch level the scans and place the sensors' heights).
* Sonar -> height of the body centre above the floor: ``range * R22 - (R @ sonar_offset)_z``.
* LIDAR -> levelled, floor/ceiling-filtered points -> KISS-ICP odometry (every scan) ->
  keyframes (distance/angle/interval).
* IMU + odometry -> :class:`PlanarMotionFilter`: the horizontal position and velocity the
  flight controller needs, and the motion prediction KISS-ICP starts from.
* Scans may arrive late (stamped with the time they were taken, after IMU samples of later
  times: the scanner's latency). Each IMU sample leaves a snapshot (levelling rotation, yaw,
  height, the motion filter's state); a scan is levelled with the snapshot of its own time,
  the motion filter goes back to that snapshot, takes the odometry position and replays the
  IMU samples since. With no latency this is exactly the on-time processing.

Frames: the odometry frame is KISS-ICP's (metres, radians, REP-103); body poses are
``(x, y, yaw)`` of the body centre; times are sim seconds.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from slam_uav.config import Config
from slam_uav.slam import se2
from slam_uav.slam.attitude import AttitudeFilter
from slam_uav.slam.chunked_rows import ChunkedRows
from slam_uav.slam.drag_velocity import drag_velocity_level
from slam_uav.slam.motion_filter import MotionState, PlanarMotionFilter, rotate_xy
from slam_uav.slam.odometry import KeyframeSelector, ScanOdometry
from slam_uav.slam.outputs import FlightEstimate
from slam_uav.slam.relocalise import Relocaliser
from slam_uav.slam.scan_filter import level_scan
from slam_uav.types import Altitude, ImuSample, LidarScan


@dataclass(frozen=True)
class KeyframeRecord:
    """One keyframe as the front end made it."""

    index: int
    t: float  # sim time the keyframe's scan was taken, s
    odom_pose: np.ndarray  # (3,) body pose (x m, y m, yaw rad), odometry frame
    height_m: float  # sonar height of the body centre, m (nan unknown)


@dataclass(frozen=True)
class ScanStep:
    """What one scan gave the front end."""

    t: float  # sim time the scan was taken, s
    odom_pose: np.ndarray  # (3,) body pose, odometry frame
    points_body: np.ndarray  # (N, 2) levelled, filtered returns in the body frame, m
    keyframe: KeyframeRecord | None  # the keyframe this scan made, if it made one
    relative: np.ndarray | None  # (3,) keyframe's motion from the previous keyframe (body)


@dataclass(slots=True)
class _ImuSnapshot:
    """The front end's state as of an IMU sample (until the next one), for late scans."""

    t: float
    rotation_level: np.ndarray  # level frame from body, from the attitude filter
    yaw: float  # attitude filter yaw, rad
    height_m: float  # body centre above the floor (updated by a sonar reading of that time)
    level_xy: np.ndarray  # levelled specific force, x-y, m/s^2 (what the motion filter took)
    dt: float  # s since the previous sample
    motion: MotionState  # the motion filter's state after this sample's prediction


class PoseTrack:
    """Timed body poses ``(x m, y m, yaw rad)`` in time order (the frame is the owner's).

    Kept in fixed blocks (:class:`~slam_uav.slam.chunked_rows.ChunkedRows`, 32 bytes a pose):
    the odometry track holds every scan of the mission (40 Hz). ``times_s`` (N,) and ``poses``
    (N, 3) are new read-only arrays on each call (the run's end reads them); ``last_time_s``
    and :meth:`at` cost the same at any length.
    """

    def __init__(self) -> None:
        self._rows = ChunkedRows(4)

    def append(self, t: float, pose: np.ndarray) -> None:
        p = np.asarray(pose, dtype=float).reshape(3)
        self._rows.append((t, p[0], p[1], p[2]))

    @property
    def times_s(self) -> np.ndarray:
        out = self._rows.columns(0, 1)[:, 0]
        out.flags.writeable = False
        return out

    @property
    def poses(self) -> np.ndarray:
        out = self._rows.columns(1, 4)
        out.flags.writeable = False
        return out

    @property
    def last_time_s(self) -> float:
        """The newest pose's time, s (the track must not be empty)."""
        return float(self._rows.row(-1)[0])

    def __len__(self) -> int:
        return len(self._rows)

    def at(self, t: float) -> np.ndarray:
        """Body pose at time ``t`` s, interpolated between the samples."""
        n = len(self._rows)
        i = self._rows.searchsorted(0, t)
        if i <= 0:
            return self._rows.row(0)[1:]
        if i >= n:
            return self._rows.row(n - 1)[1:]
        before, after = self._rows.row(i - 1), self._rows.row(i)
        a, b = before[1:], after[1:]
        w = (t - before[0]) / max(after[0] - before[0], 1e-9)
        d = se2.between(a, b)
        return se2.compose(a, w * d)


class FrontEnd:
    """Levelling, height, the motion filter with the late-scan replay, scan odometry and
    keyframe selection. Offsets are the sensors' mounts in the body frame, m."""

    def __init__(
        self,
        cfg: Config,
        lidar_offset_body_m: np.ndarray,
        sonar_offset_body_m: np.ndarray,
        tag_offset_body_m: np.ndarray,
    ) -> None:
        self._odometry_cfg = cfg.slam.odometry
        self._lidar_off = np.asarray(lidar_offset_body_m, dtype=float)
        self._sonar_off = np.asarray(sonar_offset_body_m, dtype=float)
        self._tag_off = np.asarray(tag_offset_body_m, dtype=float)
        self._mount = np.array([self._lidar_off[0], self._lidar_off[1], 0.0])  # body->sensor
        self._attitude = AttitudeFilter(gravity_mps2=cfg.physics.gravity_mps2)
        self._odometry = ScanOdometry(cfg.slam.odometry)
        self._selector = KeyframeSelector(cfg.slam.keyframes)
        self._motion = PlanarMotionFilter()
        #: after a long blackout, scans are located in the map before they are registered
        self.relocaliser = Relocaliser(cfg.slam.relocalise)
        self._blackout_after_s = cfg.slam.blackout_aid_after_s
        self._blackout_accel_sigma = cfg.slam.blackout_accel_sigma_mps2
        self._drag_sigma = cfg.slam.drag_velocity_sigma_mps
        #: linear drag over mass along body x, y (1/s); None: no drag-velocity aid
        self.drag_per_mass_per_s: np.ndarray | None = None
        self.height_m = math.nan  # body centre above the floor, from the sonar
        self.track = PoseTrack()  # every scan's body pose, odometry frame
        self.keyframes: dict[int, KeyframeRecord] = {}
        self.path_m = 0.0  # odometry path length flown, m
        self.last_odom: np.ndarray | None = None  # newest scan's body pose, odometry frame
        self._last_imu_t: float | None = None
        self._last_scan_t: float | None = None  # the newest registered scan's time, s
        self._att_yaw_at_scan = 0.0
        self._motion_xy_at_scan = np.zeros(2)
        self._snapshots: deque[_ImuSnapshot] = deque()  # IMU samples since the last scan's

    # ------------------------------------------------------------------ IMU and sonar

    def on_imu(self, imu: ImuSample) -> None:
        self._attitude.update(imu)
        dt = 0.0 if self._last_imu_t is None else imu.t - self._last_imu_t
        self._last_imu_t = imu.t
        rot = self._attitude.rotation_level()
        yaw = self._attitude.yaw()
        level_xy = (rot @ np.asarray(imu.specific_force_mps2))[:2]
        if self.last_odom is not None:
            blackout = self._in_blackout(imu.t)
            sigma = self._blackout_accel_sigma if blackout else None
            self._motion.predict(self._accel_odom(yaw, level_xy), dt, sigma)
            if blackout and self.drag_per_mass_per_s is not None:
                self._drag_update(imu, rot, yaw)
        self._snapshots.append(
            _ImuSnapshot(imu.t, rot, yaw, self.height_m, level_xy, dt, self._motion.state())
        )

    def _in_blackout(self, t: float) -> bool:
        """No scan came for ``slam.blackout_aid_after_s`` before ``t`` (after the first)."""
        after = self._blackout_after_s
        last = self._last_scan_t
        return after > 0 and last is not None and t - last >= after

    def _drag_update(self, imu: ImuSample, rot: np.ndarray, yaw: float) -> None:
        """The rotor-drag velocity of this IMU sample into the motion filter
        (:mod:`slam_uav.slam.drag_velocity`), turned into the odometry frame."""
        assert self.drag_per_mass_per_s is not None
        level = drag_velocity_level(imu.specific_force_mps2, rot, self.drag_per_mass_per_s)
        self._motion.update_velocity(self._accel_odom(yaw, level), self._drag_sigma)

    def _accel_odom(self, yaw: float, level_xy: np.ndarray) -> np.ndarray:
        """A levelled specific force (x-y) turned into the odometry frame, with the heading
        the last scan's odometry gave plus the gyro's turn since that scan was taken."""
        assert self.last_odom is not None
        return rotate_xy(self.last_odom[2] + (yaw - self._att_yaw_at_scan), level_xy)

    def on_altitude(self, msg: Altitude) -> None:
        if not math.isfinite(msg.range_m):
            return
        rot = self._attitude.rotation_level()
        if rot[2, 2] < 0.5:
            return
        self.height_m = msg.range_m * rot[2, 2] - float(rot[2] @ self._sonar_off)
        if self._snapshots and self._snapshots[-1].t <= msg.t:
            self._snapshots[-1].height_m = self.height_m

    def tag_height_m(self) -> float:
        """Height of the UWB tag above the floor now, m (nan before a sonar reading)."""
        return self.height_m + float(self._attitude.rotation_level()[2] @ self._tag_off)

    def _snapshot_at(self, t: float) -> _ImuSnapshot | None:
        """The newest IMU snapshot at or before ``t`` (None: no IMU sample yet, or none that
        old any more); older snapshots are dropped (scans arrive in time order)."""
        snaps = self._snapshots
        while len(snaps) > 1 and snaps[1].t <= t:
            snaps.popleft()
        if snaps and snaps[0].t <= t:
            return snaps[0]
        return None

    # ------------------------------------------------------------------ scans

    def on_scan(self, scan: LidarScan) -> ScanStep | None:
        """Level and register one scan (with the state of its own time), correct the motion
        filter, and select a keyframe. None: the scan was not registered, as the first scans
        after a long blackout are not until one is re-localised (:attr:`relocaliser`)."""
        snap = self._snapshot_at(scan.t)
        if snap is None:  # no IMU: the state now is all there is
            rot, yaw = self._attitude.rotation_level(), self._attitude.yaw()
            height, motion_xy = self.height_m, self._motion.position_m
        else:
            rot, height, yaw = snap.rotation_level, snap.height_m, snap.yaw
            motion_xy = snap.motion.position_m
        lidar_h = height + float(rot[2] @ self._lidar_off) if math.isfinite(height) else None
        pts = level_scan(scan, rot, lidar_h, self._odometry_cfg)
        predicted = self._predicted_sensor_delta(motion_xy, yaw)
        if self.relocaliser.needed(scan.t, self._last_scan_t):
            predicted = self._relocalised_delta(scan.t, pts, predicted)
            if predicted is None:
                return None
        sensor_pose = self._odometry.register(pts, predicted)
        body = se2.compose(sensor_pose, se2.inverse(self._mount))
        self.track.append(scan.t, body)
        self._last_scan_t = scan.t
        if self.last_odom is not None:
            self.path_m += float(np.hypot(*(body[:2] - self.last_odom[:2])))
        self.last_odom = body
        self._att_yaw_at_scan = yaw
        self._correct_motion(snap, body[:2])
        points_body = se2.transform_points(self._mount, pts[:, :2]) if len(pts) else pts[:, :2]
        kf = self._selector.update(scan.t, body)
        if kf is None:
            return ScanStep(scan.t, body, points_body, None, None)
        record = KeyframeRecord(kf.index, scan.t, body, height)
        self.keyframes[kf.index] = record
        return ScanStep(scan.t, body, points_body, record, kf.relative)

    def _relocalised_delta(
        self, t: float, pts: np.ndarray, predicted: np.ndarray | None
    ) -> np.ndarray | None:
        """The level sensor frame's motion since the last registered scan (previous sensor
        frame) as the re-localisation found it for the levelled points ``pts`` of time ``t``
        (sensor frame, m), searched around the prediction ``predicted``; None: not (yet)."""
        if predicted is None or self.last_odom is None:
            return None
        before = se2.compose(self.last_odom, self._mount)
        pose = self.relocaliser.attempt(
            t,
            pts[:, :2],
            self._odometry.map_points_xy(),
            se2.compose(before, predicted),
            self._motion.position_sigma_m,
        )
        return None if pose is None else se2.between(before, pose)

    @property
    def last_scan_t(self) -> float | None:
        """The newest registered scan's time, s (None before the first)."""
        return self._last_scan_t

    def _correct_motion(self, snap: _ImuSnapshot | None, odom_xy: np.ndarray) -> None:
        """Correct the motion filter with the odometry position of a scan taken at ``snap``'s
        time: back to that state, update, replay the IMU samples since (refreshing their
        snapshots, which a later scan may go back to)."""
        if snap is not None:
            self._motion.restore(snap.motion)
        self._motion.update(odom_xy)
        self._motion_xy_at_scan = self._motion.position_m
        if snap is None:
            return
        snap.motion = self._motion.state()
        for later in itertools.islice(self._snapshots, 1, None):
            self._motion.predict(self._accel_odom(later.yaw, later.level_xy), later.dt)
            later.motion = self._motion.state()

    def aid_position(self, xy_odom_m: np.ndarray, sigma_m: float) -> None:
        """Correct the motion filter with a position from another source (odometry frame,
        m, isotropic 1-sigma ``sigma_m``): a UWB fix while no scans come. The newest IMU
        snapshot takes the corrected state, so a late scan of a later time keeps it."""
        if not self._motion.initialised:
            return
        self._motion.update(xy_odom_m, sigma_m)
        if self._snapshots:
            self._snapshots[-1].motion = self._motion.state()

    @property
    def motion_sigma_m(self) -> float:
        """The motion filter's position 1-sigma per axis, m."""
        return self._motion.position_sigma_m

    def _predicted_sensor_delta(self, motion_xy: np.ndarray, yaw: float) -> np.ndarray | None:
        """The level sensor frame's motion since the last scan as the IMU-driven motion filter
        (its position ``motion_xy`` and the gyro's ``yaw`` at the new scan's time) predicts it
        (previous sensor frame), or None before there is one."""
        if self.last_odom is None or not self._motion.initialised:
            return None
        moved = motion_xy - self._motion_xy_at_scan
        predicted_body = np.array(
            [
                self.last_odom[0] + moved[0],
                self.last_odom[1] + moved[1],
                self.last_odom[2] + (yaw - self._att_yaw_at_scan),
            ]
        )
        before = se2.compose(self.last_odom, self._mount)
        after = se2.compose(predicted_body, self._mount)
        return se2.between(before, after)

    # ------------------------------------------------------------------ outputs

    def flight_estimate(self, pose_map: np.ndarray) -> FlightEstimate:
        """The motion filter's state carried into the map frame, given the body pose now in
        the map frame ``pose_map`` (the newest scan's, plus nothing since)."""
        pose = pose_map
        if self.last_odom is None or not self._motion.initialised:
            return FlightEstimate(pose[:2].copy(), float(pose[2]), np.zeros(2))
        map_from_odom = se2.compose(pose, se2.inverse(self.last_odom))
        xy = se2.transform_points(map_from_odom, self._motion.position_m[None, :])[0]
        velocity = rotate_xy(float(map_from_odom[2]), self._motion.velocity_mps)
        yaw = float(pose[2]) + (self._attitude.yaw() - self._att_yaw_at_scan)
        return FlightEstimate(xy, yaw, velocity)
