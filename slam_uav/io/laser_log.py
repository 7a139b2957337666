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

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from slam_uav.errors import UserError
from slam_uav.limits import MAX_COORDINATE_M, coordinate_problem, stamp_problem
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


_ANGLE_SLACK_RAD = 1e-3
"""How far past a full turn a scan's beams may reach (a 361-beam scan at 1° ends at 360°)."""


def scan_problem(scan: LidarScan) -> str | None:
    """Why ``scan`` is not a usable 2D scan, or None: its stamp (:func:`stamp_problem`), its
    angles (finite; the beams span at most a turn, with a non-zero increment), its range
    bounds (``0 <= range_min < range_max``, finite) and its finite ranges (within
    :data:`~slam_uav.limits.MAX_COORDINATE_M`)."""
    if problem := stamp_problem(scan.t):
        return problem
    a0, inc, n = scan.angle_min_rad, scan.angle_increment_rad, scan.ranges_m.size
    if not (math.isfinite(a0) and abs(a0) <= 2 * math.pi):
        return f"angle_min {a0} rad is not an angle"
    if not (math.isfinite(inc) and inc != 0.0):
        return f"angle increment {inc} rad is not a non-zero angle"
    if abs(inc) * max(n - 1, 0) > 2 * math.pi + _ANGLE_SLACK_RAD:
        return f"{n} beams {inc:g} rad apart span more than a turn"
    lo, hi = scan.range_min_m, scan.range_max_m
    if not (math.isfinite(hi) and hi <= MAX_COORDINATE_M and 0.0 <= lo < hi):
        return f"range bounds [{lo}, {hi}] m are not 0 <= range_min < range_max <= 10 km"
    finite = scan.ranges_m[np.isfinite(scan.ranges_m)]
    if finite.size and (finite.max() > MAX_COORDINATE_M or finite.min() < 0.0):
        worst = finite.max() if finite.max() > MAX_COORDINATE_M else finite.min()
        return f"range {worst:g} m is negative or farther than {MAX_COORDINATE_M:g} m"
    return None


def first_coordinate_problem(values: np.ndarray) -> str | None:
    """:func:`~slam_uav.limits.coordinate_problem` of an array (m), vectorized: the problem of
    its first non-finite or too-far value, or None."""
    flat = np.asarray(values, dtype=np.float64).ravel()
    bad = np.flatnonzero(~np.isfinite(flat) | (np.abs(flat) > MAX_COORDINATE_M))
    return coordinate_problem([float(flat[bad[0]])]) if bad.size else None


def stamps_problem(t: np.ndarray) -> str | None:
    """:func:`~slam_uav.limits.stamp_problem` of an array of stamps (s), vectorized."""
    t = np.asarray(t, dtype=np.float64).ravel()
    if not t.size:
        return None
    bad = np.flatnonzero(~np.isfinite(t))
    return stamp_problem(float(t[bad[0]] if bad.size else t[np.argmax(np.abs(t))]))


def odometry_track(t: np.ndarray, xy_yaw: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``(odom_t (M,), odom_xy_yaw (M, 3))`` in stamp order (a stable sort: the log's order
    among equal stamps), the later poses of a repeated stamp dropped, so that the stamps are
    strictly increasing. :class:`UserError` (``what``: the message's start) for a stamp beyond
    :func:`~slam_uav.limits.stamp_problem`, a position beyond
    :func:`~slam_uav.limits.coordinate_problem` or a non-finite yaw. Yaw is kept as read
    (rad, not wrapped)."""
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    xy_yaw = np.asarray(xy_yaw, dtype=np.float64).reshape(-1, 3)
    if problem := stamps_problem(t):
        raise UserError(f"{what}: odometry {problem}")
    if problem := first_coordinate_problem(xy_yaw[:, :2]):
        raise UserError(f"{what}: odometry position: {problem}")
    if not np.isfinite(xy_yaw[:, 2]).all():
        raise UserError(f"{what}: odometry yaw is not finite")
    order = np.argsort(t, kind="stable")
    t, xy_yaw = t[order], xy_yaw[order]
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = np.diff(t) > 0
    return t[keep], xy_yaw[keep]


def sorted_scans(scans: Sequence[LidarScan]) -> tuple[LidarScan, ...]:
    """``scans`` in stamp order (stable: the log's order among equal stamps)."""
    order = np.argsort(np.array([s.t for s in scans], dtype=np.float64), kind="stable")
    return tuple(scans[i] for i in order)
