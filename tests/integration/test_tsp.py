"""The frontier-tour planner (``--nav tsp``) flies the small world on the live estimate: it
ends the run, safely, with the map covered, and reports its replan timings."""

from __future__ import annotations

from slam_uav.config import load_config
from slam_uav.mission import Mission
from slam_uav.world.world_spec import load_world_spec


def test_tsp_maps_the_small_world():
    cfg = load_config(None, ["seed=0", "mission.max_time_s=120"])
    res = Mission(load_world_spec("small"), "tsp", 0, cfg).run().results
    assert res["localisation"] == "estimate"
    assert res["collisions"] == 0
    assert res["completed"], res["reason"]
    assert res["reason"] in ("coverage", "explored")
    assert res["coverage"] >= 0.9
    assert res["sim_time_s"] < 120
    stats = res["nav_stats"]
    assert isinstance(stats["replans"], int) and stats["replans"] > 0
    assert stats["tour_solves"] > 0
    assert stats["replan_ms_median"] <= stats["replan_ms_p95"]
