"""The explore_lite baseline: its frontier search and cost rule on a hand-made grid, the
minimum frontier size, the progress-timeout blacklist and the early stop, reframe, and a
flight of the small world."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import GridConfig, TargetConfig, load_config
from slam_uav.grid import OccupancyGrid
from slam_uav.nav import registry
from slam_uav.nav.base import NavInput
from slam_uav.nav.explore_lite import ExploreLiteConfig, ExploreLitePlanner
from slam_uav.nav.frontier_search import frontier_cost, search_from
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.types import Pose2

HERE = np.array([1.52, 3.02])  # its cell's centre is (1.55, 3.05)


def room(gaps: dict[str, tuple[float, float]]) -> OccupancyGrid:
    """A 0.1 m grid (so the 0.1 m lattice is the grid itself): the 10 m x 6 m room observed
    free, a one-cell wall ring round it, unknown outside; ``gaps`` leave parts of the east
    wall (``"east": (y0, y1)``) and of the north wall (``"north": (x0, x1)``) unknown."""
    g = OccupancyGrid(GridConfig(resolution_m=0.1, initial_size_m=16.0), center_xy_m=(5.0, 3.0))
    xy = g.cell_to_world(*np.indices(g.shape).reshape(2, -1))
    x, y = xy[:, 0], xy[:, 1]
    inside = (x > 0) & (x < 10) & (y > 0) & (y < 6)
    ring = (x > -0.1) & (x < 10.1) & (y > -0.1) & (y < 6.1) & ~inside
    for side, (lo, hi) in gaps.items():
        if side == "east":
            ring &= ~((x > 10) & (y > lo) & (y < hi))
        else:
            ring &= ~((y > 6) & (x > lo) & (x < hi))
    store = g._log_odds.reshape(-1)  # the fixture writes through the private store
    store[inside] = -2.0
    store[ring] = 3.5
    return g


def lattice(grid: OccupancyGrid) -> PlanningGrid:
    return PlanningGrid(grid, 0.1, TargetConfig().clearance_m)


def test_cost_rule_picks_what_its_formula_says():
    """A 2 m gap far away (8.5 m) and a 1 m gap near (3 m): explore_lite's defaults weigh
    the size (the far, large one wins); a large potential_scale weighs the distance."""
    pg = lattice(room({"east": (2.0, 4.0), "north": (1.0, 2.0)}))
    found = search_from(pg, HERE, 1e-3, 1.0, 0.5)
    assert [f.size for f in found] == [20, 10]
    far, near = found
    assert far.min_distance_m == pytest.approx(8.5)
    assert near.min_distance_m == pytest.approx(3.0)
    assert far.cost == pytest.approx(1e-3 * 8.5 * 0.1 - 20 * 0.1)
    assert near.cost == pytest.approx(1e-3 * 3.0 * 0.1 - 10 * 0.1)
    assert far.cost == pytest.approx(frontier_cost(8.5, 20, 0.1, 1e-3, 1.0))
    assert far.centroid_xy == pytest.approx([10.05, 3.0])
    assert near.centroid_xy == pytest.approx([1.5, 6.05])
    assert far.middle_xy == pytest.approx([10.05, 3.05])
    flipped = search_from(pg, HERE, 10.0, 1.0, 0.5)
    assert [f.size for f in flipped] == [10, 20]  # 10*3*0.1 - 1 = 2.0 < 10*8.5*0.1 - 2 = 6.5
    assert flipped[0].cost == pytest.approx(2.0) and flipped[1].cost == pytest.approx(6.5)


def test_frontiers_below_the_minimum_size_are_dropped():
    pg = lattice(room({"east": (2.0, 4.0), "north": (1.0, 1.4)}))  # 2 m and 0.4 m
    assert [f.size for f in search_from(pg, HERE, 1e-3, 1.0, 0.5)] == [20]
    assert [f.size for f in search_from(pg, HERE, 1e-3, 1.0, 0.4)] == [20, 4]
    assert search_from(pg, HERE, 1e-3, 1.0, 2.1) == []


def test_frontiers_of_another_free_region_are_not_searched():
    """The BFS runs over the robot's 4-connected free region only."""
    g = room({"east": (2.0, 4.0)})
    xy = g.cell_to_world(*np.indices(g.shape).reshape(2, -1))
    wall = (np.abs(xy[:, 0] - 5.05) < 0.01) & (xy[:, 1] > 0) & (xy[:, 1] < 6)
    g._log_odds.reshape(-1)[wall] = 3.5  # a full wall at x = 5: the east gap is cut off
    assert search_from(lattice(g), HERE, 1e-3, 1.0, 0.5) == []
    assert [f.size for f in search_from(lattice(g), np.array([7.0, 3.0]), 1e-3, 1.0, 0.5)] == [20]


def step(planner: ExploreLitePlanner, grid: OccupancyGrid, t: float, xy=HERE):
    return planner.step(
        NavInput(t, Pose2(float(xy[0]), float(xy[1]), 0.0), np.eye(3), 1.0, None, grid)
    )


def test_no_progress_for_the_timeout_blacklists_the_goal_then_stops():
    """The vehicle is held still: the goal's frontier stays the same and its min_distance
    does not drop, so after progress_timeout_s the goal is blacklisted and the next frontier
    is sent; once both are blacklisted explore_lite stops."""
    grid = room({"east": (2.0, 4.0), "north": (1.0, 2.0)})
    planner = ExploreLitePlanner(ExploreLiteConfig(), 1.0)
    t = 0.0
    step(planner, grid, t)
    assert planner.goals_sent == 1 and planner.goal is not None
    assert planner.goal[0] > 9.0  # the east gap: the larger frontier
    while t < 30.0:
        t += 1.0
        step(planner, grid, t)
        assert planner.blacklist == [] and planner.goals_sent == 1
    while not planner.blacklist:
        t += 1.0
        step(planner, grid, t)
    assert t <= 30.0 + 1.0 / 0.33 + 1.0
    assert planner.blacklist[0] == pytest.approx([10.05, 3.0])
    assert planner.goals_sent == 2 and planner.goal[1] > 5.0  # now the north gap
    while not planner.done and t < 200.0:
        t += 1.0
        step(planner, grid, t)
    assert planner.done and planner.done_reason == "all_blacklisted"
    stats = planner.stats()
    assert stats["blacklisted"] == 2 and stats["goals_sent"] == 2
    assert isinstance(stats["replans"], int) and stats["replans"] > 10
    assert {"replan_ms_median", "replan_ms_p95", "frontiers_last"} <= set(stats)


def test_progress_keeps_the_goal():
    """A vehicle that gets closer to the frontier every plan is never timed out."""
    grid = room({"east": (2.0, 4.0)})
    planner = ExploreLitePlanner(ExploreLiteConfig(), 1.0)
    for k in range(60):
        step(planner, grid, float(k), xy=(1.5 + 0.1 * k, 3.0))
    assert planner.blacklist == [] and planner.goals_sent == 1 and not planner.done


def test_no_frontier_left_is_the_early_stop():
    planner = ExploreLitePlanner(ExploreLiteConfig(), 1.0)
    step(planner, room({}), 0.0)
    assert planner.done and planner.done_reason == "no_frontiers"


def test_reframe_carries_goal_and_blacklist():
    grid = room({"east": (2.0, 4.0), "north": (1.0, 2.0)})
    planner = ExploreLitePlanner(ExploreLiteConfig(), 1.0)
    step(planner, grid, 0.0)
    planner.blacklist.append(np.array([1.0, 2.0]))
    goal = planner.goal.copy()
    planner.reframe(np.array([1.0, -2.0, math.pi / 2]))
    assert planner.goal == pytest.approx([1.0 - goal[1], -2.0 + goal[0]])
    assert planner.blacklist[0] == pytest.approx([-1.0, -1.0])
    assert planner.prev_goal == pytest.approx([1.0 - 3.0, -2.0 + 10.05])


def test_registered_as_a_builtin_with_its_section():
    assert registry.resolve("explore_lite") is ExploreLitePlanner
    assert registry.registered()["explore_lite"].builtin
    cfg = load_config(None, ["nav.explore_lite.potential_scale=3.0"])
    section = cfg.nav.section("explore_lite", ExploreLiteConfig)
    assert section.potential_scale == 3.0 and section.gain_scale == 1.0
    assert section.speed_mps == TargetConfig().speed_mps


@pytest.mark.slow
def test_flies_the_small_world():
    from slam_uav.mission import Mission
    from slam_uav.world.world_spec import load_world_spec

    cfg = load_config(None, ["seed=0", "mission.max_time_s=120"])
    res = Mission(load_world_spec("small"), "explore_lite", 0, cfg).run().results
    assert res["collisions"] == 0
    assert res["reason"] in ("coverage", "no_frontiers", "all_blacklisted", "timeout")
    assert res["nav_stats"]["goals_sent"] >= 1
    assert res["coverage"] >= 0.5
