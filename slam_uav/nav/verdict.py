"""When a planner may say "the map is explored": only when the map can support it.

An empty list of frontier destinations is not yet a verdict. Right after take-off the map
holds a few square metres and the clearance lattice may have no candidate at all; the
scanner's 90-degree blind sector hides what is behind the vehicle; frontier cells too close
to a wall to be destinations themselves are still unexplored floor; and a map in the
odometry frame is about to be re-mapped by the UWB alignment. So, once the planner's own list
is empty, :class:`ExploredRule` says what to do next, in this order:

1. ``look_around``: no full turn has been made yet: turn once in place (the first verdict).
2. ``view``: a frontier cell of the reachable region (free, next to unknown space, with or
   without the clearance) is seen from the flyable cell of the vehicle's region nearest to it
   with a line of sight (within ``VIEW_SEARCH_M``), unless that spot was flown to already:
   fly there and look.
3. ``align``: the map frame is not settled (the estimator has not aligned its odometry with
   the world and has not given up): fly to the reachable flyable cell farthest from here and
   from the previous such spots, so the alignment gets its path.
4. ``look_around``: no full turn was made within ``TURN_RADIUS_M`` of here: turn once more
   (the last verdict is taken where the vehicle has looked all round).
5. ``explored``.

Frames: the planner's map frame, metres; :meth:`ExploredRule.reframe` carries what it
remembers across a change of frame. All mask work is numpy/scipy on the planning lattice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from slam_uav.nav.base import NavInput, transform_xy, wrap_angle
from slam_uav.nav.frontiers import frontier_cells
from slam_uav.nav.planning_grid import PlanningGrid

VIEW_SEARCH_M = 3.0
"""Radius around a leftover frontier cell searched for a reachable spot that sees it, m."""
MAX_VIEW_TESTS = 24
"""Leftover frontier cells (nearest first, 0.5 m apart) given a viewpoint search per call."""
VIEW_SPACING_M = 0.5
"""Leftover frontier cells nearer than this to one already tested share its viewpoint."""
TURN_RADIUS_M = 1.0
"""A full turn counts for the places within this distance of where it was made, m."""
SPOT_TOLERANCE_M = 0.6
"""Two viewpoints (or excursion spots) nearer than this are the same place, m."""
FULL_TURN_RAD = 2.0 * math.pi

Action = Literal["look_around", "view", "align", "explored"]


@dataclass(frozen=True)
class Verdict:
    """What to do with an empty destination list: ``action`` and, to fly, its ``spot``."""

    action: Action
    spot: np.ndarray | None = None


class LookAround:
    """A full turn in place: :meth:`update` with each pose until it returns True."""

    def __init__(self) -> None:
        self.active = False
        self._turned = 0.0
        self._last_yaw = 0.0

    def start(self, yaw_rad: float) -> None:
        self.active, self._turned, self._last_yaw = True, 0.0, yaw_rad

    def update(self, yaw_rad: float) -> bool:
        """Accumulate the turn since the last call; True (and inactive) once it is complete."""
        self._turned += abs(wrap_angle(yaw_rad - self._last_yaw))
        self._last_yaw = yaw_rad
        if self._turned >= FULL_TURN_RAD:
            self.active = False
            return True
        return False


class ExploredRule:
    """Decides, once a planner's destination list is empty, whether the map is explored; see
    the module docstring. Remembers where it turned, looked and flew (map frame)."""

    def __init__(self) -> None:
        self.turns: list[np.ndarray] = []  # where full turns were completed
        self.viewpoints: list[np.ndarray] = []  # spots flown to for leftover frontier cells
        self.excursions: list[np.ndarray] = []  # spots flown to for the alignment
        self.views_started = 0
        self.excursions_started = 0

    def decide(
        self,
        inp: NavInput,
        pg: PlanningGrid,
        min_cluster_cells: int,
        min_unknown_cells: int,
    ) -> Verdict:
        here = np.array([inp.pose.x, inp.pose.y])
        if not self.turns:
            return Verdict("look_around")
        spot = self._viewpoint(pg, here, min_cluster_cells, min_unknown_cells)
        if spot is not None:
            self.viewpoints.append(spot)
            self.views_started += 1
            return Verdict("view", spot)
        if not inp.frame_settled:
            spot = self._excursion(pg, here)
            if spot is not None:
                self.excursions.append(spot)
                self.excursions_started += 1
                return Verdict("align", spot)
        if not _near_any(here, self.turns, TURN_RADIUS_M):
            return Verdict("look_around")
        return Verdict("explored")

    def turned_at(self, xy: np.ndarray) -> None:
        self.turns.append(np.asarray(xy, dtype=float)[:2].copy())

    def _viewpoint(
        self, pg: PlanningGrid, here: np.ndarray, min_cluster_cells: int, min_unknown_cells: int
    ) -> np.ndarray | None:
        """A reachable spot not flown to yet that sees a leftover frontier cell, or None."""
        if pg.nearest_flyable(here, pg.required_clearance_m) is None:
            return None
        rows, cols = np.nonzero(frontier_cells(pg, min_cluster_cells, min_unknown_cells))
        if len(rows) == 0:
            return None
        cells = pg.centre_of(rows, cols)
        tested: list[np.ndarray] = []
        for k in np.argsort(np.hypot(*(cells - here).T), kind="stable"):
            if len(tested) >= MAX_VIEW_TESTS:
                break
            cell = cells[k]
            if _near_any(cell, tested, VIEW_SPACING_M):
                continue
            tested.append(cell)
            spot = pg.nearest_reachable(here, cell, VIEW_SEARCH_M, visible=True)
            if spot is None or _near_any(spot, self.viewpoints, SPOT_TOLERANCE_M):
                continue
            if float(np.hypot(*(spot - here))) < SPOT_TOLERANCE_M:
                self.viewpoints.append(spot)  # standing there already: looked at it
                continue
            return spot
        return None

    def _excursion(self, pg: PlanningGrid, here: np.ndarray) -> np.ndarray | None:
        """The flyable cell of the vehicle's region farthest from here and from the previous
        excursion spots (farthest-point choice), or None when the region is a single spot."""
        if pg.nearest_flyable(here, pg.required_clearance_m) is None:
            return None
        cells = pg.centre_of(*np.nonzero(pg.flyable))
        cells = cells[pg.reachable_from(here, cells)]
        if len(cells) == 0:
            return None
        seen = np.array([here, *self.excursions])
        d = np.sqrt(((cells[:, None, :] - seen[None, :, :]) ** 2).sum(axis=-1)).min(axis=1)
        k = int(np.argmax(d))
        if d[k] < 2.0 * SPOT_TOLERANCE_M:
            return None
        return cells[k]

    def reframe(self, old_in_new: np.ndarray) -> None:
        t = np.asarray(old_in_new, dtype=float)
        self.turns = [transform_xy(t, p)[0] for p in self.turns]
        self.viewpoints = [transform_xy(t, p)[0] for p in self.viewpoints]
        self.excursions = [transform_xy(t, p)[0] for p in self.excursions]

    def stats(self) -> dict[str, int]:
        return {
            "look_arounds": len(self.turns),
            "views": self.views_started,
            "alignment_excursions": self.excursions_started,
        }


def _near_any(xy: np.ndarray, points: list[np.ndarray], radius_m: float) -> bool:
    return any(float(np.hypot(*(xy - p))) < radius_m for p in points)
