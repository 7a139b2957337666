"""When the target planner may declare a map explored (nav/verdict.py): never on the first
empty list, never before a full turn, never with leftover frontier next to a wall that a
reachable spot sees, never in a map frame still to be aligned."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import TargetConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.nav.base import NavInput
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.target import TargetPlanner
from slam_uav.nav.verdict import ExploredRule, LookAround
from slam_uav.types import Pose2

from .test_planning_grid import room_grid

HERE = (5.0, 3.0)


def unknown_strip_by_the_wall(grid: OccupancyGrid) -> OccupancyGrid:
    """The room with a 0.2 m strip of unknown floor along the south wall for 4 < x < 6:
    too near the wall for any destination with the vehicle's clearance."""
    xy = grid.cell_to_world(*np.indices(grid.shape).reshape(2, -1))
    strip = (xy[:, 0] > 4.0) & (xy[:, 0] < 6.0) & (xy[:, 1] > 0.1) & (xy[:, 1] < 0.3)
    grid._log_odds.reshape(-1)[strip] = 0.0
    return grid


def nav_input(grid, xy=HERE, yaw=0.0, t=0.0, settled=True) -> NavInput:
    return NavInput(t, Pose2(xy[0], xy[1], yaw), np.eye(3), 1.0, None, grid, settled)


def turn_fully(planner: TargetPlanner, grid, xy=HERE, settled=True) -> int:
    """Step the planner through its turn in place (as if the vehicle turned as commanded);
    the number of steps taken."""
    yaw, steps = 0.0, 0
    while True:
        cmd = planner.step(nav_input(grid, xy, yaw, 0.05 * steps, settled))
        steps += 1
        if not planner._look.active:
            return steps
        assert cmd.vx_mps == 0.0 and cmd.vy_mps == 0.0 and cmd.yaw_rate_rps > 0.0
        yaw = (yaw + cmd.yaw_rate_rps * 0.05 + math.pi) % (2 * math.pi) - math.pi
        assert steps < 1000


def test_the_fully_known_room_is_explored_only_after_a_full_turn():
    grid = room_grid()
    planner = TargetPlanner(TargetConfig(), 1.0)
    planner.step(nav_input(grid))
    assert not planner.done and planner._look.active  # first empty list: look around first
    steps = turn_fully(planner, grid)
    assert steps * 0.05 * TargetConfig().max_yaw_rate_rps >= 2 * math.pi - 0.06
    planner.step(nav_input(grid))
    assert planner.done and planner.done_reason == "explored"
    assert planner.rule.stats()["look_arounds"] == 1


def test_the_papers_rule_declares_it_on_the_first_empty_list():
    planner = TargetPlanner(TargetConfig(explored_rule="paper"), 1.0)
    planner.step(nav_input(room_grid()))
    assert planner.done and planner.done_reason == "explored"


def test_leftover_frontier_by_a_wall_is_looked_at_from_the_nearest_spot():
    grid = unknown_strip_by_the_wall(room_grid())
    pg = PlanningGrid(grid, 0.1, TargetConfig().clearance_m)
    planner = TargetPlanner(TargetConfig(), 1.0)
    assert len(planner._candidates(pg)) == 0  # no destination: all of it is too near the wall
    turn_fully(planner, grid)
    planner.step(nav_input(grid))
    assert not planner.done and planner.goal is not None
    spot = planner.goal
    assert 4.0 - 0.5 < spot[0] < 6.0 + 0.5 and spot[1] < 1.0  # in front of the strip
    assert pg.flyable[tuple(int(v[0]) for v in pg.cell_of(spot[None, :]))]
    # arrived and the strip is still unknown (this grid never learns): each spot is flown to
    # once, a few along the 2 m strip, then the verdict waits for a turn where it is taken
    spots = [spot.copy()]
    xy = tuple(spot)
    for _ in range(10):
        planner.step(nav_input(grid, xy=xy))
        if planner.goal is None:
            break
        spots.append(planner.goal.copy())
        xy = tuple(planner.goal)
    assert 1 <= len(spots) <= 5
    assert min(math.dist(a, b) for a in spots for b in spots if a is not b) > 0.5 or len(spots) == 1
    assert not planner.done and planner._look.active
    turn_fully(planner, grid, xy=xy)
    planner.step(nav_input(grid, xy=xy))
    assert planner.done and planner.rule.stats()["views"] == len(spots)


def test_an_unaligned_map_frame_sends_the_vehicle_on_an_excursion():
    grid = room_grid()
    planner = TargetPlanner(TargetConfig(), 1.0)
    planner.step(nav_input(grid, settled=False))
    turn_fully(planner, grid, settled=False)
    planner.step(nav_input(grid, settled=False))
    assert not planner.done and planner.goal is not None
    first = planner.goal.copy()
    assert math.dist(first, HERE) > 4.0  # far across the room: the alignment gets its path
    planner.step(nav_input(grid, xy=tuple(first), settled=False))
    planner.step(nav_input(grid, xy=tuple(first), settled=False))
    assert planner.goal is not None and math.dist(planner.goal, first) > 4.0  # somewhere new
    assert planner.rule.stats()["alignment_excursions"] == 2


def test_excursion_spots_are_carried_into_a_new_map_frame():
    rule = ExploredRule()
    rule.turned_at(np.array([1.0, 0.0]))
    rule.excursions.append(np.array([2.0, 0.0]))
    rule.reframe(np.array([10.0, 0.0, math.pi / 2]))
    assert np.allclose(rule.turns[0], [10.0, 1.0]) and np.allclose(rule.excursions[0], [10.0, 2.0])


def test_look_around_counts_the_turn_across_the_wrap():
    look = LookAround()
    look.start(3.0)
    yaws = [3.0 + 0.3 * k for k in range(1, 22)]
    done = [look.update((y + math.pi) % (2 * math.pi) - math.pi) for y in yaws]
    assert done.index(True) == 20  # 21 * 0.3 rad = 6.3 rad > 2 pi, the 20 before are not
