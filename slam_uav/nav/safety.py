"""The safety layer every planner's command passes through.

A velocity command (map frame) is checked against the obstacles near the vehicle: the LIDAR
returns of the latest scan and the occupied cells of the estimated map within
``map_radius_m`` in every direction (they matter in the scanner's 90-degree blind zone behind
the vehicle; elsewhere they duplicate the scan). For each obstacle point at
distance ``d`` in direction ``u`` (from the body centre) the speed toward it, ``v . u``, may be
at most ``v_ref * clip((d - clearance) / slow_zone, -push, 1)``: full speed far away, zero at
the clearance, a push away inside it, at least ``push_speed * min(1, (clearance - d) /
push_depth)``. The slow zone's slope alone pushes at a few cm/s a few cm inside, which a
gust outruns (wind at 1 m/s with 2 m/s gusts carried map2 start 5 from 0.45 m into a
barrier over 1.3 s while the command pushed at 0.05 m/s). The most violated constraint is
removed by taking the excess off along ``u`` (so a command into a wall is slowed, one at a
glancing angle is deflected along it), a few times over. Work is proportional to the scan.

In a team, each teammate heard from is an obstacle too: the nearest point of a disc of
``team_margin_m`` around its reported position (the LIDAR sees its airframe as well, but not
in the blind zone and not through the report's latency), ``team_yield_margin_m`` for a
teammate of a lower id. Where two vehicles meet, the one of the higher id keeps the larger
distance and so backs off first: the doorway deadlock rule (priority by id).
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import SafetyConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.nav.base import ScanView, TeamView
from slam_uav.types import Pose2, VelocityCommand

PUSH_FRACTION = 0.5
"""Inside the clearance, the vehicle is pushed away at up to this fraction of ``v_ref``."""
MIN_REF_SPEED_MPS = 0.3
PASSES = 4
INSIDE_DISC_M = 0.01
"""A vehicle inside a teammate's disc sees it this near (pushed away at full strength)."""


class SafetyLayer:
    """:meth:`filter` a map-frame :class:`VelocityCommand`; counts how often it intervened."""

    def __init__(self, cfg: SafetyConfig) -> None:
        self.cfg = cfg
        self.interventions = 0
        self.min_obstacle_m = math.inf  # nearest obstacle seen, for the results

    def obstacles_body(
        self,
        pose: Pose2,
        scan: ScanView | None,
        grid: OccupancyGrid | None,
        team: TeamView | None = None,
    ):
        """Obstacle points (N, 2) near the vehicle, body frame (level), m."""
        reach = self.cfg.clearance_m + self.cfg.slow_zone_m
        parts = []
        if scan is not None and len(scan.points_xy):
            near = np.hypot(scan.points_xy[:, 0], scan.points_xy[:, 1]) < reach
            parts.append(scan.points_xy[near])
        if grid is not None and self.cfg.map_radius_m > 0:
            parts.append(_occupied_near(grid, pose, self.cfg.map_radius_m))
        if team is not None and len(team.ids):
            parts.append(self._teammates_body(pose, team, reach))
        if not parts:
            return np.zeros((0, 2))
        return np.vstack(parts)

    def _teammates_body(self, pose: Pose2, team: TeamView, reach: float) -> np.ndarray:
        """Per teammate within ``reach`` of its disc, the disc's nearest point (toward the
        teammate, ``INSIDE_DISC_M`` away when inside the disc), body frame."""
        cfg = self.cfg
        radius = np.where(team.ids < team.me, cfg.team_yield_margin_m, cfg.team_margin_m)
        rel = team.positions_xy - np.array([pose.x, pose.y])
        d = np.hypot(rel[:, 0], rel[:, 1])
        near = (d - radius < reach) & (d > 1e-6)
        if not near.any():
            return np.zeros((0, 2))
        gap = np.maximum(d[near] - radius[near], INSIDE_DISC_M)
        pts = rel[near] / d[near][:, None] * gap[:, None]
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        return np.column_stack((c * pts[:, 0] + s * pts[:, 1], -s * pts[:, 0] + c * pts[:, 1]))

    def filter(
        self,
        cmd: VelocityCommand,
        pose: Pose2,
        scan: ScanView | None,
        grid: OccupancyGrid | None,
        team: TeamView | None = None,
    ) -> VelocityCommand:
        if not self.cfg.enabled or cmd.frame != "world":
            return cmd
        pts = self.obstacles_body(pose, scan, grid, team)
        if len(pts) == 0:
            return cmd
        d = np.hypot(pts[:, 0], pts[:, 1])
        ok = d > 1e-3
        pts, d = pts[ok], d[ok]
        if len(d) == 0:
            return cmd
        self.min_obstacle_m = min(self.min_obstacle_m, float(d.min()))
        u = pts / d[:, None]
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        vb = np.array([c * cmd.vx_mps + s * cmd.vy_mps, -s * cmd.vx_mps + c * cmd.vy_mps])
        v_ref = max(math.hypot(*vb), MIN_REF_SPEED_MPS)
        allowed = self._allowed_speed(d, v_ref)
        changed = False
        for _ in range(PASSES):
            excess = u @ vb - allowed
            i = int(np.argmax(excess))
            if excess[i] <= 1e-6:
                break
            vb = vb - excess[i] * u[i]
            changed = True
        if not changed:
            return cmd
        self.interventions += 1
        vx, vy = c * vb[0] - s * vb[1], s * vb[0] + c * vb[1]
        return VelocityCommand(float(vx), float(vy), cmd.altitude_m, cmd.yaw_rate_rps, "world")

    def _allowed_speed(self, d: np.ndarray, v_ref: float) -> np.ndarray:
        """The largest speed toward each obstacle at distance ``d`` (m) from the body centre,
        m/s (negative: away from it) for a command of reference speed ``v_ref`` m/s."""
        cfg = self.cfg
        allowed = v_ref * np.clip((d - cfg.clearance_m) / cfg.slow_zone_m, -PUSH_FRACTION, 1.0)
        inside = d < cfg.clearance_m
        if cfg.push_speed_mps > 0.0 and inside.any():
            depth = np.minimum((cfg.clearance_m - d[inside]) / cfg.push_depth_m, 1.0)
            allowed[inside] = np.minimum(allowed[inside], -cfg.push_speed_mps * depth)
        return allowed


def _occupied_near(grid: OccupancyGrid, pose: Pose2, radius_m: float) -> np.ndarray:
    """Centres of occupied cells within ``radius_m`` of the pose, body frame (N, 2), m."""
    lo = np.array([[pose.x - radius_m, pose.y - radius_m]])
    hi = np.array([[pose.x + radius_m, pose.y + radius_m]])
    r0, c0 = (int(v[0]) for v in grid.world_to_cell(lo))
    r1, c1 = (int(v[0]) for v in grid.world_to_cell(hi))
    n_rows, n_cols = grid.shape
    r0, c0 = max(r0, 0), max(c0, 0)
    r1, c1 = min(r1, n_rows - 1), min(c1, n_cols - 1)
    if r0 > r1 or c0 > c1:
        return np.zeros((0, 2))
    rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    rows, cols = rows.ravel(), cols.ravel()
    occ = grid.occupied_mask_at(rows, cols)
    if not occ.any():
        return np.zeros((0, 2))
    xy = grid.cell_to_world(rows[occ], cols[occ]) - np.array([pose.x, pose.y])
    xy = xy[np.hypot(xy[:, 0], xy[:, 1]) <= radius_m]
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.column_stack((c * xy[:, 0] + s * xy[:, 1], -s * xy[:, 0] + c * xy[:, 1]))
