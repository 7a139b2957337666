"""Rounded corners: tangent arcs that stay flyable, and the speed their curvature allows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.nav.planning_grid import PlanningGrid
from slam_uav.nav.smooth_path import curvature_speed_caps, fillet_path


def lattice(flyable: np.ndarray, res: float = 0.1) -> PlanningGrid:
    """A planning lattice with only the masks the path code reads."""
    pg = PlanningGrid.__new__(PlanningGrid)
    pg.flyable = flyable
    pg.occupied = ~flyable
    pg.origin_xy_m, pg.resolution_m = (0.0, 0.0), res
    return pg


def turn_angles(path: np.ndarray) -> np.ndarray:
    d = np.diff(path, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    return np.abs((np.diff(h) + math.pi) % (2 * math.pi) - math.pi)


@pytest.mark.parametrize("angle_deg", [30, 60, 90, 135])
@pytest.mark.parametrize("radius", [0.5, 1.0, 2.0])
def test_open_corner_becomes_a_tangent_arc(angle_deg, radius):
    pg = lattice(np.ones((200, 200), dtype=bool))
    start = np.array([2.0, 10.0])
    corner = np.array([10.0, 10.0])
    a = math.radians(angle_deg)
    goal = corner + 6.0 * np.array([math.cos(a), math.sin(a)])
    path, r = fillet_path(pg, start, np.array([corner, goal]), radius, 0.1)
    assert np.allclose(path[-1], goal)
    assert np.hypot(*np.diff(np.vstack([start, path]), axis=0).T).max() <= 0.1 + 1e-9
    on_arc = np.isfinite(r)
    want = min(radius, 0.5 * 6.0 / math.tan(0.5 * a))  # tangent points within half a leg
    assert on_arc.any() and np.allclose(r[on_arc], want)
    # no kink sharper than the arc's sampling; the curve passes the corner at R(sec - 1)
    assert turn_angles(np.vstack([start, path])).max() < math.radians(12)
    gap = want * (1.0 / math.cos(0.5 * a) - 1.0)
    nearest = np.hypot(*(path - corner).T).min()  # sampled every 0.1 m along the arc
    assert gap - 1e-6 <= nearest <= gap + 0.05


def test_arc_shrinks_or_corner_stays_next_to_an_obstacle():
    """A left turn round a block's corner: the 2 m arc would cut into the block, so the arc
    is smaller (or the corner kept), and every leg of the path stays flyable."""
    fly = np.ones((120, 120), dtype=bool)
    fly[55:, :48] = False  # the block inside the turn: x < 4.8 m, y > 5.5 m
    pg = lattice(fly)
    start = np.array([1.0, 5.05])
    corners = np.array([[5.05, 5.05], [5.05, 11.0]])
    path, r = fillet_path(pg, start, corners, 2.0, 0.1)
    pts = np.vstack([start, path])
    assert all(pg.is_flyable(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True))
    assert np.where(np.isfinite(r), r, 0.0).max() < 2.0
    assert np.allclose(path[-1], corners[-1])


def test_speed_caps_follow_curvature_and_braking():
    pg = lattice(np.ones((200, 200), dtype=bool))
    corners = np.array([[10.0, 10.0], [10.0, 18.0]])
    path, r = fillet_path(pg, np.array([2.0, 10.0]), corners, 1.0, 0.1)
    caps = curvature_speed_caps(path, r, 0.6, 0.5)
    on_arc = np.isfinite(r)
    assert np.allclose(caps[on_arc], math.sqrt(0.6 * 1.0))
    assert np.isinf(caps[-1])
    seg = np.hypot(*np.diff(path, axis=0).T)
    assert (caps[:-1] ** 2 <= caps[1:] ** 2 + 2 * 0.5 * seg + 1e-9).all()
    assert caps[0] > caps[on_arc].max()
