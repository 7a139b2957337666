"""map_server maps as worlds: exact box merging, map_server's conventions, broken maps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from slam_uav.errors import UserError
from slam_uav.io.map_server import write_map
from slam_uav.world.map_world import (
    SKIN_CELLS,
    cover_rectangles,
    import_map_server,
    merge_rectangles,
    rectangle_walls,
    skin,
    solid_cells,
)
from slam_uav.world.world_completion import navigable_space


def two_rooms(rows: int = 40, cols: int = 70) -> np.ndarray:
    """Map values [row = y, col = x]: two rooms, a 1.4 m doorway, unknown outside (0.1 m)."""
    v = np.full((rows, cols), -1, dtype=np.int8)
    v[2:-2, 2:-2] = 100
    v[4:-4, 4:-4] = 0
    v[4:-4, 34:36] = 100
    v[13:27, 34:36] = 0  # doorway
    return v


def _write(tmp_path: Path, values: np.ndarray, origin=(0.0, 0.0), res=0.1) -> Path:
    return write_map(tmp_path, values, origin, res, name="plan")[1]


def _union(rects, shape) -> np.ndarray:
    cover = np.zeros(shape, dtype=np.int32)
    for r0, c0, r1, c1 in rects:
        cover[r0:r1, c0:c1] += 1
    return cover


def test_merged_rectangles_cover_the_mask_exactly_once():
    rng = np.random.default_rng(0)
    for _ in range(5):
        mask = rng.uniform(size=(37, 53)) < 0.4
        mask[10:20, 5:40] = True
        cover = _union(merge_rectangles(mask), mask.shape)
        assert np.array_equal(cover, mask.astype(np.int32))
        crossing = _union(cover_rectangles(mask), mask.shape)  # may overlap, never spill
        assert np.array_equal(crossing > 0, mask)


def test_a_straight_wall_stays_one_box_through_its_junctions():
    mask = np.zeros((60, 60), dtype=bool)
    mask[:, 29:31] = True  # a vertical wall crossed by three horizontal ones
    for r in (10, 30, 50):
        mask[r : r + 2, :] = True
    assert len(merge_rectangles(mask)) == 7
    assert len(cover_rectangles(mask)) == 4


def test_thick_and_square_rectangles_become_valid_walls():
    walls = rectangle_walls([(0, 0, 30, 30), (40, 0, 41, 1)], (0.0, 0.0), 0.1)
    boxes = [b for i, w in enumerate(walls) for b in w.pieces(i, 2.5)]
    assert all(w.thickness_m <= 1.0 for w in walls)
    area = sum(4 * b.half_extents[0] * b.half_extents[1] for b in boxes)
    assert area == pytest.approx(3.0 * 3.0 + 0.1 * 0.1)


def test_imported_boxes_are_the_map_cell_for_cell(tmp_path):
    values = two_rooms()
    origin, res = (-2.0, 3.0), 0.1
    spec = import_map_server(_write(tmp_path, values, origin, res))
    assert spec.name == "map_plan" and len(spec.starts) == 10
    solid = skin(solid_cells(values))
    rows, cols = np.indices(solid.shape)
    x = origin[0] + (cols - SKIN_CELLS + 0.5) * res
    y = origin[1] + (rows - SKIN_CELLS + 0.5) * res
    inside = np.any([b.contains_xy(x, y) for b in spec.wall_boxes()], axis=0)
    assert np.array_equal(inside, solid)
    nav = navigable_space(spec.solids())
    assert nav.components == 1
    xs = np.array([s.x for s in spec.starts])
    door_x = origin[0] + 34.5 * res
    assert (xs < door_x).any() and (xs > door_x).any()  # both rooms


def test_negate_thresholds_and_png_are_honoured(tmp_path):
    values = two_rooms()
    reference = import_map_server(_write(tmp_path, values))
    # the same map as a PNG with negate: 1 (dark = free) and tighter thresholds
    pixels = np.flipud(np.where(values == 0, 0, np.where(values == 100, 255, 128)))
    Image.fromarray(pixels.astype(np.uint8)).save(tmp_path / "neg.png")
    (tmp_path / "neg.yaml").write_text(
        "image: neg.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 1\n"
        "occupied_thresh: 0.9\nfree_thresh: 0.1\n"
    )
    negated = import_map_server(tmp_path / "neg.yaml")
    assert negated.model_dump()["walls"] == reference.model_dump()["walls"]


def test_a_60_m_map_at_10_cm_stays_a_few_hundred_boxes():
    n = 600
    v = np.zeros((n, n), np.int8)
    for k in range(0, n, 50):  # 12 x 12 rooms of 5 m, 1.4 m doors
        v[k : k + 2, :] = 100
        v[:, k : k + 2] = 100
        for j in range(0, n, 50):
            if k:
                v[k : k + 2, j + 20 : j + 34] = 0
                v[j + 20 : j + 34, k : k + 2] = 0
    rects = cover_rectangles(skin(solid_cells(v)))
    assert len(rects) < 400


def test_no_free_space(tmp_path):
    with pytest.raises(UserError, match="no free space"):
        import_map_server(_write(tmp_path, np.full((20, 20), 100, dtype=np.int8)))


def test_size_stated_in_the_yaml_must_match_the_image(tmp_path):
    path = _write(tmp_path, two_rooms())
    path.write_text(path.read_text() + "width: 70\nheight: 41\n")
    with pytest.raises(UserError, match="image is 70 x 40 pixels but the YAML says height 41"):
        import_map_server(path)


def test_truncated_pgm(tmp_path):
    path = _write(tmp_path, two_rooms())
    pgm = tmp_path / "plan.pgm"
    pgm.write_bytes(pgm.read_bytes()[:-100])
    with pytest.raises(UserError, match="cannot be read") as excinfo:
        import_map_server(path)
    assert "\n" not in str(excinfo.value)


def test_free_space_too_tight_for_the_starts(tmp_path):
    values = np.full((30, 30), 100, dtype=np.int8)
    values[10:20, 10:20] = 0  # 1 m x 1 m of free floor: no start is 0.6 m from every wall
    with pytest.raises(UserError, match="no room for 10 start poses"):
        import_map_server(_write(tmp_path, values))
