"""Single-epoch trilateration of a tag at a known height from ranges to 3D anchors.

The paper's localisation baseline (one epoch, no motion model) and the estimator's first-pose
initialiser. Geometry is exact 3D: with anchors ``a_k = (ax, ay, az)`` (world frame, m) and the
tag at ``(x, y, z_tag)``, the model is ``r_k = || (x, y, z_tag) - a_k ||``; only ``x, y`` are
unknown. A 3D range is never used as a planar one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Trilateration", "trilaterate"]


class Trilateration(NamedTuple):
    """Result of :func:`trilaterate` (unpacks as ``xy, covariance, rms_residual``)."""

    xy: np.ndarray  # (2,) world frame, m
    covariance: np.ndarray  # (2, 2) m^2, from the range sigma and the geometry (GDOP)
    rms_residual: float  # m, RMS of measured minus predicted ranges at the solution


def trilaterate(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    tag_height_m: float,
    initial_xy: np.ndarray | None = None,
    range_sigma_m: float = 0.1,
    loss_scale_m: float | None = None,
) -> Trilateration:
    """Least-squares position ``(x, y)`` of a tag at height ``tag_height_m`` (m).

    ``anchor_positions`` is ``(K, 3)`` (world frame, m) and ``ranges`` ``(K,)`` (m), K >= 3.
    The cost is robust (``soft_l1`` with scale ``loss_scale_m``, default ``3 * range_sigma_m``)
    so one NLOS range does not drag the solution. Without ``initial_xy`` several starts are
    tried: the linearised closed form, the anchor centroid and, for each, its mirror image
    across the anchors' principal axis (the second minimum of a near-collinear layout); the
    lowest robust cost wins, and the search stops early once a start explains the ranges
    (median absolute residual below two sigmas). The covariance is
    ``range_sigma_m**2 * (J^T J)^-1`` at the
    solution (``J`` the range Jacobian), i.e. ``sigma^2`` times the squared GDOP matrix.

    Raises ``ValueError`` for fewer than 3 anchors, mismatched shapes or non-finite input.
    """
    anchors, r = _check(anchor_positions, ranges, tag_height_m)
    dz2 = (tag_height_m - anchors[:, 2]) ** 2
    scale = 3.0 * range_sigma_m if loss_scale_m is None else float(loss_scale_m)

    def residual(xy: np.ndarray) -> np.ndarray:
        return _predict(xy, anchors, dz2) - r

    def jacobian(xy: np.ndarray) -> np.ndarray:
        return _jacobian(xy, anchors, dz2)

    starts = (
        [np.asarray(initial_xy, dtype=float).reshape(2)]
        if initial_xy is not None
        else (_initial_guesses(anchors, r, dz2))
    )
    best_xy, best_cost = None, np.inf
    for x0 in starts:
        xy_try, cost = _robust_gauss_newton(np.asarray(x0, dtype=float), residual, jacobian, scale)
        if cost < best_cost:
            best_xy, best_cost = xy_try, cost
        if np.median(np.abs(residual(best_xy))) < 2.0 * range_sigma_m:
            break  # a start that explains the ranges: the other starts guard bad layouts
    xy = best_xy
    jac = jacobian(xy)
    cov = range_sigma_m**2 * np.linalg.pinv(jac.T @ jac)
    rms = float(np.sqrt(np.mean(residual(xy) ** 2)))
    return Trilateration(xy=xy, covariance=cov, rms_residual=rms)


def _robust_gauss_newton(
    x0: np.ndarray, residual, jacobian, scale: float, iterations: int = 20
) -> tuple[np.ndarray, float]:
    """Iteratively reweighted Gauss-Newton with the soft-L1 loss ``2 (sqrt(1 + z) - 1)``,
    ``z = (res / scale)^2``; returns the solution and its robust cost.

    A 2-unknown problem solved this way costs tens of microseconds, where
    ``scipy.optimize.least_squares`` spends milliseconds in set-up (it runs at every epoch).
    """
    x = x0.copy()
    for _ in range(iterations):
        res = residual(x)
        jac = jacobian(x)
        w = 1.0 / np.sqrt(1.0 + (res / scale) ** 2)
        a = jac.T @ (w[:, None] * jac) + 1e-9 * np.eye(2)
        step = np.linalg.solve(a, jac.T @ (w * res))
        x = x - step
        if float(step @ step) < 1e-12:
            break
    z = (residual(x) / scale) ** 2
    return x, float(scale**2 * np.sum(np.sqrt(1.0 + z) - 1.0))


def _check(
    anchor_positions: np.ndarray, ranges: np.ndarray, tag_height_m: float
) -> tuple[np.ndarray, np.ndarray]:
    anchors = np.asarray(anchor_positions, dtype=float)
    r = np.asarray(ranges, dtype=float).reshape(-1)
    if anchors.ndim != 2 or anchors.shape[1] != 3 or anchors.shape[0] != r.size:
        raise ValueError(f"need anchors (K, 3) and ranges (K,), got {anchors.shape} and {r.shape}")
    if r.size < 3:
        raise ValueError(f"trilateration needs at least 3 anchors, got {r.size}")
    if not (np.all(np.isfinite(anchors)) and np.all(np.isfinite(r)) and np.isfinite(tag_height_m)):
        raise ValueError("anchors, ranges and tag height must be finite")
    return anchors, r


def _predict(xy: np.ndarray, anchors: np.ndarray, dz2: np.ndarray) -> np.ndarray:
    d = xy[None, :] - anchors[:, :2]
    return np.sqrt(np.sum(d * d, axis=1) + dz2)


def _jacobian(xy: np.ndarray, anchors: np.ndarray, dz2: np.ndarray) -> np.ndarray:
    d = xy[None, :] - anchors[:, :2]
    dist = np.sqrt(np.sum(d * d, axis=1) + dz2)
    return d / np.maximum(dist, 1e-12)[:, None]


def _initial_guesses(anchors: np.ndarray, r: np.ndarray, dz2: np.ndarray) -> list[np.ndarray]:
    """Closed-form linearised solution, the centroid, and their mirror images."""
    centroid = anchors[:, :2].mean(axis=0)
    guesses = [centroid]
    closed = _linearised(anchors, r, dz2)
    if closed is not None:
        guesses.insert(0, closed)
    # mirror across the anchors' principal axis (through the centroid)
    centred = anchors[:, :2] - centroid
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    normal = np.array([-axis[1], axis[0]])
    spread = float(np.sqrt(np.mean(r**2)))
    mirrored = [g - 2.0 * np.dot(g - centroid, normal) * normal for g in guesses]
    # off-axis starts on both sides, for layouts where the centroid sits on the axis
    sides = [centroid + s * spread * normal for s in (-1.0, 1.0)]
    return guesses + mirrored + sides


def _linearised(anchors: np.ndarray, r: np.ndarray, dz2: np.ndarray) -> np.ndarray | None:
    """Subtract the mean range equation: a linear system in ``(x, y)``; None if degenerate.

    ``|p|^2 - 2 a_k.p + |a_k|^2 + dz_k^2 = r_k^2`` for each anchor; the mean over ``k``
    removes ``|p|^2``.
    """
    a = anchors[:, :2]
    rhs = r**2 - dz2 - np.sum(a * a, axis=1)
    lhs = -2.0 * (a - a.mean(axis=0))
    rhs = rhs - rhs.mean()
    sol, _, rank, _ = np.linalg.lstsq(lhs, rhs, rcond=None)
    return sol if rank == 2 else None
