"""PlanningGrid pooling, clearance, isFlyable and FindOpenSpaces on hand-made grids."""

from __future__ import annotations

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.nav.frontiers import find_open_spaces, frontier_mask
from slam_uav.nav.planning_grid import PlanningGrid


def room_grid(known_x_max: float = 10.0) -> OccupancyGrid:
    """A 10 m x 6 m room (walls occupied), observed free for x < known_x_max, unknown beyond."""
    g = OccupancyGrid(GridConfig(initial_size_m=16.0), center_xy_m=(5.0, 3.0))
    lo = g.log_odds  # read-only view: write through the private store for the fixture
    store = g._log_odds
    xy = g.cell_to_world(*np.indices(lo.shape).reshape(2, -1))
    x, y = xy[:, 0].reshape(lo.shape), xy[:, 1].reshape(lo.shape)
    inside = (x > 0) & (x < 10) & (y > 0) & (y < 6)
    wall = ((np.abs(x) < 0.1) | (np.abs(x - 10) < 0.1)) & (y > -0.1) & (y < 6.1)
    wall |= ((np.abs(y) < 0.1) | (np.abs(y - 6) < 0.1)) & (x > -0.1) & (x < 10.1)
    store[inside & (x < known_x_max)] = -2.0
    store[wall & (x < known_x_max + 0.1)] = 3.5
    return g


def test_pooling_and_clearance():
    pg = PlanningGrid(room_grid(), 0.1, 0.45)
    assert pg.resolution_m == 0.1 and pg.factor == 2
    r, c = pg.cell_of(np.array([[5.0, 3.0], [0.2, 3.0], [5.0, 5.7]]))
    assert pg.free[r, c].all()
    assert pg.clearance_m[r[0], c[0]] > 2.5
    assert pg.flyable[r[0], c[0]] and not pg.flyable[r[1], c[1]] and not pg.flyable[r[2], c[2]]
    wr, wc = pg.cell_of(np.array([[0.0, 3.0]]))
    assert pg.occupied[wr, wc].all()


def test_is_flyable():
    pg = PlanningGrid(room_grid(), 0.1, 0.45)
    assert pg.is_flyable(np.array([1.0, 1.0]), np.array([9.0, 5.0]))
    assert not pg.is_flyable(np.array([1.0, 3.0]), np.array([11.0, 3.0]))  # through the wall
    assert not pg.is_flyable(np.array([5.0, 0.2]), np.array([5.0, 3.0]))  # starts at the wall
    assert pg.is_flyable(np.array([5.0, 0.2]), np.array([5.0, 3.0]), exempt_start_m=0.45)


def test_frontiers_of_a_half_seen_room():
    pg = PlanningGrid(room_grid(known_x_max=6.0), 0.1, 0.45)
    front = frontier_mask(pg, min_cluster_cells=4)
    xy = pg.centre_of(*np.nonzero(front))
    assert len(xy) > 10
    assert np.all(np.abs(xy[:, 0] - 6.0) < 0.25)  # on the border to the unknown half
    assert np.all((xy[:, 1] > 0.45) & (xy[:, 1] < 5.55))  # with clearance from the walls
    assert not frontier_mask(PlanningGrid(room_grid(), 0.1, 0.45), 4).any()  # all seen


def test_find_open_spaces_skips_visited_and_blacklisted():
    pg = PlanningGrid(room_grid(known_x_max=6.0), 0.1, 0.45)
    all_xy = find_open_spaces(pg, np.zeros((0, 2)), np.zeros((0, 2)), 1.0, 4)
    some = find_open_spaces(pg, np.array([[6.0, 1.0]]), np.array([[6.0, 5.0]]), 1.0, 4)
    assert 0 < len(some) < len(all_xy)
    assert np.all(np.hypot(*(some - [6.0, 1.0]).T) > 1.0)
    assert np.all(np.hypot(*(some - [6.0, 5.0]).T) > 1.0)
    assert len(np.unique(all_xy, axis=0)) == len(all_xy)  # each point listed once


def test_small_frontier_specks_are_ignored():
    g = room_grid()
    store = g._log_odds
    r, c = g.world_to_cell(np.array([[5.01, 3.01]]))
    store[r[0] : r[0] + 4, c[0] : c[0] + 4] = 0.0  # a 0.2 m speck of unobserved floor
    pg = PlanningGrid(g, 0.1, 0.45)
    assert frontier_mask(pg, 1).any()
    assert not frontier_mask(pg, 1, min_unknown_cells=5).any()
    half = room_grid(known_x_max=6.0)  # a real frontier survives both thresholds
    assert frontier_mask(PlanningGrid(half, 0.1, 0.45), 6, min_unknown_cells=10).any()


def test_planning_starts_from_the_nearest_flyable_cell_near_a_wall():
    """Standing 0.25 m from a wall (inside the inflation) still plans, and blacklists nothing."""
    from slam_uav.config import TargetConfig
    from slam_uav.nav.base import NavInput
    from slam_uav.nav.target import TargetPlanner
    from slam_uav.types import Pose2

    g = room_grid(known_x_max=6.0)
    store = g._log_odds
    xy = g.cell_to_world(*np.indices(g.shape).reshape(2, -1))
    inner = (np.abs(xy[:, 0] - 3.0) < 0.08) & (xy[:, 1] > 1.5) & (xy[:, 1] < 6.0)
    store.reshape(-1)[inner] = 3.5  # an inner wall x = 3 from y = 1.5 up: the way round is south
    pg = PlanningGrid(g, 0.1, 0.45)
    here = np.array([2.75, 3.0])  # 0.25 m west of the inner wall
    assert pg.nearest_flyable(here, 0.0) is None
    assert pg.nearest_flyable(here, 0.45) is not None
    planner = TargetPlanner(TargetConfig(), 1.0)
    inp = NavInput(0.0, Pose2(2.75, 3.0, 0.0), np.eye(3), 1.0, None, g)
    planner.step(inp)
    assert planner.goal is not None and not planner.blacklist
    assert len(planner.path) >= 1
