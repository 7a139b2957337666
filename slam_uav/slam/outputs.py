"""What the estimator hands out: its public outputs as named, frozen dataclasses.

Frames are said per field: the *map frame* (odometry until the world alignment, world after;
:attr:`Estimator.map_frame`), the world (anchors') frame or the odometry frame. Poses are
``(x m, y m, yaw rad)`` of the body centre; times sim seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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


@dataclass(frozen=True)
class PoseSeries:
    """Timed body poses, in time order (the frame is the method's)."""

    times_s: np.ndarray  # (N,) sim time, s
    poses: np.ndarray  # (N, 3) body pose (x m, y m, yaw rad)


@dataclass(frozen=True)
class TagFixes:
    """Single-epoch trilaterated tag positions (the paper's baseline), world frame."""

    times_s: np.ndarray  # (N,) sim time of the epoch, s
    xy_m: np.ndarray  # (N, 2) tag position, m


@dataclass(frozen=True)
class EstimatorStats:
    """What the estimator did, in counts and timings (for evaluation; no ground truth)."""

    keyframes: int  # keyframes in the graph (0 before the alignment)
    ranges: int  # range factors in the graph
    loop_closures_accepted: int
    loop_closures_rejected: int
    grid_rebuilds: int  # rebuilds of the grid after corrections
    init_yaw_sigma_rad: float  # heading sigma of the world alignment (nan: none)
    isam_update_ms: tuple[float, ...]  # wall time of each iSAM2 update, ms
    scan_ms: tuple[float, ...]  # wall time of each scan's processing, ms
