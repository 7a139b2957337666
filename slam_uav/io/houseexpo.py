"""HouseExpo floor plans (JSON): reading and checking the contour.

Format (../shared/datasets/README.md): ``{"verts": [[x, y], ...], "id": ..., ...}``, ``verts``
in metres, one outer contour of the free space; interior walls appear as thin slits in it and
doorways as openings between them. Only ``verts`` (and ``id`` for the name) is read. Frame: the
plan's x, y (REP-103), metres. The world made of a plan is :mod:`slam_uav.world.houseexpo`'s.

The contour *closes* when its vertices, joined in order and back from the last to the first,
bound a simple polygon: all coordinates finite, at least 3 distinct vertices once consecutive
repeats (and an explicit repeat of the first vertex at the end) are dropped, an area of at
least :data:`MIN_AREA_M2`, and no two edges that do not share a vertex crossing each other.
Anything else raises :class:`UserError` with one line.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from slam_uav.errors import UserError
from slam_uav.io.text_file import read_user_text

MIN_AREA_M2 = 1.0
_DUPLICATE_M = 1e-9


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
    pts = np.array(verts, dtype=float).reshape(-1, 2)
    if not np.isfinite(pts).all():
        raise UserError(f"HouseExpo plan {path}: the contour has non-finite coordinates")
    pts = _drop_repeats(pts)
    problem = contour_problem(pts)
    if problem:
        raise UserError(f"HouseExpo plan {path}: the contour does not close: {problem}")
    plan_id = data.get("id")
    return pts, str(plan_id) if plan_id is not None else Path(path).stem


def _drop_repeats(pts: np.ndarray) -> np.ndarray:
    if len(pts) == 0:
        return pts
    keep = np.ones(len(pts), dtype=bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > _DUPLICATE_M
    pts = pts[keep]
    while len(pts) > 1 and math.dist(pts[0], pts[-1]) <= _DUPLICATE_M:
        pts = pts[:-1]
    return pts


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
