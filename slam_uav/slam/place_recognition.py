"""Place recognition over keyframes for 2D LIDAR: a loop-closure fallback when drift is large.

When the pose estimate has drifted too far for the covariance-gated candidates of
:mod:`slam_uav.slam.loop_closure`, the keyframe that shows the same place is found from the
points alone. Two stages, numpy/scipy only:

1. **Retrieval by an invariant key.** Indoors a keyframe revisited 1 m away is 10-25 % of a
   room away: a sensor-centred polar grid (Scan Context, Kim & Kim 2018) changes a lot under
   such a shift (measured on the synthetic rooms of the tests: the same room 1 m away scored
   worse than other rooms). The key here is invariant to both translation and rotation: the
   histogram of the distances between the points (the D2 shape distribution, Osada et al.
   2002) and the magnitudes of the low harmonics of the wall-direction histogram. A
   :class:`scipy.spatial.cKDTree` over the keys (rebuilt in batches, the newest keys searched
   by brute force) gives ``candidates`` keyframes.
2. **Yaw, translation and the check.** The yaw comes from the circular cross-correlation of
   the histograms of wall normal directions (Weiss, Wetzler & von Puttkamer 1994: translation
   does not change a wall's direction); its ``yaw_hypotheses`` best peaks are tried. For the
   ``verify`` best candidates, the query points rotated by each hypothesis are rasterised and
   cross-correlated (FFT) with the keyframe's stored occupancy image (``grid_cell_m`` cells,
   shifts up to ``max_shift_m``). The best peak gives the translation, and the match's
   distance is ``1 - overlap``: the smaller of the fractions of each side's occupied cells,
   among those the other side could see, that meet an occupied cell of the other (within one
   cell). A wall of one side in the other's free space counts against the match; what one
   side could not see (behind the 180-degree scanner, behind a wall) does not.

Memory per keyframe: the key, the wall-direction histogram and the bit-packed occupancy
image (about 1.7 kB with the defaults), never the points.

Frames and units: a keyframe's points are 2D, in that keyframe's frame (x forward, y left, m),
typically a *local submap* (:func:`local_submap`) so that a 180-degree scanner still shows most
of the place. A match's ``(x_m, y_m, yaw_rad)`` is the pose of the query frame in the matched
keyframe's frame (``T_match_query``: a query point ``p`` is ``R(yaw) p + (x, y)`` in the match's
frame), the measurement of a ``BetweenFactorPose2(match, query)`` and the initial guess of the
caller's ICP check.

Limits: a symmetric room (a rectangle) matches itself turned by 180 degrees as well as the
truth (the check picks one); corridors look alike along their length; rooms of nearly the same
shape and size are not told apart; a single 180-degree scan sees too little to reject a wrong
room (query with local submaps; a 180-degree scan is also retrieved poorly, its key differs
from a submap's); only ``max_radius_m`` around the keyframe is described (a large hall is
cut); a query farther than ``max_shift_m`` per axis from every keyframe of the place is not
aligned. The caller must verify every match (ICP, the graph).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import fft
from scipy.spatial import cKDTree
from scipy.spatial.distance import pdist

from slam_uav.slam import se2


@dataclass(frozen=True)
class PlaceConfig:
    """Settings of a :class:`PlaceIndex`. The defaults were chosen on the synthetic rooms of
    tests/slam/place_rooms.py (indoor scale, 4-12 m rooms), not yet on a real log.

    ``max_radius_m``: points farther than this from the keyframe are ignored, m.
    ``voxel_m``: the points are reduced to one per square cell of this edge first, m.
    ``normal_neighbours``, ``normal_radius_m``: a wall direction is fitted to this many nearest
    points, all within this radius (m); fits less straight than ``min_linearity`` (0..1) are
    dropped.
    ``angle_bins``: bins of the wall-normal direction histogram over 360 degrees.
    ``harmonics``, ``harmonic_weight``: the key holds the magnitudes of this many harmonics of
    that histogram (rotation-invariant), scaled by this weight.
    ``distance_bins``, ``distance_voxel_m``: the D2 histogram of the distances between points
    (reduced to one per cell of this edge, m) over ``[0, 2 max_radius_m]``.
    ``candidates``: keyframes taken from the KD-tree per query; ``verify``: of those, the
    best by key distance get the correlative check; ``yaw_hypotheses``: yaws tried per check
    at most, those whose direction-histogram correlation reaches ``yaw_min_ratio`` (0..1) of
    the best one's.
    ``grid_cell_m``: cell edge of the occupancy image of the check, m; ``max_shift_m``: the
    translation searched per axis, m (the query is expected within this of a keyframe).
    ``max_distance``: a match's distance (``1 - overlap``, 0..1) must not exceed this.
    ``min_points``: fewer points than this (after the voxel filter): no descriptor, no match.
    ``rebuild_fraction``: the KD-tree is rebuilt when the keyframes added since its last build
    exceed this fraction of its size (and ``candidates``); they are searched by brute force
    meanwhile.
    """

    max_radius_m: float = 10.0
    voxel_m: float = 0.1
    normal_neighbours: int = 7
    normal_radius_m: float = 0.4
    min_linearity: float = 0.8
    angle_bins: int = 72
    harmonics: int = 8
    harmonic_weight: float = 0.5
    distance_bins: int = 40
    distance_voxel_m: float = 0.3
    candidates: int = 25
    verify: int = 6
    yaw_hypotheses: int = 3
    yaw_min_ratio: float = 0.7
    grid_cell_m: float = 0.2
    max_shift_m: float = 2.0
    max_distance: float = 0.05
    min_points: int = 20
    rebuild_fraction: float = 0.1


@dataclass(frozen=True)
class PlaceMatch:
    """One retrieved keyframe.

    ``index``: the keyframe's index as given to :meth:`PlaceIndex.add`.
    ``distance``: ``1 - overlap`` after alignment, 0 (identical) .. 1.
    ``x_m, y_m, yaw_rad``: the pose of the query frame in the keyframe's frame (m, m, rad).
    ``key_distance``: the Euclidean distance of the two invariant keys.
    """

    index: int
    distance: float
    yaw_rad: float
    x_m: float
    y_m: float
    key_distance: float


@dataclass(frozen=True)
class _Entry:
    """What the index keeps of one keyframe (no points)."""

    index: int
    angles: np.ndarray  # (angle_bins,) float32 wall-normal histogram, unit norm
    image_bits: np.ndarray  # packed (n, n) occupancy image, uint8


@dataclass(frozen=True)
class Descriptor:
    """A keyframe's description: the invariant ``key``, the wall-normal direction histogram
    ``angles`` (bin ``j`` covers ``[j, j+1) * 360 / angle_bins`` degrees in the keyframe's
    frame, unit norm) and the occupancy ``image`` (:func:`occupancy_image`)."""

    key: np.ndarray
    angles: np.ndarray
    image: np.ndarray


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


def _voxel(points_xy: np.ndarray, cell_m: float) -> np.ndarray:
    """One point per square cell of edge ``cell_m`` (the first in input order), input order."""
    cells = np.floor(points_xy / cell_m).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    return points_xy[np.sort(first)]


def _prepare(points_xy, cfg: PlaceConfig) -> np.ndarray | None:
    """Finite points within ``max_radius_m``, one per ``voxel_m`` cell; None when fewer than
    ``min_points`` remain (or the input is empty)."""
    pts = np.asarray(points_xy, dtype=float)
    if pts.size == 0:
        return None
    pts = pts.reshape(-1, pts.shape[-1])[:, :2]
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) < cfg.max_radius_m]
    if len(pts) < cfg.min_points:
        return None
    pts = _voxel(pts, cfg.voxel_m)
    return pts if len(pts) >= cfg.min_points else None


def wall_normals(points_xy: np.ndarray, cfg: PlaceConfig) -> np.ndarray:
    """Directions of the wall normals at the points that lie on a straight wall, rad in
    ``[0, 2 pi)`` (the points' frame), each turned towards the frame's origin (the sensor).

    A point's wall is the principal axis of its ``normal_neighbours`` nearest points (all
    within ``normal_radius_m``); it counts when its linearity ``(l1 - l2) / (l1 + l2)`` of the
    scatter's eigenvalues reaches ``min_linearity``.
    """
    k = min(cfg.normal_neighbours, len(points_xy))
    dist, nb = cKDTree(points_xy).query(points_xy, k=k, distance_upper_bound=cfg.normal_radius_m)
    full = np.all(np.isfinite(np.reshape(dist, (len(points_xy), -1))), axis=1)
    if k < 3 or not full.any():
        return np.zeros(0)
    near = points_xy[np.reshape(nb, (len(points_xy), -1))[full]]
    c = near - near.mean(axis=1, keepdims=True)
    sxx, syy = (c[..., 0] ** 2).mean(axis=1), (c[..., 1] ** 2).mean(axis=1)
    sxy = (c[..., 0] * c[..., 1]).mean(axis=1)
    spread = np.hypot(sxx - syy, 2.0 * sxy)
    straight = spread >= cfg.min_linearity * np.maximum(sxx + syy, 1e-12)
    normal = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)[straight] + 0.5 * np.pi
    p = points_xy[full][straight]
    away = np.cos(normal) * p[:, 0] + np.sin(normal) * p[:, 1] > 0.0
    return np.mod(normal + np.where(away, np.pi, 0.0), 2.0 * np.pi)


def angle_histogram(normals_rad: np.ndarray, bins: int) -> np.ndarray:
    """Histogram ``(bins,)`` of directions over ``[0, 2 pi)``, smoothed circularly with
    ``[1, 2, 1] / 4`` and scaled to unit norm (all zeros when there is no direction)."""
    b = np.minimum((normals_rad * (bins / (2.0 * np.pi))).astype(np.int64), bins - 1)
    h = np.bincount(b, minlength=bins).astype(np.float64)
    h = 0.5 * h + 0.25 * (np.roll(h, 1) + np.roll(h, -1))
    norm = np.linalg.norm(h)
    return h / norm if norm > 0 else h


def distance_histogram(points_xy: np.ndarray, cfg: PlaceConfig) -> np.ndarray:
    """The D2 shape distribution ``(distance_bins,)``: the distances between the points (one
    per ``distance_voxel_m`` cell) binned over ``[0, 2 max_radius_m]`` m, as the square roots
    of the bins' fractions (Euclidean distance of two such vectors ~ Hellinger distance)."""
    pts = _voxel(points_xy, cfg.distance_voxel_m)
    if len(pts) < 2:
        return np.zeros(cfg.distance_bins)
    h, _ = np.histogram(pdist(pts), bins=cfg.distance_bins, range=(0.0, 2.0 * cfg.max_radius_m))
    return np.sqrt(h / max(1, h.sum()))


def describe(points_xy, cfg: PlaceConfig) -> Descriptor | None:
    """The :class:`Descriptor` of a keyframe's points ``(N, 2)`` (its frame, m); None when
    fewer than ``cfg.min_points`` remain after the radius and voxel filters."""
    pts = _prepare(points_xy, cfg)
    if pts is None:
        return None
    angles = angle_histogram(wall_normals(pts, cfg), cfg.angle_bins)
    spectrum = np.abs(np.fft.rfft(angles))[: cfg.harmonics]
    norm = np.linalg.norm(spectrum)
    spectrum = spectrum / norm if norm > 0 else spectrum
    key = np.concatenate((distance_histogram(pts, cfg), cfg.harmonic_weight * spectrum))
    return Descriptor(key, angles, occupancy_image(pts, cfg))


def yaw_hypotheses(query: np.ndarray, other: np.ndarray, count: int, min_ratio: float = 0.0):
    """The ``count`` most likely yaws (rad) of the query frame in the other's frame from two
    wall-normal histograms: the highest local maxima of their circular cross-correlation
    (query bin ``j`` against bin ``j + s`` of the other) that reach ``min_ratio`` times the
    highest, refined to a fraction of a bin by a parabola through the peak and its
    neighbours. A list of floats, best first, ties by shift."""
    bins = len(query)
    corr = np.fft.irfft(np.conj(np.fft.rfft(query)) * np.fft.rfft(other), n=bins)
    left, right = np.roll(corr, 1), np.roll(corr, -1)
    peaks = np.flatnonzero((corr > left) & (corr >= right))
    peaks = peaks[np.lexsort((peaks, -corr[peaks]))][:count]
    peaks = peaks[corr[peaks] >= min_ratio * corr[peaks[0]]] if len(peaks) else peaks
    curv = left[peaks] - 2.0 * corr[peaks] + right[peaks]
    frac = np.where(curv < 0, 0.5 * (left[peaks] - right[peaks]) / np.where(curv < 0, curv, 1), 0)
    return [
        se2.wrap_angle(float((s + f) * 2.0 * np.pi / bins))
        for s, f in zip(peaks, frac, strict=True)
    ]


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


class PlaceIndex:
    """Keyframes' descriptors, searchable by place (see the module docstring).

    :meth:`add` a keyframe's points (its frame, m); :meth:`query` with another keyframe's
    points returns the best matches among the keyframes with ``index <= max_index``. The
    index keeps descriptors only (:meth:`descriptor_bytes` a keyframe). Deterministic: the same
    calls give the same answers.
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
        self._fft_size = fft.next_fast_len(_image_size(cfg) + 2 * self._pad, real=True)

    def __len__(self) -> int:
        """Number of keyframes indexed."""
        return len(self._entries)

    def add(self, index: int, points_xy: np.ndarray) -> bool:
        """Index keyframe ``index`` from its points ``(N, 2)`` in its own frame (m).

        Returns False (and stores nothing) when fewer than ``cfg.min_points`` points remain
        after the radius and voxel filters: such a keyframe is never returned by a query.
        Raises ValueError if ``index`` was added before.
        """
        if int(index) in self._known:
            raise ValueError(f"keyframe {index} is already in the place index")
        desc = describe(points_xy, self.cfg)
        if desc is None:
            return False
        entry = _Entry(int(index), desc.angles.astype(np.float32), np.packbits(desc.image))
        self._entries.append(entry)
        self._keys.append(desc.key.astype(np.float32))
        self._ids.append(int(index))
        self._known.add(int(index))
        pending = len(self._entries) - self._tree_size
        if pending > max(self.cfg.candidates, self.cfg.rebuild_fraction * self._tree_size):
            self._tree = cKDTree(np.array(self._keys, dtype=np.float64))
            self._tree_size = len(self._keys)
        return True

    def descriptor_bytes(self) -> int:
        """Bytes of descriptor kept per keyframe (key, direction histogram, image bits)."""
        if not self._entries:
            return 0
        e = self._entries[0]
        return self._keys[0].nbytes + e.angles.nbytes + e.image_bits.nbytes

    def query(self, points_xy: np.ndarray, max_index: int, k: int = 3) -> list[PlaceMatch]:
        """The keyframes (``index <= max_index``) that show the place of ``points_xy``.

        ``points_xy`` ``(N, 2)``: the query keyframe's points in its own frame, m. Returns at
        most ``k`` matches with ``distance <= cfg.max_distance``, best (smallest distance)
        first, ties by index; an empty list when there is none or the input is degenerate.
        """
        cfg = self.cfg
        desc = describe(points_xy, cfg)
        if desc is None or not self._entries or k <= 0:
            return []
        rows, key_dist = self._candidate_rows(desc.key, max_index)
        query_pts = _prepare(points_xy, cfg)
        cache: dict[int, tuple[_View, np.ndarray]] = {}
        matches = []
        for row, kd in zip(rows[: max(cfg.verify, k)], key_dist, strict=False):
            entry = self._entries[row]
            overlap, yaw, x, y = self._align(query_pts, desc.angles, entry, cache)
            if 1.0 - overlap <= cfg.max_distance:
                matches.append(PlaceMatch(entry.index, 1.0 - overlap, yaw, x, y, float(kd)))
        matches.sort(key=lambda m: (m.distance, m.index))
        return matches[:k]

    def _candidate_rows(self, key: np.ndarray, max_index: int):
        """Rows and key distances of the ``cfg.candidates`` eligible keyframes (``index <=
        max_index``) whose keys are nearest ``key``, nearest first (ties by row): the KD-tree
        for the rows it holds, brute force for the rest."""
        eligible = np.asarray(self._ids) <= max_index
        want = min(self.cfg.candidates, int(eligible.sum()))
        dists, rows = [np.zeros(0)], [np.zeros(0, dtype=np.int64)]
        if want > 0 and self._tree is not None:
            excluded = self._tree_size - int(eligible[: self._tree_size].sum())
            kq = min(self._tree_size, want + excluded)
            d, r = self._tree.query(key, k=kq)
            d, r = np.atleast_1d(d), np.atleast_1d(r).astype(np.int64)
            dists.append(d[eligible[r]])
            rows.append(r[eligible[r]])
        tail = np.arange(self._tree_size, len(self._keys))
        tail = tail[eligible[tail]]
        if want > 0 and len(tail):
            others = np.array([self._keys[i] for i in tail], dtype=np.float64)
            dists.append(np.linalg.norm(others - key, axis=1))
            rows.append(tail)
        d, r = np.concatenate(dists), np.concatenate(rows)
        order = np.lexsort((r, d))[:want]
        return r[order], d[order]

    def _align(self, pts: np.ndarray, angles: np.ndarray, entry: _Entry, cache: dict):
        """Correlative alignment of the query points with ``entry``'s image at each of the
        yaw hypotheses of the two direction histograms.

        Returns ``(overlap, yaw_rad, x_m, y_m)``: the pose of the query frame in the entry's
        frame and the two-sided overlap (:func:`_overlap`, 0..1) there (overlap 0 when no
        hypothesis). ``cache`` keeps the query's rotated view per 0.5-degree yaw step across
        the candidates of one query.
        """
        cfg, pad = self.cfg, self._pad
        other = entry.angles.astype(np.float64)
        hypotheses = yaw_hypotheses(angles, other, cfg.yaw_hypotheses, cfg.yaw_min_ratio)
        stored = _View.of_image(self._image(entry), cfg)
        stored_fft = self._fft(stored.dilated)
        best = (0.0, 0.0, 0.0, 0.0)
        for yaw in hypotheses:
            step = round(math.degrees(yaw) * 2.0)
            if step not in cache:
                rotated = se2.transform_points(np.array([0.0, 0.0, math.radians(step / 2)]), pts)
                view = _View.of_image(occupancy_image(rotated, cfg), cfg)
                cache[step] = (view, self._fft(view.image))
            view, query_fft = cache[step]
            corr = fft.irfft2(np.conj(query_fft) * stored_fft, s=(self._fft_size,) * 2)
            du, dv = _peak(corr, pad)
            overlap = _overlap(view, stored, (round(du), round(dv)), cfg)
            if overlap > best[0]:
                yaw_q = se2.wrap_angle(math.radians(step / 2))
                best = (overlap, yaw_q, float(du * cfg.grid_cell_m), float(dv * cfg.grid_cell_m))
        return best

    def _fft(self, image: np.ndarray) -> np.ndarray:
        """2D real FFT of ``image`` in the corner of a zero frame of the FFT size (the frame
        leaves at least ``max_shift_m`` of zeros on every side, so circular shifts up to it do
        not wrap content onto content)."""
        frame = np.zeros((self._fft_size, self._fft_size))
        n = image.shape[0]
        frame[:n, :n] = image
        return fft.rfft2(frame)

    def _image(self, entry: _Entry) -> np.ndarray:
        """The stored occupancy image of ``entry``, boolean ``(n, n)``."""
        n = _image_size(self.cfg)
        return np.unpackbits(entry.image_bits, count=n * n).reshape(n, n).astype(bool)


def _peak(corr: np.ndarray, pad: int) -> tuple[float, float]:
    """Best shift ``(du, dv)`` in cells of a circular cross-correlation within ``+-pad`` cells
    per axis, refined to a fraction of a cell by a parabola through the peak and its
    neighbours on each axis (first of equal peaks in row-major order)."""
    idx = (np.arange(2 * pad + 1) - pad) % corr.shape[0]
    window = np.rint(corr[np.ix_(idx, idx)])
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
    return offsets[0], offsets[1]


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
        dilated = _dilate(image)
        r, b = _polar_of_cells(cells, cfg)
        profile = np.zeros(PROFILE_BINS)
        np.maximum.at(profile, b, r)
        return _View(image, cells, dilated, profile)


def _dilate(image: np.ndarray) -> np.ndarray:
    """Boolean image dilated by one cell (3 x 3 square), same shape."""
    n, m = image.shape
    padded = np.zeros((n + 2, m + 2), dtype=bool)
    padded[1:-1, 1:-1] = image
    rows = padded[:-2] | padded[1:-1] | padded[2:]
    return rows[:, :-2] | rows[:, 1:-1] | rows[:, 2:]


def _polar_of_cells(cells: np.ndarray, cfg: PlaceConfig):
    """Range (m) and bearing bin (``PROFILE_BINS`` over 360 degrees) of image cells' centres
    seen from the image centre (the keyframe's origin)."""
    xy = (cells + 0.5) * cfg.grid_cell_m - cfg.max_radius_m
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
    r, bins = _polar_of_cells(moved, cfg)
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
