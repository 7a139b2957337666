"""UWB anchor layouts: line-of-sight coverage, wall-mounted candidate sites, greedy placement.

Frame: world frame (REP-103), metres; the floor's top is z = 0. The vehicle's UWB tag flies at
``tag_z`` (default :data:`TAG_HEIGHT_M`, 1.05 m: cruise altitude 1.0 m plus the tag's offset).

Line of sight (LOS) between a tag and an anchor is decided exactly, in 3D, against the spec's
solids (wall pieces and obstacles, each an upright yawed box or an upright cylinder): the
segment tag -> anchor is blocked when it meets any solid (slab test for boxes, a quadratic in
the segment parameter clipped by the z-slab for cylinders). This is what the UWB radio's
pybullet ray decides, without pybullet and without rasterisation error: a cube 1.0 m tall
does not hide an anchor at 2.3 m from a tag at 1.05 m unless the segment really dips into it.

This module is pure geometry on the spec (numpy, scipy); it never imports pybullet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from slam_uav.world.world_spec import (
    ANCHOR_WALL_OFFSET_M,
    LIDAR_PLANE_Z_M,
    Box,
    Cylinder,
    Solid,
    WorldSpec,
    rasterize_solids,
)

TAG_HEIGHT_M = 1.05
"""Height of the UWB tag above the floor at cruise altitude, m."""
SITE_HEIGHTS_M = (0.6, 1.2, 1.8, 2.3)
"""Mounting heights of the candidate anchor sites, m."""
ANCHOR_HEIGHT_RANGE_M = (0.5, 2.3)
"""Heights an anchor may be mounted at, m (inclusive)."""
MAX_RANGE_M = 40.0
"""Anchors farther than this from the tag are out of range (the radio's default), m."""
SITE_END_MARGIN_M = 0.15
"""Sites keep this far (along the wall) from the ends of their wall piece's face, m."""
SITE_OBSTACLE_CLEARANCE_M = 0.15
"""Sites keep at least this horizontal distance from every obstacle footprint, m."""
_CHUNK_PAIRS = 1 << 20
"""Segments handled per vectorised block (bounds the memory of the LOS computation)."""


# --------------------------------------------------------------------------- line of sight


def _blocked_by_box(p0: np.ndarray, d: np.ndarray, box: Box) -> np.ndarray:
    """(M,) bool: segments ``p0 + t d``, t in [0, 1] (world, m), that meet ``box``."""
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    rel = p0 - np.asarray(box.center)
    lo = np.stack(
        (c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]), axis=1
    )
    ld = np.stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]), axis=1)
    half = np.asarray(box.half_extents)
    t_in = np.zeros(len(p0))
    t_out = np.ones(len(p0))
    parallel = np.abs(ld) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - lo) / ld
        t2 = (half - lo) / ld
    inside_slab = np.abs(lo) <= half
    t_near = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    t_far = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    t_in = np.maximum(t_in, t_near.max(axis=1))
    t_out = np.minimum(t_out, t_far.min(axis=1))
    return t_in <= t_out


def _blocked_by_cylinder(p0: np.ndarray, d: np.ndarray, cyl: Cylinder) -> np.ndarray:
    """(M,) bool: segments ``p0 + t d``, t in [0, 1] (world, m), that meet ``cyl``."""
    rx = p0[:, 0] - cyl.center[0]
    ry = p0[:, 1] - cyl.center[1]
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = rx * d[:, 0] + ry * d[:, 1]
    cc = rx**2 + ry**2 - cyl.radius**2
    disc = b**2 - a * cc
    vertical = a < 1e-18
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        t_in = np.where(vertical, -np.inf, (-b - root) / a)
        t_out = np.where(vertical, np.inf, (-b + root) / a)
    hits_xy = np.where(vertical, cc <= 0.0, disc >= 0.0)
    dz = d[:, 2]
    flat = np.abs(dz) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        z1 = (cyl.z_min - p0[:, 2]) / dz
        z2 = (cyl.z_max - p0[:, 2]) / dz
    in_z = (p0[:, 2] >= cyl.z_min) & (p0[:, 2] <= cyl.z_max)
    tz_in = np.where(flat, np.where(in_z, -np.inf, np.inf), np.minimum(z1, z2))
    tz_out = np.where(flat, np.where(in_z, np.inf, -np.inf), np.maximum(z1, z2))
    lo = np.maximum.reduce([t_in, tz_in, np.zeros_like(t_in)])
    hi = np.minimum.reduce([t_out, tz_out, np.ones_like(t_out)])
    return hits_xy & (lo <= hi)


@dataclass(frozen=True)
class SolidSet:
    """Solids ready for :func:`segments_blocked`: largest footprint first, with their bounds
    ``(x_min, y_min, x_max, y_max, z_min, z_max)`` (m) as rows of ``bounds``. Build it once
    with :meth:`of` when the same solids are tested many times."""

    solids: tuple[Solid, ...]
    bounds: tuple[tuple[float, float, float, float, float, float], ...]

    @staticmethod
    def of(solids: Sequence[Solid]) -> SolidSet:
        rows = [(*s.aabb_xy(), s.z_min, s.z_max) for s in solids]
        order = sorted(
            range(len(rows)),
            key=lambda i: (rows[i][2] - rows[i][0]) * (rows[i][3] - rows[i][1]),
            reverse=True,
        )
        return SolidSet(tuple(solids[i] for i in order), tuple(rows[i] for i in order))


def segments_blocked(
    p0: np.ndarray, p1: np.ndarray, solids: Sequence[Solid] | SolidSet
) -> np.ndarray:
    """(M,) bool: True where the segment ``p0[i] -> p1[i]`` ((M, 3) each, world, m) meets a solid.

    Each solid is tested only on the segments still unblocked whose bounding box overlaps its
    own (footprint and z range); the solids with the largest footprints go first, so in a
    world of many walls most segments are settled early and drop out (the answer does not
    depend on the order).
    """
    p0 = np.asarray(p0, dtype=float).reshape(-1, 3)
    p1 = np.asarray(p1, dtype=float).reshape(-1, 3)
    blocked = np.zeros(len(p0), dtype=bool)
    active = np.arange(len(p0))
    lo = np.minimum(p0, p1).T.copy()  # (3, M): contiguous rows for the bounding-box tests
    hi = np.maximum(p0, p1).T.copy()
    group = solids if isinstance(solids, SolidSet) else SolidSet.of(list(solids))
    for solid, (x0, y0, x1, y1, z0, z1) in zip(group.solids, group.bounds, strict=True):
        if active.size == 0:
            break
        near = (
            (lo[0] <= x1)
            & (hi[0] >= x0)
            & (lo[1] <= y1)
            & (hi[1] >= y0)
            & (lo[2] <= z1)
            & (hi[2] >= z0)
        )
        local = np.flatnonzero(near)
        if local.size == 0:
            continue
        idx = active[local]
        a, d = p0[idx], p1[idx] - p0[idx]
        if isinstance(solid, Cylinder):
            hit = _blocked_by_cylinder(a, d, solid)
        else:
            hit = _blocked_by_box(a, d, solid)
        if hit.any():
            blocked[idx[hit]] = True
            keep = np.ones(active.size, dtype=bool)
            keep[local[hit]] = False
            active, lo, hi = active[keep], lo[:, keep], hi[:, keep]
    return blocked


def los_matrix(
    spec: WorldSpec,
    anchors_xyz: np.ndarray,
    sample_xy: np.ndarray,
    tag_z: float = TAG_HEIGHT_M,
    max_range_m: float = MAX_RANGE_M,
    solids: SolidSet | None = None,
) -> np.ndarray:
    """(N, K) bool: anchor k (``anchors_xyz`` (K, 3), world, m) is in line of sight and within
    ``max_range_m`` (3D, m) of a tag at ``(sample_xy[n], tag_z)`` (``sample_xy`` (N, 2), m).
    ``solids``: the spec's solids prepared once (:meth:`SolidSet.of`), for repeated calls."""
    anchors = np.asarray(anchors_xyz, dtype=float).reshape(-1, 3)
    xy = np.asarray(sample_xy, dtype=float).reshape(-1, 2)
    n, k = len(xy), len(anchors)
    out = np.zeros((n, k), dtype=bool)
    if n == 0 or k == 0:
        return out
    solids = SolidSet.of(spec.solids()) if solids is None else solids
    tags = np.column_stack((xy, np.full(n, float(tag_z))))
    rows = max(1, _CHUNK_PAIRS // k)
    for r0 in range(0, n, rows):
        t = tags[r0 : r0 + rows]
        p0 = np.repeat(t, k, axis=0)
        p1 = np.tile(anchors, (len(t), 1))
        seen = np.linalg.norm(p1 - p0, axis=1) <= max_range_m
        near = np.flatnonzero(seen)  # only pairs in range need the line-of-sight test
        seen[near] = ~segments_blocked(p0[near], p1[near], solids)
        out[r0 : r0 + rows] = seen.reshape(len(t), k)
    return out


def los_counts(
    spec: WorldSpec,
    anchors_xyz: np.ndarray,
    sample_xy: np.ndarray,
    tag_z: float = TAG_HEIGHT_M,
    max_range_m: float = MAX_RANGE_M,
) -> np.ndarray:
    """(N,) int: how many anchors (``(K, 3)``, world, m) each tag position ``(sample_xy[n],
    tag_z)`` (``(N, 2)``, m) sees in line of sight and within ``max_range_m`` (m)."""
    return los_matrix(spec, anchors_xyz, sample_xy, tag_z, max_range_m).sum(axis=1)


def hdop(
    anchors_xyz: np.ndarray,
    sample_xy: np.ndarray,
    los: np.ndarray,
    tag_z: float = TAG_HEIGHT_M,
) -> np.ndarray:
    """(N,) horizontal dilution of precision of each sample from its LOS anchors.

    The tag height is known (the estimator solves for x, y at a measured altitude), so the
    geometry matrix row of anchor k is the horizontal part of the unit vector anchor -> tag;
    ``HDOP = sqrt(trace((H^T H)^-1))`` (dimensionless: metres of horizontal error per metre
    of range noise). ``inf`` with fewer than 2 LOS anchors or a singular geometry. ``los`` is
    the (N, K) mask of :func:`los_matrix`.
    """
    anchors = np.asarray(anchors_xyz, dtype=float).reshape(-1, 3)
    xy = np.asarray(sample_xy, dtype=float).reshape(-1, 2)
    delta = np.empty((len(xy), len(anchors), 3))
    delta[..., :2] = xy[:, None, :] - anchors[None, :, :2]
    delta[..., 2] = tag_z - anchors[None, :, 2]
    dist = np.linalg.norm(delta, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(dist[..., None] > 0.0, delta[..., :2] / dist[..., None], 0.0)
    h = h * np.asarray(los, dtype=float)[..., None]
    g = np.einsum("nki,nkj->nij", h, h)
    det = g[:, 0, 0] * g[:, 1, 1] - g[:, 0, 1] ** 2
    trace = g[:, 0, 0] + g[:, 1, 1]
    ok = det > 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(ok, np.sqrt(trace / np.where(ok, det, 1.0)), np.inf)
    return out


# --------------------------------------------------------------------------- sites and samples


@dataclass(frozen=True)
class FreeSpace:
    """Cells of the LIDAR plane (``LIDAR_PLANE_Z_M``) reachable from start 0 (4-connected).

    ``reachable[row, col]``: rows along world +y, columns along +x, cell ``(0, 0)``'s lower-left
    corner at ``origin_xy_m`` (m), ``resolution_m`` squares; the same grid and occupancy rule
    (a cell is occupied when its centre lies in a solid cutting the plane) as
    :func:`slam_uav.world.truth_map.truth_raster` (written when this module sat below ``eval``
    in the layering; both now live in ``world``).
    """

    reachable: np.ndarray
    origin_xy_m: tuple[float, float]
    resolution_m: float

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool: world points ``xy`` ((N, 2), m) lie in reachable free cells."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        col = np.floor((xy[:, 0] - self.origin_xy_m[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((xy[:, 1] - self.origin_xy_m[1]) / self.resolution_m).astype(np.int64)
        rows, cols = self.reachable.shape
        ok = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
        out = np.zeros(len(xy), dtype=bool)
        out[ok] = self.reachable[row[ok], col[ok]]
        return out


def free_space(spec: WorldSpec, resolution_m: float = 0.05, margin_m: float = 1.0) -> FreeSpace:
    """The :class:`FreeSpace` of ``spec`` at ``resolution_m`` (m per cell)."""
    res = float(resolution_m)
    occupied, (ox, oy) = rasterize_solids(spec, LIDAR_PLANE_Z_M, res, margin_m)
    labels, _ = ndimage.label(~occupied)
    sx, sy = spec.starts[0].xy
    label = labels[int((sy - oy) // res), int((sx - ox) // res)]
    reachable = (labels == label) if label else np.zeros_like(occupied)
    return FreeSpace(reachable=reachable, origin_xy_m=(ox, oy), resolution_m=res)


def free_samples(
    spec: WorldSpec, spacing_m: float = 0.5, free: FreeSpace | None = None
) -> np.ndarray:
    """(N, 2) world xy (m) of a ``spacing_m`` grid (points at odd multiples of half the spacing)
    that lie in the free space reachable from start 0 at the LIDAR plane (``free``, default
    :func:`free_space`)."""
    free = free_space(spec) if free is None else free
    x0, y0, x1, y1 = spec.bounds_xy()
    xs = (np.arange(math.floor(x0 / spacing_m), math.ceil(x1 / spacing_m)) + 0.5) * spacing_m
    ys = (np.arange(math.floor(y0 / spacing_m), math.ceil(y1 / spacing_m)) + 0.5) * spacing_m
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack((gx.ravel(), gy.ravel()))
    return pts[free.contains(pts)]


def _wall_gap(spec: WorldSpec, xy: np.ndarray) -> np.ndarray:
    """(N,) distance (m) from points (world xy) to the nearest wall piece footprint."""
    return np.min([w.distance_xy(xy[:, 0], xy[:, 1]) for w in spec.wall_boxes()], axis=0)


def _round_site(xy: np.ndarray, spec: WorldSpec) -> np.ndarray:
    """Sites rounded to the millimetre where that keeps them exactly on their offset."""
    rounded = np.round(xy, 3)
    exact = np.abs(_wall_gap(spec, rounded) - ANCHOR_WALL_OFFSET_M) <= 1e-9
    return np.where(exact[:, None], rounded, xy)


def candidate_sites(
    spec: WorldSpec,
    spacing_m: float = 1.0,
    heights_m: Sequence[float] = SITE_HEIGHTS_M,
    free: FreeSpace | None = None,
) -> np.ndarray:
    """(C, 3) candidate anchor positions (world, m) on the long faces of every wall piece.

    Along both faces of each piece (door jambs, the short end faces, carry none), sites are
    spread at most ``spacing_m`` apart (snapped to the centimetre along the face),
    ``SITE_END_MARGIN_M`` in from the face's ends, and pushed ``ANCHOR_WALL_OFFSET_M`` off the
    face into the room (exactly: axis-aligned sites end up on the millimetre grid), one per
    height in ``heights_m``. A site is kept only when its nearest wall is its own at exactly
    that offset (not in a corner), it lies in free space reachable from start 0 at the LIDAR
    plane, and no obstacle stands within ``SITE_OBSTACLE_CLEARANCE_M``. Order: wall piece,
    face, along the face, height (deterministic).
    """
    free = free_space(spec) if free is None else free
    pts: list[np.ndarray] = []
    for box in spec.wall_boxes():
        hx, hy = box.half_extents[0], box.half_extents[1]
        usable = 2.0 * (hx - SITE_END_MARGIN_M)
        if usable < 0.0:
            continue
        n = int(math.floor(usable / spacing_m + 1e-9)) + 1
        s = np.linspace(-0.5 * usable, 0.5 * usable, n) if n > 1 else np.zeros(1)
        c, si = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
        u = np.array([c, si])
        normal = np.array([-si, c])
        for side in (1.0, -1.0):
            off = side * (hy + ANCHOR_WALL_OFFSET_M)
            centre = np.asarray(box.center[:2])
            # on the centimetre grid along the face, then exactly back onto the offset line
            q = np.round(centre + s[:, None] * u + off * normal, 2)
            pts.append(q - (((q - centre) @ normal) - off)[:, None] * normal)
    xy = np.vstack(pts) if pts else np.zeros((0, 2))
    xy = _round_site(xy, spec)
    ok = np.abs(_wall_gap(spec, xy) - ANCHOR_WALL_OFFSET_M) <= 1e-6
    ok &= free.contains(xy)
    for obstacle in spec.obstacle_solids():
        ok &= obstacle.distance_xy(xy[:, 0], xy[:, 1]) >= SITE_OBSTACLE_CLEARANCE_M
    xy = xy[ok]
    h = np.asarray(heights_m, dtype=float)
    return np.column_stack((np.repeat(xy, len(h), axis=0), np.tile(h, len(xy))))


# --------------------------------------------------------------------------- placement


@dataclass(frozen=True)
class Coverage:
    """LOS coverage of an anchor layout over a sample grid (tag at ``tag_z``)."""

    samples: int
    anchors: int
    frac_ge3: float
    frac_ge4: float
    hdop_median: float
    hdop_p95: float
    """HDOP statistics over the samples with at least 3 LOS anchors."""


def coverage(
    spec: WorldSpec,
    anchors_xyz: np.ndarray,
    sample_xy: np.ndarray | None = None,
    tag_z: float = TAG_HEIGHT_M,
) -> Coverage:
    """Fractions of samples (default :func:`free_samples`) seeing >= 3 and >= 4 LOS anchors,
    and the median / 95th percentile HDOP of the samples seeing >= 3."""
    xy = free_samples(spec) if sample_xy is None else np.asarray(sample_xy, dtype=float)
    anchors = np.asarray(anchors_xyz, dtype=float).reshape(-1, 3)
    los = los_matrix(spec, anchors, xy, tag_z)
    counts = los.sum(axis=1)
    d = hdop(anchors, xy, los, tag_z)[counts >= 3]
    med, p95 = (np.median(d), np.percentile(d, 95)) if d.size else (np.inf, np.inf)
    return Coverage(
        samples=len(xy),
        anchors=len(anchors),
        frac_ge3=float(np.mean(counts >= 3)) if len(xy) else 0.0,
        frac_ge4=float(np.mean(counts >= 4)) if len(xy) else 0.0,
        hdop_median=float(med),
        hdop_p95=float(p95),
    )


def _unique_height(z: float, used: set[float]) -> float:
    """``z`` (m) moved by the fewest centimetres, within the mounting range, to an unused value."""
    lo, hi = ANCHOR_HEIGHT_RANGE_M
    for step in range(int(round((hi - lo) * 100)) + 1):
        for cand in (z - 0.01 * step, z + 0.01 * step):
            cand = round(cand, 2)
            if lo - 1e-9 <= cand <= hi + 1e-9 and cand not in used:
                return cand
    raise ValueError("no unused anchor height left")


def place_anchors(
    spec: WorldSpec,
    min_los: int = 4,
    target_fraction: float = 0.95,
    existing: Sequence[Sequence[float]] = (),
    max_anchors: int = 40,
    *,
    spacing_m: float = 1.0,
    sample_spacing_m: float = 0.5,
    min_separation_m: float = 2.0,
    tag_z: float = TAG_HEIGHT_M,
    max_sites: int | None = None,
) -> list[tuple[float, float, float]]:
    """Greedy, deterministic anchor layout: ``existing`` (kept first, in order) plus added sites.

    Samples are :func:`free_samples` at ``sample_spacing_m``; candidates are
    :func:`candidate_sites` at ``spacing_m``. Each round adds the candidate with the largest
    gain of ``sum_n min(count_n, min_los)`` (``count_n``: LOS anchors of sample n), i.e. the
    most samples still below ``min_los`` that gain an anchor; this submodular surrogate of
    "samples reaching ``min_los``" makes progress where no single anchor completes a sample
    and spreads anchors over every room rather than finishing one room at a time. Ties (mostly
    the heights of one wall site) are broken by the most samples brought up to ``min_los``,
    then by height diversity (the mean height gap, in 5 cm steps, to the anchors the served
    samples already see), then by the largest 3D distance to the anchors already placed, then
    by candidate order (deterministic).
    Candidates closer than ``min_separation_m`` (horizontal, m) to a placed anchor are skipped.
    Every placed anchor gets a height unused so far (moved by whole centimetres within
    ``ANCHOR_HEIGHT_RANGE_M``) so the vertical stays observable; its LOS is recomputed at that
    height. Stops once ``target_fraction`` of the samples see ``min_los`` anchors, at
    ``max_anchors`` anchors in all, or when no candidate helps. ``max_sites`` (None: all)
    keeps every k-th candidate wall site (all its heights) so at most that many candidates
    remain, bounding the cost in large worlds. Returns (x, y, z) in metres.
    """
    free = free_space(spec)
    samples = free_samples(spec, sample_spacing_m, free)
    sites = _every_kth_site(candidate_sites(spec, spacing_m, free=free), max_sites)
    placed = [tuple(float(v) for v in a) for a in existing]
    used = {round(a[2], 2) for a in placed}
    group = SolidSet.of(spec.solids())
    placed_los = los_matrix(spec, np.array(placed).reshape(-1, 3), samples, tag_z, solids=group)
    counts = placed_los.sum(axis=1)
    los = los_matrix(spec, sites, samples, tag_z, solids=group)
    los_i = los.astype(np.int32)
    alive = np.ones(len(sites), dtype=bool)
    while len(placed) < max_anchors and np.mean(counts >= min_los) < target_fraction:
        p = np.array(placed).reshape(-1, 3)
        if placed:
            alive &= _horizontal_gap(sites, p) >= min_separation_m
        pick = _best_site(sites, los, los_i, alive, counts, min_los, placed_los, p)
        if pick is None:
            break
        x, y, z = (float(v) for v in sites[pick])
        z = _unique_height(z, used)
        used.add(z)
        placed.append((x, y, z))
        alive[pick] = False
        new = los_matrix(spec, np.array([[x, y, z]]), samples, tag_z, solids=group)
        placed_los = np.hstack((placed_los, new))
        counts = counts + new[:, 0]
    return placed


def _height_diversity(
    cand: np.ndarray, gains: np.ndarray, placed_los: np.ndarray, placed: np.ndarray
) -> np.ndarray:
    """(T,) mean, over the samples each candidate serves (``gains`` (N, T)), of the height gap
    (m) between the candidate (``cand`` (T, 3)) and the closest-in-height placed anchor
    (``placed`` (P, 3)) that the sample already sees (``placed_los`` (N, P)); a sample that sees
    none counts the full mounting range."""
    lo, hi = ANCHOR_HEIGHT_RANGE_M
    dz = np.abs(cand[:, None, 2] - placed[None, :, 2])  # (T, P)
    out = np.zeros(len(cand))
    for t in range(len(cand)):
        rows = placed_los[gains[:, t]]
        if rows.size == 0:
            continue
        gap = np.where(rows, dz[t][None, :], np.inf).min(axis=1)
        out[t] = np.where(np.isfinite(gap), gap, hi - lo).mean()
    return out


def _every_kth_site(sites: np.ndarray, max_sites: int | None) -> np.ndarray:
    """Every k-th wall site of ``sites`` (all its heights) so at most ``max_sites`` remain."""
    if max_sites is None or len(sites) <= max_sites:
        return sites
    per_site = len(SITE_HEIGHTS_M)
    stride = math.ceil(len(sites) / max_sites)
    wall_site = np.arange(len(sites)) // per_site
    return sites[wall_site % stride == 0]


def _horizontal_gap(sites: np.ndarray, placed: np.ndarray) -> np.ndarray:
    """Horizontal distance (m) of each site to the nearest placed anchor."""
    return np.hypot(*(sites[:, None, :2] - placed[None, :, :2]).transpose(2, 0, 1)).min(1)


def _best_site(
    sites: np.ndarray,
    los: np.ndarray,
    los_i: np.ndarray,
    alive: np.ndarray,
    counts: np.ndarray,
    min_los: int,
    placed_los: np.ndarray,
    placed: np.ndarray,
) -> int | None:
    """Index of the next site by :func:`place_anchors`' rule (gain, then samples completed,
    height diversity, distance to the placed anchors ``placed`` (K, 3), order); None when no
    live candidate helps."""
    if not alive.any():
        return None
    n = len(counts)
    needy = counts < min_los
    progress = needy.astype(np.int32) @ los_i
    completes = (counts == min_los - 1).astype(np.int32) @ los_i
    score = np.where(alive, progress.astype(float) * (n + 1) + completes, -1.0)
    if score.max() <= 0:
        return None
    best = np.flatnonzero(score == score.max())
    if len(best) > 1 and len(placed):
        div = _height_diversity(sites[best], los[:, best] & needy[:, None], placed_los, placed)
        best = best[np.round(div / 0.05) == np.round(div.max() / 0.05)]
    if len(best) > 1 and len(placed):
        spread = np.linalg.norm(sites[best, None, :] - placed[None, :, :], axis=2).min(axis=1)
        best = best[[int(np.argmax(spread))]]
    return int(best[0])
