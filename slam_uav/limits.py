"""Limits on what a user's file may ask for, checked before anything large is allocated.

A file beyond a limit is refused with one :class:`~slam_uav.errors.UserError` line naming the
limit (exit code 2), instead of a traceback, an hour of swapping or an out-of-memory kill. The
readers check them where the number is first known: the image size in its header, a plan's
coordinates as read, a world's footprint before it is rasterised.

The numbers, and why:

* :data:`MAX_COORDINATE_M` (10 km): every coordinate of a world (walls, obstacles, anchors,
  starts, tour, a map's origin) lies within this distance of the origin, and is finite. Far
  enough for any building in any local frame; near enough that the recording's float32
  positions (rerun) keep 1 mm and nothing overflows (1e308 did, in the raster's size). A
  range dataset's positions, ranges and odometry steps obey it too (the range-only back end
  failed on a 1e300 m range or a -1e6 m step).
* :data:`MAX_WORLD_SIDE_M` (1 km) and :data:`MAX_WORLD_AREA_M2` (100,000 m², e.g. 316 m x
  316 m): a world's footprint (the box around its walls and obstacles). The footprint, plus a
  1 m margin, is rasterised at 0.05 m (the completion of an imported plan: free space,
  clearance, starts, anchors; the ground truth; the coverage): 400 cells a square metre. The
  import of a plan peaks at about 55 bytes a cell (measured: a 200 m square plan, 1.6e7
  cells, 1.0 GB resident), so the area limit, 4e7 cells, keeps that under ~2.2 GB, and a
  world's own rasters (a bool truth raster of 40 MB, float64 clearance fields of 320 MB) well
  under 1 GiB. A plan a few kilometres wide used to allocate tens of GiB before failing.
* :data:`MAX_IMAGE_PIXELS` (4e7, e.g. 6300 x 6300): a map_server image, checked from its
  header before the pixels are decoded: the same cell budget as the world area (a 316 m square
  at 0.05 m a pixel). Pillow's own guard (a warning above 8.9e7 pixels, an error above 1.8e8)
  would let a 1e8-pixel map through to a 2 GB decode.
* :data:`MIN_MAP_RESOLUTION_M` (1 mm): a map_server map's cell; its walls are boxes a cell
  thick whose coordinates are rounded to 1e-6 m, and a cell below ~1e-5 m rounds to nothing.
  Real maps use 1-10 cm.
* :data:`MAX_CONTOUR_VERTICES` (2,000): a HouseExpo contour; the self-intersection check
  compares every pair of edges (4e6 pairs, ~0.3 s). Real plans have tens to hundreds.
* :data:`MAX_DOCUMENT_VALUES` (1e6): the values (mapping entries, list items, scalars) of a
  YAML or TOML file once YAML aliases are expanded, counted before it is validated: a
  "billion laughs" document of a few hundred bytes otherwise takes hours to validate. A world
  spec of 10,000 walls holds about 100,000.
* :data:`MAX_SCAN_BEAMS` (10,000): the beams of one 2D LIDAR scan (a bag's LaserScan, a CARMEN
  laser line), checked from the beam count before the ranges are parsed. Real planar scanners
  have 180 (the SICK LMS of the SLAM benchmark) to 8,400 (a Pepperl+Fuchs R2000 at 0.042°).
* :data:`MAX_LOG_BEAMS` (1e8, 800 MB of float64 ranges): the beams of a whole 2D LIDAR log,
  counted as the scans are read (each scan is at most :data:`MAX_SCAN_BEAMS`, so the count stops
  a log before it holds more). The Intel log holds 2.5e6; an hour of a 1,081-beam scanner at
  25 Hz, 9.7e7.
* :data:`MAX_LOG_RECORDS` (5e6): the scans, odometry poses or relations of one log, checked from
  a bag's index before anything is read and as a text log's lines are counted: the odometry
  alone is kept as four float64 a pose (160 MB at the limit). The Intel bag holds 26,915
  odometry messages; 5e6 is 14 h of 100 Hz odometry.
* :data:`MAX_LOG_LINE_CHARS` (1e6): one line of a text log (CARMEN, relations), read with a
  bounded ``readline``: a ROBOTLASER1 line of :data:`MAX_SCAN_BEAMS` ranges and as many
  remissions takes ~250,000 characters; a file of one endless line (a gzip bomb without a
  newline) is refused after 1 MB instead of being read whole.
* :data:`MAX_STAMP_S` (1e10 s, the year 2286 in Unix time): the magnitude of a log's stamps
  (scans, odometry, relations). float64 keeps 2 µs at 1e10 s (the relations match scan stamps
  within microseconds); at 1e16 s two stamps a second apart are the same number.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from slam_uav.errors import UserError

MAX_COORDINATE_M = 10_000.0
MAX_WORLD_SIDE_M = 1_000.0
MAX_WORLD_AREA_M2 = 100_000.0
MAX_IMAGE_PIXELS = 40_000_000
MIN_MAP_RESOLUTION_M = 0.001
MAX_CONTOUR_VERTICES = 2_000
MAX_DOCUMENT_VALUES = 1_000_000
MAX_SCAN_BEAMS = 10_000
MAX_LOG_BEAMS = 100_000_000
MAX_LOG_RECORDS = 5_000_000
MAX_LOG_LINE_CHARS = 1_000_000
MAX_STAMP_S = 1e10


def coordinate_problem(values: Iterable[float]) -> str | None:
    """Why ``values`` (m) are not world coordinates (:data:`MAX_COORDINATE_M`), or None."""
    for v in values:
        if not math.isfinite(v):
            return f"non-finite coordinate {v}"
        if abs(v) > MAX_COORDINATE_M:
            return f"coordinate {v:g} m is farther than {MAX_COORDINATE_M:g} m from the origin"
    return None


def check_coordinates(values: Iterable[float], what: str) -> None:
    """:class:`UserError` (``what``: the message's start) unless every value (m) is a finite
    coordinate within :data:`MAX_COORDINATE_M` of the origin."""
    problem = coordinate_problem(values)
    if problem:
        raise UserError(f"{what}: {problem} (limit, see slam_uav/limits.py)")


def extent_problem(x_min: float, y_min: float, x_max: float, y_max: float) -> str | None:
    """Why a footprint (m, world) is too large a world, or None (see the module docstring)."""
    w, h = x_max - x_min, y_max - y_min
    if not (math.isfinite(w) and math.isfinite(h)):
        return "its footprint is not finite"
    if max(w, h) > MAX_WORLD_SIDE_M:
        return (
            f"its footprint is {w:.6g} m x {h:.6g} m, wider than {MAX_WORLD_SIDE_M:g} m on a side"
        )
    if w * h > MAX_WORLD_AREA_M2:
        return (
            f"its footprint is {w:.6g} m x {h:.6g} m = {w * h:.6g} m², more than "
            f"{MAX_WORLD_AREA_M2:g} m²"
        )
    return None


def check_extent(bounds_xy: tuple[float, float, float, float], what: str) -> None:
    """:class:`UserError` when the footprint ``(x_min, y_min, x_max, y_max)`` (m) is beyond
    :data:`MAX_WORLD_SIDE_M` or :data:`MAX_WORLD_AREA_M2`."""
    problem = extent_problem(*bounds_xy)
    if problem:
        raise UserError(f"{what} is too large: {problem} (limit, see slam_uav/limits.py)")


def check_image_pixels(width: int, height: int, what: str) -> None:
    """:class:`UserError` when a ``width`` x ``height`` image has more than
    :data:`MAX_IMAGE_PIXELS` pixels."""
    if width * height > MAX_IMAGE_PIXELS:
        raise UserError(
            f"{what} is {width} x {height} = {width * height:,} pixels, more than "
            f"{MAX_IMAGE_PIXELS:,} (limit, see slam_uav/limits.py)"
        )


def check_document_size(data: Any, what: str, limit: int = MAX_DOCUMENT_VALUES) -> None:
    """:class:`UserError` when ``data`` (a parsed YAML/TOML/JSON document) holds more than
    ``limit`` values, counting a value reached twice (a YAML alias) twice and a cycle (a
    recursive alias) without end. Work and memory stop at the limit; no recursion."""
    count, stack = 1, [data]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            children = [*item.keys(), *item.values()]
        elif isinstance(item, list | tuple | set):
            children = list(item)
        else:
            continue
        count += len(children)
        if count > limit:
            raise UserError(
                f"{what} holds more than {limit:,} values (YAML aliases expanded; limit, see "
                "slam_uav/limits.py)"
            )
        stack.extend(children)


def check_scan_beams(n: int, what: str) -> None:
    """:class:`UserError` when a scan of ``n`` beams is beyond :data:`MAX_SCAN_BEAMS`."""
    if n > MAX_SCAN_BEAMS:
        raise UserError(
            f"{what} has {n:,} beams, more than {MAX_SCAN_BEAMS:,} (limit, see slam_uav/limits.py)"
        )


def check_log_count(count: int, limit: int, unit: str, what: str) -> None:
    """:class:`UserError` when ``count`` ``unit`` (e.g. "beams", "records") of a log are beyond
    ``limit`` (:data:`MAX_LOG_BEAMS`, :data:`MAX_LOG_RECORDS`)."""
    if count > limit:
        raise UserError(f"{what} holds more than {limit:,} {unit} (limit, see slam_uav/limits.py)")


def stamp_problem(t_s: float) -> str | None:
    """Why ``t_s`` is not a log's stamp (finite, within :data:`MAX_STAMP_S`), or None."""
    if not math.isfinite(t_s):
        return f"non-finite stamp {t_s}"
    if abs(t_s) > MAX_STAMP_S:
        return f"stamp {t_s:g} s is beyond {MAX_STAMP_S:g} s (limit, see slam_uav/limits.py)"
    return None
