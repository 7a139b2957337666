"""Ground-truth raster: hand-made cases, then free areas, starts and tours of shipped worlds."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.world.truth_map import (
    TruthRaster,
    clearance_field,
    free_area_m2,
    min_clearance_along,
    reachable_free,
    sample_polyline,
    truth_raster,
)
from slam_uav.world.world_spec import WorldSpec, load_world_spec

PROOF_RESOLUTION_M = 0.02  # fine raster: the clearance lower bound loses <= 0.03 m


def _spec(walls: list[dict], obstacles: list[dict] | None = None) -> WorldSpec:
    return WorldSpec.model_validate(
        {
            "name": "handmade",
            "walls": walls,
            "obstacles": obstacles or [],
            "starts": [{"x": 1.0, "y": 1.0}] * 10,
            "tour": [[1.0, 1.0]],
        }
    )


def _occupied_at(raster: TruthRaster, xy: tuple[float, float]) -> bool:
    r, c = raster.world_to_cell(np.array(xy))
    return bool(raster.occupied[r, c])


# ------------------------------------------------------------------ hand-made specs


def test_axis_aligned_box_and_cylinder_cells() -> None:
    spec = _spec(
        walls=[{"start": [0, 0], "end": [4, 0], "thickness_m": 0.2}],
        obstacles=[
            {"name": "cube_1", "kind": "cube", "position": [2.0, 2.0]},
            {"name": "person_1", "kind": "person", "position": [5.0, 5.0]},
        ],
    )
    raster = truth_raster(spec, resolution_m=0.05, margin_m=1.0)
    assert raster.origin_xy_m == pytest.approx((-1.1, -1.1))
    # wall: x in [-0.1, 4.1] -> 84 cell centres, y in [-0.1, 0.1] -> 4; cube: 20 x 20 cells
    centres = raster.cell_to_world(np.indices(raster.shape).transpose(1, 2, 0))
    near_person = np.hypot(centres[..., 0] - 5.0, centres[..., 1] - 5.0) <= 0.25
    assert raster.occupied.sum() == 84 * 4 + 20 * 20 + near_person.sum()
    assert raster.occupied[near_person].all()
    assert _occupied_at(raster, (1.52, 2.48)) and not _occupied_at(raster, (1.48, 2.48))
    assert _occupied_at(raster, (4.09, 0.0)) and not _occupied_at(raster, (4.11, 0.0))


def test_rotated_cube_and_height_filter() -> None:
    spec = _spec(
        walls=[{"start": [0, 0], "end": [1, 0]}],
        obstacles=[
            {"name": "cube_1", "kind": "cube", "position": [2.025, -2.975], "yaw_deg": 45},
            {"name": "person_1", "kind": "person", "position": [-2.0, 2.0]},
        ],
    )
    raster = truth_raster(spec, resolution_m=0.05)
    # corner tips of a 45 deg cube are 0.707 m from its centre along x and y
    assert _occupied_at(raster, (2.025 + 0.6, -2.975))
    assert _occupied_at(raster, (2.025, -2.975 - 0.6))
    assert not _occupied_at(raster, (2.025 + 0.75, -2.975))
    assert not _occupied_at(raster, (2.025 + 0.4, -2.975 + 0.4))  # beyond the face at 0.354
    r0, c0 = raster.world_to_cell(np.array([1.1, -3.9]))
    r1, c1 = raster.world_to_cell(np.array([2.9, -2.1]))
    # 421 lattice points fall in the 45 deg square of 400 cells
    assert raster.occupied[r0:r1, c0:c1].sum() == 421
    # at 1.5 m the cube (1 m tall) is gone, the person (1.8 m) and the wall remain
    high = truth_raster(spec, z_m=1.5, resolution_m=0.05)
    assert not _occupied_at(high, (2.025, -2.975))
    assert _occupied_at(high, (-2.0, 2.0)) and _occupied_at(high, (0.5, 0.0))
    assert not _occupied_at(truth_raster(spec, z_m=2.0), (-2.0, 2.0))


def test_cell_round_trip() -> None:
    raster = TruthRaster(np.zeros((10, 20), bool), origin_xy_m=(-1.0, 2.0), resolution_m=0.1)
    rc = np.array([[3, 7], [0, 0], [9, 19]])
    assert (raster.world_to_cell(raster.cell_to_world(rc)) == rc).all()
    assert raster.cell_to_world(np.array([0, 0])) == pytest.approx([-0.95, 2.05])
    assert list(raster.in_bounds(np.array([[0, 0], [10, 0], [0, -1]]))) == [True, False, False]


def test_reachable_free_in_a_closed_room() -> None:
    # a 4 m x 3 m room (centre lines), 0.1 m walls: 3.9 m x 2.9 m inside
    corners = [[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]
    walls = [
        {"start": a, "end": b, "thickness_m": 0.1}
        for a, b in zip(corners[:-1], corners[1:], strict=True)
    ]
    spec = _spec(walls)
    assert free_area_m2(spec, resolution_m=0.05) == pytest.approx(3.9 * 2.9, rel=0.01)
    raster = truth_raster(spec)
    outside = reachable_free(raster, (-0.5, -0.5))
    inside = reachable_free(raster, (1.0, 1.0))
    assert outside.any() and not (outside & inside).any()
    assert not reachable_free(raster, (0.0, 1.0)).any()  # inside a wall
    with pytest.raises(ValueError, match="outside"):
        reachable_free(raster, (100.0, 0.0))


def test_clearance_is_a_tight_lower_bound() -> None:
    spec = _spec(walls=[{"start": [0, 0], "end": [4, 0], "thickness_m": 0.2}])
    raster = truth_raster(spec, resolution_m=0.02, margin_m=2.0)
    # a line 1.0 m above the wall's top face (y = 0.1)
    line = np.array([[0.5, 1.1], [3.5, 1.1]])
    clearance = min_clearance_along(raster, line, step_m=0.05)
    assert clearance.size == len(sample_polyline(line, 0.05)) == 61
    assert np.all(clearance <= 1.0) and np.all(clearance >= 1.0 - 0.03)
    assert min_clearance_along(raster, np.array([[2.0, 0.0]]))[0] == 0.0
    empty = TruthRaster(np.zeros((5, 5), bool), (0.0, 0.0), 1.0)
    assert np.isinf(clearance_field(empty)).all()


# ------------------------------------------------------------------ shipped worlds

_rasters: dict[str, TruthRaster] = {}


def _fine(name: str) -> tuple[WorldSpec, TruthRaster]:
    if name not in _rasters:
        _rasters[name] = truth_raster(load_world_spec(name), resolution_m=PROOF_RESOLUTION_M)
    return load_world_spec(name), _rasters[name]


@pytest.mark.parametrize(("name", "area"), [("map1", 280.0), ("map2", 850.0)])
def test_free_area_within_ten_percent(name: str, area: float) -> None:
    assert free_area_m2(load_world_spec(name)) == pytest.approx(area, rel=0.10)


def test_small_world_area() -> None:
    assert 30.0 < free_area_m2(load_world_spec("small")) < 40.0


@pytest.mark.parametrize("name", ["map1", "map2", "small"])
def test_starts_have_clearance(name: str) -> None:
    spec, raster = _fine(name)
    starts = np.array([s.xy for s in spec.starts])
    field = clearance_field(raster)
    clearance = [min_clearance_along(raster, xy[None, :], field=field)[0] for xy in starts]
    assert min(clearance) >= 0.7


@pytest.mark.parametrize("name", ["map1", "map2", "small"])
def test_one_free_space_holds_every_start_and_waypoint(name: str) -> None:
    spec, raster = _fine(name)
    free = reachable_free(raster, spec.starts[0].xy)
    rc = raster.world_to_cell(np.array([*(s.xy for s in spec.starts), *spec.tour]))
    assert free[rc[:, 0], rc[:, 1]].all()
    # the free space is the building's inside: it does not reach the raster's border
    assert not (free[0].any() or free[-1].any() or free[:, 0].any() or free[:, -1].any())


@pytest.mark.parametrize("name", ["map1", "map2", "small"])
def test_tour_keeps_clearance(name: str) -> None:
    spec, raster = _fine(name)
    tour = np.array([spec.starts[0].xy, *spec.tour])
    assert min_clearance_along(raster, tour, step_m=0.01).min() >= 0.55
    assert spec.tour_length_m() <= 250.0
