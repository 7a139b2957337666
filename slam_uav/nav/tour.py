"""Scripted tour: fly a fixed waypoint polyline with a carrot on the position controller.

The carrot moves along the polyline at ``speed_mps`` but waits whenever the vehicle falls more
than ``lead_m`` behind it, so the controller always gets a near, reachable position setpoint
and the flown path stays on the polyline (which the world's spec keeps clear of obstacles).
The heading follows the direction of travel so the 270-degree LIDAR looks ahead.

The tour is a :class:`~slam_uav.nav.base.Planner` like the exploration algorithms, but a
scripted evaluation path (the SLAM benchmark's), not one of them: the mission builds it from
the world's tour (not through the registry) and flies it on a vehicle whose localisation is
the truth, without the safety layer (the world's spec keeps the tour clear of obstacles).
Its commands are position setpoints; it reads only ``t`` and ``pose`` of its input.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.nav.base import NavInput, NavVisuals
from slam_uav.types import PositionCommand


class TourPlanner:
    """Entry point :meth:`step`; ``done`` (reason ``tour_complete``) once the last waypoint is
    reached; ``stops`` counts the waypoints reached."""

    name = "tour"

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
        self.stops = 0
        self.done = False
        self.done_reason: str | None = None

    def _point_at(self, s: float) -> tuple[np.ndarray, float]:
        """Polyline point at arc length ``s`` and the heading of its segment."""
        if len(self._pts) == 1:
            return self._pts[0], 0.0
        i = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._seg_len) - 1))
        seg_len = self._seg_len[i]
        frac = 0.0 if seg_len == 0 else (s - self._cum[i]) / seg_len
        a, b = self._pts[i], self._pts[i + 1]
        return a + min(max(frac, 0.0), 1.0) * (b - a), math.atan2(b[1] - a[1], b[0] - a[0])

    def step(self, inp: NavInput) -> PositionCommand:
        """Next position setpoint for the vehicle at ``inp.pose`` (world frame)."""
        t = inp.t
        dt = 0.0 if self._t_last is None else max(t - self._t_last, 0.0)
        self._t_last = t
        here = np.array([inp.pose.x, inp.pose.y])
        carrot, heading = self._point_at(self._s)
        if np.hypot(*(carrot - here)) < self._lead:
            self._s = min(self._s + self._speed * dt, self.length_m)
            carrot, heading = self._point_at(self._s)
        # a waypoint counts once the carrot, with the vehicle within lead_m of it, passed it
        self.stops = int(np.searchsorted(self._cum, self._s + 1e-9, side="right"))
        last = self._pts[-1]
        if self._s >= self.length_m and np.hypot(*(last - here)) < self._tol:
            self.done, self.done_reason = True, "tour_complete"
        return PositionCommand(float(carrot[0]), float(carrot[1]), self._alt, heading)

    def reframe(self, old_in_new: np.ndarray) -> None:
        """Never called: the tour flies in the world frame on the true pose."""

    def visuals(self) -> NavVisuals:
        return NavVisuals(path_xy=self._pts.copy(), goal_xy=self._pts[-1].copy())

    def stats(self) -> dict[str, int]:
        return {"waypoints_reached": self.stops}
