"""The floor-plan generator: valid by construction over many seeds, deterministic per seed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from slam_uav.errors import UserError
from slam_uav.world.floorplan import DOOR_WIDTH_M, generate_floor_plan
from slam_uav.world.world_completion import START_CLEARANCE_M, navigable_space

CASES = [(seed, 120.0, 4) for seed in range(16)] + [
    (100, 40.0, 0),
    (101, 60.0, 2),
    (102, 300.0, 10),
    (103, 400.0, 12),
]


def _islands(spec) -> int:
    """Walls standing free: no other wall within 0.5 m of any of their pieces."""
    boxes = [w.pieces(i, spec.wall_height_m) for i, w in enumerate(spec.walls)]
    count = 0
    for i, own in enumerate(boxes):
        corners = np.vstack([b.footprint_xy() for b in own])
        others = [b for j, bs in enumerate(boxes) if j != i for b in bs]
        if all(b.distance_xy(*corners.T).min() > 0.5 for b in others):
            count += 1
    return count


@pytest.mark.parametrize(("seed", "area", "obstacles"), CASES)
def test_generated_plans_are_one_reachable_free_space(seed, area, obstacles):
    spec = generate_floor_plan(seed, area, obstacles)
    nav = navigable_space(spec.solids())
    assert ndimage.label(nav.interior)[1] == 1  # one enclosed free space
    assert nav.components == 1  # one piece with the vehicle's clearance
    rows, cols = nav.cells(np.array([s.xy for s in spec.starts]))
    assert nav.region[rows, cols].all()
    assert (nav.clearance_m[rows, cols] >= START_CLEARANCE_M - 1e-9).all()
    doors = [d for w in spec.walls for d in w.doors]
    assert doors and all(d.width_m >= DOOR_WIDTH_M[0] for d in doors)
    assert len(spec.obstacles) == obstacles
    assert len(spec.anchors) >= 4
    x0, y0, x1, y1 = spec.bounds_xy()
    assert (x1 - x0) * (y1 - y0) == pytest.approx(area, rel=0.1)


def test_the_generator_makes_corridors_and_islands():
    specs = [generate_floor_plan(seed, 200.0, 6) for seed in range(5)]
    assert any("corridor" in s.description for s in specs)
    assert sum(_islands(s) for s in specs) >= 1
    assert any(o.kind == "barrier" for s in specs for o in s.obstacles)


def test_same_seed_same_world_other_seed_other_world():
    a, b = generate_floor_plan(5, 120.0, 4), generate_floor_plan(5, 120.0, 4)
    assert a.model_dump() == b.model_dump()
    assert generate_floor_plan(6, 120.0, 4).model_dump()["walls"] != a.model_dump()["walls"]


@pytest.mark.parametrize(
    ("area", "obstacles", "needle"),
    [(5.0, 0, "--area"), (1e6, 0, "--area"), (60.0, 50, "--obstacles"), (60.0, -1, "--obstacles")],
)
def test_impossible_requests_are_user_errors(area, obstacles, needle):
    with pytest.raises(UserError, match=needle):
        generate_floor_plan(0, area, obstacles)
