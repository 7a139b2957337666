"""What a planner sees and what it returns.

Every planner reads a :class:`NavInput` (the estimated pose, the estimated occupancy grid and
the latest LIDAR scan, all in the *map frame* of the estimator) and returns a
:class:`~slam_uav.types.VelocityCommand` in that frame (the scripted tour,
:mod:`slam_uav.nav.tour`, returns position setpoints). Nothing here knows the simulator or
the estimator's internals; the mission builds the input from the estimator's outputs.

The map frame can change once, when the estimator aligns its odometry frame with the world
(UWB anchors). The mission then calls :meth:`Planner.reframe` with the pose of the old frame
in the new one, and every remembered position is carried across.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from slam_uav.config import Section
from slam_uav.grid import OccupancyGrid
from slam_uav.types import LidarScan, Pose2, Setpoint


@dataclass(frozen=True, slots=True)
class ScanView:
    """A LIDAR scan seen from the body centre (body frame, level, m / rad).

    ``bearings_rad[i]`` and ``ranges_m[i]`` are the direction and distance of beam ``i``'s
    return from the body centre (the sensor sits at ``lidar_offset_xy`` in the body frame);
    beams without a return have ``ranges_m = inf`` and the bearing of the beam itself.
    ``points_xy`` (N, 2) are the finite returns.
    """

    t: float
    bearings_rad: np.ndarray
    ranges_m: np.ndarray
    points_xy: np.ndarray

    @staticmethod
    def from_scan(scan: LidarScan, lidar_offset_xy: np.ndarray) -> ScanView:
        angles = scan.angles_rad
        r = np.asarray(scan.ranges_m, dtype=float)
        finite = np.isfinite(r)
        rr = np.where(finite, r, 0.0)
        off = np.asarray(lidar_offset_xy, dtype=float)[:2]
        x = off[0] + rr * np.cos(angles)
        y = off[1] + rr * np.sin(angles)
        bearings = np.where(finite, np.arctan2(y, x), angles)
        ranges = np.where(finite, np.hypot(x, y), np.inf)
        return ScanView(scan.t, bearings, ranges, np.column_stack((x[finite], y[finite])))

    def min_range_in(self, lo_rad: float, hi_rad: float) -> float:
        """Nearest return with a bearing in ``[lo_rad, hi_rad]`` (body frame), m; inf if none."""
        sel = (self.bearings_rad >= lo_rad) & (self.bearings_rad <= hi_rad)
        return float(self.ranges_m[sel].min()) if sel.any() else math.inf


@dataclass(frozen=True, slots=True)
class TeamView:
    """What a vehicle knows of its teammates (map frame = the shared world frame, m).

    One row per teammate heard from: its id, the position it last reported, how old that
    report is (s) and the goal it claimed (``nan`` rows where it claimed none). A planner
    that coordinates reads it; one that does not may ignore it (the safety layer keeps the
    vehicles apart either way)."""

    me: int
    ids: np.ndarray  # (M,) int
    positions_xy: np.ndarray  # (M, 2)
    ages_s: np.ndarray  # (M,)
    goals_xy: np.ndarray  # (M, 2), nan: no claim

    @staticmethod
    def empty(me: int) -> TeamView:
        z = np.zeros((0, 2))
        return TeamView(me, np.zeros(0, dtype=int), z, np.zeros(0), z.copy())

    def claimed_goals(self, higher_priority_only: bool = False) -> np.ndarray:
        """The teammates' claimed goals (K, 2); only those of lower ids (higher priority)
        with ``higher_priority_only``."""
        ok = np.isfinite(self.goals_xy).all(axis=1)
        if higher_priority_only:
            ok &= self.ids < self.me
        return self.goals_xy[ok]


@dataclass(frozen=True, slots=True)
class NavInput:
    """Everything a planner may know at time ``t`` (map frame)."""

    t: float
    pose: Pose2
    covariance: np.ndarray
    altitude_m: float
    scan: ScanView | None
    grid: OccupancyGrid
    #: the map frame will not change again: the estimator has aligned its odometry with the
    #: world, or has flown far enough to know it cannot (a planner may declare the map
    #: explored only then; see :mod:`slam_uav.nav.verdict`)
    frame_settled: bool = True
    #: the teammates, in a team run once this vehicle's map frame is the shared one
    team: TeamView | None = None


@dataclass
class NavVisuals:
    """What a planner wants drawn (map frame, m): candidate targets, its path, its goal."""

    frontiers_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    path_xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    goal_xy: np.ndarray | None = None


class Planner(Protocol):
    """The one entry point is :meth:`step`. ``stops`` counts destinations reached (the paper's
    stop points); ``done`` is set with a ``done_reason`` when the planner ends the run.

    A planner class also names itself (``name``: its config section is ``nav.<name>``) and
    its section's schema (``config_type``, a :class:`~slam_uav.config.Section` subclass), and
    is built as ``cls(cfg, altitude_m)``; :mod:`slam_uav.nav.registry` finds and checks it."""

    name: ClassVar[str]
    config_type: ClassVar[type[Section]]
    stops: int
    done: bool
    done_reason: str | None

    def step(self, inp: NavInput) -> Setpoint: ...

    def reframe(self, old_in_new: np.ndarray) -> None: ...

    def visuals(self) -> NavVisuals: ...

    def stats(self) -> dict[str, Any]:
        """The planner's counters for ``results.json``'s ``nav_stats`` (JSON values)."""
        ...


def timing_stats(prefix: str, ms: list[float]) -> dict[str, float]:
    """``{prefix}_ms_median`` and ``{prefix}_ms_p95`` of durations ``ms`` (none if empty)."""
    if not ms:
        return {}
    a = np.asarray(ms)
    return {
        f"{prefix}_ms_median": round(float(np.median(a)), 3),
        f"{prefix}_ms_p95": round(float(np.percentile(a, 95)), 3),
    }


def wrap_angle(a: float) -> float:
    """``a`` wrapped to ``[-pi, pi)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def transform_xy(pose: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Points ``xy`` (N, 2) of a frame whose pose is ``pose`` (x, y, yaw), expressed outside it."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.column_stack(
        (pose[0] + c * xy[:, 0] - s * xy[:, 1], pose[1] + s * xy[:, 0] + c * xy[:, 1])
    )


def heading_command(pose: Pose2, yaw_target_rad: float, gain: float, max_rate_rps: float) -> float:
    """Yaw rate (rad/s) that turns ``pose`` toward ``yaw_target_rad``, P control, limited."""
    rate = gain * wrap_angle(yaw_target_rad - pose.yaw)
    return max(-max_rate_rps, min(max_rate_rps, rate))
