"""Trajectory error metrics against ground truth (pure numpy; no files, no alignment).

Both metrics compare planar positions (m, world frame). The ground truth is linearly
interpolated at the estimate's times; estimate samples outside the ground truth's time span are
left out (never extrapolated). Nothing is aligned: an estimate in a shifted or rotated frame
scores the full offset, which is the point for an estimator that must find the world frame
itself (anchors).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ate_rmse", "interpolate_xy", "position_errors", "rpe"]


def interpolate_xy(t_gt: np.ndarray, xy_gt: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Ground-truth positions ``(len(t), 2)`` at times ``t`` (s), linear interpolation.

    ``t_gt`` must be non-decreasing; ``t`` must lie within its span.
    """
    t_gt = np.asarray(t_gt, dtype=float)
    xy_gt = np.asarray(xy_gt, dtype=float)
    t = np.asarray(t, dtype=float)
    return np.column_stack((np.interp(t, t_gt, xy_gt[:, 0]), np.interp(t, t_gt, xy_gt[:, 1])))


def position_errors(
    t_est: np.ndarray, xy_est: np.ndarray, t_gt: np.ndarray, xy_gt: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Planar position errors (m) of the estimate samples within the ground truth's span.

    Returns ``(errors (M,), mask (N,))``: ``mask`` marks the estimate samples used. Raises
    ``ValueError`` for mismatched shapes or when no sample overlaps the ground truth.
    """
    t_est, xy_est, t_gt, xy_gt = _check(t_est, xy_est, t_gt, xy_gt)
    mask = (t_est >= t_gt[0]) & (t_est <= t_gt[-1])
    if not mask.any():
        raise ValueError("the estimate's times do not overlap the ground truth's")
    diff = xy_est[mask] - interpolate_xy(t_gt, xy_gt, t_est[mask])
    return np.hypot(diff[:, 0], diff[:, 1]), mask


def ate_rmse(t_est: np.ndarray, xy_est: np.ndarray, t_gt: np.ndarray, xy_gt: np.ndarray) -> float:
    """Absolute trajectory error: RMSE (m) of planar position, no alignment.

    ``t_est`` ``(N,)`` s and ``xy_est`` ``(N, 2)`` m (extra columns such as yaw are ignored);
    likewise ``t_gt``, ``xy_gt``. See :func:`position_errors` for the sample selection.
    """
    err, _ = position_errors(t_est, xy_est, t_gt, xy_gt)
    return float(np.sqrt(np.mean(err**2)))


def rpe(
    t_est: np.ndarray,
    xy_est: np.ndarray,
    t_gt: np.ndarray,
    xy_gt: np.ndarray,
    delta: float,
    by: str = "distance",
    yaw_est: np.ndarray | None = None,
    yaw_gt: np.ndarray | None = None,
) -> dict[str, float]:
    """Relative position error over a fixed ``delta`` of travel (m) or time (s).

    For every estimate sample ``i`` the partner ``j`` is the first sample at least ``delta``
    later, measured along the ground-truth path (``by="distance"``) or in time (``by="time"``).
    The error is ``|(p_est_j - p_est_i) - (p_gt_j - p_gt_i)|`` with both displacements in the
    world frame, or, when both headings are given (rad, same convention), each displacement
    rotated into its own frame ``i`` (the usual RPE). Returns ``rmse``, ``mean``, ``median``,
    ``max`` (m) and ``count``; ``count`` is 0 (stats NaN) when no pair spans ``delta``.
    """
    if delta <= 0:
        raise ValueError("delta must be positive")
    if by not in ("distance", "time"):
        raise ValueError("by must be 'distance' or 'time'")
    t_est, xy_est, t_gt, xy_gt = _check(t_est, xy_est, t_gt, xy_gt)
    mask = (t_est >= t_gt[0]) & (t_est <= t_gt[-1])
    t, p_est = t_est[mask], xy_est[mask]
    p_gt = interpolate_xy(t_gt, xy_gt, t)
    if by == "distance":
        step = np.hypot(*np.diff(p_gt, axis=0).T)
        along = np.concatenate(([0.0], np.cumsum(step)))
    else:
        along = t
    j = np.searchsorted(along, along + delta, side="left")
    ok = j < len(along)
    i, j = np.nonzero(ok)[0], j[ok]
    d_est = p_est[j] - p_est[i]
    d_gt = p_gt[j] - p_gt[i]
    if yaw_est is not None and yaw_gt is not None:
        ye = np.asarray(yaw_est, dtype=float)[mask][i]
        yg = np.interp(t[i], t_gt, np.unwrap(np.asarray(yaw_gt, dtype=float)))
        d_est = _rotate(d_est, -ye)
        d_gt = _rotate(d_gt, -yg)
    err = np.hypot(*(d_est - d_gt).T) if len(i) else np.empty(0)
    if err.size == 0:
        nan = float("nan")
        return {"rmse": nan, "mean": nan, "median": nan, "max": nan, "count": 0}
    return {
        "rmse": float(np.sqrt(np.mean(err**2))),
        "mean": float(err.mean()),
        "median": float(np.median(err)),
        "max": float(err.max()),
        "count": int(err.size),
    }


def _rotate(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack((c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]))


def _check(
    t_est: np.ndarray, xy_est: np.ndarray, t_gt: np.ndarray, xy_gt: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    t_est = np.asarray(t_est, dtype=float).reshape(-1)
    t_gt = np.asarray(t_gt, dtype=float).reshape(-1)
    xy_est = np.asarray(xy_est, dtype=float)
    xy_gt = np.asarray(xy_gt, dtype=float)
    if xy_est.ndim != 2 or xy_est.shape[0] != t_est.size or xy_est.shape[1] < 2:
        raise ValueError(f"estimate needs t (N,) and xy (N, 2+), got {t_est.shape}, {xy_est.shape}")
    if xy_gt.ndim != 2 or xy_gt.shape[0] != t_gt.size or xy_gt.shape[1] < 2:
        raise ValueError(
            f"ground truth needs t (G,) and xy (G, 2+), got {t_gt.shape}, {xy_gt.shape}"
        )
    if t_gt.size == 0 or np.any(np.diff(t_gt) < 0):
        raise ValueError("ground-truth times must be non-empty and non-decreasing")
    return t_est, xy_est[:, :2], t_gt, xy_gt[:, :2]
