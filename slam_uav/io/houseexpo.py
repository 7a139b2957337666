"""HouseExpo floor plans (JSON): reading and checking the contour.

Format (../shared/datasets/README.md): ``{"verts": [[x, y], ...], "id": ..., ...}``, ``verts``
in metres, one outer contour of the free space; interior walls appear as thin slits in it and
doorways as openings between them. Only ``verts`` (and ``id`` for the name) is read. Frame: the
plan's x, y (REP-103), metres. The world made of a plan is :mod:`slam_uav.world.houseexpo`'s.

The contour *closes* when its vertices, joined in order and back from the last to the first,
bound a simple polygon: all coordinates finite, at least 3 distinct vertices once consecutive
repeats (vertices within :data:`DUPLICATE_M` of the one before, and an explicit repeat of the
first vertex at the end) are dropped, an area of at least :data:`MIN_AREA_M2`, and no two edges
that do not share a vertex crossing each other. A plan beyond the limits of
:mod:`slam_uav.limits` (coordinates, vertex count) is refused before the pairwise edge check.
Anything else raises :class:`UserError` with one line.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.text_file import read_user_text
from slam_uav.limits import MAX_CONTOUR_VERTICES, check_coordinates

MIN_AREA_M2 = 1.0
DUPLICATE_M = 1e-5
"""Vertices closer than this (m) to the one before are repeats. Far below a plan's precision
(HouseExpo's are centimetres) and far above the 1e-6 m that the walls made of the edges are
rounded to, so every edge kept still has a length once its wall's ends are rounded."""


def read_contour(path: Path) -> tuple[np.ndarray, str]:
    """The closed contour ``(N, 2)`` (m, consecutive repeats dropped) and the plan's id."""
    text = read_user_text(path, "HouseExpo plan", "JSON")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise UserError(
            f"HouseExpo plan {path} is not valid JSON: {exc.msg} at line {exc.lineno} "
            f"column {exc.colno}"
        ) from None
    except RecursionError:  # the decoder recurses once per nesting level
        raise UserError(f"HouseExpo plan {path} is not a plan: its JSON nests too deeply") from None
    if not isinstance(data, dict):
        raise UserError(f"HouseExpo plan {path} must hold a JSON object with 'verts'")
    verts = data.get("verts")
    if not isinstance(verts, list):
        raise UserError(f"HouseExpo plan {path}: 'verts' must be a list of [x, y] points")
    for i, v in enumerate(verts):
        if (
            not isinstance(v, list)
            or len(v) != 2
            or not all(isinstance(c, int | float) and not isinstance(c, bool) for c in v)
        ):
            raise UserError(f"HouseExpo plan {path}: verts[{i}] is not an [x, y] pair: {v!r}")
    if len(verts) > MAX_CONTOUR_VERTICES:
        raise UserError(
            f"HouseExpo plan {path} has {len(verts)} vertices, more than "
            f"{MAX_CONTOUR_VERTICES} (limit, see slam_uav/limits.py)"
        )
    try:
        pts = np.array(verts, dtype=float).reshape(-1, 2)
    except OverflowError:  # JSON integers have no size limit; floats end at 1.8e308
        raise UserError(f"HouseExpo plan {path}: a coordinate is too large for a float") from None
    check_coordinates(pts.ravel(), f"HouseExpo plan {path}")
    pts = _drop_repeats(pts)
    problem = contour_problem(pts)
    if problem:
        raise UserError(f"HouseExpo plan {path}: the contour does not close: {problem}")
    plan_id = data.get("id")
    return pts, str(plan_id) if plan_id is not None else Path(path).stem


def _drop_repeats(pts: np.ndarray) -> np.ndarray:
    """``pts`` without the vertices within :data:`DUPLICATE_M` of the last one kept (and of
    the first, at the end)."""
    kept: list[np.ndarray] = []
    for p in pts:
        if not kept or math.dist(kept[-1], p) > DUPLICATE_M:
            kept.append(p)
    while len(kept) > 1 and math.dist(kept[0], kept[-1]) <= DUPLICATE_M:
        kept.pop()
    return np.array(kept, dtype=float).reshape(-1, 2)


def signed_area_m2(pts: np.ndarray) -> float:
    """Shoelace area (m²) of the closed polygon ``pts``; positive when counter-clockwise."""
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def contour_problem(pts: np.ndarray) -> str | None:
    """Why ``pts`` ((N, 2), m, no consecutive repeats) is not a simple closed polygon, or None."""
    if len(pts) < 3:
        return f"it has {len(pts)} distinct vertices (at least 3 needed)"
    area = abs(signed_area_m2(pts))
    if area < MIN_AREA_M2:
        return f"it encloses {area:.3g} m² (at least {MIN_AREA_M2:g} m² needed)"
    a, b = pts, np.roll(pts, -1, axis=0)
    n = len(pts)

    def orient(p, q, r):  # sign of the turn p -> q -> r for every pair (broadcast)
        return np.sign(
            (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        )

    a_i, b_i = a[:, None, :], b[:, None, :]
    a_j, b_j = a[None, :, :], b[None, :, :]
    crosses = (orient(a_i, b_i, a_j) * orient(a_i, b_i, b_j) < 0) & (
        orient(a_j, b_j, a_i) * orient(a_j, b_j, b_i) < 0
    )
    idx = np.arange(n)
    gap = np.abs(idx[:, None] - idx[None, :])
    crosses &= (gap > 1) & (gap < n - 1)  # edges sharing a vertex may touch there
    if crosses.any():
        i, j = (int(k) for k in np.argwhere(crosses)[0])
        return f"edges {i} and {j} cross (the polygon intersects itself)"
    return None
