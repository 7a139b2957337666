"""A flyable path with rounded corners and the speed its curvature allows.

The shortcut path (A* cells with line-of-sight shortcuts: straight legs between corners) is
flown by a carrot follower that turns in place at sharp corners. :func:`fillet_path` replaces
each corner by a circular arc tangent to both legs, of the largest radius up to
``max_radius_m`` whose tangent points stay within half of each leg (two arcs never overlap)
and whose arc stays flyable on the planning lattice (halved until it does, else the corner
is kept); the arc's radius bounds the curvature, and :func:`curvature_speed_caps` turns it
into a speed cap ``sqrt(lateral_accel * radius)`` per point. Straight legs are sampled every
``step_m`` too, so the carrot slides along the curve instead of jumping between corners.

Frames: map frame, m; paths are (N, 2) arrays that exclude the start and end at the goal.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.nav.planning_grid import PlanningGrid

MIN_TURN_RAD = math.radians(2.0)
"""Corners that turn less than this are left as they are."""
SHRINK_TRIES = 3
"""An arc that is not flyable is retried at half the radius this many times."""


def fillet_path(
    pg: PlanningGrid,
    start_xy: np.ndarray,
    corners_xy: np.ndarray,
    max_radius_m: float,
    step_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The path ``start -> corners`` with its interior corners rounded, sampled every
    ``step_m``: points (M, 2) (start excluded, the last corner last) and the radius of the
    curve at each point (``inf`` on straight legs), m."""
    pts = np.vstack([np.asarray(start_xy, dtype=float)[None, :2], corners_xy])
    out_xy, out_r = [], []
    cursor = pts[0]
    for k in range(1, len(pts) - 1):
        arc = _corner_arc(pg, pts[k - 1], pts[k], pts[k + 1], max_radius_m, step_m)
        if arc is None:
            _append_leg(out_xy, out_r, cursor, pts[k], step_m)
            cursor = pts[k]
            continue
        arc_xy, radius = arc
        _append_leg(out_xy, out_r, cursor, arc_xy[0], step_m)
        out_xy.append(arc_xy[1:])
        out_r.append(np.full(len(arc_xy) - 1, radius))
        cursor = arc_xy[-1]
    _append_leg(out_xy, out_r, cursor, pts[-1], step_m)
    return np.vstack(out_xy), np.concatenate(out_r)


def _append_leg(out_xy: list, out_r: list, a: np.ndarray, b: np.ndarray, step_m: float) -> None:
    """Points every ``step_m`` from ``a`` (excluded) to ``b`` (included)."""
    n = max(1, math.ceil(float(np.hypot(*(b - a))) / step_m))
    s = np.arange(1, n + 1)[:, None] / n
    out_xy.append(a + s * (b - a))
    out_r.append(np.full(n, np.inf))


def _corner_arc(
    pg: PlanningGrid,
    a: np.ndarray,
    p: np.ndarray,
    b: np.ndarray,
    max_radius_m: float,
    step_m: float,
) -> tuple[np.ndarray, float] | None:
    """The arc (points from tangent point to tangent point, and its radius) replacing corner
    ``p`` between legs ``a -> p`` and ``p -> b``; None to keep the corner."""
    la, lb = float(np.hypot(*(p - a))), float(np.hypot(*(b - p)))
    if la < 1e-6 or lb < 1e-6:
        return None
    u, v = (p - a) / la, (b - p) / lb
    turn = math.acos(max(-1.0, min(1.0, float(u @ v))))
    if turn < MIN_TURN_RAD or turn > math.pi - 1e-3:
        return None
    half_tan = math.tan(0.5 * turn)
    radius = min(max_radius_m, 0.5 * min(la, lb) / half_tan)
    side = 1.0 if u[0] * v[1] - u[1] * v[0] > 0 else -1.0  # left turn: centre on the left
    for _ in range(SHRINK_TRIES + 1):
        arc = _arc_points(p, u, v, radius, half_tan, side, step_m)
        if all(pg.is_flyable(s, e) for s, e in zip(arc[:-1], arc[1:], strict=True)):
            return arc, radius
        radius *= 0.5
    return None


def _arc_points(
    p: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    radius: float,
    half_tan: float,
    side: float,
    step_m: float,
) -> np.ndarray:
    """Points along the arc of ``radius`` tangent to direction ``u`` before ``p`` and ``v``
    after it, from one tangent point to the other."""
    t = radius * half_tan
    start = p - u * t
    normal = side * np.array([-u[1], u[0]])
    centre = start + normal * radius
    a0 = math.atan2(start[1] - centre[1], start[0] - centre[0])
    sweep = side * 2.0 * math.atan(half_tan)  # = side * turn angle
    n = max(2, math.ceil(abs(sweep) * radius / step_m) + 1)
    ang = a0 + np.linspace(0.0, sweep, n)
    return centre + radius * np.column_stack((np.cos(ang), np.sin(ang)))


def curvature_speed_caps(
    path_xy: np.ndarray, radius_m: np.ndarray, lateral_accel_mps2: float, decel_mps2: float
) -> np.ndarray:
    """Per path point, the speed (m/s) from which the vehicle can still slow to every later
    point's curvature limit ``sqrt(lateral_accel * radius)`` at ``decel_mps2``."""
    limit = np.sqrt(lateral_accel_mps2 * radius_m)  # inf on straight legs
    seg = np.hypot(*np.diff(path_xy, axis=0).T) if len(path_xy) > 1 else np.zeros(0)
    caps = limit.copy()
    for i in range(len(caps) - 2, -1, -1):  # backwards: v_i^2 <= v_{i+1}^2 + 2 a s
        caps[i] = min(caps[i], math.sqrt(caps[i + 1] ** 2 + 2.0 * decel_mps2 * seg[i]))
    return caps
