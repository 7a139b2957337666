"""ROS map_server maps (YAML + PGM/PNG) as worlds.

The map is read by :func:`slam_uav.io.map_server.read_map` (resolution, origin, negate,
thresholds and mode honoured). A cell is *free* when its occupancy value is known and below 50
(p < 0.5: free cells of a trinary map, the low band of a scaled one); occupied and unknown
cells are *solid*, and so is everything beyond the image's edge (the world is closed).

Only the skin of the solid matters to the vehicle and its sensors, so solid cells farther than
:data:`SKIN_CELLS` cells (Chebyshev) from every free cell are dropped; the rest become
full-height axis-aligned wall boxes (:func:`cover_rectangles`): runs of solid cells along each
row merged with the identical runs of the following rows, the same along columns, the wide
rectangles of the first and the tall ones of the second kept (overlapping where walls cross),
and whatever they miss covered by row runs; the union of the boxes is the solid skin, cell for
cell. A rectangle thicker than 1 m (the spec's limit) is cut into
strips; a square one into two halves (a wall needs a length). A 60 m x 60 m office at 0.1 m is
a few hundred boxes; a real robot's SLAM map of that size (ragged walls, speckle, glimpsed
rooms) about ten thousand, which reach pybullet as a few wall meshes
(:mod:`slam_uav.world.world_urdf`). Speckle is kept: an isolated occupied or unknown cell is a
0.1 m post the vehicle must avoid, as the map says.

An optional ``width``/``height`` (pixels) in the YAML, not part of map_server's format, is
checked against the image. Frame: world xy = map xy (REP-103), metres; cell (0, 0)'s lower-left
corner at the YAML's origin.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from scipy import ndimage

from slam_uav.errors import UserError
from slam_uav.io.map_server import read_map, read_map_yaml
from slam_uav.limits import MIN_MAP_RESOLUTION_M, check_coordinates, check_extent
from slam_uav.world.world_completion import complete_world
from slam_uav.world.world_spec import Wall, WorldSpec

SKIN_CELLS = 2
MAX_THICKNESS_M = 1.0
FREE_BELOW = 50


def solid_cells(values: np.ndarray) -> np.ndarray:
    """Solid mask (``[row = y, col = x]``) of map values (int8, -1 unknown, 0..100)."""
    return ~((values >= 0) & (values < FREE_BELOW))


def skin(solid: np.ndarray, cells: int = SKIN_CELLS) -> np.ndarray:
    """``solid`` padded by ``cells`` solid cells on every side (the closed world) and
    restricted to the cells within ``cells`` (Chebyshev) of a free cell; same padding."""
    padded = np.pad(solid, cells, constant_values=True)
    near_free = ndimage.binary_dilation(~padded, structure=np.ones((3, 3)), iterations=cells)
    return padded & near_free


def merge_rectangles(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Rectangles ``(row0, col0, row1, col1)`` (half-open) covering ``mask`` exactly: row runs,
    each merged with the identical runs of the following rows. Deterministic order."""
    rows, _ = mask.shape
    open_rects: dict[tuple[int, int], int] = {}  # (col0, col1) -> row0
    out: list[tuple[int, int, int, int]] = []
    padded = np.zeros((rows, mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    for r in range(rows + 1):
        if r < rows:
            starts = np.flatnonzero(edges[r] == 1)
            ends = np.flatnonzero(edges[r] == -1)
            runs = set(zip(starts.tolist(), ends.tolist(), strict=True))
        else:
            runs = set()
        for run in sorted(set(open_rects) - runs):
            out.append((open_rects.pop(run), run[0], r, run[1]))
        for run in sorted(runs - set(open_rects)):
            open_rects[run] = r
    return sorted(out)


def cover_rectangles(mask: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Rectangles (as :func:`merge_rectangles`) whose union is ``mask`` exactly, overlapping
    where walls cross: the wide rectangles of the row-run merge, the tall ones of the
    column-run merge (so a straight wall stays one box through its junctions), and the
    row-run merge of whatever cells those leave uncovered."""
    wide = [r for r in merge_rectangles(mask) if r[3] - r[1] >= r[2] - r[0]]
    tall = [
        (c0, r0, c1, r1)
        for r0, c0, r1, c1 in merge_rectangles(mask.T)
        if c1 - c0 > r1 - r0  # in the transposed frame: taller than wide
    ]
    covered = np.zeros_like(mask, dtype=bool)
    for r0, c0, r1, c1 in wide + tall:
        covered[r0:r1, c0:c1] = True
    return sorted(wide + tall + merge_rectangles(mask & ~covered))


def rectangle_walls(
    rects: list[tuple[int, int, int, int]],
    origin_xy_m: tuple[float, float],
    resolution_m: float,
) -> list[Wall]:
    """Walls whose boxes are exactly the cell rectangles (world m; see the module docstring)."""
    ox, oy = origin_xy_m
    res = resolution_m
    max_cells = max(1, int(math.floor(MAX_THICKNESS_M / res + 1e-9)))
    walls: list[Wall] = []

    def add(x0: float, y0: float, x1: float, y1: float) -> None:
        w, h = x1 - x0, y1 - y0
        if w >= h:  # along x, thickness h
            yc = 0.5 * (y0 + y1)
            walls.append(Wall(start=(x0 + 0.5 * h, yc), end=(x1 - 0.5 * h, yc), thickness_m=h))
        else:
            xc = 0.5 * (x0 + x1)
            walls.append(Wall(start=(xc, y0 + 0.5 * w), end=(xc, y1 - 0.5 * w), thickness_m=w))

    for r0, c0, r1, c1 in rects:
        nr, nc = r1 - r0, c1 - c0
        pieces = []
        if min(nr, nc) > max_cells:  # strips across the shorter side
            if nr <= nc:
                cuts = np.linspace(r0, r1, math.ceil(nr / max_cells) + 1).round().astype(int)
                pieces = [(a, c0, b, c1) for a, b in zip(cuts, cuts[1:], strict=False)]
            else:
                cuts = np.linspace(c0, c1, math.ceil(nc / max_cells) + 1).round().astype(int)
                pieces = [(r0, a, r1, b) for a, b in zip(cuts, cuts[1:], strict=False)]
        else:
            pieces = [(r0, c0, r1, c1)]
        for a0, b0, a1, b1 in pieces:
            x0, x1 = ox + b0 * res, ox + b1 * res
            y0, y1 = oy + a0 * res, oy + a1 * res
            x0, x1, y0, y1 = (round(v, 6) for v in (x0, x1, y0, y1))
            if a1 - a0 == b1 - b0:  # a square: two halves, each with a length
                ym = round(0.5 * (y0 + y1), 6)
                add(x0, y0, x1, ym)
                add(x0, ym, x1, y1)
            else:
                add(x0, y0, x1, y1)
    return walls


def world_name(yaml_path: Path) -> str:
    """A valid world name for a map file: ``map_`` + its stem, lower case, ``_`` for the rest."""
    slug = re.sub(r"[^a-z0-9_]", "_", yaml_path.stem.lower()) or "map"
    return f"map_{slug}"


def _check_size(
    path: Path, origin: tuple[float, float], res: float, shape: tuple[int, int]
) -> None:
    """:class:`UserError` for a map beyond the limits of :mod:`slam_uav.limits`: its cells
    (walls a cell thick must survive rounding), its footprint and its far corner."""
    if res < MIN_MAP_RESOLUTION_M:
        raise UserError(
            f"map {path}: resolution {res:g} m is finer than {MIN_MAP_RESOLUTION_M:g} m "
            "(limit, see slam_uav/limits.py)"
        )
    if res > MAX_THICKNESS_M:  # a one-cell wall would be thicker than a wall may be
        raise UserError(
            f"map {path}: resolution {res:g} m is coarser than {MAX_THICKNESS_M:g} m, the "
            "thickest wall a world may have"
        )
    pad = SKIN_CELLS * res  # the closed world's border, solid
    x0, y0 = origin[0] - pad, origin[1] - pad
    x1, y1 = origin[0] + shape[1] * res + pad, origin[1] + shape[0] * res + pad
    check_extent((x0, y0, x1, y1), f"map {path}")
    check_coordinates((x0, y0, x1, y1), f"map {path}")


def import_map_server(path: str | Path) -> WorldSpec:
    """The world of a map_server map: skin wall boxes, generated starts and anchors."""
    path = Path(path)
    meta = read_map_yaml(path)
    values, origin, res = read_map(path)
    rows, cols = values.shape
    if values.size == 0:
        raise UserError(f"map image of {path} is empty")
    for key, have in (("width", cols), ("height", rows)):
        if key in meta and meta[key] != have:
            raise UserError(
                f"map {path}: the image is {cols} x {rows} pixels but the YAML says "
                f"{key} {meta[key]!r}"
            )
    _check_size(path, origin, res, values.shape)
    solid = solid_cells(values)
    if solid.all():
        raise UserError(f"map {path} has no free space (every cell is occupied or unknown)")
    pad = SKIN_CELLS
    rects = cover_rectangles(skin(solid, pad))
    walls = rectangle_walls(rects, (origin[0] - pad * res, origin[1] - pad * res), res)
    spec, _ = complete_world(
        world_name(path),
        walls,
        description=f"map_server map {path.name} ({cols} x {rows} cells of {res:g} m)",
    )
    return spec
