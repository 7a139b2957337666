"""Place recognition over keyframes for 2D LIDAR: a loop-closure fallback when drift is large.

When the pose estimate has drifted too far for the covariance-gated candidates of
:mod:`slam_uav.slam.loop_closure`, the keyframe that shows the same place is found from the
points alone. Two stages, both numpy/scipy only:

1. **Scan Context** (Kim & Kim, IROS 2018) adapted to 2D: a polar grid of ``rings`` x
   ``sectors`` cells within ``max_radius_m`` around the keyframe; a cell is 1 when a point
   (after a voxel filter) falls in it, then each column is smoothed along the rings so that a
   wall moved by one ring still overlaps. The *ring key* (each ring's occupied fraction,
   normalised) does not change with yaw: a :class:`scipy.spatial.cKDTree` over the ring keys
   gives ``candidates`` keyframes, and the column-shift search of the full descriptor (mean
   cosine of the columns that both sides see) ranks them and gives the yaw to a sector.
2. **Correlative check**: for the ``verify`` best of them, the query points rotated by that yaw
   (and half a sector either side) are rasterised and cross-correlated (FFT) with the
   keyframe's stored occupancy image (``grid_cell_m`` cells). The best peak gives the
   translation and the match's distance: ``1 - overlap``, the fraction of cells of the smaller
   image that find an occupied cell of the other within one cell. A 2D descriptor distance
   alone does not tell a place seen 1 m apart from a different room of similar size; the
   overlap after alignment does, and it is the initial guess an ICP check needs.

Memory per keyframe: the occupancy bits of the polar grid, the ring key and the bit-packed
occupancy image (about 1.5 kB with the defaults), never the points.

Frames and units: a keyframe's points are 2D, in that keyframe's frame (x forward, y left, m),
typically a *local submap* (:func:`local_submap`). A match's ``(x_m, y_m, yaw_rad)`` is the pose
of the query frame in the matched keyframe's frame (``T_match_query``: a query point ``p`` is
``R(yaw) p + (x, y)`` in the match's frame), the measurement of a
``BetweenFactorPose2(match, query)`` and the initial guess of an ICP check.

Limits: a rectangular or otherwise symmetric room matches itself turned by 180 degrees as well
as the truth (the correlation picks one); long featureless corridors look alike along their
length; rooms of nearly the same shape are not told apart. The caller must verify every match
(ICP, consistency with the graph).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from slam_uav.slam import se2


@dataclass(frozen=True)
class PlaceConfig:
    """Settings of a :class:`PlaceIndex` (defaults suit indoor 2D LIDAR logs).

    ``max_radius_m``: points farther than this from the keyframe are ignored, m.
    ``rings`` x ``sectors``: the polar grid (ring width ``max_radius_m / rings`` m, sector
    ``360 / sectors`` degrees).
    ``voxel_m``: the points are reduced to one per square cell of this edge first, m.
    ``candidates``: keyframes taken from the ring-key KD-tree per query.
    ``verify``: of those, the best by Scan Context distance get the correlative check.
    ``max_sc_distance``: candidates whose Scan Context distance (0..1) exceeds this are dropped.
    ``grid_cell_m``: cell edge of the occupancy image of the correlative check, m.
    ``max_shift_m``: translation searched by the correlative check, per axis, m.
    ``max_distance``: a match's distance (``1 - overlap``, 0..1) must not exceed this.
    ``min_points``: fewer points than this (after the voxel filter): no descriptor, no match.
    ``min_columns``: fewer sectors seen by both sides than this: no Scan Context match.
    ``rebuild_fraction``: the KD-tree is rebuilt when the keyframes added since its last build
    exceed this fraction of its size (they are searched by brute force meanwhile).
    """

    max_radius_m: float = 10.0
    rings: int = 20
    sectors: int = 60
    voxel_m: float = 0.1
    candidates: int = 25
    verify: int = 6
    max_sc_distance: float = 0.8
    grid_cell_m: float = 0.2
    max_shift_m: float = 3.0
    max_distance: float = 0.45
    min_points: int = 20
    min_columns: int = 6
    rebuild_fraction: float = 0.1


@dataclass(frozen=True)
class PlaceMatch:
    """One retrieved keyframe.

    ``index``: the keyframe's index as given to :meth:`PlaceIndex.add`.
    ``distance``: ``1 - overlap`` after alignment, 0 (identical) .. 1.
    ``x_m, y_m, yaw_rad``: the pose of the query frame in the keyframe's frame (m, m, rad).
    ``sc_distance``: the Scan Context distance of the pair at the best column shift (0..1).
    """

    index: int
    distance: float
    yaw_rad: float
    x_m: float
    y_m: float
    sc_distance: float


@dataclass(frozen=True)
class _Entry:
    """What the index keeps of one keyframe (no points)."""

    index: int
    polar_bits: np.ndarray  # packed (rings, sectors) occupancy, uint8
    image_bits: np.ndarray  # packed (n, n) occupancy image, uint8
    image_cells: int  # occupied cells of the image


def local_submap(center_pose, poses, scans_xy) -> np.ndarray:
    """Scans composed into the frame of ``center_pose``, ``(N, 2)`` m.

    ``center_pose`` and each of ``poses`` are ``(x_m, y_m, yaw_rad)`` in one common frame (the
    odometry or map frame); ``scans_xy[i]`` is an ``(N_i, 2)`` (or ``(N_i, 3)``, z dropped) point
    set in the frame of ``poses[i]``. Non-finite points are dropped.
    """
    center = np.asarray(center_pose, dtype=float)
    parts = [np.zeros((0, 2))]
    for pose, scan in zip(poses, scans_xy, strict=True):
        pts = np.asarray(scan, dtype=float).reshape(-1, np.shape(scan)[-1] if np.size(scan) else 2)
        pts = pts[:, :2][np.all(np.isfinite(pts[:, :2]), axis=1)]
        rel = se2.between(center, np.asarray(pose, dtype=float))
        parts.append(se2.transform_points(rel, pts))
    return np.concatenate(parts, axis=0)


def _prepare(points_xy, cfg: PlaceConfig) -> np.ndarray | None:
    """Finite points within ``max_radius_m``, one per ``voxel_m`` cell (deterministic order);
    None when fewer than ``min_points`` remain."""
    pts = np.asarray(points_xy, dtype=float)
    if pts.size == 0:
        return None
    pts = pts.reshape(-1, pts.shape[-1])[:, :2]
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) < cfg.max_radius_m]
    if len(pts) == 0:
        return None
    cells = np.floor(pts / cfg.voxel_m).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    pts = pts[np.sort(first)]
    return pts if len(pts) >= cfg.min_points else None


def polar_occupancy(points_xy: np.ndarray, cfg: PlaceConfig) -> np.ndarray:
    """Boolean ``(rings, sectors)`` grid: cell ``[i, j]`` holds a point at range
    ``[i, i+1) * max_radius_m / rings`` m and bearing ``[j, j+1) * 2 pi / sectors`` rad
    (counter-clockwise from +x of the points' frame)."""
    r = np.hypot(points_xy[:, 0], points_xy[:, 1])
    bearing = np.mod(np.arctan2(points_xy[:, 1], points_xy[:, 0]), 2.0 * np.pi)
    ring = np.minimum((r * (cfg.rings / cfg.max_radius_m)).astype(np.int64), cfg.rings - 1)
    sector = np.minimum((bearing * (cfg.sectors / (2.0 * np.pi))).astype(np.int64), cfg.sectors - 1)
    grid = np.zeros(cfg.rings * cfg.sectors, dtype=bool)
    grid[ring * cfg.sectors + sector] = True
    return grid.reshape(cfg.rings, cfg.sectors)


def scan_context(occupancy: np.ndarray) -> np.ndarray:
    """The Scan Context of a polar occupancy grid: ``(..., rings, sectors)`` float, each column
    smoothed along the rings with ``[1, 2, 1] / 4`` (so a wall one ring away still overlaps)."""
    occ = np.asarray(occupancy, dtype=np.float64)
    out = 0.5 * occ
    out[..., 1:, :] += 0.25 * occ[..., :-1, :]
    out[..., :-1, :] += 0.25 * occ[..., 1:, :]
    return out


def ring_key(occupancy: np.ndarray) -> np.ndarray:
    """Rotation-invariant key ``(rings,)``: the occupied fraction of each ring, unit norm (a
    180-degree view and a 360-degree view of the same place then have similar keys)."""
    key = scan_context(occupancy).mean(axis=-1)
    norm = np.linalg.norm(key)
    return key / norm if norm > 0 else key


def sc_distances(query: np.ndarray, others: np.ndarray, min_columns: int):
    """Scan Context distance of ``query`` ``(rings, sectors)`` to each of ``others``
    ``(M, rings, sectors)`` at every column shift, minimised over the shift.

    Returns ``(distance (M,), shift (M,))``: ``distance = 1 - mean cosine`` of the column pairs
    both sides see, at the shift ``s`` that minimises it (query column ``j`` against column
    ``j + s`` of the other: the query frame is turned by ``+s`` sectors in the other's frame).
    Fewer than ``min_columns`` common columns: distance 1.
    """
    sectors = query.shape[-1]
    qn, qseen = _unit_columns(query)
    on, oseen = _unit_columns(others)
    idx = (np.arange(sectors)[:, None] + np.arange(sectors)[None, :]) % sectors  # [s, j]
    sims = np.einsum("rj,mrsj->ms", qn, on[:, :, idx])
    common = np.einsum("j,msj->ms", qseen.astype(np.float64), oseen[:, idx].astype(np.float64))
    dist = np.where(common >= min_columns, 1.0 - sims / np.maximum(common, 1.0), 1.0)
    shift = np.argmin(dist, axis=1)
    return dist[np.arange(len(dist)), shift], shift


def _unit_columns(desc: np.ndarray):
    """Columns scaled to unit norm (empty ones stay zero) and the mask of non-empty ones."""
    norm = np.linalg.norm(desc, axis=-2)
    seen = norm > 0
    return desc / np.where(seen, norm, 1.0)[..., None, :], seen


def _image_size(cfg: PlaceConfig) -> int:
    """Cells per side of the occupancy image covering ``[-max_radius_m, max_radius_m]``."""
    return 2 * math.ceil(cfg.max_radius_m / cfg.grid_cell_m)


def occupancy_image(points_xy: np.ndarray, cfg: PlaceConfig) -> np.ndarray:
    """Boolean ``(n, n)`` image of the points: cell ``[i, j]`` covers
    ``x in -R + [i, i+1) * grid_cell_m``, ``y in -R + [j, j+1) * grid_cell_m`` (R =
    ``max_radius_m``, m); points outside are dropped."""
    n = _image_size(cfg)
    cell = np.floor((points_xy + cfg.max_radius_m) / cfg.grid_cell_m).astype(np.int64)
    ok = np.all((cell >= 0) & (cell < n), axis=1)
    image = np.zeros((n, n), dtype=bool)
    image[cell[ok, 0], cell[ok, 1]] = True
    return image


def _padded_fft(image: np.ndarray, pad: int) -> np.ndarray:
    """2D real FFT of ``image`` placed in the middle of a zero frame ``pad`` cells wide."""
    n = image.shape[0]
    frame = np.zeros((n + 2 * pad, n + 2 * pad))
    frame[pad : pad + n, pad : pad + n] = image
    return np.fft.rfft2(frame)


def _peak(corr: np.ndarray, pad: int):
    """Best shift of a circular cross-correlation within ``+-pad`` cells per axis.

    Returns ``(count, du, dv)``: the peak's (rounded) value and its shift in cells, refined
    to a fraction of a cell by a parabola through the peak and its neighbours on each axis.
    """
    window = np.rint(np.roll(corr, (pad, pad), axis=(0, 1))[: 2 * pad + 1, : 2 * pad + 1])
    u, v = np.unravel_index(int(np.argmax(window)), window.shape)
    offsets = []
    for axis, c in ((0, u), (1, v)):
        line = window[:, v] if axis == 0 else window[u, :]
        frac = 0.0
        if 0 < c < len(line) - 1:
            left, mid, right = line[c - 1], line[c], line[c + 1]
            curv = left - 2.0 * mid + right
            frac = 0.5 * (left - right) / curv if curv < 0 else 0.0
        offsets.append(c - pad + frac)
    return float(window[u, v]), offsets[0], offsets[1]


class PlaceIndex:
    """Keyframes' descriptors, searchable by place (see the module docstring).

    :meth:`add` a keyframe's points (its frame, m); :meth:`query` with another keyframe's
    points returns the best matches among the keyframes with ``index <= max_index``. The
    index keeps descriptors only (about 1.5 kB a keyframe with the defaults). Deterministic:
    the same calls give the same answers.
    """

    def __init__(self, cfg: PlaceConfig = PlaceConfig()) -> None:
        self.cfg = cfg
        self._entries: list[_Entry] = []
        self._keys: list[np.ndarray] = []
        self._ids: list[int] = []
        self._known: set[int] = set()
        self._tree: cKDTree | None = None
        self._tree_size = 0
        self._pad = math.ceil(cfg.max_shift_m / cfg.grid_cell_m)

    def __len__(self) -> int:
        """Number of keyframes indexed."""
        return len(self._entries)

    def add(self, index: int, points_xy: np.ndarray) -> bool:
        """Index keyframe ``index`` from its points ``(N, 2)`` in its own frame (m).

        Returns False (and stores nothing) when fewer than ``cfg.min_points`` points remain
        after the radius and voxel filters: such a keyframe is never returned by a query.
        Raises ValueError if ``index`` was added before.
        """
        if index in self._known:
            raise ValueError(f"keyframe {index} is already in the place index")
        pts = _prepare(points_xy, self.cfg)
        if pts is None:
            return False
        occ = polar_occupancy(pts, self.cfg)
        image = occupancy_image(pts, self.cfg)
        entry = _Entry(int(index), np.packbits(occ), np.packbits(image), int(image.sum()))
        self._entries.append(entry)
        self._keys.append(ring_key(occ))
        self._ids.append(int(index))
        self._known.add(int(index))
        pending = len(self._entries) - self._tree_size
        if pending > max(self.cfg.candidates, self.cfg.rebuild_fraction * self._tree_size):
            self._tree = cKDTree(np.array(self._keys))
            self._tree_size = len(self._keys)
        return True

    def descriptor_bytes(self) -> int:
        """Bytes kept per keyframe (polar bits, ring key, image bits, bookkeeping ints)."""
        if not self._entries:
            return 0
        e = self._entries[0]
        return e.polar_bits.nbytes + e.image_bits.nbytes + self._keys[0].nbytes + 2 * 8

    def _candidate_rows(self, key: np.ndarray, max_index: int) -> np.ndarray:
        """Rows of the ``cfg.candidates`` eligible keyframes (``index <= max_index``) whose ring
        keys are nearest ``key``: the KD-tree for the rows it holds, brute force for the rest;
        ties broken by row."""
        eligible = np.asarray(self._ids) <= max_index
        want = min(self.cfg.candidates, int(eligible.sum()))
        if want == 0:
            return np.zeros(0, dtype=np.int64)
        dists, rows = [np.zeros(0)], [np.zeros(0, dtype=np.int64)]
        if self._tree is not None:
            excluded = self._tree_size - int(eligible[: self._tree_size].sum())
            kq = min(self._tree_size, want + excluded)
            d, r = self._tree.query(key, k=kq)
            d, r = np.atleast_1d(d), np.atleast_1d(r).astype(np.int64)
            keep = eligible[r]
            dists.append(d[keep])
            rows.append(r[keep])
        tail = np.arange(self._tree_size, len(self._keys))
        tail = tail[eligible[tail]]
        if len(tail):
            dists.append(np.linalg.norm(np.array([self._keys[i] for i in tail]) - key, axis=1))
            rows.append(tail)
        d, r = np.concatenate(dists), np.concatenate(rows)
        order = np.lexsort((r, d))[:want]
        return r[order]

    def query(self, points_xy: np.ndarray, max_index: int, k: int = 3) -> list[PlaceMatch]:
        """The keyframes (``index <= max_index``) that show the place of ``points_xy``.

        ``points_xy`` ``(N, 2)``: the query keyframe's points in its own frame, m. Returns at
        most ``k`` matches with ``distance <= cfg.max_distance``, best (smallest distance)
        first, ties by index; an empty list when there is none or the input is degenerate.
        """
        cfg = self.cfg
        pts = _prepare(points_xy, cfg)
        if pts is None or not self._entries or k <= 0:
            return []
        occ = polar_occupancy(pts, cfg)
        rows = self._candidate_rows(ring_key(occ), max_index)
        if len(rows) == 0:
            return []
        polar = np.stack([self._polar(r) for r in rows])
        sc_dist, shift = sc_distances(scan_context(occ), scan_context(polar), cfg.min_columns)
        order = np.lexsort((rows, sc_dist))
        order = order[sc_dist[order] <= cfg.max_sc_distance][: max(cfg.verify, k)]
        cache: dict[int, tuple[np.ndarray, int]] = {}
        matches = []
        for i in order:
            entry = self._entries[rows[i]]
            overlap, yaw, x, y = self._align(pts, entry, int(shift[i]), cache)
            if 1.0 - overlap <= cfg.max_distance:
                matches.append(PlaceMatch(entry.index, 1.0 - overlap, yaw, x, y, float(sc_dist[i])))
        matches.sort(key=lambda m: (m.distance, m.index))
        return matches[:k]

    def _polar(self, row: int) -> np.ndarray:
        """The stored polar occupancy of ``row``, boolean ``(rings, sectors)``."""
        n = self.cfg.rings * self.cfg.sectors
        bits = np.unpackbits(self._entries[row].polar_bits, count=n)
        return bits.astype(bool).reshape(self.cfg.rings, self.cfg.sectors)

    def _align(self, pts: np.ndarray, entry: _Entry, shift: int, cache: dict):
        """Correlative alignment of the query points with ``entry``'s image around the yaw of
        Scan Context column ``shift`` (that yaw and half a sector either side).

        Returns ``(overlap, yaw_rad, x_m, y_m)``: the pose of the query frame in the entry's
        frame and the two-sided overlap (:func:`_overlap`, 0..1) there. ``cache`` keeps the
        query's view per half-sector yaw step across the candidates of one query.
        """
        cfg, pad = self.cfg, self._pad
        stored = _View.of_image(self._image(entry), cfg)
        stored_fft = _padded_fft(stored.dilated, pad)
        size = (stored.dilated.shape[0] + 2 * pad,) * 2
        half = math.pi / cfg.sectors
        best = (-1.0, 0.0, 0.0, 0.0)
        for step in (2 * shift - 1, 2 * shift, 2 * shift + 1):
            step %= 2 * cfg.sectors
            yaw = se2.wrap_angle(float(step * half))
            if step not in cache:
                rotated = se2.transform_points(np.array([0.0, 0.0, yaw]), pts)
                view = _View.of_image(occupancy_image(rotated, cfg), cfg)
                cache[step] = (view, _padded_fft(view.image, pad))
            view, query_fft = cache[step]
            corr = np.fft.irfft2(np.conj(query_fft) * stored_fft, s=size)
            _, du, dv = _peak(corr, pad)
            overlap = _overlap(view, stored, (round(du), round(dv)), cfg)
            if overlap > best[0]:
                best = (overlap, yaw, du * cfg.grid_cell_m, dv * cfg.grid_cell_m)
        return best

    def _image(self, entry: _Entry) -> np.ndarray:
        """The stored occupancy image of ``entry``, boolean ``(n, n)``."""
        n = _image_size(self.cfg)
        return np.unpackbits(entry.image_bits, count=n * n).reshape(n, n).astype(bool)


PROFILE_BINS = 180
"""Bearing bins of a view's range profile (2 degrees each)."""

VIEW_MARGIN_CELLS = 2
"""A cell up to this many image cells beyond a view's profile still counts as seen by it."""

MIN_SEEN_CELLS = 15
"""Fewer cells of either image in the other's view than this: overlap 0."""


@dataclass(frozen=True)
class _View:
    """An occupancy image with what the overlap test needs: occupied cells ``(K, 2)`` (image
    indices), the image dilated by one cell, and the range profile (farthest occupied cell per
    bearing bin from the image centre, m; 0 where the bin is empty)."""

    image: np.ndarray
    cells: np.ndarray
    dilated: np.ndarray
    profile: np.ndarray

    @staticmethod
    def of_image(image: np.ndarray, cfg: PlaceConfig) -> _View:
        """The view of a boolean ``(n, n)`` occupancy image (:func:`occupancy_image`)."""
        cells = np.argwhere(image)
        dilated = ndimage.binary_dilation(image, np.ones((3, 3), dtype=bool))
        r, b = _polar_of_cells(cells, np.zeros(2), cfg)
        profile = np.zeros(PROFILE_BINS)
        np.maximum.at(profile, b, r)
        return _View(image, cells, dilated, profile)


def _polar_of_cells(cells: np.ndarray, origin_cells: np.ndarray, cfg: PlaceConfig):
    """Range (m) and bearing bin of image cells' centres seen from ``origin_cells`` (a shift
    in cells from the image centre)."""
    xy = (cells + 0.5 - origin_cells) * cfg.grid_cell_m - cfg.max_radius_m
    bearing = np.mod(np.arctan2(xy[:, 1], xy[:, 0]), 2.0 * np.pi)
    b = np.minimum((bearing * (PROFILE_BINS / (2.0 * np.pi))).astype(np.int64), PROFILE_BINS - 1)
    return np.hypot(xy[:, 0], xy[:, 1]), b


def _explained(a: _View, b: _View, shift: tuple[int, int], cfg: PlaceConfig) -> tuple[int, int]:
    """Of ``a``'s cells, moved by ``shift`` cells into ``b``'s image, those that ``b`` could
    see (within its range profile: not behind its walls, not where it has no return) and,
    of them, those within one cell of a ``b`` cell. Returns ``(seen, explained)``."""
    moved = a.cells + np.asarray(shift)
    n = b.image.shape[0]
    inside = np.all((moved >= 0) & (moved < n), axis=1)
    r, bins = _polar_of_cells(moved, np.zeros(2), cfg)
    reach = b.profile[bins]
    seen = inside & (reach > 0) & (r <= reach + VIEW_MARGIN_CELLS * cfg.grid_cell_m)
    hits = np.zeros(len(moved), dtype=bool)
    hits[inside] = b.dilated[moved[inside, 0], moved[inside, 1]]
    return int(seen.sum()), int((seen & hits).sum())


def _overlap(query: _View, stored: _View, shift: tuple[int, int], cfg: PlaceConfig) -> float:
    """Two-sided overlap of the query view moved by ``shift`` cells onto the stored view:
    the smaller of the fractions of each side's cells, among those the other side could see,
    that meet a cell of the other side (within one cell). A wall of one side in the other's
    free space lowers it; what either side could not see does not. 0 when either side sees
    fewer than ``MIN_SEEN_CELLS`` of the other's cells."""
    seen_q, hit_q = _explained(query, stored, shift, cfg)
    seen_s, hit_s = _explained(stored, query, (-shift[0], -shift[1]), cfg)
    if min(seen_q, seen_s) < MIN_SEEN_CELLS:
        return 0.0
    return min(hit_q / seen_q, hit_s / seen_s)
