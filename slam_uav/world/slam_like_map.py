"""Synthetic occupancy grids that look like a real robot's SLAM map (tests and benchmarks).

A map_server map made by a real robot is not a clean raster of a floor plan: its walls are
ragged (1-2 cell bumps and bites along both faces), it is speckled (isolated occupied cells and
never-observed cells in the free floor, isolated free cells out in the unknown), whole rooms
were only glimpsed through their doors (a ragged free fan inside, the rest unknown) and the
outside of the building is unknown. :func:`slam_like_map` draws such a grid, deterministic per
seed, so the import and the simulator can be tested on the kind of map users bring first
(issue 13 D: one with 8,908 wall boxes crashed pybullet).

Layout: a rectangular building ``size_m`` across minus a 1.5 m unknown margin, cut into rooms by
binary space partitioning (every cut a 0.2 m wall with one 1.3-1.8 m door, so all rooms
connect); about a quarter of the rooms are "glimpsed" only. Values ``[row = y, col = x]`` int8,
``-1`` unknown, ``0`` free, ``100`` occupied (map_server's trinary values); cell (0, 0)'s
lower-left corner at the world origin. Pure numpy/scipy: no pybullet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

UNKNOWN, FREE, OCCUPIED = -1, 0, 100


@dataclass(frozen=True)
class SlamLikeMap:
    values: np.ndarray  # int8 [row = y, col = x]
    resolution_m: float
    rooms: int
    glimpsed_rooms: int


def _split(rng, box, min_room, out, walls, doors):
    """Binary space partition of ``box`` (r0, c0, r1, c1 in cells, interior incl. walls)."""
    r0, c0, r1, c1 = box
    h, w = r1 - r0, c1 - c0
    can_r, can_c = h >= 2 * min_room, w >= 2 * min_room
    if not (can_r or can_c) or (max(h, w) < 2.6 * min_room and rng.uniform() < 0.3):
        out.append(box)
        return
    along_rows = can_r and (not can_c or h > w or (h == w and rng.uniform() < 0.5))
    if along_rows:  # a horizontal wall at row k
        k = int(rng.integers(r0 + min_room, r1 - min_room + 1))
        walls.append((k - 1, c0, k + 1, c1))
        width = int(rng.integers(13, 19))
        d = int(rng.integers(c0 + 3, max(c0 + 4, c1 - width - 3)))
        doors.append((k - 1, d, k + 1, d + width))
        _split(rng, (r0, c0, k - 1, c1), min_room, out, walls, doors)
        _split(rng, (k + 1, c0, r1, c1), min_room, out, walls, doors)
    else:
        k = int(rng.integers(c0 + min_room, c1 - min_room + 1))
        walls.append((r0, k - 1, r1, k + 1))
        width = int(rng.integers(13, 19))
        d = int(rng.integers(r0 + 3, max(r0 + 4, r1 - width - 3)))
        doors.append((d, k - 1, d + width, k + 1))
        _split(rng, (r0, c0, r1, k - 1), min_room, out, walls, doors)
        _split(rng, (r0, k + 1, r1, c1), min_room, out, walls, doors)


def _rough_walls(v: np.ndarray, rng, door_mask: np.ndarray, ragged: float) -> None:
    """Ragged wall faces (bumps into the floor, bites out of the wall, a half-seen skin) and
    furniture blobs with an unknown shadow, in place; ``ragged`` scales them."""
    rows, cols = v.shape
    known_free = v == FREE
    face = known_free & ndimage.binary_dilation(v == OCCUPIED)
    bumps = face & (_noise(rng, v.shape, 1.5) < 0.35 * ragged) & ~door_mask
    v[bumps] = OCCUPIED
    face2 = (v == FREE) & ndimage.binary_dilation(bumps)
    v[face2 & (rng.uniform(size=v.shape) < 0.25 * ragged) & ~door_mask] = OCCUPIED
    outer = (v == OCCUPIED) & ndimage.binary_dilation(v == UNKNOWN)
    v[outer & (rng.uniform(size=v.shape) < 0.3 * ragged)] = UNKNOWN  # half-seen skin
    # furniture: small occupied blobs with an unknown shadow, in the seen rooms
    for _ in range(int(40 * ragged)):
        r, c = int(rng.integers(rows)), int(rng.integers(cols))
        hr, hc = (int(x) for x in rng.integers(2, 6, size=2))
        patch = np.s_[max(0, r - hr) : r + hr, max(0, c - hc) : c + hc]
        grown = np.s_[max(0, r - hr - 8) : r + hr + 8, max(0, c - hc - 8) : c + hc + 8]
        if (v[grown] == FREE).all():
            v[patch] = OCCUPIED
            shadow = np.s_[max(0, r - hr + 1) : r + hr - 1, max(0, c - hc + 1) : c + hc - 1]
            v[shadow] = UNKNOWN


def _speckle(v: np.ndarray, rng, door_mask: np.ndarray, speckle: float) -> None:
    """Isolated cells, the noise every real SLAM map carries, in place; ``speckle`` scales it."""
    u = rng.uniform(size=v.shape)
    is_free = v == FREE
    near_wall = ndimage.binary_dilation(v != FREE, iterations=4)
    keep_doors = ~ndimage.binary_dilation(door_mask, iterations=6)
    v[is_free & keep_doors & (u < 0.0006 * speckle)] = OCCUPIED
    v[is_free & keep_doors & (u > 1 - 0.0012 * speckle)] = UNKNOWN
    v[is_free & near_wall & keep_doors & (np.abs(u - 0.5) < 0.01 * speckle)] = OCCUPIED
    unknown_near = (v == UNKNOWN) & ndimage.binary_dilation(is_free, iterations=25)
    v[unknown_near & (u < 0.003 * speckle)] = FREE
    in_wall = v == OCCUPIED
    v[in_wall & (u < 0.02 * speckle)] = FREE  # a free cell inside a wall's skin


def _noise(rng, shape, sigma):
    """Smooth noise in [0, 1] (Gaussian-filtered uniform noise, rescaled by rank)."""
    field = ndimage.gaussian_filter(rng.uniform(size=shape), sigma)
    ranks = field.ravel().argsort().argsort()
    return (ranks / max(1, ranks.size - 1)).reshape(shape)


def slam_like_map(
    seed: int = 0,
    size_m: tuple[float, float] = (54.0, 59.0),
    resolution_m: float = 0.1,
    *,
    speckle: float = 1.0,
    ragged: float = 1.0,
) -> SlamLikeMap:
    """A SLAM-like map ``size_m`` (x, y) across; ``speckle`` and ``ragged`` scale the noise
    (0 gives clean walls and no speckle, for comparisons)."""
    rng = np.random.default_rng(seed)
    cols, rows = (int(round(s / resolution_m)) for s in size_m)
    margin = int(round(1.5 / resolution_m))
    v = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    b0, b1 = (margin, margin), (rows - margin, cols - margin)
    wall = np.zeros((rows, cols), dtype=bool)
    wall[b0[0] : b1[0], b0[1] : b1[1]] = True
    wall[b0[0] + 2 : b1[0] - 2, b0[1] + 2 : b1[1] - 2] = False  # 0.2 m outer wall
    rooms: list[tuple[int, int, int, int]] = []
    cuts: list[tuple[int, int, int, int]] = []
    doors: list[tuple[int, int, int, int]] = []
    min_room = int(round(4.5 / resolution_m))
    _split(rng, (b0[0] + 2, b0[1] + 2, b1[0] - 2, b1[1] - 2), min_room, rooms, cuts, doors)
    for r0, c0, r1, c1 in cuts:
        wall[r0:r1, c0:c1] = True
    for r0, c0, r1, c1 in doors:
        wall[r0:r1, c0:c1] = False
    inside = np.zeros_like(wall)
    inside[b0[0] : b1[0], b0[1] : b1[1]] = True
    free = inside & ~wall

    # glimpsed rooms: seen only through a door, a ragged free fan inside, the rest unknown
    seen = np.ones_like(wall)
    order = rng.permutation(len(rooms))
    glimpsed = [rooms[i] for i in order[1 : 1 + len(rooms) // 4]]  # never the first room
    door_mask = np.zeros_like(wall)
    for r0, c0, r1, c1 in doors:
        door_mask[r0:r1, c0:c1] = True
    dist_to_door = ndimage.distance_transform_edt(~door_mask) * resolution_m
    fan = 1.2 + 2.5 * _noise(rng, wall.shape, 6.0)  # m, how far the glimpse reached
    for r0, c0, r1, c1 in glimpsed:
        sl = np.s_[r0 - 2 : r1 + 2, c0 - 2 : c1 + 2]
        seen[sl] &= dist_to_door[sl] <= fan[sl]
    # the doors of a glimpsed room stay seen (the robot looked through them)
    seen |= door_mask

    v[free & seen] = FREE
    v[wall & seen] = OCCUPIED

    if ragged > 0:
        _rough_walls(v, rng, door_mask, ragged)
    if speckle > 0:
        _speckle(v, rng, door_mask, speckle)
    return SlamLikeMap(v, resolution_m, len(rooms), len(glimpsed))
