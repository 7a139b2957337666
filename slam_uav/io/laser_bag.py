"""2D LIDAR logs in ROS bags: ROS 1 (``.bag``) and ROS 2 (``.mcap``, ``.db3``, a rosbag2
folder), read with ``rosbags`` (:class:`~slam_uav.io.ros2_bag_reader.Ros2BagReader`, which
reads both) into a :class:`~slam_uav.io.laser_log.LaserLog`. File format only.

What is read:

* the scans: ``sensor_msgs/LaserScan`` on ``scan_topic``, stamped with their header (s),
  sorted by stamp, all in one frame. A beam without a valid return (``inf``, ``nan``, outside
  ``[range_min, range_max]``, REP-117) is ``inf``, and so is a beam **at** ``range_max``: the
  converted CARMEN logs store "no return" as the maximum range (ACES: 11,139 beams at exactly
  50.0 m; Intel stores 81.83 m, beyond its 80 m ``range_max``).
* the odometry: ``nav_msgs/Odometry`` on ``odom_topic``, the pose of its ``child_frame_id``
  (the base frame) in its header's frame: x, y (m) and the yaw of the quaternion (rad); z, roll
  and pitch are ignored. Sorted by header stamp, repeated stamps dropped (the first kept). A
  bag without ``odom_topic`` (or without a message on it) has no odometry (empty arrays);
  odometry of several child frames is refused.
* the laser's mount: the scans' ``header.frame_id`` in the base frame, composed from the
  ``/tf_static`` transforms (through intermediate frames: the two frames' paths up to a common
  ancestor); the identity when ``/tf_static`` does not connect them (or the bag has none).
  Without odometry (or with an empty ``child_frame_id``) the base frame is the root of the
  laser's static tree. A mount tilted more
  than :data:`MAX_MOUNT_TILT_DEG` from level (roll/pitch, or an upside-down laser) is refused.
  ``/tf`` (dynamic) transforms are not read.

Every failure a file can cause is one :class:`~slam_uav.errors.UserError` line: a missing or
unreadable bag, a missing scan topic, a topic of another type, a scan or pose beyond the
limits (:mod:`slam_uav.limits`: :data:`~slam_uav.limits.MAX_SCAN_BEAMS` a scan,
:data:`~slam_uav.limits.MAX_LOG_BEAMS` and :data:`~slam_uav.limits.MAX_LOG_RECORDS` a log,
coordinates, stamps).
"""

from __future__ import annotations

import math
import os
from array import array
from typing import Any

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.laser_log import (
    LaserLog,
    first_coordinate_problem,
    odometry_track,
    scan_problem,
    sorted_scans,
)
from slam_uav.io.ros2_bag_reader import Ros2BagReader, StaticFrame, one_line, scan_from_msg
from slam_uav.limits import (
    MAX_LOG_BEAMS,
    MAX_LOG_RECORDS,
    check_log_count,
    check_scan_beams,
)
from slam_uav.types import LidarScan

SCAN_TYPE = "sensor_msgs/msg/LaserScan"
ODOM_TYPE = "nav_msgs/msg/Odometry"
TF_TYPE = "tf2_msgs/msg/TFMessage"
MAX_MOUNT_TILT_DEG = 1.0
"""A laser tilted more than this from level (deg) sees the floor or over the walls: refused."""


def read_laser_bag(
    path: str | os.PathLike[str], scan_topic: str = "/scan", odom_topic: str = "/odom"
) -> LaserLog:
    """The 2D LIDAR log in the ROS 1 or ROS 2 bag ``path`` (see the module docstring): scans
    of ``scan_topic``, odometry of ``odom_topic`` (none when the bag lacks the topic), the
    laser's mount from ``/tf_static``. :class:`UserError` (one line) for a bad bag."""
    with Ros2BagReader(path) as bag:
        topics = bag.topics()
        bag.require(scan_topic, SCAN_TYPE)
        has_odom = topics.get(odom_topic, ("", 0))[1] > 0  # an empty topic: no odometry
        if has_odom:
            bag.require(odom_topic, ODOM_TYPE)
        counts = [topics[scan_topic][1], topics[odom_topic][1] if has_odom else 0]
        check_log_count(max(counts), MAX_LOG_RECORDS, "messages of a topic", f"bag {bag.path}")
        scans, odom, frames = _read_topics(bag, scan_topic, odom_topic if has_odom else None)
        laser_frames = sorted({frame for _, frame in scans})
        if len(laser_frames) > 1:
            raise UserError(f"bag {bag.path}: {scan_topic} scans in several frames {laser_frames}")
        mount = _laser_mount(bag, laser_frames[0] if scans else "", frames)
        kind = "ROS 2 bag" if bag.is_ros2 else "ROS 1 bag"
        odom_name = odom_topic if has_odom else "no odometry"
    odom_t, odom_xy_yaw = odometry_track(odom[0], odom[1], f"bag {bag.path}")
    return LaserLog(
        scans=sorted_scans([s for s, _ in scans]),
        odom_t=odom_t,
        odom_xy_yaw=odom_xy_yaw,
        laser_mount_xy_yaw=mount,
        source=f"{bag.path.name} ({kind}, {scan_topic}, {odom_name})",
    )


def _read_topics(
    bag: Ros2BagReader, scan_topic: str, odom_topic: str | None
) -> tuple[list[tuple[LidarScan, str]], tuple[np.ndarray, np.ndarray], set[str]]:
    """One pass over the bag: ``[(scan, frame_id)]``, the odometry ``(t (M,), xy_yaw (M, 3))``
    as read, and the odometry's child frames."""
    scans: list[tuple[LidarScan, str]] = []
    odom = array("d")  # t, x, y, yaw: compact while the bag is read
    frames: set[str] = set()
    beams = 0
    for topic, ns, msg in bag.messages(*{scan_topic, odom_topic} - {None}):
        where = f"bag {bag.path}: {topic} message at {ns / 1e9:.6f} s"
        try:
            if topic == scan_topic:
                scans.append(_scan(msg, where))
                beams += scans[-1][0].ranges_m.size
                check_log_count(beams, MAX_LOG_BEAMS, "beams", f"bag {bag.path}")
            else:
                odom.extend(_odom_row(msg))
                if msg.child_frame_id:  # an empty child frame names no base frame
                    frames.add(str(msg.child_frame_id))
        except (AttributeError, TypeError, ValueError, OverflowError) as exc:
            raise UserError(f"{where} is not a valid message: {one_line(exc)}") from None
    table = np.frombuffer(odom, dtype=np.float64).reshape(-1, 4)
    return scans, (table[:, 0].copy(), table[:, 1:].copy()), frames


def _scan(msg: Any, where: str) -> tuple[LidarScan, str]:
    """A LaserScan as a :class:`LidarScan` (a beam at ``range_max`` is no return) and its
    frame; :class:`UserError` for a scan beyond the limits."""
    check_scan_beams(len(msg.ranges), where)
    scan = scan_from_msg(msg)
    scan.ranges_m[scan.ranges_m >= scan.range_max_m] = np.inf
    if problem := scan_problem(scan):
        raise UserError(f"{where}: {problem}")
    return scan, str(msg.header.frame_id)


def _odom_row(msg: Any) -> tuple[float, float, float, float]:
    """``(t s, x m, y m, yaw rad)`` of an Odometry message (yaw of the quaternion, which need
    not be normalised; a zero quaternion reads as yaw 0)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), q.w**2 + q.x**2 - q.y**2 - q.z**2)
    stamp = msg.header.stamp
    return (stamp.sec * 10**9 + stamp.nanosec) / 1e9, float(p.x), float(p.y), yaw


def _laser_mount(bag: Ros2BagReader, laser_frame: str, base_frames: set[str]) -> np.ndarray:
    """The laser frame in the base frame ``(x m, y m, yaw rad)`` from ``/tf_static`` (module
    docstring); :class:`UserError` for several base frames or a tilted mount."""
    if "/tf_static" not in bag.topics():
        return np.zeros(3)
    bag.require("/tf_static", TF_TYPE)
    try:
        frames = bag.static_frames()
    except (AttributeError, TypeError, ValueError) as exc:
        raise UserError(f"bag {bag.path}: /tf_static is not valid: {one_line(exc)}") from None
    if len(base_frames) > 1:
        raise UserError(f"bag {bag.path}: the odometry moves several frames {sorted(base_frames)}")
    base = next(iter(base_frames), None)
    laser_in_root = _ancestors(laser_frame, frames, bag)
    if base is None:  # no odometry: the laser in the root of its static tree
        base = list(laser_in_root)[-1]
    base_in_root = _ancestors(base, frames, bag)
    common = next((f for f in laser_in_root if f in base_in_root), None)
    if common is None:
        return np.zeros(3)
    mount = np.linalg.inv(base_in_root[common]) @ laser_in_root[common]
    return _planar(mount, f"bag {bag.path}: the mount of {laser_frame!r} in {base!r}")


def _ancestors(frame: str, frames: dict[str, StaticFrame], bag: Ros2BagReader) -> dict:
    """``{ancestor: 4x4 pose of frame in ancestor}`` from ``frame`` itself (the identity) up
    to the root of its static tree, in that order; :class:`UserError` for a cycle."""
    out = {frame: np.eye(4)}
    pose = np.eye(4)
    while frame in frames:
        link = frames[frame]
        pose = _matrix(link, bag) @ pose
        frame = link.parent
        if frame in out:
            raise UserError(f"bag {bag.path}: /tf_static has a cycle through {frame!r}")
        out[frame] = pose
    return out


def _matrix(link: StaticFrame, bag: Ros2BagReader) -> np.ndarray:
    """The 4x4 transform of a static frame (m; its quaternion normalised)."""
    q = np.asarray(link.quaternion_xyzw, dtype=np.float64)
    norm = float(np.linalg.norm(q))
    if not (math.isfinite(norm) and norm > 1e-9):
        raise UserError(f"bag {bag.path}: /tf_static {link.parent!r} has a non-rotation {q}")
    x, y, z, w = q / norm
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = link.translation_m
    return m


def _planar(mount: np.ndarray, what: str) -> np.ndarray:
    """``(x, y, yaw)`` of a 4x4 mount; :class:`UserError` unless its z axis is within
    :data:`MAX_MOUNT_TILT_DEG` of the base's (the laser scans the base's plane)."""
    tilt_deg = math.degrees(math.acos(float(np.clip(mount[2, 2], -1.0, 1.0))))
    if tilt_deg > MAX_MOUNT_TILT_DEG:
        raise UserError(
            f"{what} is tilted {tilt_deg:.3g} deg from level (more than "
            f"{MAX_MOUNT_TILT_DEG:g} deg: not a planar scan of the base's plane)"
        )
    xy_yaw = np.array([mount[0, 3], mount[1, 3], math.atan2(mount[1, 0], mount[0, 0])])
    if problem := first_coordinate_problem(xy_yaw[:2]):
        raise UserError(f"{what}: {problem}")
    return xy_yaw
