"""Replay a ROS 2 bag through the live estimator (``slam-uav replay bag FILE``).

A thin driver, like :mod:`slam_uav.mission.replay`: read the bag (:mod:`slam_uav.io.ros2_bag`),
hand its ``/imu``, ``/altitude``, ``/scan`` and ``/uwb`` messages to an
:class:`~slam_uav.slam.estimator.Estimator` in record-time order (within one record time in the
mission's order: IMU, sonar, scan, UWB, as :func:`slam_uav.mission.vehicle.feed_estimator`
does), evaluate, write the outputs (atomically).

What the estimator is given besides the messages: the anchors (``/uwb/anchors``, else the
``map -> uwb_anchor_<id>`` static frames) and the sensors' mounts (``base_link -> laser |
sonar | uwb_tag`` on ``/tf_static``; a mount the bag lacks is taken at ``base_link``). Without
anchors the UWB ranges are not used; without ``/altitude`` the height is unknown, and the
estimator takes no UWB range either (it needs the tag's height). ``/scan`` and ``/imu`` are
required.

The ground truth (``map -> base_link_truth`` on ``/tf``, present in the bags this project
writes) is read for evaluation only: the ATE is the planar RMSE of the keyframes against it,
interpolated at the keyframe times, without alignment, and only once the estimate is in the
world (``map``) frame. A bag of this project replays close to its live run, not bit for bit:
LaserScan ranges and angles are float32 on the wire, stamps are whole nanoseconds.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slam_uav.config import Config
from slam_uav.errors import UserError
from slam_uav.eval.trajectory_metrics import ate_rmse
from slam_uav.io.atomic import atomic_write_text
from slam_uav.io.map_server import write_map
from slam_uav.io.ros2_bag import (
    BASE,
    LASER,
    MAP,
    SONAR,
    TAG,
    TOPIC_TYPES,
    TRUTH,
)
from slam_uav.io.ros2_bag_reader import (
    FrameTrack,
    Ros2BagReader,
)
from slam_uav.io.tum import write_tum
from slam_uav.slam.estimator import Estimator
from slam_uav.types import Altitude, ImuSample, LidarScan, UwbEpoch

Progress = Callable[[float, float], None]
"""``progress(sim time replayed s, bag duration s)``, called once per replayed second."""


@dataclass(frozen=True)
class _BagSetup:
    """What the estimator and the evaluation take from the bag besides the sensor stream."""

    anchors: dict[int, np.ndarray]
    mounts: dict[str, np.ndarray]  # laser / sonar / uwb_tag offsets, body frame, m
    mounts_found: list[str]  # the mounts /tf_static gave
    truth: FrameTrack | None
    topics: dict[str, int]
    duration_s: float


def run_bag_replay(
    bag: str | Path,
    out_dir: str | Path,
    cfg: Config | None = None,
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Replay ``bag`` through the estimator (``cfg``: the config, its ``slam`` and ``grid``
    sections matter; default the defaults) and write ``results.json``,
    ``trajectory_est.tum`` (keyframes, map frame), ``trajectory_gt.tum`` (when the bag holds
    the truth) and ``map.pgm`` + ``map.yaml`` into ``out_dir``; returns the results.
    :class:`UserError` for a missing or unreadable bag, or one without ``/scan`` or ``/imu``."""
    wall0 = time.perf_counter()
    cfg = cfg if cfg is not None else Config()
    with Ros2BagReader(bag) as reader:
        reader.require("/scan", TOPIC_TYPES["/scan"])
        reader.require("/imu", TOPIC_TYPES["/imu"])
        _prepare_out_dir(Path(out_dir))  # before the work: an unwritable folder fails now
        setup = _setup(reader)
        m = setup.mounts
        est = Estimator(cfg, setup.anchors, m[LASER], m[SONAR], m[TAG], use_uwb=bool(setup.anchors))
        counts = _feed(reader, est, setup, progress)
    est.finish()
    wall = time.perf_counter() - wall0
    results = _results(Path(bag), est, setup, counts, wall)
    _write_outputs(Path(out_dir), est, setup.truth, results)
    return results


def _prepare_out_dir(out: Path) -> None:
    """Create ``out``; :class:`UserError` when that is impossible (no physics imported here:
    the replay runs without the simulator)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"cannot create output folder {out}: {exc.strerror or exc}") from None


def _setup(reader: Ros2BagReader) -> _BagSetup:
    statics = reader.static_frames()
    mounts, found = {}, []
    for frame in (LASER, SONAR, TAG):
        s = statics.get(frame)
        if s is not None and s.parent == BASE:
            mounts[frame] = s.translation_m
            found.append(frame)
        else:
            mounts[frame] = np.zeros(3)
    topics = {name: count for name, (_, count) in reader.topics().items()}
    return _BagSetup(
        reader.anchors(),
        mounts,
        found,
        reader.frame_track(MAP, TRUTH),
        topics,
        reader.duration_s,
    )


def _feed(
    reader: Ros2BagReader, est: Estimator, setup: _BagSetup, progress: Progress | None
) -> dict[str, int]:
    """Every sensor message to the estimator; counts of what it was given."""
    counts = {"scans_used": 0, "imu_samples": 0, "altitude_readings": 0, "uwb_ranges": 0}
    t_first, next_report = None, 1.0
    for t, msgs in reader.sensor_stream(setup.anchors):
        for msg in msgs:
            if isinstance(msg, ImuSample):
                est.on_imu(msg)
                counts["imu_samples"] += 1
            elif isinstance(msg, Altitude):
                est.on_altitude(msg)
                counts["altitude_readings"] += 1
            elif isinstance(msg, LidarScan):
                est.on_scan(msg)
                counts["scans_used"] += 1
            elif isinstance(msg, UwbEpoch):
                est.on_uwb(msg)
                counts["uwb_ranges"] += len(msg.ranges)
        t_first = t if t_first is None else t_first
        if progress is not None and t - t_first >= next_report:
            progress(t - t_first, setup.duration_s)
            next_report += 1.0
    return counts


def _results(
    bag: Path, est: Estimator, setup: _BagSetup, counts: dict[str, int], wall_s: float
) -> dict[str, Any]:
    """``results.json``: what was replayed, what the estimator made of it, the ATE."""
    kf = est.trajectory()
    stats = est.stats()
    truth = setup.truth
    ate = None
    if truth is not None and est.map_frame == "world" and len(kf):
        ate = round(ate_rmse(kf.times_s, kf.poses[:, :2], truth.t, truth.xyz[:, :2]), 4)
    return {
        "bag": str(bag),
        "topics": setup.topics,
        "sim_time_s": round(setup.duration_s, 3),
        **counts,
        "anchors": len(setup.anchors),
        "mounts_from_tf_static": setup.mounts_found,
        "keyframes": len(kf),
        "loop_closures": stats.loop_closures_accepted,
        "map_frame": est.map_frame,
        "truth_frame": TRUTH if truth is not None else None,
        "ate_rmse_m": ate,
        "evaluation": "planar RMSE of the keyframes against the bag's map -> base_link_truth "
        "interpolated at the keyframe times, no alignment; null without truth or without the "
        "world alignment",
        "wall_time_s": round(wall_s, 3),
        "real_time_factor": round(setup.duration_s / wall_s, 3) if wall_s > 0 else None,
    }


def _write_outputs(
    out: Path, est: Estimator, truth: FrameTrack | None, results: dict[str, Any]
) -> None:
    """The trajectories, the map and ``results.json``, each written atomically."""
    kf = est.trajectory()
    if len(kf):
        xyz = np.column_stack((kf.poses[:, :2], kf.heights_m))
        write_tum(out / "trajectory_est.tum", kf.times_s, xyz, _yaw_quats(kf.poses[:, 2]))
        grid = est.grid
        write_map(out, grid.values(), grid.origin_xy_m, grid.resolution_m)
    if truth is not None:
        write_tum(out / "trajectory_gt.tum", truth.t, truth.xyz, truth.quat_xyzw)
    atomic_write_text(out / "results.json", json.dumps(results, indent=2) + "\n")


def _yaw_quats(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw quaternions of rotations by ``yaw`` (rad) about +z."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zeros = np.zeros_like(half)
    return np.column_stack((zeros, zeros, np.sin(half), np.cos(half)))
