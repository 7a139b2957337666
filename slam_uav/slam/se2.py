"""Planar rigid transforms (SE(2)) as ``(x, y, yaw)`` arrays (numpy only).

A pose ``a = (x, y, yaw)`` (m, m, rad) is the transform from its own frame to the frame it is
expressed in: a point ``p`` given in frame ``a`` is ``R(yaw) p + (x, y)`` in the parent frame.
Every function takes arrays of shape ``(3,)`` or ``(..., 3)`` and broadcasts over the leading
axes; yaw results are wrapped to ``[-pi, pi)``.

Single poses take a fast path (the estimator composes tens of thousands of them per mission)
that performs exactly the same floating-point operations as the broadcasting one, on numpy
scalars instead of 0-d arrays, so both paths give bit-identical results.
"""

from __future__ import annotations

import numpy as np

_TWO_PI = 2.0 * np.pi


def wrap_angle(angle_rad: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to ``[-pi, pi)``, rad (scalar in, scalar out)."""
    if isinstance(angle_rad, float):  # also numpy float64 scalars
        return float(np.mod(angle_rad + np.pi, _TWO_PI) - np.pi)
    wrapped = np.mod(np.asarray(angle_rad) + np.pi, _TWO_PI) - np.pi
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def _pose(a) -> np.ndarray:
    return a if type(a) is np.ndarray and a.dtype == np.float64 else np.asarray(a, dtype=float)


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a ∘ b``: pose ``b`` (given in frame ``a``) expressed in ``a``'s parent frame."""
    a, b = _pose(a), _pose(b)
    if a.shape == (3,) and b.shape == (3,):
        ax, ay, ayaw = a
        bx, by, byaw = b
        c, s = np.cos(ayaw), np.sin(ayaw)
        x = ax + c * bx - s * by
        y = ay + s * bx + c * by
        return np.array((x, y, wrap_angle(ayaw + byaw)))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    return np.stack((x, y, wrap_angle(a[..., 2] + b[..., 2])), axis=-1)


def inverse(a: np.ndarray) -> np.ndarray:
    """``a⁻¹``: the parent frame expressed in frame ``a``."""
    a = _pose(a)
    if a.shape == (3,):
        ax, ay, ayaw = a
        c, s = np.cos(ayaw), np.sin(ayaw)
        return np.array((-c * ax - s * ay, s * ax - c * ay, wrap_angle(-ayaw)))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -c * a[..., 0] - s * a[..., 1]
    y = s * a[..., 0] - c * a[..., 1]
    return np.stack((x, y, wrap_angle(-a[..., 2])), axis=-1)


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a⁻¹ ∘ b``: pose ``b`` expressed in frame ``a`` (both given in the same parent frame).

    This is the relative motion from ``a`` to ``b`` as an odometry factor measures it.
    """
    a, b = _pose(a), _pose(b)
    if a.shape == (3,) and b.shape == (3,):
        ax, ay, ayaw = a
        bx, by, byaw = b
        c, s = np.cos(ayaw), np.sin(ayaw)
        dx, dy = bx - ax, by - ay
        return np.array((c * dx + s * dy, -s * dx + c * dy, wrap_angle(byaw - ayaw)))
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    dx = b[..., 0] - a[..., 0]
    dy = b[..., 1] - a[..., 1]
    return np.stack((c * dx + s * dy, -s * dx + c * dy, wrap_angle(b[..., 2] - a[..., 2])), axis=-1)


def transform_points(a: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """Points ``(N, 2)`` (or ``(N, 3)``, z kept) given in frame ``a`` -> parent frame, m."""
    pts = np.asarray(points_xy, dtype=float)
    c, s = np.cos(a[2]), np.sin(a[2])
    out = pts.copy()
    out[:, 0] = a[0] + c * pts[:, 0] - s * pts[:, 1]
    out[:, 1] = a[1] + s * pts[:, 0] + c * pts[:, 1]
    return out


def from_matrix(transform: np.ndarray) -> np.ndarray:
    """``(x, y, yaw)`` of a homogeneous 3x3 (SE(2)) or 4x4 (SE(3)) transform.

    For a 4x4 the rotation is projected onto yaw (``atan2(R[1,0], R[0,0])``) and z dropped.
    """
    t = np.asarray(transform, dtype=float)
    k = t.shape[-1] - 1
    yaw = np.arctan2(t[..., 1, 0], t[..., 0, 0])
    return np.stack((t[..., 0, k], t[..., 1, k], yaw), axis=-1)


def to_matrix(a: np.ndarray, dim: int = 3) -> np.ndarray:
    """Homogeneous transform of pose ``a`` (3,): 3x3 (``dim=3``) or 4x4 (``dim=4``)."""
    if dim not in (3, 4):
        raise ValueError(f"dim must be 3 or 4, got {dim}")
    x, y, yaw = (float(v) for v in a)
    c, s = np.cos(yaw), np.sin(yaw)
    t = np.eye(dim)
    t[:2, :2] = ((c, -s), (s, c))
    t[0, dim - 1] = x
    t[1, dim - 1] = y
    return t
