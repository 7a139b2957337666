"""The rerun recording of a laser-log replay (``slam-uav replay laser``).

The entity paths of a mission's recording (DESIGN.md): the robot's estimated pose
``world/est/uav`` at every scan, its scans ``world/est/uav/lidar`` (sensor frame, one a
second of log time: a large log's every scan would weigh hundreds of MB), the estimated path
``world/est/path``, the keyframes, the loop-closure edges ``world/est/loop_closures`` and the
final map ``world/map/occupancy``. The ``sim_time`` timeline is the log's time since its first
scan, s; ``frame`` the scan's index. Poses are the final (smoothed) ones, map frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from slam_uav.viz.recorder import RerunRecorder

SCAN_LOG_PERIOD_S = 1.0
"""One scan a second of log time is recorded."""


def _yaw_quaternions(yaw_rad: np.ndarray) -> np.ndarray:
    half = 0.5 * np.asarray(yaw_rad, dtype=np.float64)
    return np.column_stack((np.zeros((half.size, 2)), np.sin(half), np.cos(half)))


def record_laser_replay(path: Path, log, slam, t: np.ndarray, poses: np.ndarray, grid) -> None:
    """Write ``path`` (atomically, through :class:`RerunRecorder`): ``log`` the LaserLog,
    ``slam`` the finished LaserSlam, ``t`` ``(N,)`` / ``poses`` ``(N, 3)`` every scan's
    laser pose (map frame), ``grid`` the final OccupancyGrid."""
    t0 = float(t[0]) if len(t) else 0.0
    quats = _yaw_quaternions(poses[:, 2])
    xyz = np.column_stack((poses[:, :2], np.zeros(len(poses))))
    with RerunRecorder(path, application_id="slam_uav_laser", single_vehicle=False) as rec:
        last_scan_t = -np.inf
        for i, scan in enumerate(log.scans):
            rec.log_est_pose(t[i] - t0, i, xyz[i], quats[i])
            if t[i] - last_scan_t >= SCAN_LOG_PERIOD_S:
                last_scan_t = t[i]
                rec.log_scan(t[i] - t0, i, scan.points_sensor())
        end, frame = float(t[-1] - t0), len(t) - 1
        rec.log_est_path(end, xyz, frame)
        kf = slam.keyframe_poses
        rec.log_keyframes(end, frame, np.column_stack((kf[:, :2], np.zeros(len(kf)))))
        if slam.loops.edges:
            seg = [[[*kf[a, :2], 0.0], [*kf[b, :2], 0.0]] for a, b in slam.loops.edges]
            rec.log_loop_closures(end, frame, np.array(seg))
        rec.log_occupancy(end, frame, grid.values(), grid.origin_xy_m, grid.resolution_m)
