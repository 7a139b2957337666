"""Trajectory bookkeeping for evaluation: sampled true poses and the distance travelled."""

from __future__ import annotations

import numpy as np

from slam_uav.slam.chunked_rows import ChunkedRows


class TrajectoryLog:
    """Append-only log of timestamped 3D poses, in fixed blocks
    (:class:`~slam_uav.slam.chunked_rows.ChunkedRows`: no reallocation, memory that grows with
    the samples). ``t``, ``xyz`` and ``quat_xyzw`` build a new array on each call."""

    def __init__(self) -> None:
        self._rows = ChunkedRows(8)

    def append(self, t: float, xyz: np.ndarray, quat_xyzw: np.ndarray) -> None:
        x, y, z = np.asarray(xyz, dtype=float).reshape(3)
        qx, qy, qz, qw = np.asarray(quat_xyzw, dtype=float).reshape(4)
        self._rows.append((t, x, y, z, qx, qy, qz, qw))

    def __len__(self) -> int:
        return len(self._rows)

    @property
    def t(self) -> np.ndarray:
        return self._rows.columns(0, 1)[:, 0]

    @property
    def xyz(self) -> np.ndarray:
        return self._rows.columns(1, 4)

    @property
    def quat_xyzw(self) -> np.ndarray:
        return self._rows.columns(4, 8)


def path_length_m(xyz: np.ndarray, planar: bool = True) -> float:
    """Length of a sampled path, m; ``planar`` measures the horizontal (x, y) part only."""
    pts = np.asarray(xyz, dtype=float)
    if len(pts) < 2:
        return 0.0
    d = np.diff(pts[:, :2] if planar else pts, axis=0)
    return float(np.sqrt((d * d).sum(axis=1)).sum())


def max_displacement_m(log: TrajectoryLog, t0_s: float, t1_s: float | None) -> float | None:
    """Farthest horizontal distance (m) of the logged positions on ``t0_s <= t <= t1_s`` from
    the position at ``t0_s`` (the first sample at or after it); None without an end or
    without samples in the window."""
    if t1_s is None:
        return None
    t = log.t
    inside = (t >= t0_s) & (t <= t1_s)
    if not inside.any():
        return None
    xy = log.xyz[inside, :2]
    return float(np.hypot(*(xy - xy[0]).T).max())
