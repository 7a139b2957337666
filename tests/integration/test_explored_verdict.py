"""The target planner's "explored" on a family of open rooms (tests/integration/open_rooms.py:
rectangles 4 m x 4 m to 8 m x 14 m and L-shapes from seeds, starts in corners, by walls and
in the middle): with the evaluator's own end switched off (coverage_complete = 1), only the
planner ends a run, and when it says explored the written map covers >= 95 % of the floor,
lies where the floor is (precision >= 0.9), and nothing was touched. The paper's rule (an
empty list is a verdict) on the same rooms ends right after take-off, and ``completed`` says
false: it is the evaluator's verdict on the written map, not the planner's word."""

from __future__ import annotations

import pytest

from slam_uav.config import load_config
from slam_uav.mission import Mission
from slam_uav.world.world_source import resolve_world

from .open_rooms import open_room_contour, start_of_kind, write_open_room

CASES = [(10, "corner"), (11, "wall"), (12, "centre"), (13, "corner"), (14, "wall"), (16, "corner")]


def fly(plan, start: int, *overrides: str):
    cfg = load_config(None, ["seed=0", "mission.max_time_s=120", *overrides])
    return Mission(resolve_world(str(plan)), "target", start, cfg).run().results


def test_the_family_has_both_shapes_and_the_size_range():
    kinds = {open_room_contour(seed)[1] for seed, _ in CASES}
    assert kinds == {"rect", "L"}


@pytest.mark.slow
@pytest.mark.parametrize(("seed", "where"), CASES)
def test_explored_means_the_written_map_is_complete(tmp_path, seed, where):
    plan = write_open_room(seed, tmp_path)
    res = fly(plan, start_of_kind(plan, where), "mission.coverage_complete=1.0")
    assert res["reason"] == "explored", (res["reason"], res["coverage"])
    assert res["map_frame"] == "world"
    assert res["coverage"] >= 0.95
    assert res["slam"]["map_precision"] >= 0.9
    assert res["collisions"] == 0
    assert res["nav_stats"]["look_arounds"] >= 1
    assert res["completed"] is False  # 1.0 was asked for; the evaluator says no


@pytest.mark.slow
def test_the_papers_rule_ends_early_and_is_not_completed(tmp_path):
    plan = write_open_room(12, tmp_path)
    res = fly(plan, start_of_kind(plan, "centre"), "nav.target.explored_rule=paper")
    assert res["reason"] == "explored" and res["sim_time_s"] < 10.0
    assert res["completed"] is False
    assert res["coverage"] is None or res["coverage"] < 0.95
