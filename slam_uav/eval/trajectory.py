"""Trajectory bookkeeping for evaluation: sampled true poses and the distance travelled."""

from __future__ import annotations

import numpy as np


class TrajectoryLog:
    """Append-only log of timestamped 3D poses (grows in chunks, no per-sample reallocation)."""

    def __init__(self, capacity: int = 4096) -> None:
        self._t = np.empty(capacity)
        self._xyz = np.empty((capacity, 3))
        self._q = np.empty((capacity, 4))
        self._n = 0

    def append(self, t: float, xyz: np.ndarray, quat_xyzw: np.ndarray) -> None:
        if self._n == len(self._t):
            grow = len(self._t)
            self._t = np.concatenate((self._t, np.empty(grow)))
            self._xyz = np.concatenate((self._xyz, np.empty((grow, 3))))
            self._q = np.concatenate((self._q, np.empty((grow, 4))))
        self._t[self._n] = t
        self._xyz[self._n] = xyz
        self._q[self._n] = quat_xyzw
        self._n += 1

    def __len__(self) -> int:
        return self._n

    @property
    def t(self) -> np.ndarray:
        return self._t[: self._n]

    @property
    def xyz(self) -> np.ndarray:
        return self._xyz[: self._n]

    @property
    def quat_xyzw(self) -> np.ndarray:
        return self._q[: self._n]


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
