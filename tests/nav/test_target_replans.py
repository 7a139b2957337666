"""The target planner's replans: one per A* search, each timed; stats() reports the count and
the replan time beside its existing keys (``plan_ms_*``: one whole destination selection)."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import TargetConfig
from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.target import TargetPlanner

from .test_target_recovery import step, two_rooms


def test_each_astar_search_is_one_timed_replan():
    grid = two_rooms(door_width_m=1.2)
    pg = PlanningGrid(grid, 0.1, TargetConfig().clearance_m)
    planner = TargetPlanner(TargetConfig(), 1.0)
    here = np.array([2.0, 3.0])
    assert planner._plan(pg, here, np.array([3.0, 3.0])) is not None  # in line of sight
    assert planner.replans == 0 and planner.replan_ms == []  # no search, no replan
    assert planner._plan(pg, here, np.array([6.3, 1.0])) is not None  # through the door
    assert planner.replans == 1 and len(planner.replan_ms) == 1
    step(planner, grid)
    assert planner.replans == len(planner.replan_ms)
    assert all(ms >= 0.0 for ms in planner.replan_ms)


def test_stats_report_replans_and_their_time_beside_the_existing_keys():
    planner = TargetPlanner(TargetConfig(), 1.0)
    assert "replan_ms_median" not in planner.stats()  # no replan yet: no time reported
    planner.replans, planner.replan_ms = 3, [1.0, 2.0, 7.0]
    planner.plan_ms = [4.0, 5.0]
    stats = planner.stats()
    assert stats["replans"] == 3
    assert stats["replan_ms_median"] == 2.0 and stats["replan_ms_p95"] == pytest.approx(6.5)
    assert stats["plan_ms_median"] == 4.5  # unchanged meaning: per destination selection
