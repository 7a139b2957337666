"""Map precision / recall and coverage against a hand-made room's ground-truth raster."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import GridConfig
from slam_uav.eval.map_quality import coverage, map_precision_recall, observable_walls
from slam_uav.grid import OccupancyGrid
from slam_uav.world.truth_map import TruthRaster, reachable_free, truth_raster
from slam_uav.world.world_spec import WorldSpec

START = (1.0, 1.0)
RES = 0.05


@pytest.fixture(scope="module")
def truth() -> TruthRaster:
    """A 4 m x 3 m room (wall centre lines), 0.1 m walls, a 1 m cube at (2.5, 1.5)."""
    corners = [[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]
    walls = [
        {"start": a, "end": b, "thickness_m": 0.1}
        for a, b in zip(corners[:-1], corners[1:], strict=True)
    ]
    spec = WorldSpec.model_validate(
        {
            "name": "room",
            "walls": walls,
            "obstacles": [{"name": "cube_1", "kind": "cube", "position": [2.5, 1.5]}],
            "starts": [{"x": 1.0, "y": 1.0}] * 10,
            "tour": [[1.0, 1.0]],
        }
    )
    return truth_raster(spec, resolution_m=RES)


def _perfect(truth: TruthRaster) -> np.ndarray:
    """The map a perfect mapper would build: walls seen occupied, reachable space free."""
    values = np.full(truth.shape, -1, dtype=np.int8)
    values[reachable_free(truth, START)] = 0
    values[truth.occupied] = 100
    return values


def test_perfect_map_scores_one(truth: TruthRaster) -> None:
    values = _perfect(truth)
    assert map_precision_recall(values, truth.origin_xy_m, RES, truth, START) == (1.0, 1.0)
    assert coverage(values, truth.origin_xy_m, RES, truth, START) == 1.0


def test_other_origin_and_extent_are_resampled_by_world_position(truth: TruthRaster) -> None:
    # the same map inside a bigger grid: 7 unknown columns left, 3 unknown rows below
    values = np.full((truth.shape[0] + 10, truth.shape[1] + 20), -1, dtype=np.int8)
    values[3 : 3 + truth.shape[0], 7 : 7 + truth.shape[1]] = _perfect(truth)
    origin = (truth.origin_xy_m[0] - 7 * RES, truth.origin_xy_m[1] - 3 * RES)
    precision, recall = map_precision_recall(values, origin, RES, truth, START)
    assert precision == pytest.approx(1.0) and recall == pytest.approx(1.0)
    assert coverage(values, origin, RES, truth, START) == pytest.approx(1.0)
    # the same map cropped to the room's inside plus its walls: nothing lost
    r0, c0 = truth.world_to_cell(np.array([-0.1, -0.1]))
    r1, c1 = truth.world_to_cell(np.array([4.1, 3.1]))
    crop = _perfect(truth)[r0 : r1 + 1, c0 : c1 + 1]
    crop_origin = tuple(truth.cell_to_world(np.array([r0, c0])) - RES / 2)
    assert map_precision_recall(crop, crop_origin, RES, truth, START) == (1.0, pytest.approx(1.0))


def test_map_shifted_by_three_cells_loses_precision(truth: TruthRaster) -> None:
    values = _perfect(truth)
    shifted = (truth.origin_xy_m[0] + 3 * RES, truth.origin_xy_m[1])
    precision, recall = map_precision_recall(values, shifted, RES, truth, START)
    # vertical faces land 3 cells off (2-cell walls): beyond the 1-cell tolerance
    assert precision < 0.85 and recall < 0.85
    assert precision > 0.3  # horizontal faces slide along themselves and still match
    # a tolerance that covers the shift forgives it
    p3, r3 = map_precision_recall(values, shifted, RES, truth, START, tolerance_cells=3)
    assert p3 == pytest.approx(1.0) and r3 == pytest.approx(1.0)
    # one cell of shift is inside the default tolerance
    one = (truth.origin_xy_m[0] + RES, truth.origin_xy_m[1])
    assert map_precision_recall(values, one, RES, truth, START) == (1.0, 1.0)


def test_empty_map(truth: TruthRaster) -> None:
    values = np.full(truth.shape, -1, dtype=np.int8)
    assert map_precision_recall(values, truth.origin_xy_m, RES, truth, START) == (0.0, 0.0)
    assert coverage(values, truth.origin_xy_m, RES, truth, START) == 0.0


def test_recall_counts_only_observable_wall_faces(truth: TruthRaster) -> None:
    free = reachable_free(truth, START)
    observable = observable_walls(truth, free)
    assert 0 < observable.sum() < truth.occupied.sum()
    # the outside face of the room and the cube's interior are not observable
    assert not observable[truth.world_to_cell(np.array([-0.03, 1.5]))[0], :].all()
    r, c = truth.world_to_cell(np.array([2.5, 1.5]))
    assert truth.occupied[r, c] and not observable[r, c]
    # a map holding only the inside faces of the walls and the cube's faces has full recall
    values = np.full(truth.shape, -1, dtype=np.int8)
    values[observable] = 100
    precision, recall = map_precision_recall(values, truth.origin_xy_m, RES, truth, START)
    assert precision == 1.0 and recall == 1.0
    # one wall missing: the recall drops by its share
    values[:, : truth.world_to_cell(np.array([0.5, 0.0]))[1]] = -1
    _, recall = map_precision_recall(values, truth.origin_xy_m, RES, truth, START)
    assert 0.6 < recall < 0.95


def test_coverage_of_known_and_half_known_maps(truth: TruthRaster) -> None:
    values = np.zeros(truth.shape, dtype=np.int8)  # everything known free ...
    values[truth.occupied] = 100  # ... except the solids
    assert coverage(values, truth.origin_xy_m, RES, truth, START) == pytest.approx(1.0)
    free = reachable_free(truth, START)
    values[:, truth.world_to_cell(np.array([2.0, 0.0]))[1] :] = 50  # right half uncertain
    half = coverage(values, truth.origin_xy_m, RES, truth, START, reachable=free)
    assert 0.35 < half < 0.65
    values[values == 50] = 35  # at the free limit (p = 0.35) counts as free
    assert coverage(values, truth.origin_xy_m, RES, truth, START) == pytest.approx(1.0)


def test_finer_estimate_is_compared_by_nearest_cell(truth: TruthRaster) -> None:
    fine = np.repeat(np.repeat(_perfect(truth), 2, axis=0), 2, axis=1)
    precision, recall = map_precision_recall(fine, truth.origin_xy_m, RES / 2, truth, START)
    assert precision == pytest.approx(1.0) and recall == pytest.approx(1.0)
    assert coverage(fine, truth.origin_xy_m, RES / 2, truth, START) == pytest.approx(1.0)


def test_grid_built_from_scans_scores_high(truth: TruthRaster) -> None:
    """End to end: noise-free scans of the room's inner faces into an OccupancyGrid."""
    grid = OccupancyGrid(GridConfig(), center_xy_m=(2.0, 1.5))
    angles = np.linspace(-np.pi, np.pi, 1081, endpoint=False)
    directions = np.stack((np.cos(angles), np.sin(angles)), axis=1)
    for origin in ([1.0, 1.0], [1.0, 2.2], [3.4, 0.5], [3.4, 2.5], [2.0, 2.6], [2.0, 0.4]):
        origin = np.array(origin)
        ranges = _ray_cast(truth, origin, directions)
        grid.update_scan(origin, origin + ranges[:, None] * directions, np.isfinite(ranges))
    values = grid.values()
    precision, recall = map_precision_recall(values, grid.origin_xy_m, RES, truth, START)
    assert precision > 0.98 and recall > 0.95
    assert coverage(values, grid.origin_xy_m, RES, truth, START) > 0.95


def _ray_cast(truth: TruthRaster, origin: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Range (m) to the first occupied truth cell along each direction, by fine marching."""
    steps = np.arange(1, 420) * (RES / 4)  # to 5.2 m: beyond the room's diagonal
    points = origin + steps[None, :, None] * directions[:, None, :]
    rc = np.clip(truth.world_to_cell(points), 0, np.array(truth.shape) - 1)
    occupied = truth.occupied[rc[..., 0], rc[..., 1]]
    first = np.argmax(occupied, axis=1)
    return np.where(occupied.any(axis=1), steps[first], np.inf)
