"""Point-to-plane ICP of two 3D point clouds that repeats bit for bit (the loop closures').

The same iteration as open3d's ``registration_icp`` with ``TransformationEstimationPointToPlane``
(open3d 0.20, L2 kernel): the source is moved by the guess; then, until ``max_iterations`` or
until the fitness and the inlier RMSE both change by less than their relative criteria, each
source point is paired with its nearest target point within ``max_correspondence_m``, the
linearised point-to-plane system ``sum J J^T x = -sum J r`` (``r = (s - t) . n_t``,
``J = [s x n_t, n_t]``) is solved for a small motion ``x = (rx, ry, rz, tx, ty, tz)``, and the
source is moved by ``Rz(rz) Ry(ry) Rx(rx)``, ``t``.

Why not open3d's own: its result varies in the last bits from call to call on the same input
(also with ``OMP_NUM_THREADS=1``: its correspondences are gathered in an order that varies),
and where the problem is ill-conditioned by millimetres to centimetres (4 of the 361
registrations of a 1560 s office mission, measured). Rounding the result hid the last bits
but not a varying number of iterations or a fitness that straddles a gate: a seed's long
mission must repeat. Here the pairs come from scipy's KD-tree in source order and the sums
are fixed-order einsums, so the same inputs give the same bits. On well-conditioned inputs the
two agree to ~1e-12, below the loop closure's rounding (tests/slam/test_point_to_plane.py).

Frames: both clouds and the transforms in one frame, m; transforms 4 x 4, source -> target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class IcpResult:
    """``transformation`` (4, 4) source -> target; ``fitness`` the share of source points
    paired (0-1); ``inlier_rmse_m`` their RMS distance (0 without pairs, as open3d);
    ``iterations`` the linear solves made."""

    transformation: np.ndarray
    fitness: float
    inlier_rmse_m: float
    iterations: int


def icp_point_to_plane(
    source_xyz: np.ndarray,
    target_xyz: np.ndarray,
    target_normals: np.ndarray,
    max_correspondence_m: float,
    init: np.ndarray,
    relative_fitness: float = 1e-6,
    relative_rmse: float = 1e-6,
    max_iterations: int = 30,
) -> IcpResult:
    """Align ``source_xyz`` (N, 3) to ``target_xyz`` (M, 3) with unit ``target_normals``
    (M, 3), starting from ``init`` (4, 4); the stopping rule and pairing are open3d's."""
    target = np.ascontiguousarray(target_xyz, dtype=np.float64)
    normals = np.ascontiguousarray(target_normals, dtype=np.float64)
    tree = cKDTree(target)
    transformation = np.asarray(init, dtype=np.float64).copy()
    source = _transformed(np.asarray(source_xyz, dtype=np.float64), transformation)
    pairs, fitness, rmse = _pairs(tree, source, max_correspondence_m)
    iterations = 0
    for _ in range(max_iterations):
        update = _point_to_plane_step(source[pairs[0]], target[pairs[1]], normals[pairs[1]])
        transformation = update @ transformation
        source = _transformed(source, update)
        iterations += 1
        last_fitness, last_rmse = fitness, rmse
        pairs, fitness, rmse = _pairs(tree, source, max_correspondence_m)
        if abs(last_fitness - fitness) < relative_fitness and abs(last_rmse - rmse) < relative_rmse:
            break
    return IcpResult(transformation, fitness, rmse, iterations)


def _transformed(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    return points @ transform[:3, :3].T + transform[:3, 3]


def _pairs(tree: cKDTree, source: np.ndarray, max_distance_m: float):
    """(source indices, target indices) of every source point's nearest target point within
    ``max_distance_m``, in source order; the fitness and inlier RMSE of those pairs."""
    dist, idx = tree.query(source, k=1, distance_upper_bound=max_distance_m)
    found = np.flatnonzero(np.isfinite(dist))
    if len(found) == 0:
        return (found, found), 0.0, 0.0
    d = dist[found]
    rmse = float(np.sqrt(np.einsum("i,i->", d, d) / len(found)))
    return (found, idx[found]), len(found) / len(source), rmse


def _point_to_plane_step(src: np.ndarray, tgt: np.ndarray, nrm: np.ndarray) -> np.ndarray:
    """The 4 x 4 motion of one Gauss-Newton step for the pairs ``src`` -> ``tgt`` (normals
    ``nrm``).

    A motion no pair constrains (a zero row of ``J^T J``: ``tz`` for the loop closures'
    horizontal normals) stays 0, as in Eigen's LDLT that open3d solves with; the identity when
    the rest is singular too."""
    if len(src) == 0:
        return np.eye(4)
    residual = np.einsum("ij,ij->i", src - tgt, nrm)
    jacobian = np.hstack((np.cross(src, nrm), nrm))
    jtj = np.einsum("ki,kj->ij", jacobian, jacobian)
    jtr = np.einsum("ki,k->i", jacobian, residual)
    free = np.flatnonzero(np.diag(jtj) > 0.0)
    x = np.zeros(6)
    try:
        x[free] = np.linalg.solve(jtj[np.ix_(free, free)], -jtr[free])
    except np.linalg.LinAlgError:
        return np.eye(4)
    if not np.all(np.isfinite(x)):
        return np.eye(4)
    return _motion(x)


def _motion(x: np.ndarray) -> np.ndarray:
    """``(rx, ry, rz, tx, ty, tz)`` as a 4 x 4 transform, rotation ``Rz Ry Rx``."""
    cx, sx = np.cos(x[0]), np.sin(x[0])
    cy, sy = np.cos(x[1]), np.sin(x[1])
    cz, sz = np.cos(x[2]), np.sin(x[2])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    out = np.eye(4)
    out[:3, :3] = rz @ ry @ rx
    out[:3, 3] = x[3:]
    return out
