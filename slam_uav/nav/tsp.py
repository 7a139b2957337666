"""Frontier-tour exploration (``--nav tsp``), in the class of FUEL (Zhou et al., RA-L 2021).

On the estimated grid's planning lattice (:mod:`slam_uav.nav.planning_grid`), each replan:

1. **clusters**: the frontier clusters, updated incrementally (only the box of lattice cells
   that changed is re-examined; small clusters dropped, long ones split along their
   principal axis: :mod:`slam_uav.nav.clusters`);
2. **viewpoints**: around each cluster, flyable spots in the vehicle's region that see it,
   scored by information gain (the unknown cells a 270-degree LIDAR would see from there,
   with the heading that turns the blind sector away from the unknown:
   :mod:`slam_uav.nav.viewpoints`, :mod:`slam_uav.nav.info_gain`); a cluster whose best
   viewpoint sees fewer than ``min_gain_cells`` unknown cells is done;
3. **cost matrix**: real lattice path lengths from one multi-source Dijkstra pass
   (vehicle + the best viewpoint of each cluster), as travel times with a heading-change
   bound (:mod:`slam_uav.nav.cost_matrix`);
4. **tour**: the open asymmetric TSP from the vehicle through one viewpoint per cluster
   (LKH-3 via elkai; why in :mod:`slam_uav.nav.atsp`). The current goal is kept unless the
   new tour is cheaper than the tour that keeps it first by ``switch_margin``
   (no oscillation between two goals). In a team (``NavInput.team``) the tour is split
   between the vehicles: the teammates' reported positions join the cost matrix and the
   min-sum open multiple TSP from every vehicle (:func:`~slam_uav.nav.atsp.team_route`)
   gives this vehicle the clusters it serves best (its current goal's first while it stays
   its own); when the teammates serve every cluster more cheaply it flies its own tour;
5. **refinement**: the viewpoints of the next ``refine_clusters`` clusters of the tour are
   re-picked (dynamic programming over their candidate viewpoints, straight-line times) to
   minimise the time through them; the first is the goal.

The goal is flown to like ``target`` flies (A*, line-of-sight shortcut, carrot, the same
stall / blocked-path / set-aside rules: this class reuses :class:`TargetPlanner`'s), with a
speed profile: never above ``max_speed_mps`` (target's ``speed_mps`` by default, for a fair
comparison), slower near obstacles (``clearance_speed_gain``) and when the known-free
distance ahead is short (``decel_mps2``); the mission's safety layer still caps it. A goal
whose own gain falls below the threshold is dropped and the tour re-solved. With no cluster
left, the :class:`~slam_uav.nav.verdict.ExploredRule` decides as for ``target`` (look around,
leftover frontier views, alignment excursions while the frame is not settled).
"""

from __future__ import annotations

import math
import time
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from slam_uav.config import TargetConfig
from slam_uav.nav.atsp import path_cost, solve_open_atsp, solve_open_atsp_first, team_route
from slam_uav.nav.base import (
    NavInput,
    NavVisuals,
    timing_stats,
    transform_xy,
    wrap_angle,
)
from slam_uav.nav.clusters import FrontierClusters
from slam_uav.nav.cost_matrix import path_lengths, travel_costs
from slam_uav.nav.gain_cache import GainCache
from slam_uav.nav.info_gain import gain_at, unknown_holes
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.smooth_path import curvature_speed_caps, fillet_path
from slam_uav.nav.target import TargetPlanner, follow_path
from slam_uav.nav.viewpoints import Viewpoints, candidate_spots, cluster_viewpoints
from slam_uav.types import VelocityCommand

_SPEED_DEFAULT = TargetConfig.model_fields["speed_mps"].default
KEEP_RADIUS_M = 1.0
"""A cluster with a viewpoint this near the current goal is the goal's cluster (viewpoints
move a little between replans as the cluster grows and shrinks), m."""


class TspConfig(TargetConfig):
    """The section ``nav.tsp``: target's keys (same meaning, same defaults; ``speed_mps`` is
    not used, ``max_speed_mps`` is the cap) plus the tour's."""

    max_speed_mps: float = Field(
        _SPEED_DEFAULT, gt=0.0, le=3.0, description="cruise cap; target's speed_mps (fair test)"
    )
    lidar_range_m: float = Field(30.0, gt=0.5, le=200.0, description="the LIDAR's max range")
    gain_range_m: float = Field(
        6.0,
        gt=0.5,
        le=30.0,
        description="gain ray-casts stop at min(this, lidar_range_m): the cost grows with "
        "the range, and most of what lies farther is seen again on the way",
    )
    gain_rays: int = Field(72, ge=8, le=1080, description="rays over 360 deg (5 deg apart)")
    min_gain_cells: int = Field(
        15,
        ge=1,
        le=100000,
        description="a cluster whose best viewpoint sees fewer lattice cells (0.15 m2 at 0.1 m) "
        "is done (60 cells left too much floor for the 95 % rule: map2 205 m vs 144 m)",
    )
    gain_min_unknown_m2: float = Field(
        0.1,
        ge=0.0,
        le=100.0,
        description="unknown regions smaller than this are holes between far beams, no gain "
        "(target's min_unknown_area_m2)",
    )
    cost_lattice_factor: int = Field(
        2, ge=1, le=8, description="the cost matrix's Dijkstra runs on the lattice pooled by this"
    )
    viewpoints_per_cluster: int = Field(4, ge=1, le=50)
    view_radii_m: tuple[Annotated[float, Field(gt=0.0, le=30.0)], ...] = Field(
        (0.8, 1.8, 3.0, 4.5),
        min_length=1,
        max_length=8,
        description="rings of candidate viewpoints around a cluster's centre, m (8 spots each);"
        " the outer rings let a room's far frontier be seen from where the vehicle already is"
        " (map2 starts 0/2/4/5: 144/167/254/107 m with (0.8, 1.8))",
    )
    max_cluster_extent_m: float = Field(
        3.0, gt=0.2, le=50.0, description="longer clusters are split along their main axis"
    )
    refine_clusters: int = Field(3, ge=1, le=6, description="tour clusters re-picked locally")
    switch_margin: float = Field(
        0.15, ge=0.0, le=1.0, description="a new first goal must save this fraction of time"
    )
    switch_min_s: float = Field(
        8.0,
        ge=0.0,
        le=600.0,
        description="... and at least this much, s (near the end the tour is short and a "
        "fraction of it flips the goal between two neighbouring clusters every replan)",
    )
    clearance_speed_gain: float = Field(
        3.0, gt=0.0, le=20.0, description="speed cap per m of clearance beyond the required"
    )
    decel_mps2: float = Field(0.6, gt=0.0, le=10.0, description="stop within the known-free run")
    corner_radius_m: float = Field(
        1.0, ge=0.0, le=10.0, description="largest radius of a rounded corner, m (0: sharp)"
    )
    lateral_accel_mps2: float = Field(
        0.6, gt=0.0, le=10.0, description="speed on a curve of radius R: sqrt(this * R)"
    )
    path_step_m: float = Field(0.2, gt=0.01, le=2.0, description="spacing of the flown path")


MATE_SNAP_M = 1.0
"""A teammate's reported position is moved to the nearest flyable lattice cell within this."""


class TspPlanner(TargetPlanner):
    """Frontier-tour exploration (FUEL-like): clusters, viewpoints, ATSP tour, refinement."""

    name = "tsp"
    config_type = TspConfig

    def __init__(self, cfg: TspConfig, altitude_m: float) -> None:
        super().__init__(cfg, altitude_m)
        self.cfg: TspConfig = cfg
        self.fc = FrontierClusters(cfg.min_frontier_cells, cfg.max_cluster_extent_m)
        self.gain_cache = GainCache(cfg.gain_rays, self._range())
        self.views: list[Viewpoints] = []
        self.tour_xy = np.zeros((0, 2))
        self.goal_yaw: float | None = None
        self.tour_replans = 0
        self.tour_solves = 0
        self.unreachable_clusters = 0
        self.replan_ms: list[float] = []
        self._pg: PlanningGrid | None = None
        self._pg_t = -math.inf
        self._holes_of: PlanningGrid | None = None
        self._holes_mask = np.zeros((0, 0), dtype=bool)
        self._goal_cells: np.ndarray | None = None  # global cells of the goal's cluster
        self._caps: np.ndarray | None = None  # curvature speed caps along the planned path

    # ------------------------------------------------------------------ replanning

    def _planning_grid(self, inp: NavInput) -> PlanningGrid:
        """One lattice per navigation step: the tour's checks and target's share it."""
        if self._pg is None or self._pg_t != inp.t:
            self._pg, self._pg_t = super()._planning_grid(inp), inp.t
        return self._pg

    def _range(self) -> float:
        return min(self.cfg.gain_range_m, self.cfg.lidar_range_m)

    def _select(self, inp: NavInput, here: np.ndarray) -> None:
        self._last_check_t = inp.t
        pg = self._planning_grid(inp)
        self._readmit(pg, here)
        pick = self._replan(pg, here, inp.pose.yaw, keep=None)
        if pick is None:
            self._nothing_to_fly(inp, pg, here)
            return
        self._unreachable_since = None
        if pg.nearest_flyable(here, pg.required_clearance_m) is None:
            return  # too near an obstacle: the safety layer pushes it clear first
        self._fly_to(inp.t, pg, here, pick)

    def _fly_to(self, t: float, pg: PlanningGrid, here: np.ndarray, pick: tuple) -> bool:
        goal, yaw = pick
        path = self._plan(pg, here, goal)
        if path is None:
            self._set_aside(goal)
            return False
        self._set_goal(t, here, goal, path)
        self.goal_yaw = yaw
        return True

    def _nothing_to_fly(self, inp: NavInput, pg: PlanningGrid, here: np.ndarray) -> None:
        """No reachable cluster with gain: clusters out of reach are looked at from close by
        (target's approach rule), else the explored verdict."""
        if self.unreachable_clusters == 0:
            self._list_empty(inp, pg, here)
            return
        if self._approach(inp.t, pg, here, self._unreachable_xy):
            return
        if self._unreachable_since is None:
            self._unreachable_since = inp.t
        if inp.t - self._unreachable_since > self.cfg.stall_timeout_s:
            self._list_empty(inp, pg, here)  # what the scanner cannot reach is not space

    def _replan(
        self, pg: PlanningGrid, here: np.ndarray, yaw: float, keep: np.ndarray | None
    ) -> tuple[np.ndarray, float] | None:
        """Clusters, viewpoints, cost matrix, tour, refinement: the next goal and its heading,
        or None when no reachable cluster has gain. ``keep``: the current goal (hysteresis)."""
        t0 = time.perf_counter()
        self.tour_replans += 1
        self._viewpoints(pg, here)
        live = [i for i, v in enumerate(self.views) if len(v)]
        if not live:
            self.tour_xy = np.zeros((0, 2))
            self.replan_ms.append((time.perf_counter() - t0) * 1e3)
            return None
        kept = self._goal_cluster(keep, live)
        order = self._tour(pg, here, yaw, live, kept)
        if keep is not None and (kept is None or order[0] == kept):
            # the goal still sees unknown (checked before): its cluster first, or lost track
            # of (a cluster that changed beyond recognition): keep flying to it
            pick = (keep.copy(), self.goal_yaw if self.goal_yaw is not None else yaw)
            if kept is not None:
                self._goal_cells = self.fc.clusters[kept]
        else:  # a new first cluster: its viewpoint re-picked with the next ones
            pick = self._refine(here, yaw, order)
            self._goal_cells = self.fc.clusters[order[0]]
        self.replan_ms.append((time.perf_counter() - t0) * 1e3)
        return pick

    def _viewpoints(self, pg: PlanningGrid, here: np.ndarray) -> None:
        cfg = self.cfg
        clusters = self.fc.update(pg)
        holes = self._holes(pg)
        excluded = np.array(self.visited + self.blacklist + self.set_aside).reshape(-1, 2)
        per_cluster = [
            candidate_spots(
                pg, here, self.fc.cells_xy(c), excluded, cfg.visit_radius_m, cfg.view_radii_m
            )
            for c in clusters
        ]
        spots = np.vstack([np.zeros((0, 2)), *[s for s, _ in per_cluster]])
        yaws, gains = self.gain_cache.gains(pg, spots, holes)
        self.views, unreachable = [], []
        k = 0
        for cells, (mine, out_of_reach) in zip(clusters, per_cluster, strict=True):
            part = slice(k, k + len(mine))
            k += len(mine)
            v = cluster_viewpoints(
                mine, yaws[part], gains[part], cfg.min_gain_cells, cfg.viewpoints_per_cluster
            )
            self.views.append(v)
            if not len(v) and out_of_reach:
                unreachable.append(self.fc.cells_xy(cells).mean(axis=0))
        self.unreachable_clusters = len(unreachable)
        self._unreachable_xy = np.array(unreachable).reshape(-1, 2)

    def _holes(self, pg: PlanningGrid) -> np.ndarray:
        """Unknown specks not counted as gain (see ``gain_min_unknown_m2``), once per lattice
        (a check asks for them for the goal's gain and again for the replan)."""
        if self._holes_of is not pg:
            cells = max(1, round(self.cfg.gain_min_unknown_m2 / pg.resolution_m**2))
            self._holes_of, self._holes_mask = pg, unknown_holes(pg, cells)
        return self._holes_mask

    def _tour(
        self, pg: PlanningGrid, here: np.ndarray, yaw: float, live: list[int], kept: int | None
    ) -> list[int]:
        """Cluster indices in tour order (the ATSP over each cluster's best viewpoint); the
        goal's cluster ``kept`` stays first unless another tour saves ``switch_margin`` of
        the time and ``switch_min_s``."""
        cfg = self.cfg
        mates = self._mate_nodes(pg)
        m = len(mates)
        nodes = np.vstack([here, *mates, *[self.views[i].xy[0] for i in live]])
        yaws = np.array([yaw, *np.zeros(m), *[self.views[i].yaw[0] for i in live]])
        start = pg.nearest_flyable(here, pg.required_clearance_m + pg.resolution_m)
        if start is None:
            start = tuple(int(v[0]) for v in pg.cell_of(here[None, :]))
        lengths = path_lengths(pg, nodes, start, cfg.cost_lattice_factor)
        cost = travel_costs(lengths, yaws, cfg.max_speed_mps, cfg.max_yaw_rate_rps)
        if m:
            cost[1 : m + 1] = lengths[1 : m + 1] / cfg.max_speed_mps  # teammates: no heading
            mine = self._team_share(cost, m, live, kept)
            if mine:
                self.tour_xy = np.vstack([here, *[self.views[i].xy[0] for i in mine]])
                return mine
            solo = [0, *range(m + 1, len(nodes))]  # the teammates serve all: fly the own tour
            nodes, cost = nodes[solo], cost[np.ix_(solo, solo)]
        order = solve_open_atsp(cost)
        self.tour_solves += 1
        k = None if kept is None else live.index(kept) + 1
        if k is not None and order[1] != k:
            alt = solve_open_atsp_first(cost, k)
            self.tour_solves += 1
            kept_cost = path_cost(cost, alt)
            saving = kept_cost - path_cost(cost, order)
            if saving < max(cfg.switch_margin * kept_cost, cfg.switch_min_s):
                order = alt
        self.tour_xy = nodes[order]
        return [live[n - 1] for n in order[1:]]

    def _mate_nodes(self, pg: PlanningGrid) -> np.ndarray:
        """The teammates heard from, on the lattice (their nearest flyable cell within 1 m;
        one without is left out), map frame (M, 2)."""
        team = self._team
        if team is None or not len(team.ids):
            return np.zeros((0, 2))
        cells = [pg.nearest_flyable(xy, MATE_SNAP_M) for xy in team.positions_xy]
        found = [c for c in cells if c is not None]
        if not found:
            return np.zeros((0, 2))
        rows, cols = np.array(found).T
        return pg.centre_of(rows, cols)

    def _team_share(self, cost: np.ndarray, m: int, live: list[int], kept: int | None) -> list[int]:
        """This vehicle's clusters of the team tour (:func:`~slam_uav.nav.atsp.team_route`),
        the current goal's cluster first while it is still this vehicle's."""
        self.tour_solves += 1
        mine = [live[n - 1 - m] for n in team_route(cost, m)]
        if kept is not None and kept in mine:
            mine.remove(kept)
            mine.insert(0, kept)
        return mine

    def _goal_cluster(self, keep: np.ndarray | None, live: list[int]) -> int | None:
        """The live cluster the current goal ``keep`` serves: the one sharing most frontier
        cells with the cluster it was picked for (clusters shrink and split as they are seen,
        and their best viewpoints jump between rings), else one with a viewpoint near it."""
        if keep is None:
            return None
        if self._goal_cells is not None and len(self._goal_cells):
            old = _cell_keys(self._goal_cells)
            shared = [int(np.isin(_cell_keys(self.fc.clusters[i]), old).sum()) for i in live]
            if max(shared) > 0:
                return live[int(np.argmax(shared))]
        for i in live:
            if (np.hypot(*(self.views[i].xy - keep).T) < KEEP_RADIUS_M).any():
                return i
        return None

    def _refine(self, here: np.ndarray, yaw: float, order: list[int]) -> tuple[np.ndarray, float]:
        """Re-pick the viewpoints of the first ``refine_clusters`` clusters of the tour: the
        sequence minimising the straight-line time through them (DP); the first is the goal."""
        cfg = self.cfg
        seq = [self.views[i] for i in order[: cfg.refine_clusters]]
        cost = np.zeros(1)
        prev_xy, prev_yaw = here[None, :], np.array([yaw])
        back: list[np.ndarray] = []
        for v in seq:
            d = np.hypot(*(v.xy[None, :, :] - prev_xy[:, None, :]).transpose(2, 0, 1))
            dy = np.abs((v.yaw[None, :] - prev_yaw[:, None] + math.pi) % (2 * math.pi) - math.pi)
            step = np.maximum(d / cfg.max_speed_mps, dy / cfg.max_yaw_rate_rps)
            total = cost[:, None] + step
            back.append(np.argmin(total, axis=0))
            cost = total.min(axis=0)
            prev_xy, prev_yaw = v.xy, v.yaw
        k = int(np.argmin(cost))
        for b in reversed(back[1:]):
            k = int(b[k])
        return seq[0].xy[k].copy(), float(seq[0].yaw[k])

    # ------------------------------------------------------------------ while flying

    def _check(self, inp: NavInput, here: np.ndarray) -> None:
        """Target's checks (progress, blocked path) plus: the goal still sees enough unknown,
        and a re-solved tour may switch to a better first goal."""
        assert self.goal is not None
        pg = self._planning_grid(inp)
        if not self._approaching and self.goal_yaw is not None:
            gain = gain_at(
                pg, self.goal, self.goal_yaw, self.cfg.gain_rays, self._range(), self._holes(pg)
            )
            if gain < self.cfg.min_gain_cells:
                self.goals_dropped += 1
                self.goal = None
                self._last_check_t = inp.t
                return
            pick = self._replan(pg, here, inp.pose.yaw, keep=self.goal)
            if pick is not None and float(np.hypot(*(pick[0] - self.goal))) > 0.5:
                self._fly_to(inp.t, pg, here, pick)
        super()._check(inp, here)

    def _plan(self, pg: PlanningGrid, here: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """Target's path (A* + shortcut) with its corners rounded (:mod:`smooth_path`), and
        the curvature's speed caps along it."""
        corners = super()._plan(pg, here, target)
        cfg = self.cfg
        if corners is None or cfg.corner_radius_m <= 0.0:
            self._caps = None
            return corners
        path, radius = fillet_path(pg, here, corners, cfg.corner_radius_m, cfg.path_step_m)
        self._caps = curvature_speed_caps(path, radius, cfg.lateral_accel_mps2, cfg.decel_mps2)
        return path

    def _candidates(self, pg: PlanningGrid) -> np.ndarray:
        """Target's goal check keeps the goal (this planner judges it by its gain)."""
        return np.zeros((0, 2)) if self.goal is None else self.goal[None, :].copy()

    def _follow(self, inp: NavInput, here: np.ndarray) -> VelocityCommand:
        def speed(path: np.ndarray, heading: float) -> float:
            self.path = path
            return self._speed(here, heading)

        cmd, self.path = follow_path(inp, here, self.path, self.cfg, self.altitude_m, speed)
        return cmd

    def _speed(self, here: np.ndarray, heading: float) -> float:
        """The speed profile: cap, goal approach, clearance, known-free distance ahead."""
        cfg = self.cfg
        rest = np.diff(np.vstack([here, self.path]), axis=0)
        dist_goal = float(np.hypot(*rest.T).sum())
        speed = min(cfg.max_speed_mps, 0.8 * dist_goal + 0.05)
        if self._caps is not None and 0 < len(self.path) <= len(self._caps):
            speed = min(speed, float(self._caps[len(self._caps) - len(self.path)]))
        pg = self._pg
        if pg is None:
            return speed
        rows, cols = pg.cell_of(here[None, :])
        if pg.inside(rows, cols).all():
            spare = float(pg.clearance_m[rows[0], cols[0]]) - pg.required_clearance_m
            speed = min(speed, 0.2 + cfg.clearance_speed_gain * max(0.0, spare))
        free = _free_run(pg, here, heading, 4.0)
        return max(0.1, min(speed, math.sqrt(2.0 * cfg.decel_mps2 * max(0.0, free - 0.3))))

    # ------------------------------------------------------------------ frames, drawing

    def reframe(self, old_in_new: np.ndarray) -> None:
        super().reframe(old_in_new)
        t = np.asarray(old_in_new, dtype=float)
        self.fc.reset()
        self.gain_cache.reset()
        self._goal_cells = None
        self.views = []
        self._pg = None
        if len(self.tour_xy):
            self.tour_xy = transform_xy(t, self.tour_xy)
        if self.goal_yaw is not None:
            self.goal_yaw = wrap_angle(self.goal_yaw + float(t[2]))

    def visuals(self) -> NavVisuals:
        """Cluster centres and viewpoints; the path to the goal, then the rest of the tour."""
        pts = [self.fc.centres_xy(), *[v.xy for v in self.views if len(v)]]
        path = np.vstack([self.path.reshape(-1, 2), self.tour_xy[2:]])
        return NavVisuals(np.vstack(pts), path, self.goal)

    def stats(self) -> dict[str, Any]:
        return {
            "replans": self.tour_replans,
            "tour_solves": self.tour_solves,
            "clusters": len(self.fc.clusters),
            "cluster_updates": self.fc.updates,
            "gain_cache_hits": self.gain_cache.hits,
            "gain_cache_misses": self.gain_cache.misses,
            "unreachable": self.unreachable_clusters,
            "astar_plans": self.replans,
            "goals_dropped": self.goals_dropped,
            "blacklisted": len(self.blacklist),
            "set_aside": len(self.set_aside),
            "approaches": self.approach_flights,
            **self.rule.stats(),
            **timing_stats("replan", self.replan_ms),
        }


def _cell_keys(cells: np.ndarray) -> np.ndarray:
    """One int64 per global lattice cell ``(row, col)`` (K, 2)."""
    return cells[:, 0].astype(np.int64) * (1 << 32) + cells[:, 1].astype(np.int64)


def _free_run(pg: PlanningGrid, here: np.ndarray, heading: float, max_m: float) -> float:
    """Known-free (flyable) distance from ``here`` along ``heading``, up to ``max_m``, m."""
    step = 0.5 * pg.resolution_m
    s = np.arange(1, int(max_m / step) + 1) * step
    pts = here + s[:, None] * np.array([math.cos(heading), math.sin(heading)])
    rows, cols = pg.cell_of(pts)
    ok = pg.inside(rows, cols)
    ok[ok] = pg.flyable[rows[ok], cols[ok]]
    s_ok = s[s > pg.required_clearance_m]  # the vehicle's own cell may be marked blocked
    bad = np.flatnonzero(~ok[s > pg.required_clearance_m])
    return float(s_ok[bad[0]]) if len(bad) else max_m
