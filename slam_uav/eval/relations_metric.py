"""The relations metric of the SLAM benchmark (Kümmerle et al. 2009), as Cartographer computes it.

Cartographer's ``compute_relations_metrics`` (Hess et al. 2016, Table II): for each relation
``(t1, t2, expected)`` (the robot's pose at ``t2`` in its frame at ``t1``), the trajectory is
interpolated at both stamps and

    error = (pose(t1)⁻¹ · pose(t2)) · expected⁻¹

is scored by its translation's length (m) and its rotation's angle (deg); the report is the
mean and the sample standard deviation (``n - 1``) of each over the relations. Relations with
a stamp outside the trajectory's time span cannot be interpolated and are not used (Cartographer
would refuse the whole file; we count them instead).

Poses are planar ``(x, y, yaw)`` (m, m, rad) of the robot's frame in any fixed frame: the metric
is invariant to that frame. Interpolation is linear in position and along the shorter arc in
yaw, as Cartographer's ``transform::Interpolate`` (slerp) is for a planar rotation.
"""

from __future__ import annotations

import math

import numpy as np

MIN_RELATIONS_FOR_STD = 2
"""The sample standard deviation needs at least this many relations (NaN below)."""


def _wrap(angle_rad: np.ndarray) -> np.ndarray:
    return (np.asarray(angle_rad) + np.pi) % (2.0 * np.pi) - np.pi


def interpolate_poses(t_s: np.ndarray, poses: np.ndarray, query_s: np.ndarray) -> np.ndarray:
    """The trajectory ``(t_s (N,), poses (N, 3))`` at ``query_s (K,)``: ``(K, 3)``, NaN rows
    for stamps outside ``[t_s[0], t_s[-1]]``. ``t_s`` must increase (ties keep the later pose)."""
    t = np.asarray(t_s, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    q = np.asarray(query_s, dtype=np.float64).reshape(-1)
    out = np.full((q.size, 3), np.nan)
    if t.size == 0:
        return out
    inside = (q >= t[0]) & (q <= t[-1])
    qi = q[inside]
    hi = np.clip(np.searchsorted(t, qi, side="right"), 1, t.size - 1) if t.size > 1 else None
    if hi is None:
        out[inside] = p[0]
        return out
    lo = hi - 1
    span = t[hi] - t[lo]
    w = np.where(span > 0.0, (qi - t[lo]) / np.where(span > 0.0, span, 1.0), 1.0)
    w = np.clip(w, 0.0, 1.0)[:, None]
    xy = p[lo, :2] + w * (p[hi, :2] - p[lo, :2])
    yaw = p[lo, 2] + w[:, 0] * _wrap(p[hi, 2] - p[lo, 2])
    out[inside] = np.column_stack((xy, _wrap(yaw)))
    return out


def _between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise ``a⁻¹ · b`` of planar poses ``(K, 3)``."""
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    return np.column_stack((c * dx + s * dy, -s * dx + c * dy, _wrap(b[:, 2] - a[:, 2])))


def _compose_inverse(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Row-wise ``actual · expected⁻¹`` of planar poses ``(K, 3)``."""
    yaw = _wrap(actual[:, 2] - expected[:, 2])
    c, s = np.cos(yaw), np.sin(yaw)
    ex, ey = expected[:, 0], expected[:, 1]
    x = actual[:, 0] - (c * ex - s * ey)
    y = actual[:, 1] - (s * ex + c * ey)
    return np.column_stack((x, y, yaw))


def relation_errors(
    t_s: np.ndarray,
    poses: np.ndarray,
    t1_s: np.ndarray,
    t2_s: np.ndarray,
    expected: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per relation: ``(translational error m, rotational error deg, used)``, each ``(K,)``.

    ``expected`` ``(K, 3)`` is each relation's pose at ``t2`` in the frame at ``t1``. Unused
    relations (a stamp outside the trajectory) have NaN errors and ``used`` False.
    """
    p1 = interpolate_poses(t_s, poses, t1_s)
    p2 = interpolate_poses(t_s, poses, t2_s)
    exp = np.asarray(expected, dtype=np.float64).reshape(-1, 3)
    error = _compose_inverse(_between(p1, p2), exp)
    used = np.isfinite(error).all(axis=1)
    trans = np.hypot(error[:, 0], error[:, 1])
    rot = np.degrees(np.abs(error[:, 2]))
    return np.where(used, trans, np.nan), np.where(used, rot, np.nan), used


def _mean_std(values: np.ndarray) -> tuple[float, float]:
    if values.size == 0:
        return math.nan, math.nan
    std = float(np.std(values, ddof=1)) if values.size >= MIN_RELATIONS_FOR_STD else math.nan
    return float(np.mean(values)), std


def relations_metric(
    t_s: np.ndarray,
    poses: np.ndarray,
    t1_s: np.ndarray,
    t2_s: np.ndarray,
    expected: np.ndarray,
) -> dict[str, float | int]:
    """The benchmark's figures of a trajectory against relations (see the module docstring).

    Returns ``trans_error_m_mean``, ``trans_error_m_std``, ``rot_error_deg_mean``,
    ``rot_error_deg_std`` (sample std), the squared-error means Cartographer also prints
    (``trans_error_m2_mean``, ``rot_error_deg2_mean``), ``relations_used`` and
    ``relations_total``.
    """
    trans, rot, used = relation_errors(t_s, poses, t1_s, t2_s, expected)
    t_mean, t_std = _mean_std(trans[used])
    r_mean, r_std = _mean_std(rot[used])
    return {
        "trans_error_m_mean": t_mean,
        "trans_error_m_std": t_std,
        "rot_error_deg_mean": r_mean,
        "rot_error_deg_std": r_std,
        "trans_error_m2_mean": float(np.mean(trans[used] ** 2)) if used.any() else math.nan,
        "rot_error_deg2_mean": float(np.mean(rot[used] ** 2)) if used.any() else math.nan,
        "relations_used": int(used.sum()),
        "relations_total": int(used.size),
    }
