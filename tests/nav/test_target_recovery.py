"""The target planner's recovery when the map shows a doorway closed: set-aside destinations
come back once the map connects them, and unreachable candidates are looked at from close by."""

from __future__ import annotations

import numpy as np

from slam_uav.config import TargetConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.nav.base import NavInput
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.target import MAX_READMISSIONS, TargetPlanner
from slam_uav.types import Pose2

from .test_planning_grid import room_grid


def two_rooms(door_width_m: float) -> OccupancyGrid:
    """The 10 m x 6 m room split by a wall at x = 5 with a door centred on y = 3; the east
    room is observed up to x = 6.5 and unknown beyond."""
    g = room_grid(known_x_max=6.5)
    xy = g.cell_to_world(*np.indices(g.shape).reshape(2, -1))
    wall = (np.abs(xy[:, 0] - 5.0) < 0.08) & (xy[:, 1] > 0.0) & (xy[:, 1] < 6.0)
    wall &= np.abs(xy[:, 1] - 3.0) > 0.5 * door_width_m
    g._log_odds.reshape(-1)[wall] = 3.5
    return g


def step(planner: TargetPlanner, grid: OccupancyGrid, xy=(2.0, 3.0), t: float = 0.0):
    return planner.step(NavInput(t, Pose2(xy[0], xy[1], 0.0), np.eye(3), 1.0, None, grid))


def test_unreachable_candidates_are_approached_not_flown_into():
    grid = two_rooms(door_width_m=0.5)  # too narrow for the drone: the east room is cut off
    pg = PlanningGrid(grid, 0.1, TargetConfig().clearance_m)
    assert not pg.reachable_from(np.array([2.0, 3.0]), np.array([[6.3, 3.0]]))[0]
    planner = TargetPlanner(TargetConfig(), 1.0)
    step(planner, grid)
    assert planner.goal is not None and len(planner.approaches) == 1
    assert planner.goal[0] < 5.0 - pg.required_clearance_m + 0.1  # stays on the west side
    assert abs(planner.goal[1] - 3.0) < 0.5  # in front of the doorway
    # reaching it is not a stop, and the same spot is not approached twice
    for _ in range(3):
        step(planner, grid, xy=tuple(planner.goal) if planner.goal is not None else (2.0, 3.0))
    assert planner.stops == 0 and len(planner.approaches) == 1 and not planner.done


def test_set_aside_destination_is_readmitted_when_the_doorway_opens():
    planner = TargetPlanner(TargetConfig(), 1.0)
    east = np.array([6.4, 3.0])
    planner._set_aside(east)
    step(planner, two_rooms(door_width_m=0.5))
    assert len(planner.set_aside) == 1  # still cut off: stays aside
    planner.goal = None
    planner._approaching = False
    step(planner, two_rooms(door_width_m=1.2))
    assert not planner.set_aside and not planner.blacklist
    assert planner.goal is not None and planner.goal[0] > 5.0  # east room, through the door


def test_a_destination_set_aside_too_often_is_blacklisted():
    planner = TargetPlanner(TargetConfig(), 1.0)
    east = np.array([6.4, 3.0])
    open_door = PlanningGrid(two_rooms(1.2), 0.1, TargetConfig().clearance_m)
    for _ in range(MAX_READMISSIONS):
        planner._set_aside(east)
        planner._readmit(open_door, np.array([2.0, 3.0]))
        assert not planner.set_aside
    planner._set_aside(east)
    assert len(planner.blacklist) == 1 and not planner.set_aside


def test_a_spot_to_look_from_must_see_the_point():
    """The reachable cell nearest to a point behind a wall is on the wall's other side; the
    nearest one that sees the point looks through the doorway."""
    pg = PlanningGrid(two_rooms(door_width_m=0.5), 0.1, TargetConfig().clearance_m)
    here, behind = np.array([2.0, 3.0]), np.array([5.6, 2.0])  # east of the wall, south of door
    blind = pg.nearest_reachable(here, behind, 3.0)
    seeing = pg.nearest_reachable(here, behind, 3.0, visible=True)
    assert blind is not None and seeing is not None
    assert abs(blind[1] - 2.0) < 0.2 and not pg.sees(blind, behind)  # straight through the wall
    assert pg.sees(seeing, behind) and seeing[1] > 2.5  # up toward the doorway


def _wall_at(grid: OccupancyGrid, x_m: float) -> OccupancyGrid:
    """``grid`` with a full-height wall across the room at ``x_m``: the west room is cut in two."""
    g = grid.copy()
    xy = g.cell_to_world(*np.indices(g.shape).reshape(2, -1))
    g._log_odds.reshape(-1)[(np.abs(xy[:, 0] - x_m) < 0.08) & (xy[:, 1] > 0.0)] = 3.5
    return g


def _check_now(planner: TargetPlanner, grid: OccupancyGrid, xy, t: float) -> None:
    planner._last_check_t = -np.inf  # the periodic check is due
    step(planner, grid, xy=xy, t=t)


def test_an_approach_whose_way_the_map_closes_is_forgotten_and_flown_again():
    """The map closes the way to the spot mid-flight (here: a wall appears between): the
    spot was never looked from, so once the way opens again it is flown to again."""
    open_map, closed = two_rooms(door_width_m=0.5), _wall_at(two_rooms(door_width_m=0.5), 3.0)
    planner = TargetPlanner(TargetConfig(), 1.0)
    step(planner, open_map)
    spot = planner.goal.copy()
    assert planner._approaching and spot[0] > 3.5
    _check_now(planner, closed, xy=(2.0, 3.0), t=1.0)
    assert planner.goal is None and not planner.approaches and not planner.done
    step(planner, open_map, t=2.0)
    assert planner._approaching and np.allclose(planner.goal, spot)
    assert planner.stats()["approaches"] == 2


def test_an_approach_closed_too_often_stays_remembered():
    """A map that keeps closing the way to one spot cannot make the vehicle fly there forever:
    after MAX_READMISSIONS aborted flights near it the spot counts as looked from."""
    open_map, closed = two_rooms(door_width_m=0.5), _wall_at(two_rooms(door_width_m=0.5), 3.0)
    planner = TargetPlanner(TargetConfig(), 1.0)
    flights = 0
    for k in range(MAX_READMISSIONS + 2):
        step(planner, open_map, t=2.0 * k)
        if planner.goal is None:
            break
        flights += 1
        _check_now(planner, closed, xy=(2.0, 3.0), t=2.0 * k + 1.0)
        assert planner.goal is None
    assert flights == MAX_READMISSIONS + 1
    assert len(planner.approaches) == 1 and planner.stats()["approaches"] == flights
