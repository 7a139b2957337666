"""A complete planner plugin: fly straight to a random frontier cell in sight (README: "Write
your own planner"). From the repository root::

    slam-uav run --world small --nav examples.random_frontier:RandomFrontierPlanner \
        --set nav.random_frontier.speed_mps=0.4

or register it in a package's pyproject.toml and fly ``--nav random_frontier``::

    [project.entry-points."slam_uav.planners"]
    random_frontier = "random_frontier:RandomFrontierPlanner"
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field

from slam_uav.config import Section
from slam_uav.nav.astar import astar
from slam_uav.nav.base import NavInput, NavVisuals, heading_command, transform_xy
from slam_uav.nav.frontiers import frontier_mask
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.types import VelocityCommand


class RandomFrontierConfig(Section):
    """The section ``nav.random_frontier`` (unknown keys are rejected)."""

    seed: int = Field(0, ge=0, description="seed of the picker's random draws")
    speed_mps: float = Field(0.5, gt=0.0, le=2.0)
    clearance_m: float = Field(0.4, gt=0.0, le=2.0, description="kept from occupied cells")
    min_goal_distance_m: float = Field(1.5, ge=0.0, description="nearer frontiers are skipped")
    goal_timeout_s: float = Field(15.0, gt=0.0, description="a goal not reached by then drops")


class RandomFrontierPlanner:
    """Flies an A* path to a random reachable frontier cell; turns on the spot when none."""

    name = "random_frontier"
    config_type = RandomFrontierConfig

    def __init__(self, cfg: RandomFrontierConfig, altitude_m: float) -> None:
        self.cfg, self.altitude_m = cfg, altitude_m
        self.rng = np.random.default_rng(cfg.seed)
        self.path = np.zeros((0, 2))  # waypoints left to the goal, map frame
        self.goal_t, self.stops, self.picks, self.dropped = 0.0, 0, 0, 0
        self.done, self.done_reason = False, None  # this planner never ends the run itself

    def step(self, inp: NavInput) -> VelocityCommand:
        here = np.array([inp.pose.x, inp.pose.y])
        while len(self.path) and math.dist(self.path[0], here) < 0.4:
            self.path = self.path[1:]
            self.stops += not len(self.path)  # the goal reached
        if len(self.path) and inp.t - self.goal_t > self.cfg.goal_timeout_s:
            self.path, self.dropped = self.path[:0], self.dropped + 1
        if not len(self.path):
            self.path = self._pick(inp, here)
        if not len(self.path):  # no frontier it can reach: turn on the spot, look again
            return VelocityCommand(0.0, 0.0, self.altitude_m, 0.5)
        d = self.path[0] - here
        v = self.cfg.speed_mps * d / max(math.hypot(*d), 1e-6)
        rate = heading_command(inp.pose, math.atan2(d[1], d[0]), 1.5, 1.0)
        return VelocityCommand(float(v[0]), float(v[1]), self.altitude_m, rate)

    def _pick(self, inp: NavInput, here: np.ndarray) -> np.ndarray:
        pg = PlanningGrid(inp.grid, 0.1, self.cfg.clearance_m)
        start = pg.nearest_flyable(here, 1.0)
        cells = np.column_stack(np.nonzero(frontier_mask(pg, min_cluster_cells=6)))
        xy = pg.centre_of(cells[:, 0], cells[:, 1])
        ok = (np.hypot(*(xy - here).T) >= self.cfg.min_goal_distance_m) & pg.reachable_from(
            here, xy
        )
        for k in self.rng.permutation(np.flatnonzero(ok))[:5]:
            path = None if start is None else astar(pg.flyable, start, tuple(cells[k]))
            if path:
                self.goal_t, self.picks = inp.t, self.picks + 1
                pts = pg.centre_of(*np.array(path).T)
                return np.vstack([pts[4::4], pts[-1:]])  # every 4th cell and the goal
        return np.zeros((0, 2))

    def reframe(self, old_in_new: np.ndarray) -> None:
        self.path = transform_xy(old_in_new, self.path)

    def visuals(self) -> NavVisuals:
        goal = self.path[-1] if len(self.path) else None
        return NavVisuals(path_xy=self.path, goal_xy=goal)

    def stats(self) -> dict[str, int]:
        return {"picks": self.picks, "goals_dropped": self.dropped}
