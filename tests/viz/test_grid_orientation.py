"""The occupancy grid is drawn where its cells are (issue 13 B).

The grid is logged through :class:`RerunRecorder`, read back from the .rrd with rerun's chunk
reader (``rr.chunk.RrdReader``), and every drawn cell is placed in the world with the viewer's
documented convention for a ``GridMap`` (rerun 0.41): the data is a row-major image whose first
row is the image's top row, and ``translation`` is the world position of the image's lower-left
corner, ``cell_size`` its pixel side. So image pixel ``(row r, column c)`` of an ``h``-row image
covers x in ``tx + [c, c + 1] * cell``, y in ``ty + [h - 1 - r, h - r] * cell``.

A recorder that logs ROS row order (row 0 = lowest y) as image rows draws the grid mirrored
top to bottom; these tests fail on it (the occupied cell lands at the mirrored y).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from slam_uav.viz.recorder import RerunRecorder

ORIGIN = (-4.0, -3.0)
RES = 0.5
CHANNELS = {1: 1, 2: 3, 3: 4}  # rerun ColorModel L, RGB, RGBA -> channels


def asymmetric_grid() -> np.ndarray:
    """6 rows x 8 columns: free, one occupied cell at (iy=1, ix=6), an unknown top row and
    left column (so a crop to the known cells changes the corner)."""
    grid = np.zeros((6, 8), dtype=np.int8)
    grid[1, 6] = 100
    grid[5, :] = -1
    grid[:, 0] = -1
    return grid


def cell_centre(iy: int, ix: int) -> tuple[float, float]:
    return ORIGIN[0] + (ix + 0.5) * RES, ORIGIN[1] + (iy + 0.5) * RES


def logged_grid_map(path: Path) -> dict[str, object]:
    """The last ``world/map/occupancy`` GridMap in the recording, as plain values."""
    chunks = [
        c
        for c in rr.chunk.RrdReader(path).stream().to_chunks()
        if c.entity_path == "/world/map/occupancy" and not c.is_empty
    ]
    assert chunks, "no occupancy grid in the recording"
    batch = chunks[-1].to_record_batch()
    last = batch.num_rows - 1

    def component(name: str) -> object:
        return batch.column(f"GridMap:{name}")[last].as_py()[0]

    return {
        "data": bytes(component("data")),
        "format": component("format"),
        "cell_size": float(component("cell_size")),
        "translation": [float(v) for v in component("translation")],
    }


def drawn_cells(grid_map: dict[str, object]) -> dict[str, list[tuple[float, float]]]:
    """World centres (m) of the cells the viewer draws occupied, free and not at all."""
    fmt = grid_map["format"]
    width, height = int(fmt["width"]), int(fmt["height"])  # type: ignore[index]
    channels = CHANNELS[int(fmt["color_model"])]  # type: ignore[index]
    pixels = np.frombuffer(grid_map["data"], dtype=np.uint8).reshape(height, width, channels)  # type: ignore[arg-type]
    if channels == 1:  # ROS values drawn with the RViz map colormap: 255 (-1) unknown
        value = pixels[..., 0]
        occupied, unknown = value == 100, value == 255
    else:  # colours: transparent = not drawn, dark = occupied
        alpha = pixels[..., 3] if channels == 4 else np.full((height, width), 255)
        unknown = alpha == 0
        occupied = ~unknown & (pixels[..., :3].max(axis=-1) < 60)
    tx, ty = grid_map["translation"][:2]  # type: ignore[index]
    cell = grid_map["cell_size"]

    def centres(mask: np.ndarray) -> list[tuple[float, float]]:
        rows, cols = np.nonzero(mask)
        xs = tx + (cols + 0.5) * cell
        ys = ty + (height - 1 - rows + 0.5) * cell
        return sorted(zip(xs.round(6).tolist(), ys.round(6).tolist(), strict=True))

    return {
        "occupied": centres(occupied),
        "free": centres(~occupied & ~unknown),
        "unknown": centres(unknown),
    }


def record_grid(path: Path, grid: np.ndarray) -> None:
    with RerunRecorder(path, recording_id="grid-orientation") as rec:
        rec.log_occupancy(1.0, 1, grid, ORIGIN, RES)


def test_occupied_cell_is_drawn_at_its_world_position(tmp_path: Path) -> None:
    path = tmp_path / "grid.rrd"
    record_grid(path, asymmetric_grid())
    cells = drawn_cells(logged_grid_map(path))
    assert cells["occupied"] == [pytest.approx(cell_centre(1, 6))]


def test_every_drawn_cell_matches_the_grid(tmp_path: Path) -> None:
    grid = asymmetric_grid()
    grid[3, 2:5] = 100  # a second, differently placed feature
    path = tmp_path / "grid.rrd"
    record_grid(path, grid)
    cells = drawn_cells(logged_grid_map(path))

    def expected(mask: np.ndarray) -> list[tuple[float, float]]:
        return sorted(
            tuple(round(v, 6) for v in cell_centre(iy, ix)) for iy, ix in np.argwhere(mask)
        )

    assert cells["occupied"] == expected(grid == 100)
    assert cells["free"] == expected(grid == 0)
    # Unknown cells are either cropped away or drawn transparent, never drawn as floor.
    assert set(cells["unknown"]) <= set(expected(grid < 0))


def test_unknown_cells_are_transparent_and_cropped_away() -> None:
    from slam_uav.viz.recorder import occupancy_image

    grid = np.full((40, 50), -1, dtype=np.int8)
    grid[10:20, 5:15] = 0
    grid[12, 7] = 100
    grid[18, 14] = -1  # unknown inside the known box
    image, corner = occupancy_image(grid, ORIGIN, RES)
    assert image.shape == (10, 10, 4)
    assert corner == pytest.approx((ORIGIN[0] + 5 * RES, ORIGIN[1] + 10 * RES))
    # grid row 18 is image row 20 - 1 - 18 + 10 = 1 of the crop; column 14 is crop column 9
    assert image[1, 9, 3] == 0
    assert (image[..., 3] == 255).sum() == 99


def test_an_all_unknown_grid_draws_nothing(tmp_path: Path) -> None:
    from slam_uav.viz.recorder import occupancy_image

    image, _ = occupancy_image(np.full((5, 5), -1, dtype=np.int8), ORIGIN, RES)
    assert image.size == 0
    path = tmp_path / "grid.rrd"
    record_grid(path, np.full((5, 5), -1, dtype=np.int8))
    assert path.stat().st_size > 0
