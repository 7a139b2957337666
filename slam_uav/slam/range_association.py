"""Range association: which UWB range goes to which keyframe, and which is dropped.

A range is buffered with the odometry pose of its time and the newest scan (for the NLOS
check). When the keyframe after it exists it is attached to the keyframe nearest in time,
with a lever arm = the tag offset plus the odometry motion between that keyframe and the
range's time (so a range taken between keyframes is modelled where it was taken).

Before it is attached a range passes two checks, the same for the ranges buffered before the
world alignment and for those after:

* NLOS: the LIDAR scan of its time, or in the scanner's blind zone the map, shows a wall
  between the vehicle and the anchor (:mod:`slam_uav.slam.nlos`);
* the innovation gate: a non-line-of-sight range reads long by 0.2–1.5 m and would drag the
  estimate even through a robust kernel when a room sees many anchors through walls, so
  ranges reading more than ``range_gate_sigmas`` combined sigmas (range noise and the
  current position uncertainty) LONGER than predicted are dropped. The gate is one-sided on
  purpose: nothing makes a radio read short, so a short range always carries information,
  and an estimate that is off can still be pulled back by the ranges that disagree with it
  (a two-sided gate would lock it out).

The association never reads the ``los`` flag of a range (that is the simulator's secret).
Frames: poses ``(x, y, yaw)`` in the world frame unless named ``odom``; metres, radians, s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from slam_uav.config import SlamConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import range_model
from slam_uav.slam.front_end import KeyframeRecord
from slam_uav.slam.nlos import bearing_sigma, blocked_by_grid, blocked_by_scan
from slam_uav.types import LidarScan, UwbEpoch


@dataclass
class PendingRange:
    """One buffered UWB range."""

    t: float  # sim time of the range, s
    anchor_id: int
    range_m: float
    tag_height_m: float  # tag above the floor at the range's time, m
    scan: LidarScan | None  # the latest scan when the range came (for the NLOS check)
    odom: np.ndarray | None  # body pose in the odometry frame at the range's time


@dataclass(frozen=True)
class RangeFactor:
    """An accepted range, ready for :meth:`PoseGraph.add_range`."""

    keyframe: int
    anchor_id: int
    range_m: float
    tag_height_m: float
    lever_xy_m: np.ndarray  # (2,) tag position at the range's time, keyframe body frame, m


@dataclass(frozen=True)
class PoseSigmas:
    """1-sigma uncertainty of a pose estimate."""

    yaw_rad: float
    position_m: float  # horizontal


def tag_lever_arm(
    kf_odom: np.ndarray, odom_at_range: np.ndarray, tag_offset_body_m: np.ndarray
) -> np.ndarray:
    """The tag's position, when the body was at ``odom_at_range`` (odometry frame), in the
    body frame of the keyframe at ``kf_odom`` (odometry frame), m."""
    rel = se2.between(kf_odom, odom_at_range)
    c, s = math.cos(rel[2]), math.sin(rel[2])
    tx, ty = tag_offset_body_m[0], tag_offset_body_m[1]
    return np.array([rel[0] + c * tx - s * ty, rel[1] + s * tx + c * ty])


class RangeAssociation:
    """Buffers ranges, checks them (NLOS, innovation gate) and attaches the rest to keyframes;
    counts what it drops. ``anchors``: id -> (3,) world position, m."""

    def __init__(
        self, cfg: SlamConfig, anchors: Mapping[int, np.ndarray], tag_offset_body_m: np.ndarray
    ) -> None:
        self._cfg = cfg
        self._anchors = anchors
        self._tag_off = tag_offset_body_m
        self.pending: list[PendingRange] = []
        self.rejected_nlos = 0
        self.rejected_gate = 0
        #: measured minus predicted range of every range that passed the NLOS check, m
        self.innovations_m: list[float] = []

    def buffer(
        self, epoch: UwbEpoch, tag_height_m: float, scan: LidarScan | None, odom: np.ndarray | None
    ) -> None:
        """Keep an epoch's ranges to known anchors until their keyframe exists."""
        for r in epoch.ranges:
            if r.anchor_id in self._anchors:
                self.pending.append(
                    PendingRange(epoch.t, r.anchor_id, r.range_m, tag_height_m, scan, odom)
                )

    def take_pending(self) -> list[PendingRange]:
        """Hand over (and forget) every buffered range (to the world alignment)."""
        out, self.pending = self.pending, []
        return out

    def seen_blocked(
        self,
        r: PendingRange,
        body_world: np.ndarray,
        sigmas: PoseSigmas,
        grid: OccupancyGrid | None,
    ) -> bool:
        """Whether the LIDAR scan, or in its blind zone the map (``grid``, world frame; None:
        no map to ask), shows a wall between the vehicle (at ``body_world``) and the anchor;
        ``sigmas`` of ``body_world`` widen the scan window (:func:`blocked_by_scan`)."""
        a = self._anchors[r.anchor_id]
        d = a[:2] - body_world[:2]
        verdict = None
        if r.scan is not None:
            bearing = math.atan2(d[1], d[0]) - body_world[2]
            distance = math.hypot(d[0], d[1])
            spread = bearing_sigma(sigmas.yaw_rad, sigmas.position_m, distance)
            verdict = blocked_by_scan(r.scan, bearing, distance, spread)
        if verdict is None and grid is not None:
            verdict = blocked_by_grid(grid, body_world[:2], a[:2])
        return bool(verdict)

    def _accepted(
        self,
        r: PendingRange,
        body_world: np.ndarray,
        guess: np.ndarray,
        lever: np.ndarray,
        checks: tuple[PoseSigmas, float, OccupancyGrid | None],
        record_innovation: bool,
    ) -> bool:
        """The NLOS check and the innovation gate of one range taken with the body at
        ``body_world``, attached to a keyframe estimated at ``guess`` with ``lever``;
        ``checks`` = (pose sigmas, combined range sigma m, map)."""
        sigmas, sigma, grid = checks
        if self.seen_blocked(r, body_world, sigmas, grid):
            self.rejected_nlos += 1
            return False
        gate = self._cfg.range_gate_sigmas
        if not gate > 0:
            return True
        predicted = range_model(guess, self._anchors[r.anchor_id], r.tag_height_m, lever)[0]
        if record_innovation:
            self.innovations_m.append(r.range_m - predicted)
        if r.range_m - predicted > gate * sigma:  # one-sided: see the module docstring
            self.rejected_gate += 1
            return False
        return True

    def attach(
        self,
        newest: int,
        keyframes: Mapping[int, KeyframeRecord],
        guesses: Mapping[int, np.ndarray],
        sigmas: PoseSigmas,
        grid: OccupancyGrid,
    ) -> list[RangeFactor]:
        """The buffered ranges taken up to keyframe ``newest``, attached to it or to the one
        before (``guesses``: their current world poses), minus the rejected; newer ranges
        stay buffered."""
        t_new = keyframes[newest].t
        prev = newest - 1 if (newest - 1) in keyframes else newest
        sigma = math.hypot(self._cfg.graph.range_sigma_m, sigmas.position_m)
        keep: list[PendingRange] = []
        out: list[RangeFactor] = []
        for r in self.pending:
            if r.t > t_new:
                keep.append(r)
                continue
            if r.odom is None:
                continue
            k = prev if abs(r.t - keyframes[prev].t) < abs(r.t - t_new) else newest
            kf_odom = keyframes[k].odom_pose
            lever = tag_lever_arm(kf_odom, r.odom, self._tag_off)
            body = se2.compose(guesses[k], se2.between(kf_odom, r.odom))
            if self._accepted(r, body, guesses[k], lever, (sigmas, sigma, grid), True):
                out.append(RangeFactor(k, r.anchor_id, r.range_m, r.tag_height_m, lever))
        self.pending = keep
        return out

    def attach_initial(
        self,
        ranges: list[PendingRange],
        keyframes: Mapping[int, KeyframeRecord],
        world_from_odom: np.ndarray,
        sigmas: PoseSigmas,
        gate_position_sigma_m: float,
        grid: OccupancyGrid,
    ) -> list[RangeFactor]:
        """The ranges buffered before the world alignment ``world_from_odom`` (whose
        uncertainty is ``sigmas``; the gate allows for ``gate_position_sigma_m``), each
        attached to the keyframe nearest in time, minus the rejected (their innovations are
        not recorded)."""
        indices = sorted(keyframes)
        sigma = math.hypot(self._cfg.graph.range_sigma_m, gate_position_sigma_m)
        out: list[RangeFactor] = []
        for r in ranges:
            k = min(indices, key=lambda i: abs(keyframes[i].t - r.t))
            body = se2.compose(world_from_odom, r.odom)
            lever = tag_lever_arm(keyframes[k].odom_pose, r.odom, self._tag_off)
            guess = se2.compose(world_from_odom, keyframes[k].odom_pose)
            if self._accepted(r, body, guess, lever, (sigmas, sigma, grid), False):
                out.append(RangeFactor(k, r.anchor_id, r.range_m, r.tag_height_m, lever))
        return out
