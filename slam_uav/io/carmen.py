"""CARMEN text logs (the SLAM benchmark's original format) into a
:class:`~slam_uav.io.laser_log.LaserLog`. File format only.

A log is plain text or gzip (told by the gzip magic bytes, not the suffix), one message a line,
whitespace-separated; ``ipc_timestamp`` (s) is every message's time (``logger_timestamp``,
the time it was written, is read and checked but not used); units m, rad unless said.

* ``FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp hostname
  logger_timestamp``: a front-laser scan of ``n`` ranges; ``odom_*`` the robot's odometry
  pose (``x y theta``, the laser's pose, which corrected logs overwrite with SLAM output, is not
  used). Beams span the field of view ``fov``: ``angle_min = -fov / 2``, ``angle_increment =
  fov / (n - 1)``, so the first beam looks right (-90°) and the last left (+90°). ``fov`` is
  180° unless a PARAM says otherwise. This is the convention of the benchmark's bags, which were
  converted from these logs: ``intel.bag`` has ``angle_min`` -pi/2 and ``angle_increment``
  pi/179 (0.0175508) for its 180 beams (``aces.bag`` has pi/180: its 180 beams end 1° short of
  +90°).
* ``ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode n
  r1..rn n_remissions [remissions] laser_x laser_y laser_theta robot_x robot_y robot_theta tv
  rv forward_safety side_safety turn_axis ipc_timestamp hostname logger_timestamp``: a scan
  with its own geometry (``angle_min = start_angle``, ``angle_increment = angular_res``, range
  limit ``max_range``); ``robot_*`` the odometry pose; the laser's pose in the robot's
  (``laser`` in ``robot``) is its mount, the median over the log's lines.
* ``ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp``: an odometry pose.
* ``PARAM name value ...``: these names apply to the FLASER lines after them (the mount: the
  values in force at the first FLASER line): ``laser_front_laser_fov`` (deg, 0 < fov <= 360),
  ``laser_front_laser_resolution`` (deg; sets ``fov = resolution * (n - 1)`` when no fov
  PARAM), ``robot_front_laser_max`` (m, default :data:`DEFAULT_MAX_RANGE_M`),
  ``robot_frontlaser_offset`` / ``robot_frontlaser_side_offset`` (m, x forward / y left) and
  ``robot_frontlaser_angular_offset`` (rad): the mount. Other PARAMs are skipped.
* Every other line (NEFF, RAWLASER, RLASER, TRUEPOS, ROBOTLASER2, ``#`` comments, blank) is
  skipped.

A range ``<= 0`` or ``>=`` the maximum range is no return (``inf``). The scans are the
ROBOTLASER1 lines when the log has any, else the FLASER lines, sorted by stamp (file order
among equal stamps); the odometry comes from the ODOM lines when the log has any, else from the
scan lines' odometry poses (``source`` says which), sorted, repeated stamps dropped.

A malformed line (a wrong field count, a word where a number belongs, a non-finite number, a
beam count that is not an integer or beyond :data:`~slam_uav.limits.MAX_SCAN_BEAMS`, a stamp
or a position beyond the limits) is one :class:`~slam_uav.errors.UserError` line naming the
file and the line number; so is a log without scans.
"""

from __future__ import annotations

import math
import os
from array import array
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.laser_log import (
    LaserLog,
    first_coordinate_problem,
    odometry_track,
    scan_problem,
    sorted_scans,
)
from slam_uav.io.text_file import log_lines
from slam_uav.limits import (
    MAX_LOG_BEAMS,
    MAX_LOG_RECORDS,
    check_log_count,
    check_scan_beams,
    coordinate_problem,
    stamp_problem,
)
from slam_uav.types import LidarScan

DEFAULT_FOV_DEG = 180.0
DEFAULT_MAX_RANGE_M = 80.0
"""FLASER's range limit without a ``robot_front_laser_max`` PARAM: the SICK LMS's 80 m (the
Intel bag's ``range_max``; its no-return readings are 81.83 m)."""

_PARAM_BOUNDS = {
    "laser_front_laser_fov": (0.0, 360.0),
    "laser_front_laser_resolution": (0.0, 360.0),
    "robot_front_laser_max": (0.0, 10_000.0),
    "robot_frontlaser_offset": (-10_000.0, 10_000.0),
    "robot_frontlaser_side_offset": (-10_000.0, 10_000.0),
    "robot_frontlaser_angular_offset": (-2 * math.pi, 2 * math.pi),
}
"""The PARAMs honoured and the bounds of their values (those with ``lo = 0`` must be > 0)."""


@dataclass
class _Log:
    """What the lines read so far hold."""

    where: str = ""
    params: dict[str, float] = field(default_factory=dict)
    flaser_mount: np.ndarray | None = None
    scans: dict[str, list[LidarScan]] = field(
        default_factory=lambda: {"FLASER": [], "ROBOTLASER1": []}
    )
    poses: dict[str, array] = field(
        default_factory=lambda: {k: array("d") for k in ("FLASER", "ROBOTLASER1", "ODOM")}
    )
    mounts: array = field(default_factory=lambda: array("d"))
    beams: int = 0
    records: int = 0

    def add_scan(self, kind: str, scan: LidarScan, pose: np.ndarray) -> None:
        if problem := scan_problem(scan):
            raise ValueError(problem)
        self.beams += scan.ranges_m.size
        check_log_count(self.beams, MAX_LOG_BEAMS, "beams", f"{self.where}: the log")
        self.scans[kind].append(scan)
        self.add_pose(kind, scan.t, pose)

    def add_pose(self, kind: str, t: float, pose: np.ndarray) -> None:
        self.records += 1
        check_log_count(self.records, MAX_LOG_RECORDS, "scans and poses", f"{self.where}: the log")
        if problem := coordinate_problem(pose[:2]):
            raise ValueError(f"pose: {problem}")
        self.poses[kind].extend((t, *pose[:3]))


def read_carmen(path: str | os.PathLike[str]) -> LaserLog:
    """The CARMEN log ``path`` (gzip or plain) as a :class:`LaserLog` (see the module
    docstring); :class:`UserError` (one line, with the file and line number) for a bad log."""
    path = Path(path)
    log = _Log()
    for lineno, line in log_lines(path, "CARMEN log"):
        tokens = line.split()
        parse = _PARSERS.get(tokens[0]) if tokens else None
        if parse is None:
            continue
        log.where = f"CARMEN log {path}:{lineno}: {tokens[0]}"
        try:
            parse(log, tokens)
        except (ValueError, OverflowError) as exc:
            raise UserError(f"{log.where}: {' '.join(str(exc).split())[:200]}") from None
    return _finish(log, path)


def _finish(log: _Log, path: Path) -> LaserLog:
    """The :class:`LaserLog` of every line read."""
    kind = "ROBOTLASER1" if log.scans["ROBOTLASER1"] else "FLASER"
    scans = log.scans[kind]
    if not scans:
        raise UserError(f"CARMEN log {path} holds no FLASER or ROBOTLASER1 line")
    odom_kind = "ODOM" if log.poses["ODOM"] else kind
    table = np.frombuffer(log.poses[odom_kind], dtype=np.float64).reshape(-1, 4)
    odom_t, odom_xy_yaw = odometry_track(table[:, 0], table[:, 1:], f"CARMEN log {path}")
    if kind == "ROBOTLASER1":
        m = np.frombuffer(log.mounts, dtype=np.float64).reshape(-1, 3)
        yaw = math.atan2(np.mean(np.sin(m[:, 2])), np.mean(np.cos(m[:, 2])))
        mount = np.array([np.median(m[:, 0]), np.median(m[:, 1]), yaw])
        if problem := first_coordinate_problem(mount[:2]):
            raise UserError(f"CARMEN log {path}: the laser's mount in the robot: {problem}")
    else:
        mount = log.flaser_mount
    odom_from = "ODOM lines" if odom_kind == "ODOM" else f"the {kind} lines' odometry poses"
    if kind == "ROBOTLASER1" and log.scans["FLASER"]:
        odom_from += f"; {len(log.scans['FLASER'])} FLASER lines not read"
    return LaserLog(
        scans=sorted_scans(scans),
        odom_t=odom_t,
        odom_xy_yaw=odom_xy_yaw,
        laser_mount_xy_yaw=mount,
        source=f"{path.name} (CARMEN log, {len(scans)} {kind} scans, odometry from {odom_from})",
    )


def _count(token: str, log: _Log, what: str) -> int:
    """A count field (a non-negative integer within :data:`MAX_SCAN_BEAMS`)."""
    if not (token.isascii() and token.isdigit()):
        raise ValueError(f"the {what} {token[:20]!r} is not a non-negative integer")
    n = int(token)  # at most 1e6 digits (the line limit); Python refuses more than 4,300
    check_scan_beams(n, f"{log.where}: the scan")
    return n


def _numbers(tokens: list[str]) -> np.ndarray:
    """``tokens`` as float64, all finite (ValueError naming the first that is not)."""
    values = np.fromiter(map(float, tokens), dtype=np.float64, count=len(tokens))
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ValueError(f"non-finite value {tokens[bad[0]][:20]!r}")
    return values


def _expect(tokens: list[str], count: int, layout: str) -> None:
    if len(tokens) != count:
        raise ValueError(f"{len(tokens)} fields, expected {count} ({layout})")


def _stamp(t: float) -> float:
    if problem := stamp_problem(t):
        raise ValueError(problem)
    return t


def _ranges(r: np.ndarray, max_range_m: float) -> np.ndarray:
    """Ranges with no return (``<= 0`` or ``>= max_range_m``) as ``inf``."""
    return np.where((r > 0.0) & (r < max_range_m), r, np.inf)


def _flaser(log: _Log, tokens: list[str]) -> None:
    n = _count(tokens[1] if len(tokens) > 1 else "", log, "beam count")
    _expect(tokens, n + 11, "FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc host logger")
    v = _numbers(tokens[2 : n + 9] + tokens[n + 10 :])
    p = log.params
    fov = math.radians(p.get("laser_front_laser_fov", DEFAULT_FOV_DEG))
    if "laser_front_laser_fov" not in p and "laser_front_laser_resolution" in p:
        fov = math.radians(p["laser_front_laser_resolution"]) * max(n - 1, 1)
    max_range = p.get("robot_front_laser_max", DEFAULT_MAX_RANGE_M)
    increment = fov / max(n - 1, 1)
    angle_min = -fov / 2 if n > 1 else 0.0
    ranges = _ranges(v[:n], max_range)
    scan = LidarScan(_stamp(float(v[n + 6])), ranges, angle_min, increment, 0.0, max_range)
    if log.flaser_mount is None:
        names = ("robot_frontlaser_offset", "robot_frontlaser_side_offset")
        names += ("robot_frontlaser_angular_offset",)
        log.flaser_mount = np.array([p.get(k, 0.0) for k in names])
    log.add_scan("FLASER", scan, v[n + 3 : n + 6])


def _robotlaser(log: _Log, tokens: list[str]) -> None:
    n = _count(tokens[8] if len(tokens) > 8 else "", log, "beam count")
    m = _count(tokens[9 + n] if len(tokens) > 9 + n else "", log, "remission count")
    _expect(tokens, n + m + 24, "ROBOTLASER1 ... n r1..rn n_remissions [remissions] ...")
    head = _numbers(tokens[1:8])  # laser_type start_angle fov angular_res max_range ...
    ranges = _numbers(tokens[9 : 9 + n])
    _numbers(tokens[10 + n : 10 + n + m])  # remissions: checked, not used
    tail = _numbers(tokens[10 + n + m : n + m + 22] + tokens[-1:])
    laser, robot = tail[0:3], tail[3:6]
    start, res, max_range = (float(x) for x in head[[1, 3, 4]])
    scan = LidarScan(
        _stamp(float(tail[11])), _ranges(ranges, max_range), start, res, 0.0, max_range
    )
    c, s = math.cos(robot[2]), math.sin(robot[2])
    dx, dy = laser[0] - robot[0], laser[1] - robot[1]
    dyaw = math.remainder(laser[2] - robot[2], 2 * math.pi)
    log.add_scan("ROBOTLASER1", scan, robot)
    log.mounts.extend((c * dx + s * dy, -s * dx + c * dy, dyaw))


def _odom(log: _Log, tokens: list[str]) -> None:
    _expect(tokens, 10, "ODOM x y theta tv rv accel ipc_timestamp hostname logger_timestamp")
    v = _numbers(tokens[1:8] + tokens[9:])
    log.add_pose("ODOM", _stamp(float(v[6])), v[:3])


def _param(log: _Log, tokens: list[str]) -> None:
    if len(tokens) < 3:
        raise ValueError("expected 'PARAM name value ...'")
    bounds = _PARAM_BOUNDS.get(tokens[1])
    if bounds is None:
        return
    value = float(_numbers(tokens[2:3])[0])
    lo, hi = bounds
    if not (lo <= value <= hi and (lo < 0.0 or value > 0.0)):
        raise ValueError(f"{tokens[1]} {value:g} is outside its bounds [{lo:g}, {hi:g}]")
    log.params[tokens[1]] = value


_PARSERS = {"FLASER": _flaser, "ROBOTLASER1": _robotlaser, "ODOM": _odom, "PARAM": _param}
