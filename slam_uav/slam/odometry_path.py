"""A dead-reckoned path integrated from odometry increments (distance along the heading and
heading change per row, as wheel odometry or the Plaza datasets give them).

Frame: the *odometry frame* starts at the path's first sample (origin, heading 0); positions m,
headings rad (counter-clockwise, not wrapped: the cumulative sum of the increments).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OdometryPath", "integrate_odometry"]


@dataclass(frozen=True)
class OdometryPath:
    """Dense dead-reckoned path in the odometry frame (starts at the origin, heading 0).

    ``t`` ``(N + 1,)`` s, ``pose`` ``(N + 1, 3)`` (m, m, rad), ``distance`` ``(N + 1,)`` m
    travelled. Sample 0 is the start (before the first increment).
    """

    t: np.ndarray
    pose: np.ndarray
    distance: np.ndarray

    def xy_at(self, t: np.ndarray) -> np.ndarray:
        """Positions ``(len(t), 2)`` at times ``t`` (s), linear between samples, clamped."""
        return np.column_stack(
            (np.interp(t, self.t, self.pose[:, 0]), np.interp(t, self.t, self.pose[:, 1]))
        )

    def time_at_distance(self, distance_m: float) -> float:
        """Time (s) of the first sample with ``distance_m`` travelled (the last if never)."""
        i = int(np.searchsorted(self.distance, distance_m))
        return float(self.t[min(i, len(self.t) - 1)])


def integrate_odometry(
    t: np.ndarray, delta_m: np.ndarray, delta_heading_rad: np.ndarray, t_start: float
) -> OdometryPath:
    """Integrate increments with the midpoint rule (heading halfway through each increment).

    ``t`` ``(N,)`` s: time of each increment; ``delta_m`` ``(N,)`` m along the heading;
    ``delta_heading_rad`` ``(N,)`` rad turned; ``t_start`` s: time of the start sample (the
    earlier of it and ``t[0]``). The midpoint rule reproduces the Plaza files' own
    dead-reckoned path to 5 cm over 1.35 km; Euler steps (turn after or before moving) differ
    by ~0.5 m. Vectorised (cumulative sums).
    """
    yaw = np.concatenate(([0.0], np.cumsum(delta_heading_rad)))
    mid = yaw[:-1] + 0.5 * np.asarray(delta_heading_rad)
    x = np.concatenate(([0.0], np.cumsum(delta_m * np.cos(mid))))
    y = np.concatenate(([0.0], np.cumsum(delta_m * np.sin(mid))))
    times = np.concatenate(([min(t_start, float(t[0]))], t))
    dist = np.concatenate(([0.0], np.cumsum(np.abs(delta_m))))
    return OdometryPath(t=times, pose=np.column_stack((x, y, yaw)), distance=dist)
