"""The long-mission benchmark's driver: explore with ``target``, then patrol for ever.

A planner plugin (``--nav benchmarks.patrol:PatrolPlanner`` from the repository root): it
flies the built-in target planner until that declares the map explored (or gives up), then
re-flies the exploration's own track (its estimated positions, one every ``min_leg_m``), in the
order it flew them and round again, each leg an A* path on the ESTIMATED map (the planning
lattice of the target planner's settings). The track, not the destinations reached: on the
60 m x 60 m office the destinations listed as visited left a route of one point (the target
planner does not list the spots of its explored check's approaches), and the patrol turned on
the spot for the last 920 s of the hour. Like every planner it reads only the estimated pose
and map: ground truth stays with the evaluation. It never ends the run itself (the time limit does).

Frames: the estimator's map frame, m; times sim s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from slam_uav.config import TargetConfig
from slam_uav.nav.astar import astar
from slam_uav.nav.base import NavInput, NavVisuals, transform_xy
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.target import TargetPlanner, follow_path
from slam_uav.types import VelocityCommand


class PatrolConfig(TargetConfig):
    """The section ``nav.patrol``: the target planner's keys, and the patrol's own."""

    leg_timeout_s: float = Field(
        120.0, gt=0.0, le=3600.0, description="a patrol leg not flown by then is skipped"
    )
    min_leg_m: float = Field(
        2.0, ge=0.0, le=100.0, description="route points nearer than this to the last are merged"
    )


class PatrolPlanner:
    """``target`` until explored, then the exploration's destinations round and round."""

    name = "patrol"
    config_type = PatrolConfig

    def __init__(self, cfg: PatrolConfig, altitude_m: float) -> None:
        self.cfg, self.altitude_m = cfg, altitude_m
        self.explorer = TargetPlanner(cfg, altitude_m)
        self.route = np.zeros((0, 2))  # the patrol's points, map frame, m
        self.track: list[np.ndarray] = []  # the exploration's positions, min_leg_m apart
        self.next_point = 0
        self.path = np.zeros((0, 2))
        self.leg_start_t = 0.0
        self.laps = self.legs = self.skipped = 0
        self.patrol_start_t: float | None = None
        self.done, self.done_reason = False, None  # never: the time limit ends the run

    @property
    def stops(self) -> int:
        return self.explorer.stops + self.legs

    def step(self, inp: NavInput) -> VelocityCommand:
        if self.patrol_start_t is None:
            here = np.array([inp.pose.x, inp.pose.y])
            if not self.track or math.dist(here, self.track[-1]) >= self.cfg.min_leg_m:
                self.track.append(here)
            cmd = self.explorer.step(inp)
            if not self.explorer.done:
                return cmd
            self._start_patrol(inp)
        return self._patrol(inp)

    def _start_patrol(self, inp: NavInput) -> None:
        self.patrol_start_t = inp.t
        self.route = np.array(self.track).reshape(-1, 2)

    def _patrol(self, inp: NavInput) -> VelocityCommand:
        here = np.array([inp.pose.x, inp.pose.y])
        if len(self.route) == 0:
            return VelocityCommand(0.0, 0.0, self.altitude_m, 0.0, "world")
        reached = len(self.path) and math.dist(self.path[-1], here) < self.cfg.reach_tolerance_m
        late = inp.t - self.leg_start_t > self.cfg.leg_timeout_s
        if not len(self.path) or reached or late:
            self.legs += bool(reached)
            self.skipped += bool(late and not reached and len(self.path))
            self.path = self._next_leg(inp, here)
            if not len(self.path):
                rate = self.cfg.max_yaw_rate_rps  # nothing to fly to now: look around
                return VelocityCommand(0.0, 0.0, self.altitude_m, rate, "world")
        cfg = self.cfg

        def speed(path: np.ndarray, heading: float) -> float:
            return cfg.speed_mps

        cmd, self.path = follow_path(inp, here, self.path, cfg, self.altitude_m, speed)
        return cmd

    def _next_leg(self, inp: NavInput, here: np.ndarray) -> np.ndarray:
        """A* to the next route point (skipping the ones it cannot reach this time)."""
        pg = PlanningGrid(inp.grid, self.cfg.planning_resolution_m, self.cfg.clearance_m)
        start = pg.nearest_flyable(here, pg.required_clearance_m)
        self.leg_start_t = inp.t
        for _ in range(len(self.route)):
            goal = self.route[self.next_point]
            self.next_point = (self.next_point + 1) % len(self.route)
            self.laps += self.next_point == 0
            rows, cols = pg.cell_of(goal[None, :])
            if start is None or not pg.inside(rows, cols).all():
                continue
            cells = astar(pg.flyable, start, (int(rows[0]), int(cols[0])))
            if cells is not None and len(cells) > 1:
                pts = pg.centre_of(*np.array(cells).T)[::3]
                return np.vstack([pts, goal[None, :]])
        return np.zeros((0, 2))

    def reframe(self, old_in_new: np.ndarray) -> None:
        self.explorer.reframe(old_in_new)
        if self.track:
            self.track = list(transform_xy(old_in_new, np.array(self.track)))
        if len(self.route):
            self.route = transform_xy(old_in_new, self.route)
        if len(self.path):
            self.path = transform_xy(old_in_new, self.path)

    def visuals(self) -> NavVisuals:
        if self.patrol_start_t is None:
            return self.explorer.visuals()
        return NavVisuals(path_xy=self.path, goal_xy=self.path[-1] if len(self.path) else None)

    def stats(self) -> dict[str, Any]:
        return {
            "patrol_start_s": self.patrol_start_t,
            # why the exploration ended ("explored", "unreachable"): a patrol that starts with
            # the office half covered says which
            "explore_done_reason": self.explorer.done_reason,
            "patrol_route_points": len(self.route),
            "patrol_laps": self.laps,
            "patrol_legs": self.legs,
            "patrol_legs_skipped": self.skipped,
        }
