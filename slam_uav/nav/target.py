"""Target-based navigation (the paper's Algorithms 2-4): fly to the nearest open space.

Main loop (Algorithm 2), run on every :meth:`TargetPlanner.step`:

1. With no destination (at the start, or DestReached): add the destination to the visited
   list, re-examine the map with FindOpenSpaces (:mod:`slam_uav.nav.frontiers`) and, if the
   list is empty, declare the map explored (``done``, reason ``"explored"``) — once the map
   can support it (``explored_rule = "checked"``, :mod:`slam_uav.nav.verdict`: a full turn
   first, leftover frontier cells too near a wall looked at from the nearest reachable
   spot, the map frame aligned with the world, a full turn where the verdict is taken);
   ``"paper"`` declares it on the first empty list, as the paper's Algorithm 2 reads.
2. SelectNextDestination (Algorithm 4): the candidate nearest to the vehicle (straight-line
   distance, as in the paper); if isFlyable (the straight segment keeps the clearance on known
   free cells) it is flown to directly, otherwise A* (8-connected, Euclidean heuristic,
   :mod:`slam_uav.nav.astar`) on the inflated lattice gives the path, shortened to its
   line-of-sight corners. A destination A* cannot reach is blacklisted (never listed again)
   and the next nearest is tried.

Interpretations and additions where the paper is silent, all configurable (``nav.target``):

* Grid points are the cells of a 0.1 m planning lattice pooled from the 0.05 m map
  (:mod:`slam_uav.nav.planning_grid`); "next to unknown space" is an 8-neighbour that is
  unknown, in a frontier cluster of at least ``min_frontier_cells`` cells.
* While flying, every ``check_period_s`` the remaining path is re-checked against the map
  (re-planned with A* when blocked) and, with ``drop_explored_goals``, a destination that
  the map no longer shows next to unknown space is given up for the next one: the LIDAR
  reaches 30 m, so most destinations are explored before they are reached.
* No progress toward the destination for ``stall_timeout_s`` blacklists it, so the planner
  never stalls or oscillates between two destinations.
* A destination that A* could not reach from a free start is set aside, not blacklisted for
  good: the estimated map narrows and widens doorways as scans come in, so an entry is
  re-admitted once the lattice puts it in the vehicle's flyable region again (at most
  ``MAX_READMISSIONS`` times per entry).
* Candidates outside the vehicle's flyable region (a doorway the lattice still shows closed,
  a room seen only through the narrow apex of the scan's view cone): when no candidate is
  reachable, the vehicle flies to the reachable cell nearest to the nearest candidate with a
  line of sight to it, to look at it from close by, once per such spot (a flight whose way the
  map closes before the spot is reached does not count); only when that gives nothing for
  ``stall_timeout_s`` does the run end ``"unreachable"``.
* In a team (``NavInput.team``): the next destination is chosen by distance minus
  ``team_utility_m`` times Burgard's discounted utility near the goals teammates claimed
  (:mod:`slam_uav.nav.coordination`), and a goal within half ``team_claim_radius_m`` of one a
  teammate of a lower id claimed is given up at the next check (``team_yields``). Alone, the
  paper's nearest-candidate rule is unchanged.
* Flight: a carrot ``lookahead_m`` along the path, speed ``speed_mps`` (slower near the
  goal), heading along the direction of travel so the 270-degree LIDAR looks ahead; a heading
  error above ``turn_in_place_rad`` turns in place first.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from slam_uav.config import TargetConfig
from slam_uav.nav.astar import astar
from slam_uav.nav.base import (
    NavInput,
    NavVisuals,
    heading_command,
    timing_stats,
    transform_xy,
    wrap_angle,
)
from slam_uav.nav.coordination import team_order
from slam_uav.nav.frontiers import find_open_spaces
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.verdict import ExploredRule, LookAround
from slam_uav.types import VelocityCommand

MAX_SELECT_TRIES = 8
"""Candidates tried (A* each) in one step before the rest wait for the next step."""
MAX_READMISSIONS = 3
"""Times a set-aside (A*-unreachable) destination may be re-admitted before it is dropped."""
APPROACH_SEARCH_M = 3.0
"""Radius around an unreachable candidate searched for a reachable spot to look from, m."""


class TargetPlanner:
    """Target-based frontier exploration (the paper's Algorithms 2-4): frontiers + A*."""

    name = "target"
    config_type = TargetConfig

    def __init__(self, cfg: TargetConfig, altitude_m: float) -> None:
        self.cfg = cfg
        self.altitude_m = altitude_m
        self.stops = 0
        self.done = False
        self.done_reason: str | None = None
        self.visited: list[np.ndarray] = []
        self.blacklist: list[np.ndarray] = []
        self.set_aside: list[np.ndarray] = []  # A* failed; re-admitted when reachable again
        self._readmitted: list[int] = []  # re-admissions so far, per set_aside entry
        self._readmit_history: list[tuple[np.ndarray, int]] = []
        self.approaches: list[np.ndarray] = []  # spots flown to for a closer look
        self.approach_flights = 0  # approach flights started (a forgotten spot's included)
        self._approach_aborts: list[tuple[np.ndarray, int]] = []  # (spot, aborts near it)
        self._approaching = False
        self.goal: np.ndarray | None = None
        self.path: np.ndarray = np.zeros((0, 2))  # remaining waypoints, map frame
        self.candidates = np.zeros((0, 2))
        self.replans = 0
        self.goals_dropped = 0
        self.team_yields = 0  # goals given up to a teammate of higher priority
        self._in_team = False
        self._team = None  # the step's team view (None alone)
        self._last_check_t = -math.inf
        self._best_dist = math.inf
        self._best_t = 0.0
        self.plan_ms: list[float] = []  # one per destination selection (_select)
        self.replan_ms: list[float] = []  # one per A* search (a replan, ``replans``)
        self._unreachable_since: float | None = None
        self.rule = ExploredRule()
        self._look = LookAround()

    # ------------------------------------------------------------------ main loop

    def step(self, inp: NavInput) -> VelocityCommand:
        here = np.array([inp.pose.x, inp.pose.y])
        self._in_team |= inp.team is not None
        self._team = inp.team
        if self.done:
            return self._hover()
        if self._look.active:
            if not self._look.update(inp.pose.yaw):
                return self._turn()
            self.rule.turned_at(here)
        if (
            self.goal is not None
            and float(np.hypot(*(self.goal - here))) < self.cfg.reach_tolerance_m
        ):
            if not self._approaching:
                self.stops += 1  # DestReached
                self.visited.append(self.goal)
            self.goal = None
            self._approaching = False
        if self.goal is not None and inp.t - self._last_check_t >= self.cfg.check_period_s:
            self._check(inp, here)
        if self.goal is None:
            self._select(inp, here)
            if self._look.active:
                return self._turn()
            if self.goal is None:
                return self._hover()
        return self._follow(inp, here)

    def _planning_grid(self, inp: NavInput) -> PlanningGrid:
        return PlanningGrid(inp.grid, self.cfg.planning_resolution_m, self.cfg.clearance_m)

    def _select(self, inp: NavInput, here: np.ndarray) -> None:
        """FindOpenSpaces + SelectNextDestination."""
        import time

        t0 = time.perf_counter()
        self._last_check_t = inp.t
        pg = self._planning_grid(inp)
        self._readmit(pg, here)
        all_cands = self._candidates(pg)
        self.candidates = all_cands
        if len(all_cands) == 0:
            self._list_empty(inp, pg, here)
            return
        # A* can only reach the vehicle's own 4-connected flyable region (its diagonal moves
        # need both orthogonal cells, so 8-moves add no reachability): candidates elsewhere
        # wait until the map joins them up, instead of costing a failing search each
        cands = all_cands[pg.reachable_from(here, all_cands)]
        if len(cands) == 0:
            if self._approach(inp.t, pg, here, all_cands):
                return
            if self._unreachable_since is None:
                self._unreachable_since = inp.t
            if inp.t - self._unreachable_since > self.cfg.stall_timeout_s:
                self.done, self.done_reason = True, "unreachable"
            return
        self._unreachable_since = None
        order = self._order(cands, here, inp)
        if pg.nearest_flyable(here, pg.required_clearance_m) is None:
            return  # too near an obstacle to plan from: the safety layer pushes it clear first
        for k in order[:MAX_SELECT_TRIES]:
            target = cands[k]
            path = self._plan(pg, here, target)
            if path is None:
                self._set_aside(target)
                continue
            self._set_goal(inp.t, here, target, path)
            break
        self.plan_ms.append((time.perf_counter() - t0) * 1e3)

    def _order(self, cands: np.ndarray, here: np.ndarray, inp: NavInput) -> np.ndarray:
        """Indices of the reachable candidates ``cands`` (C, 2), the one to try first first:
        the nearest (Algorithm 4), discounted near teammates' claims in a team."""
        cfg = self.cfg
        return team_order(cands, here, inp.team, cfg.team_claim_radius_m, cfg.team_utility_m)

    def _list_empty(self, inp: NavInput, pg: PlanningGrid, here: np.ndarray) -> None:
        """No destination left: explored, or what the verdict needs first (see the module
        docstring of :mod:`slam_uav.nav.verdict`)."""
        if self.cfg.explored_rule == "paper":
            self.done, self.done_reason = True, "explored"
            return
        verdict = self.rule.decide(
            inp, pg, self.cfg.min_frontier_cells, self._min_unknown_cells(pg)
        )
        if verdict.action == "explored":
            self.done, self.done_reason = True, "explored"
        elif verdict.action == "look_around":
            self._look.start(inp.pose.yaw)
        else:
            assert verdict.spot is not None
            path = self._plan(pg, here, verdict.spot)
            if path is not None:  # else: the rule remembers the spot and offers another
                self._set_goal(inp.t, here, verdict.spot, path)
                self._approaching = True

    def _min_unknown_cells(self, pg: PlanningGrid) -> int:
        return max(1, round(self.cfg.min_unknown_area_m2 / pg.resolution_m**2))

    def _set_aside(self, target: np.ndarray) -> None:
        target = np.asarray(target, dtype=float).copy()
        near = [
            n
            for q, n in self._readmit_history
            if float(np.hypot(*(q - target))) <= self.cfg.visit_radius_m
        ]
        n = max(near, default=0)
        if n >= MAX_READMISSIONS:
            self.blacklist.append(target)
        else:
            self.set_aside.append(target)
            self._readmitted.append(n)

    def _readmit(self, pg: PlanningGrid, here: np.ndarray) -> None:
        """Give set-aside destinations that the map now connects to the vehicle another try;
        one set aside too often is blacklisted for good."""
        if not self.set_aside:
            return
        reachable = pg.reachable_from(here, np.array(self.set_aside))
        keep, counts = [], []
        for p, n, ok in zip(self.set_aside, self._readmitted, reachable, strict=True):
            if ok:
                self._readmit_history.append((p, n + 1))
            else:
                keep.append(p)
                counts.append(n)
        self.set_aside, self._readmitted = keep, counts

    def _approach(self, t: float, pg: PlanningGrid, here: np.ndarray, cands: np.ndarray) -> bool:
        """Fly toward the nearest unreachable candidate for a closer look: to the flyable cell
        of the vehicle's region nearest to it that sees it (within ``APPROACH_SEARCH_M``),
        unless that spot was flown to already. True when such a flight was started."""
        if pg.nearest_flyable(here, pg.required_clearance_m) is None:
            return False
        for k in np.argsort(np.hypot(*(cands - here).T), kind="stable")[:MAX_SELECT_TRIES]:
            spot = pg.nearest_reachable(here, cands[k], APPROACH_SEARCH_M, visible=True)
            if spot is None:
                continue
            tol = self.cfg.reach_tolerance_m
            if float(np.hypot(*(spot - here))) < 2 * tol or any(
                float(np.hypot(*(spot - a))) < 2 * tol for a in self.approaches
            ):
                continue
            path = self._plan(pg, here, spot)
            if path is None:
                continue
            self.approaches.append(spot)
            self.approach_flights += 1
            self._set_goal(t, here, spot, path)
            self._approaching = True
            return True
        return False

    def _forget_approach(self, spot: np.ndarray) -> None:
        """An approach flight whose way the map closed never looked from ``spot``: forget the
        spot, so that it (or a spot nearer, in the vehicle's region now) can be flown to when
        the vehicle has no reachable candidate again. Otherwise a doorway that narrows in the
        map during the flight leaves the vehicle hovering where it cannot see the doorway until
        the run ends "unreachable". At most ``MAX_READMISSIONS`` times near one spot, so a
        flickering map cannot make it fly there forever."""
        near = 2 * self.cfg.reach_tolerance_m
        n = 1 + max(
            (k for q, k in self._approach_aborts if float(np.hypot(*(q - spot))) < near),
            default=0,
        )
        self._approach_aborts.append((np.asarray(spot, dtype=float).copy(), n))
        if n > MAX_READMISSIONS:
            return
        self.approaches = [a for a in self.approaches if float(np.hypot(*(a - spot))) > 1e-9]

    def _candidates(self, pg: PlanningGrid) -> np.ndarray:
        return find_open_spaces(
            pg,
            np.array(self.visited).reshape(-1, 2),
            np.array(self.blacklist + self.set_aside).reshape(-1, 2),
            self.cfg.visit_radius_m,
            self.cfg.min_frontier_cells,
            self._min_unknown_cells(pg),
        )

    def _plan(self, pg: PlanningGrid, here: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """Waypoints (N, 2) from ``here`` to ``target`` (excluded ``here``), or None."""
        exempt = pg.required_clearance_m
        if pg.is_flyable(here, target, exempt_start_m=exempt):
            return target[None, :].copy()
        start = pg.nearest_flyable(here, exempt)
        rows, cols = pg.cell_of(target[None, :])
        if start is None or not pg.inside(rows, cols).all():
            return None
        import time

        self.replans += 1
        t0 = time.perf_counter()
        try:
            cells = astar(pg.flyable, start, (int(rows[0]), int(cols[0])))
            if cells is None:
                return None
            pts = pg.centre_of(*np.array(cells).T)
            pts[-1] = target
            return _shortcut(pg, here, pts, exempt)
        finally:  # a replan's cost: the A* search and the shortcut, found or not
            self.replan_ms.append((time.perf_counter() - t0) * 1e3)

    def _set_goal(self, t: float, here: np.ndarray, goal: np.ndarray, path: np.ndarray) -> None:
        self.goal = np.asarray(goal, dtype=float).copy()
        self.path = path
        self._best_dist = float(np.hypot(*(goal - here)))
        self._best_t = t

    def _check(self, inp: NavInput, here: np.ndarray) -> None:
        """Periodic re-examination while flying: goal still open, path still clear, progress."""
        self._last_check_t = inp.t
        assert self.goal is not None
        if self._yield_goal(inp.team):
            return
        pg = self._planning_grid(inp)
        if self.cfg.drop_explored_goals and not self._approaching:
            cands = self._candidates(pg)
            self.candidates = cands
            still_open = len(cands) > 0 and bool(
                (np.hypot(*(cands - self.goal).T) <= 2.0 * pg.resolution_m).any()
            )
            if not still_open:
                self.goals_dropped += 1
                self.goal = None
                return
        dist = float(np.hypot(*(self.goal - here)))
        if dist < self._best_dist - self.cfg.min_progress_m:
            self._best_dist, self._best_t = dist, inp.t
        elif inp.t - self._best_t > self.cfg.stall_timeout_s:
            if not self._approaching:
                self.blacklist.append(self.goal)
            self.goal = None
            self._approaching = False
            return
        route = np.vstack([here, self.path])
        clear = all(
            pg.is_flyable(a, b, exempt_start_m=pg.required_clearance_m if i == 0 else 0.0)
            for i, (a, b) in enumerate(zip(route[:-1], route[1:], strict=True))
        )
        if not clear:
            path = self._plan(pg, here, self.goal)
            if path is not None:
                self.path = path
            elif pg.nearest_flyable(here, pg.required_clearance_m) is not None:
                if self._approaching:
                    self._forget_approach(self.goal)
                else:
                    self._set_aside(self.goal)  # a search from a free start failed
                self.goal = None
                self._approaching = False

    def _yield_goal(self, team) -> bool:
        """Give the goal up (True) when a teammate of a lower id claimed one within half the
        claim radius: two vehicles that chose at once keep only one of them (priority by id)."""
        if team is None or self._approaching or self.cfg.team_utility_m <= 0:
            return False
        claims = team.claimed_goals(higher_priority_only=True)
        near = 0.5 * self.cfg.team_claim_radius_m
        if not len(claims) or float(np.hypot(*(claims - self.goal).T).min()) > near:
            return False
        self.team_yields += 1
        self.goal = None
        return True

    # ------------------------------------------------------------------ flight

    def _follow(self, inp: NavInput, here: np.ndarray) -> VelocityCommand:
        cfg = self.cfg

        def speed(path: np.ndarray, heading: float) -> float:
            return min(cfg.speed_mps, 0.8 * remaining_length(here, path) + 0.05)

        cmd, self.path = follow_path(inp, here, self.path, cfg, self.altitude_m, speed)
        return cmd

    def _hover(self) -> VelocityCommand:
        return VelocityCommand(0.0, 0.0, self.altitude_m, 0.0, "world")

    def _turn(self) -> VelocityCommand:
        """Turn in place (counter-clockwise) at the heading rate limit: a look around."""
        return VelocityCommand(0.0, 0.0, self.altitude_m, self.cfg.max_yaw_rate_rps, "world")

    # ------------------------------------------------------------------ frames, drawing

    def reframe(self, old_in_new: np.ndarray) -> None:
        """Carry every remembered map-frame point into the new map frame."""
        t = np.asarray(old_in_new, dtype=float)
        self.visited = [transform_xy(t, p)[0] for p in self.visited]
        self.blacklist = [transform_xy(t, p)[0] for p in self.blacklist]
        self.set_aside = [transform_xy(t, p)[0] for p in self.set_aside]
        self.approaches = [transform_xy(t, p)[0] for p in self.approaches]
        self._approach_aborts = [(transform_xy(t, p)[0], n) for p, n in self._approach_aborts]
        self._readmit_history = [(transform_xy(t, p)[0], n) for p, n in self._readmit_history]
        self.rule.reframe(t)
        if self.goal is not None:
            self.goal = transform_xy(t, self.goal)[0]
        if len(self.path):
            self.path = transform_xy(t, self.path)
        if len(self.candidates):
            self.candidates = transform_xy(t, self.candidates)

    def visuals(self) -> NavVisuals:
        return NavVisuals(self.candidates, self.path, self.goal)

    def stats(self) -> dict[str, Any]:
        return {
            "replans": self.replans,
            "goals_dropped": self.goals_dropped,
            **({"team_yields": self.team_yields} if self._in_team else {}),
            "blacklisted": len(self.blacklist),
            "set_aside": len(self.set_aside),
            "approaches": self.approach_flights,
            **self.rule.stats(),
            **timing_stats("plan", self.plan_ms),
            **timing_stats("replan", self.replan_ms),
        }


def _carrot(here: np.ndarray, path: np.ndarray, lookahead: float) -> np.ndarray:
    """The point ``lookahead`` m along the polyline here -> path (its end if shorter)."""
    prev = here
    left = lookahead
    for p in path:
        seg = float(np.hypot(*(p - prev)))
        if seg >= left:
            return prev + (p - prev) * (left / seg)
        left -= seg
        prev = p
    return path[-1].copy()


def _shortcut(pg: PlanningGrid, here: np.ndarray, pts: np.ndarray, exempt: float) -> np.ndarray:
    """Drop the path cells that line of sight makes unnecessary; keep the corners."""
    out = []
    anchor = here
    first = True
    i = 0
    n = len(pts)
    while i < n:
        j = i
        while j + 1 < n and pg.is_flyable(anchor, pts[j + 1], exempt if first else 0.0):
            j += 1
        out.append(pts[j])
        anchor = pts[j]
        first = False
        i = j + 1
    return np.array(out)


def remaining_length(here: np.ndarray, path: np.ndarray) -> float:
    """Length (m) from ``here`` to the path's first point and along the rest of it."""
    return float(np.hypot(*(path[0] - here))) + float(
        np.hypot(*np.diff(path, axis=0).T).sum() if len(path) > 1 else 0.0
    )


def follow_path(
    inp: NavInput,
    here: np.ndarray,
    path: np.ndarray,
    cfg,
    altitude_m: float,
    speed_of: Callable[[np.ndarray, float], float],
) -> tuple[VelocityCommand, np.ndarray]:
    """Carrot following along ``path`` (map frame, (N, 2) m): drop the points reached within
    ``cfg.reach_tolerance_m``, head for the carrot ``cfg.lookahead_m`` ahead at
    ``speed_of(path left, heading)`` m/s, halved or stopped while the heading error is large
    (turn in place). Returns the command and the path left. ``cfg`` is any planner section
    with the follower's keys (``TargetConfig``'s)."""
    while len(path) > 1 and float(np.hypot(*(path[0] - here))) < cfg.reach_tolerance_m:
        path = path[1:]
    carrot = _carrot(here, path, cfg.lookahead_m)
    d = carrot - here
    n = float(np.hypot(*d))
    heading = math.atan2(d[1], d[0]) if n > 0.05 else inp.pose.yaw
    err = wrap_angle(heading - inp.pose.yaw)
    speed = speed_of(path, heading)
    if abs(err) > cfg.turn_in_place_rad:
        speed = 0.0
    elif abs(err) > 0.5 * cfg.turn_in_place_rad:
        speed *= 0.5
    v = d / n * speed if n > 1e-6 else np.zeros(2)
    rate = heading_command(inp.pose, heading, cfg.yaw_gain, cfg.max_yaw_rate_rps)
    return VelocityCommand(float(v[0]), float(v[1]), altitude_m, rate, "world"), path
