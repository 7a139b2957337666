"""Synthetic rooms and a 2D ray caster for the laser-SLAM tests (numpy only)."""

from __future__ import annotations

import numpy as np


def box_room(
    width_m: float, height_m: float, boxes: int, seed: int, margin_m: float = 1.5
) -> np.ndarray:
    """Wall segments ``(S, 2, 2)`` (m): a rectangle with ``boxes`` random square pillars, their
    centres at least ``margin_m`` from the walls."""
    rng = np.random.default_rng(seed)
    w, h = width_m, height_m
    corners = np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=float)
    segs = [np.stack((corners[i], corners[(i + 1) % 4])) for i in range(4)]
    for _ in range(boxes):
        cx, cy = rng.uniform(margin_m, w - margin_m), rng.uniform(margin_m, h - margin_m)
        s = rng.uniform(0.2, 0.6)
        sq = np.array([[cx - s, cy - s], [cx + s, cy - s], [cx + s, cy + s], [cx - s, cy + s]])
        segs += [np.stack((sq[i], sq[(i + 1) % 4])) for i in range(4)]
    return np.array(segs)


def cast(
    segments: np.ndarray,
    pose: np.ndarray,
    beams: int = 180,
    fov_rad: float = np.pi,
    max_range_m: float = 30.0,
    noise_m: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(angles (B,), ranges (B,))`` of a scanner at ``pose`` (x, y, yaw); ``inf`` = no hit."""
    angles = np.linspace(-fov_rad / 2, fov_rad / 2, beams)
    world = angles + pose[2]
    d = np.column_stack((np.cos(world), np.sin(world)))  # (B, 2)
    a, b = segments[:, 0], segments[:, 1]
    e = b - a  # (S, 2)
    o = a - pose[:2]  # (S, 2)
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (o[None, :, 0] * e[None, :, 1] - o[None, :, 1] * e[None, :, 0]) / den
        u = (o[None, :, 0] * d[:, None, 1] - o[None, :, 1] * d[:, None, 0]) / den
    hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(hit, t, np.inf).min(axis=1)
    if noise_m and rng is not None:
        r = r + rng.normal(scale=noise_m, size=r.shape)
    r[r > max_range_m] = np.inf
    return angles, r


def points(angles: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """The finite returns as ``(N, 2)`` points in the scanner frame, in beam order."""
    ok = np.isfinite(ranges)
    return np.column_stack((ranges[ok] * np.cos(angles[ok]), ranges[ok] * np.sin(angles[ok])))
