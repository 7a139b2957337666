"""Every world's tour is collision-free: proven on the geometry and by flying it."""

from __future__ import annotations

import pytest

from slam_uav.config import Config
from slam_uav.mission import Mission, tour_waypoints
from slam_uav.world.truth_map import min_clearance_along, truth_raster
from slam_uav.world.world_spec import load_world_spec

WORLDS = ("small", "map1", "map2")


@pytest.mark.parametrize("world", WORLDS)
def test_tour_from_every_start_keeps_clearance(world):
    spec = load_world_spec(world)
    raster = truth_raster(spec, resolution_m=0.02)
    for start in range(len(spec.starts)):
        pts = tour_waypoints(spec, start)
        assert min_clearance_along(raster, pts, step_m=0.02).min() >= 0.44, (world, start)


@pytest.mark.slow
@pytest.mark.parametrize("world", WORLDS)
def test_flying_the_tour_never_touches_anything(world):
    cfg = Config()
    cfg.slam.enabled = False  # this test is about flight; SLAM has its own tests
    outcome = Mission(load_world_spec(world), "tour", 0, cfg).run()
    res = outcome.results
    assert res["completed"], res["reason"]
    assert res["collisions"] == 0, res["collision_events"]
    assert res["rotor_saturation_fraction"] < 0.05
    spec = load_world_spec(world)
    assert res["distance_m"] > 0.8 * spec.tour_length_m()
