"""Which reader a 2D LIDAR log needs, from its content: a ROS 1 bag (``#ROSBAG`` magic), a
ROS 2 bag (an ``.mcap`` / ``.db3`` file or a rosbag2 folder) or a CARMEN text log (plain or
gzip). File format only."""

from __future__ import annotations

import os
from pathlib import Path

from slam_uav.errors import UserError
from slam_uav.io.laser_log import LaserLog

ROS1_MAGIC = b"#ROSBAG"
MCAP_MAGIC = b"\x89MCAP"
SQLITE_MAGIC = b"SQLite format 3"


def log_format(path: Path) -> str:
    """``"bag"`` or ``"carmen"`` for the file or folder at ``path``; UserError if unreadable."""
    if path.is_dir():
        return "bag"
    try:
        with open(path, "rb") as fh:
            head = fh.read(16)
    except OSError as exc:
        raise UserError(f"cannot read log {path}: {exc.strerror or exc}") from None
    if head.startswith((ROS1_MAGIC, MCAP_MAGIC, SQLITE_MAGIC)):
        return "bag"
    return "carmen"


def read_laser_log(
    path: str | os.PathLike[str], scan_topic: str = "/scan", odom_topic: str = "/odom"
) -> LaserLog:
    """Read any supported 2D LIDAR log (topics apply to bags only)."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"log {path} does not exist")
    if log_format(path) == "bag":
        from slam_uav.io.laser_bag import read_laser_bag

        return read_laser_bag(path, scan_topic=scan_topic, odom_topic=odom_topic)
    from slam_uav.io.carmen import read_carmen

    return read_carmen(path)
