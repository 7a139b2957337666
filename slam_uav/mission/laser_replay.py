"""``slam-uav replay laser``: the 2D LIDAR SLAM on a robot's log, scored on the benchmark's
relations when given (issue 19).

Reads the log (a ROS 1 / ROS 2 bag or a CARMEN text log), runs
:class:`~slam_uav.slam.laser_slam.LaserSlam` over its scans (with the wheel odometry as the
front end's prior, or none), and writes into the output folder, each file atomically:
``results.json`` (the relations metric, loop closures, the real-time factor), the robot's
trajectory at every scan (``trajectory.tum``, the map frame), ``map.pgm`` + ``map.yaml`` and
``run.rrd``. Times are the log's stamps (s); poses ``(x, y, yaw)`` m, m, rad.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.errors import UserError
from slam_uav.eval.relations_metric import relations_metric
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.laser_log import LaserLog, Relations
from slam_uav.io.laser_log_reader import read_laser_log
from slam_uav.io.map_server import write_map
from slam_uav.io.relations import read_relations
from slam_uav.io.tum import write_tum
from slam_uav.mission.outputs import prepare_output_dir
from slam_uav.mission.recording import yaw_quaternions
from slam_uav.provenance import git_commit
from slam_uav.slam import se2
from slam_uav.slam.laser_slam import LaserSlam, LaserSlamConfig
from slam_uav.slam.mapping import MapBuilder
from slam_uav.slam.wheel_odometry import despiked
from slam_uav.viz.laser_recording import record_laser_replay

MAX_SCAN_RANGE_M = 30.0
"""Returns beyond this range are not matched or mapped, m: a 1 deg beam spacing leaves points
half a metre apart there, and the benchmark's scanners read up to 50-80 m."""
MIN_SCAN_RANGE_M = 0.1
"""Returns closer than this are the robot itself, m."""
MAP_GRID = GridConfig(resolution_m=0.05, max_update_range_m=MAX_SCAN_RANGE_M, initial_size_m=20.0)
"""The occupancy grid of the replay's map (map.pgm): 5 cm cells."""

ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class LaserReplayOptions:
    """``odometry``: ``"wheel"`` (the log's, as the front end's prior) or ``"none"``;
    ``scan_matcher``: ``"line"`` or ``"kiss"``; ``record``: write ``run.rrd``."""

    odometry: str = "wheel"
    scan_matcher: str = "line"
    scan_topic: str = "/scan"
    odom_topic: str = "/odom"
    record: bool = True


def scan_points(scan, max_range_m: float = MAX_SCAN_RANGE_M) -> np.ndarray:
    """A scan's returns within ``[MIN_SCAN_RANGE_M, max_range_m]`` as ``(N, 2)`` points in the
    laser frame (m), in beam order."""
    r = scan.ranges_m
    ok = np.isfinite(r) & (r >= MIN_SCAN_RANGE_M) & (r <= max_range_m)
    a = scan.angles_rad[ok]
    return np.column_stack((r[ok] * np.cos(a), r[ok] * np.sin(a)))


def laser_odometry(log: LaserLog) -> np.ndarray:
    """The laser frame's wheel-odometry pose at every scan ``(N, 3)`` (odometry frame): the
    base's poses without their spikes (:mod:`slam_uav.slam.wheel_odometry`) interpolated at
    the scan stamps (yaw unwrapped), composed with the mount."""
    t = log.scan_times
    odom_t, odom = despiked(log.odom_t, log.odom_xy_yaw)
    yaw = np.unwrap(odom[:, 2])
    base = np.column_stack(
        [np.interp(t, odom_t, odom[:, k]) for k in range(2)] + [np.interp(t, odom_t, yaw)]
    )
    return np.array([se2.compose(b, log.laser_mount_xy_yaw) for b in base]).reshape(-1, 3)


def run_slam(log: LaserLog, options: LaserReplayOptions, progress: ProgressFn | None = None):
    """The SLAM over every scan; ``(slam, scan times (N,), laser poses (N, 3))``."""
    use_wheel = options.odometry == "wheel"
    if use_wheel and not log.has_odometry:
        raise UserError(f"{log.source}: the log has no odometry (use --odometry none)")
    slam = LaserSlam(LaserSlamConfig(scan_matcher=options.scan_matcher), odometry=use_wheel)
    odom = laser_odometry(log) if use_wheel else None
    n = len(log.scans)
    for i, scan in enumerate(log.scans):
        slam.add_scan(scan.t, scan_points(scan), None if odom is None else odom[i])
        if progress is not None and (i % 200 == 0 or i == n - 1):
            progress(i + 1, n)
    t, poses = slam.finish()
    return slam, t, poses


def build_map(slam: LaserSlam) -> MapBuilder:
    """The occupancy grid from every keyframe's scan at its optimised pose (map frame)."""
    builder = MapBuilder(MAP_GRID)
    for k, pose in enumerate(slam.keyframe_poses):
        if k in slam.scans:
            builder.integrate(pose, slam.scans.get(k).points_xy.astype(np.float64))
    return builder


def _robot_track(laser_poses: np.ndarray, mount: np.ndarray) -> np.ndarray:
    """The base frame's poses from the laser's (``laser = base ∘ mount``)."""
    inv = se2.inverse(mount)
    return np.array([se2.compose(p, inv) for p in laser_poses]).reshape(-1, 3)


def _front_end_robot(slam: LaserSlam, log: LaserLog) -> np.ndarray:
    """The front end's track without the graph (scan matching only), base frame."""
    return _robot_track(slam.front_end_track()[1], log.laser_mount_xy_yaw)


def _odometry_robot(log: LaserLog) -> np.ndarray:
    """The wheel odometry at every scan, base frame."""
    return _robot_track(laser_odometry(log), log.laser_mount_xy_yaw)


def _metric(t: np.ndarray, robot: np.ndarray, relations: Relations | None) -> dict:
    if relations is None:
        return {}
    return relations_metric(t, robot, relations.t1, relations.t2, relations.delta_xy_yaw)


def run_laser_replay(
    log_path: Path,
    out_dir: Path,
    relations_path: Path | None = None,
    options: LaserReplayOptions | None = None,
    progress: ProgressFn | None = None,
) -> dict:
    """Replay one log (see the module docstring); returns the results written."""
    options = options or LaserReplayOptions()
    if options.odometry not in ("wheel", "none"):
        raise UserError(f"--odometry must be wheel or none, not {options.odometry!r}")
    log = read_laser_log(log_path, options.scan_topic, options.odom_topic)
    relations = read_relations(relations_path) if relations_path is not None else None
    if len(log.scans) < 2:
        raise UserError(f"{log.source}: the log holds {len(log.scans)} scan(s), need two")
    prepare_output_dir(out_dir)
    start = time.perf_counter()
    slam, t, laser = run_slam(log, options, progress)
    wall_s = time.perf_counter() - start
    robot = _robot_track(laser, log.laser_mount_xy_yaw)
    builder = build_map(slam)
    results = _results(log, options, slam, t, robot, relations, wall_s)
    if relations is not None:
        results["scan_matching_only"] = _metric(t, _front_end_robot(slam, log), relations)
        if log.has_odometry:
            results["odometry_only"] = _metric(t, _odometry_robot(log), relations)
    results["map_cells_occupied"] = int(builder.grid.occupied_mask().sum())
    _write(out_dir, t, robot, builder, results)
    if options.record:
        record_laser_replay(out_dir / "run.rrd", log, slam, t, laser, builder.grid)
    return results


def _results(log, options, slam, t, robot, relations, wall_s) -> dict:
    out = {
        "log": log.source,
        "odometry": options.odometry,
        "scan_matcher": options.scan_matcher,
        "scans": len(log.scans),
        "duration_s": log.duration_s,
        "keyframes": slam.num_keyframes,
        "loop_closures": len(slam.loops.edges),
        "loop_attempts": slam.loops.attempts,
        "loop_rejections": dict(sorted(slam.loops.rejections.items())),
        "place_candidates": slam.loops.place_candidates,
        "place_closures": slam.loops.place_closures,
        "failed_matches": slam.failed_matches,
        "wall_time_s": wall_s,
        # a log whose stamps are all equal (one test log's are 0) has no duration to compare
        "real_time_factor": (
            log.duration_s / wall_s if wall_s > 0 and log.duration_s > 0 else math.nan
        ),
        "commit": git_commit(),
    }
    if relations is not None:
        out.update(_metric(t, robot, relations))
    return out


def _write(out_dir: Path, t, robot, builder: MapBuilder, results: dict) -> None:
    xyz = np.column_stack((robot[:, :2], np.zeros(len(robot))))
    write_tum(out_dir / "trajectory.tum", t, xyz, yaw_quaternions(robot[:, 2]))
    grid = builder.grid
    write_map(out_dir, grid.values(), grid.origin_xy_m, grid.resolution_m)
    atomic_write_text(out_dir / "results.json", json.dumps(_finite(results), indent=2) + "\n")


def _finite(value):
    """``value`` with every non-finite float (nested) as None: JSON has no NaN."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
