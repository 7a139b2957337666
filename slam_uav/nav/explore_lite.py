"""``--nav explore_lite``: a peer baseline of ROS explore_lite (m-explore, Hörner 2016).

What explore_lite does (``explore.cpp``, ``frontier_search.cpp`` of hrnr/m-explore and its
ROS 2 port, read, not copied), and what this module does the same way:

* every ``1 / planner_frequency_hz`` s (sim time; default 0.33 Hz, the package's launch
  files; the node's own default is 1 Hz) and at once after move_base ends a goal,
  ``makePlan``: the frontier search of :mod:`slam_uav.nav.frontier_search` (cost
  ``potential_scale * min_distance * res - gain_scale * size * res``, defaults 1e-3 and 1.0,
  frontiers under ``min_frontier_size_m`` = 0.5 m dropped; ``orientation_scale`` is 0 and
  unused in the release, so it is left out);
* the goal is the **centroid** of the cheapest frontier whose centroid is not within
  5 cells (``|dx|`` and ``|dy|`` below ``5 * resolution``: 0.5 m on the 0.1 m lattice,
  0.25 m on a usual 0.05 m ROS map) of a blacklisted goal;
* progress: a goal counts as the same when its centroid moved less than 1 cm; a new goal,
  or a ``min_distance`` (robot to the frontier's nearest cell) below the best so far for
  the same goal, is progress (the distance to the frontier's nearest cell, not to the
  centroid, as the original measures it); no progress for ``progress_timeout_s`` (30 s, sim time)
  blacklists the goal and plans again at once;
* the same goal is not sent again (move_base keeps flying it; once move_base has ended it,
  the vehicle waits, as explore_lite does, until the frontier changes or the timeout);
* a goal move_base aborts (no plan) is blacklisted;
* ``stops`` counts goals move_base reached; the goal usually moves on before (every
  re-plan sends the centroid of a frontier the last scans changed), so it stays low;
* no frontier left (``done_reason = "no_frontiers"``) or all of them near blacklisted
  goals (``"all_blacklisted"``): "Exploration stopped". That is explore_lite's early stop;
  there is no look-around or verdict rule (that of ``nav.target`` is not used): the
  evaluator judges completion from the written map.

"move_base" here is a stand-in, and where it differs from ROS's:

* the costmap is the :class:`~slam_uav.nav.planning_grid.PlanningGrid` of ``nav.target``
  (the 0.05 m estimated grid pooled to 0.1 m; occupied if any pooled cell is) with the same
  ``clearance_m`` (0.36 m): a cell is flyable when free and at least that far from every
  occupied cell. That is a hard inscribed radius only: there is no costmap_2d inflation
  layer (no decaying cost beyond it that pushes paths toward the middle of corridors);
* the global planner is the 8-connected A* of :mod:`slam_uav.nav.astar` on flyable cells
  (line-of-sight shortened, as ``nav.target``), not navfn's potential field;
* unknown space: ROS's navfn plans through unknown cells (``allow_unknown``; with
  ``track_unknown_space`` false the global costmap even marks them free) and drives up to
  the centroid, which lies on unknown cells. Here unknown space is never flown into blind:
  the goal is projected to the flyable cell of the vehicle's region nearest to the centroid
  within ``goal_tolerance_m`` (like navfn's ``default_tolerance``); none is an abort;
* the frontier search reads the same lattice (its free / unknown cells, explore_lite on the
  SLAM map, not on the inflated costmap), so cells are 0.1 m, not the map's 0.05 m;
* the local planner (DWA / base_local_planner) is the carrot follower and velocity law of
  ``nav.target`` (carrot ``lookahead_m`` along the path, ``speed_mps`` 0.8 m/s slowing near
  the end, heading along travel, turn in place above ``turn_in_place_rad``); its obstacle
  handling is the shared safety layer plus a path re-check every ``check_period_s`` that
  re-plans a blocked path (move_base's re-plan on a blocked local plan); recovery
  behaviours (clearing rotations) are not modelled: a re-plan that fails aborts the goal.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from pydantic import Field

from slam_uav.config import Section, TargetConfig
from slam_uav.nav.astar import astar
from slam_uav.nav.base import (
    NavInput,
    NavVisuals,
    timing_stats,
    transform_xy,
)
from slam_uav.nav.frontier_search import Frontier, search_from
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.target import _shortcut, follow_path
from slam_uav.types import VelocityCommand

BLACKLIST_TOLERANCE_CELLS = 5
"""explore_lite's ``goalOnBlacklist``: within this many cells in x and in y."""
SAME_GOAL_M = 0.01
"""explore_lite's goal equality: centroids closer than this are the same goal."""


def _target_default(key: str) -> Any:
    return TargetConfig.model_fields[key].default


class ExploreLiteConfig(Section):
    """The section ``nav.explore_lite``: explore_lite's parameters (ROS names) and the
    move_base stand-in's (``nav.target``'s defaults, for a fair comparison)."""

    potential_scale: float = Field(1e-3, ge=0.0, description="weight of min_distance")
    gain_scale: float = Field(1.0, ge=0.0, description="weight of the frontier size")
    min_frontier_size_m: float = Field(0.5, ge=0.0, description="smaller frontiers dropped")
    progress_timeout_s: float = Field(30.0, gt=0.0, description="no progress: blacklist")
    planner_frequency_hz: float = Field(0.33, gt=0.0, le=100.0, description="makePlan rate")
    visualize: bool = Field(True, description="draw the frontiers' cells in the recording")
    goal_tolerance_m: float = Field(
        1.0, ge=0.0, le=10.0, description="centroid -> nearest flyable cell within this"
    )
    planning_resolution_m: float = Field(_target_default("planning_resolution_m"), gt=0.01)
    clearance_m: float = Field(_target_default("clearance_m"), gt=0.0, le=5.0)
    speed_mps: float = Field(_target_default("speed_mps"), gt=0.0, le=3.0)
    reach_tolerance_m: float = Field(_target_default("reach_tolerance_m"), gt=0.0, le=5.0)
    lookahead_m: float = Field(_target_default("lookahead_m"), gt=0.0, le=10.0)
    turn_in_place_rad: float = Field(_target_default("turn_in_place_rad"), gt=0.0, le=3.2)
    check_period_s: float = Field(_target_default("check_period_s"), gt=0.0, le=60.0)
    yaw_gain: float = Field(_target_default("yaw_gain"), gt=0.0, le=10.0)
    max_yaw_rate_rps: float = Field(_target_default("max_yaw_rate_rps"), gt=0.0, le=5.0)


class ExploreLitePlanner:
    """ROS explore_lite's greedy frontier exploration (a peer baseline) on A*."""

    name = "explore_lite"
    config_type = ExploreLiteConfig

    def __init__(self, cfg: ExploreLiteConfig, altitude_m: float) -> None:
        self.cfg, self.altitude_m = cfg, altitude_m
        self.stops, self.done, self.done_reason = 0, False, None
        self.blacklist: list[np.ndarray] = []
        self.frontiers: list[Frontier] = []
        self.prev_goal: np.ndarray | None = None  # explore_lite's prev_goal_ (a centroid)
        self.prev_distance = 0.0
        self.last_progress_t = 0.0
        self.goal: np.ndarray | None = None  # move_base's active goal (projected), or None
        self.path = np.zeros((0, 2))
        self.goals_sent = self.replans = self.aborted = 0
        self.replan_ms: list[float] = []
        self._next_plan_t = -math.inf
        self._last_check_t = -math.inf
        self._retry = False  # a goal not sent yet: the vehicle stood too near an obstacle

    # ------------------------------------------------------------------ main loop

    def step(self, inp: NavInput) -> VelocityCommand:
        here = np.array([inp.pose.x, inp.pose.y])
        if not self.done and self.goal is not None:
            self._move_base_status(inp, here)
        if not self.done and inp.t >= self._next_plan_t:
            self._make_plan(inp, here)
        elif self._retry and self.goal is None and self.prev_goal is not None:
            self._send_goal(inp, here, self._planning_grid(inp), self.prev_goal)
        if self.done or self.goal is None:
            return self._hover()
        return self._follow(inp, here)

    def _make_plan(self, inp: NavInput, here: np.ndarray) -> None:
        """explore_lite's ``makePlan``: search, pick, time out, send."""
        t0 = time.perf_counter()
        self._next_plan_t = inp.t + 1.0 / self.cfg.planner_frequency_hz
        pg = self._planning_grid(inp)
        if not pg.free.any():  # no map yet (explore_lite waits for its costmap)
            return
        self.replans += 1
        cfg = self.cfg
        self.frontiers = search_from(
            pg, here, cfg.potential_scale, cfg.gain_scale, cfg.min_frontier_size_m
        )
        self._choose(inp, here, pg)
        self.replan_ms.append((time.perf_counter() - t0) * 1e3)

    def _choose(self, inp: NavInput, here: np.ndarray, pg: PlanningGrid) -> None:
        while True:
            if not self.frontiers:
                self._stop("no_frontiers")
                return
            frontier = next((f for f in self.frontiers if not self.on_blacklist(f)), None)
            if frontier is None:
                self._stop("all_blacklisted")
                return
            target = frontier.centroid_xy
            same = self.prev_goal is not None and _dist(self.prev_goal, target) < SAME_GOAL_M
            self.prev_goal = target
            if not same or self.prev_distance > frontier.min_distance_m:
                self.last_progress_t, self.prev_distance = inp.t, frontier.min_distance_m
            if inp.t - self.last_progress_t > self.cfg.progress_timeout_s:
                self.blacklist.append(target.copy())
                continue  # explore_lite calls makePlan again at once (same map)
            if not same:
                self._send_goal(inp, here, pg, target)
            return

    def on_blacklist(self, frontier: Frontier) -> bool:
        """explore_lite's ``goalOnBlacklist`` for the frontier's centroid."""
        tol = BLACKLIST_TOLERANCE_CELLS * self.cfg.planning_resolution_m
        c = frontier.centroid_xy
        return any(abs(c[0] - b[0]) < tol and abs(c[1] - b[1]) < tol for b in self.blacklist)

    def _stop(self, reason: str) -> None:
        """ "Exploration stopped": cancel the goal, end the run."""
        self.goal, self.path = None, np.zeros((0, 2))
        self.done, self.done_reason = True, reason

    # ------------------------------------------------------------------ move_base stand-in

    def _planning_grid(self, inp: NavInput) -> PlanningGrid:
        return PlanningGrid(inp.grid, self.cfg.planning_resolution_m, self.cfg.clearance_m)

    def _send_goal(self, inp: NavInput, here: np.ndarray, pg: PlanningGrid, centroid) -> None:
        """A new goal to move_base: projected to a flyable cell, planned with A*; a goal it
        cannot plan to is aborted (blacklisted, and the next makePlan runs at once)."""
        self.goal, self.path = None, np.zeros((0, 2))
        self._retry = pg.nearest_flyable(here, pg.required_clearance_m) is None
        if self._retry:
            return  # too near an obstacle to plan from: the safety layer pushes it clear
        self.goals_sent += 1
        spot = pg.nearest_reachable(here, centroid, self.cfg.goal_tolerance_m)
        path = None if spot is None else self._plan(pg, here, spot)
        if path is None:
            self._abort()
            return
        self.goal, self.path = spot, path
        self._last_check_t = inp.t

    def _abort(self) -> None:
        """move_base's ABORTED: explore_lite blacklists the goal and plans again at once."""
        self.aborted += 1
        if self.prev_goal is not None:
            self.blacklist.append(self.prev_goal.copy())
        self.goal, self.path = None, np.zeros((0, 2))
        self._next_plan_t = -math.inf

    def _plan(self, pg: PlanningGrid, here: np.ndarray, spot: np.ndarray) -> np.ndarray | None:
        """Waypoints (N, 2) from ``here`` to ``spot`` (here excluded), or None."""
        exempt = pg.required_clearance_m
        if pg.is_flyable(here, spot, exempt_start_m=exempt):
            return spot[None, :].copy()
        start = pg.nearest_flyable(here, exempt)
        rows, cols = pg.cell_of(spot[None, :])
        if start is None or not pg.inside(rows, cols).all():
            return None
        cells = astar(pg.flyable, start, (int(rows[0]), int(cols[0])))
        if cells is None:
            return None
        pts = pg.centre_of(*np.array(cells).T)
        pts[-1] = spot
        return _shortcut(pg, here, pts, exempt)

    def _move_base_status(self, inp: NavInput, here: np.ndarray) -> None:
        """Goal reached (SUCCEEDED: plan again at once), or the path re-checked every
        ``check_period_s`` and re-planned when the map blocks it (ABORTED if it cannot)."""
        assert self.goal is not None
        if _dist(self.goal, here) < self.cfg.reach_tolerance_m:
            self.stops += 1
            self.goal, self.path = None, np.zeros((0, 2))
            self._next_plan_t = -math.inf
            return
        if inp.t - self._last_check_t < self.cfg.check_period_s:
            return
        self._last_check_t = inp.t
        pg = self._planning_grid(inp)
        exempt = pg.required_clearance_m
        route = np.vstack([here, self.path])
        if all(
            pg.is_flyable(a, b, exempt_start_m=exempt if i == 0 else 0.0)
            for i, (a, b) in enumerate(zip(route[:-1], route[1:], strict=True))
        ):
            return
        path = self._plan(pg, here, self.goal)
        if path is not None:
            self.path = path
        elif pg.nearest_flyable(here, exempt) is not None:
            self._abort()

    # ------------------------------------------------------------------ flight

    def _follow(self, inp: NavInput, here: np.ndarray) -> VelocityCommand:
        """``nav.target``'s path follower and velocity law (:func:`follow_path`)."""
        cfg = self.cfg

        def speed(path: np.ndarray, heading: float) -> float:
            dist_goal = _dist(path[0], here) + float(
                np.hypot(*np.diff(path, axis=0).T).sum() if len(path) > 1 else 0.0
            )
            return min(cfg.speed_mps, 0.8 * dist_goal + 0.05)

        cmd, self.path = follow_path(inp, here, self.path, cfg, self.altitude_m, speed)
        return cmd

    def _hover(self) -> VelocityCommand:
        return VelocityCommand(0.0, 0.0, self.altitude_m, 0.0, "world")

    # ------------------------------------------------------------------ frames, drawing

    def reframe(self, old_in_new: np.ndarray) -> None:
        """Carry the goals, the blacklist and the drawn frontiers into the new map frame."""
        t = np.asarray(old_in_new, dtype=float)
        self.blacklist = [transform_xy(t, p)[0] for p in self.blacklist]
        if self.prev_goal is not None:
            self.prev_goal = transform_xy(t, self.prev_goal)[0]
        if self.goal is not None:
            self.goal = transform_xy(t, self.goal)[0]
        if len(self.path):
            self.path = transform_xy(t, self.path)
        self.frontiers = [_moved(f, t) for f in self.frontiers]

    def visuals(self) -> NavVisuals:
        cells = [f.cells_xy for f in self.frontiers] if self.cfg.visualize else []
        pts = np.vstack(cells) if cells else np.zeros((0, 2))
        return NavVisuals(pts, self.path, self.goal)

    def stats(self) -> dict[str, Any]:
        return {
            "frontiers_last": len(self.frontiers),
            "goals_sent": self.goals_sent,
            "blacklisted": len(self.blacklist),
            "aborted": self.aborted,
            "replans": self.replans,
            **timing_stats("replan", self.replan_ms),
        }


def _dist(a: np.ndarray, b: np.ndarray) -> float:
    return float(math.hypot(a[0] - b[0], a[1] - b[1]))


def _moved(f: Frontier, t: np.ndarray) -> Frontier:
    """Frontier ``f`` with its points in the frame ``t`` moves them to."""
    return Frontier(
        f.size,
        f.min_distance_m,
        f.cost,
        transform_xy(t, f.initial_xy)[0],
        transform_xy(t, f.centroid_xy)[0],
        transform_xy(t, f.middle_xy)[0],
        transform_xy(t, f.cells_xy),
    )
