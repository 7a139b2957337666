"""A 2D LIDAR log as read from a file: the scans, the wheel odometry and the laser's mount.

What every log reader returns (:mod:`slam_uav.io.laser_bag` for ROS 1 / ROS 2 bags,
:mod:`slam_uav.io.carmen` for CARMEN text logs), whatever the format. File format only: no
estimator, no world.

Frames and units. ``odom_xy_yaw[k]`` is the robot's base frame in the odometry frame at
``odom_t[k]`` (m, m, rad; x forward, y left, yaw counter-clockwise). ``laser_mount_xy_yaw`` is
the laser's frame in the base frame (m, m, rad). Scans are :class:`~slam_uav.types.LidarScan`
in the laser frame: beam ``i`` at ``angle_min_rad + i * angle_increment_rad``, ``inf`` where
there is no valid return. Times are the log's own stamps, s (Unix time for the benchmark's
logs).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slam_uav.types import LidarScan


@dataclass(frozen=True)
class LaserLog:
    """A 2D LIDAR log: scans in time order, optional wheel odometry, the laser's mount.

    ``odom_t`` ``(M,)`` s strictly increasing and ``odom_xy_yaw`` ``(M, 3)``: empty arrays
    (``M = 0``) when the log has no odometry. ``source`` names the file and format for
    messages, e.g. ``"intel.bag (ROS 1 bag, /scan, /odom)"``.
    """

    scans: tuple[LidarScan, ...]
    odom_t: np.ndarray
    odom_xy_yaw: np.ndarray
    laser_mount_xy_yaw: np.ndarray = field(default_factory=lambda: np.zeros(3))
    source: str = ""

    @property
    def has_odometry(self) -> bool:
        """True when the log holds at least two odometry poses."""
        return self.odom_t.size >= 2

    @property
    def scan_times(self) -> np.ndarray:
        """Every scan's stamp ``(N,)``, s."""
        return np.array([s.t for s in self.scans], dtype=np.float64)

    @property
    def duration_s(self) -> float:
        """From the first scan to the last, s (0 for fewer than two scans)."""
        return float(self.scans[-1].t - self.scans[0].t) if len(self.scans) >= 2 else 0.0


@dataclass(frozen=True)
class Relations:
    """Relative poses of a SLAM-benchmark ``.relations`` file (Kümmerle et al. 2009).

    Relation ``k``: the robot's pose at ``t2[k]`` in its own frame at ``t1[k]``,
    ``delta_xy_yaw[k]`` (m, m, rad); times s, the log's stamps.
    """

    t1: np.ndarray
    t2: np.ndarray
    delta_xy_yaw: np.ndarray

    def __len__(self) -> int:
        return int(self.t1.size)
