"""Scripted tour: fly a fixed waypoint polyline with a carrot on the position controller.

The carrot moves along the polyline at ``speed_mps`` but waits whenever the vehicle falls more
than ``lead_m`` behind it, so the controller always gets a near, reachable position setpoint
and the flown path stays on the polyline (which the world's spec keeps clear of obstacles).
The heading follows the direction of travel so the 270-degree LIDAR looks ahead.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.types import PoseEstimate, PositionCommand


class TourFollower:
    """Entry point :meth:`setpoint`; ``done`` once the last waypoint is reached."""

    def __init__(
        self,
        waypoints_xy: np.ndarray,
        altitude_m: float,
        speed_mps: float,
        tolerance_m: float,
        lead_m: float = 0.5,
    ) -> None:
        pts = np.asarray(waypoints_xy, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1:
            raise ValueError("waypoints must be an (N, 2) array with N >= 1")
        self._pts = pts
        seg = np.diff(pts, axis=0)
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self._cum = np.concatenate(([0.0], np.cumsum(self._seg_len)))
        self.length_m = float(self._cum[-1])
        self._alt = altitude_m
        self._speed = speed_mps
        self._tol = tolerance_m
        self._lead = lead_m
        self._s = 0.0
        self._t_last: float | None = None
        self.waypoints_reached = 0
        self.done = False

    def _point_at(self, s: float) -> tuple[np.ndarray, float]:
        """Polyline point at arc length ``s`` and the heading of its segment."""
        if len(self._pts) == 1:
            return self._pts[0], 0.0
        i = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._seg_len) - 1))
        seg_len = self._seg_len[i]
        frac = 0.0 if seg_len == 0 else (s - self._cum[i]) / seg_len
        a, b = self._pts[i], self._pts[i + 1]
        return a + min(max(frac, 0.0), 1.0) * (b - a), math.atan2(b[1] - a[1], b[0] - a[0])

    def setpoint(self, estimate: PoseEstimate) -> PositionCommand:
        """Next position setpoint for the vehicle at ``estimate`` (world frame)."""
        t = estimate.t
        dt = 0.0 if self._t_last is None else max(t - self._t_last, 0.0)
        self._t_last = t
        here = np.array([estimate.pose.x, estimate.pose.y])
        carrot, heading = self._point_at(self._s)
        if np.hypot(*(carrot - here)) < self._lead:
            self._s = min(self._s + self._speed * dt, self.length_m)
            carrot, heading = self._point_at(self._s)
        # a waypoint counts once the carrot, with the vehicle within lead_m of it, passed it
        self.waypoints_reached = int(np.searchsorted(self._cum, self._s + 1e-9, side="right"))
        last = self._pts[-1]
        if self._s >= self.length_m and np.hypot(*(last - here)) < self._tol:
            self.done = True
        return PositionCommand(float(carrot[0]), float(carrot[1]), self._alt, heading)
