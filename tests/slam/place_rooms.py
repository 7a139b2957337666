"""Synthetic rooms and a small numpy 2D ray caster for the place-recognition tests (and
benchmarks/place_recognition.py).

A room is a set of wall segments ``(M, 2, 2)`` (m, world frame): an outer contour (box,
L-shape or box with notches, 4-12 m a side) and 2-4 box obstacles, all drawn from one seed,
with a *reference pose* whose 1.5 m neighbourhood is free (so poses up to ~1 m away are inside
the room and out of the obstacles).
"""

from __future__ import annotations

import numpy as np

from slam_uav.slam import se2
from slam_uav.slam.place_recognition import local_submap

FREE_RADIUS_M = 1.5


def _box(x0: float, y0: float, x1: float, y1: float) -> list:
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return [(corners[i], corners[(i + 1) % 4]) for i in range(4)]


def _contour(rng: np.random.Generator, w: float, h: float) -> list:
    """Outer walls: a box, an L (one corner cut) or a box with a notch in one wall."""
    kind = rng.integers(3)
    if kind == 0:
        return _box(0.0, 0.0, w, h)
    if kind == 1:
        cx, cy = rng.uniform(0.3, 0.45) * w, rng.uniform(0.3, 0.45) * h
        pts = [(0, 0), (w, 0), (w, h - cy), (w - cx, h - cy), (w - cx, h), (0, h)]
    else:
        a, b, d = rng.uniform(0.2, 0.4) * w, rng.uniform(0.6, 0.8) * w, rng.uniform(0.5, 1.5)
        pts = [(0, 0), (a, 0), (a, -d), (b, -d), (b, 0), (w, 0), (w, h), (0, h)]
    return [(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]


def make_room(seed: int, size_m: tuple[float, float] | None = None):
    """``(segments (M, 2, 2), reference_pose (3,))`` of the room drawn from ``seed``; its outer
    box is ``size_m`` (width, height) if given, else drawn in 4-12 m."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(4.0, 12.0, 2)
    if size_m is not None:
        w, h = size_m
    walls = _contour(rng, w, h)
    ref = np.array([rng.uniform(0.35, 0.5) * w, rng.uniform(0.35, 0.5) * h, rng.uniform(-3, 3)])
    placed = 0
    for _ in range(200):
        if placed >= rng.integers(2, 5):
            break
        sx, sy = rng.uniform(0.3, 1.5, 2)
        x0, y0 = rng.uniform(0.3, w - sx - 0.3), rng.uniform(0.3, h - sy - 0.3)
        nx, ny = np.clip(ref[0], x0, x0 + sx), np.clip(ref[1], y0, y0 + sy)
        if np.hypot(nx - ref[0], ny - ref[1]) > FREE_RADIUS_M + 0.2:
            walls += _box(x0, y0, x0 + sx, y0 + sy)
            placed += 1
    return np.array(walls, dtype=float), ref


def cast(segments: np.ndarray, pose, angles_rad: np.ndarray, max_range_m: float = 30.0):
    """Ranges ``(N,)`` from ``pose`` (world, (x, y, yaw)) along beams at ``angles_rad`` in the
    sensor frame to the nearest segment; ``inf`` where no segment is hit within range."""
    o = np.asarray(pose[:2], dtype=float)
    d = np.column_stack((np.cos(angles_rad + pose[2]), np.sin(angles_rad + pose[2])))
    a, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    ao = a - o
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    safe = np.where(np.abs(denom) < 1e-12, np.nan, denom)
    t = (ao[None, :, 0] * e[None, :, 1] - ao[None, :, 1] * e[None, :, 0]) / safe
    u = (ao[None, :, 0] * d[:, None, 1] - ao[None, :, 1] * d[:, None, 0]) / safe
    hit = (t > 1e-9) & (u >= 0.0) & (u <= 1.0)
    r = np.where(hit, t, np.inf).min(axis=1)
    return np.where(r <= max_range_m, r, np.inf)


def scan_xy(segments, pose, rng, fov_deg: int = 360, noise_m=0.01, drop=0.05) -> np.ndarray:
    """A scan from ``pose`` in the sensor frame ``(N, 2)`` m: 1-degree beams over ``fov_deg``
    centred on +x (180: a SICK LMS like Intel's and ACES's), Gaussian range noise, a fraction
    ``drop`` of the beams lost."""
    angles = np.deg2rad(np.arange(fov_deg) - (fov_deg // 2 if fov_deg < 360 else 0))
    r = cast(segments, pose, angles)
    r = r + rng.normal(0.0, noise_m, r.shape)
    r[rng.random(r.shape) < drop] = np.inf
    ok = np.isfinite(r)
    return np.column_stack((r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok])))


def view(segments, pose, rng, kind: str) -> np.ndarray:
    """What a keyframe at ``pose`` holds, in its frame: ``"360"`` one 360-degree scan;
    ``"180"`` one 180-degree scan; ``"submap180"`` three 180-degree scans (the robot turning
    by ~120 degrees twice while moving up to 0.2 m) composed into the pose's frame."""
    if kind in ("360", "180"):
        return scan_xy(segments, pose, rng, fov_deg=int(kind))
    poses = [np.asarray(pose, dtype=float)]
    for turn in (2.0 * np.pi / 3.0, -2.0 * np.pi / 3.0):
        step = rng.uniform(-0.1, 0.1, 2)
        poses.append(
            np.array([pose[0] + step[0], pose[1] + step[1], se2.wrap_angle(pose[2] + turn)])
        )
    scans = [scan_xy(segments, p, rng, fov_deg=180) for p in poses]
    return local_submap(poses[0], poses, scans)


def offset_pose(ref: np.ndarray, rng: np.random.Generator, max_offset_m: float = 1.0):
    """A pose within ``max_offset_m`` of ``ref`` (uniform in the disc), any yaw."""
    r, a = max_offset_m * np.sqrt(rng.random()), rng.uniform(-np.pi, np.pi)
    return np.array([ref[0] + r * np.cos(a), ref[1] + r * np.sin(a), rng.uniform(-np.pi, np.pi)])


def distinct_sizes(step_m: float = 2.0, lo_m: float = 4.0, hi_m: float = 12.0):
    """Two families of outer sizes ``(w, h)``, m: ``known`` on a ``step_m`` grid and ``novel``
    half a step off it, so that a novel room's sorted sides differ from every known room's by
    at least ``step_m / 2`` (turning a room by 90 degrees swaps its sides)."""
    known = [
        (a, b)
        for a in np.arange(lo_m, hi_m + 1e-9, step_m)
        for b in np.arange(a, hi_m + 1e-9, step_m)
    ]
    novel = [(a + step_m / 2, b + step_m / 2) for a, b in known if b + step_m / 2 <= hi_m]
    return known, novel


def room_outline(seed: int) -> tuple[int, float, float]:
    """``(contour kind, shorter side, longer side)`` of :func:`make_room` ``(seed)``'s outer box
    (kind 0 box, 1 L-shape, 2 notched box), m."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(4.0, 12.0, 2)
    return int(rng.integers(3)), float(min(w, h)), float(max(w, h))
