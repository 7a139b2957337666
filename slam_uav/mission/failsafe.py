"""What a vehicle does when its estimate is not healthy (:mod:`slam_uav.slam.health`).

* ``degraded``: the planner flies on, its horizontal speed scaled by
  ``health.degraded_speed_scale``;
* ``lost``: the planner is not asked (never fly on a lost estimate): the vehicle holds the
  position of its last scan (where the estimate was last whole) on what is left, a
  proportional pull back to it on the estimator's motion filter (IMU + UWB fixes through a
  LIDAR blackout, IMU + odometry otherwise; through the safety layer), and recovers when
  the monitor says so;
* lost for ``health.land_after_lost_s``: it lands where it is and the run ends with
  ``reason: "failsafe_land"`` once the altitude is below ``health.landed_altitude_m``
  (``land_reason: "lost_too_long"``). The clock stops once the scans are back: while the
  monitor is lost only to re-localise after a long blackout (``relocalising``,
  :mod:`slam_uav.slam.relocalise`) or is recovering (its latest inputs call for a better
  state), the re-localisation's own timeout decides;
* the re-localisation failed (``relocalise_failed``: no scan located within
  ``slam.relocalise.timeout_s``): it lands at once (``land_reason: "relocalise_failed"``).
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import HealthConfig
from slam_uav.slam.health import HealthMonitor
from slam_uav.types import VelocityCommand

LAND_TARGET_ALTITUDE_M = 0.0
"""The landing setpoint: the floor (the controller's vertical speed limit sets the descent)."""
HOLD_GAIN_PER_S = 1.0
"""Speed toward the hold point per metre away from it, 1/s (a 1 s time constant: slower
than the motion filter's UWB corrections settle, so their noise is not flown)."""
HOLD_MAX_SPEED_MPS = 0.3
"""The hold's speed limit, m/s."""


class Failsafe:
    """The monitor's state turned into the vehicle's policy, one navigation tick at a time."""

    def __init__(self, cfg: HealthConfig) -> None:
        self.cfg = cfg
        self.monitor = HealthMonitor(cfg)
        self.landing = False
        self._lost_since: float | None = None
        self._hold_xy: np.ndarray | None = None  # where this hold began, map frame, m
        self.holds = 0  # times the vehicle started holding
        self.land_reason: str | None = None  # "lost_too_long" or "relocalise_failed"

    def lost(self, t: float) -> bool:
        """True while the planner must not fly (lost or landing); counts the hold time."""
        if self.monitor.state != "lost":
            self._lost_since = None
            return self.landing
        if self._lost_since is None:
            self._lost_since = t
            self._hold_xy = None
            self.holds += 1
        if self.landing:
            return True
        if "relocalise_failed" in self.monitor.wanted_reasons:
            self.landing, self.land_reason = True, "relocalise_failed"
        elif t - self._lost_since >= self.cfg.land_after_lost_s and self._hold_clock_runs():
            self.landing, self.land_reason = True, "lost_too_long"
        return True

    def _hold_clock_runs(self) -> bool:
        """The hold's limit applies: the latest inputs still call for ``lost`` for a reason
        other than a pending re-localisation (or there were none yet)."""
        m = self.monitor
        if m.wanted is None:
            return True
        return m.wanted == "lost" and not set(m.wanted_reasons) <= {"relocalising"}

    def hold(self, altitude_m: float, anchor_xy_m: np.ndarray, xy_m: np.ndarray) -> VelocityCommand:
        """Fly to the hold point (or descend there, once landing), map frame, m: the
        ``anchor_xy_m`` given when the hold began (the last scan's pose: where the estimate
        was last whole); ``xy_m`` is the flight estimate's position now."""
        here = np.asarray(xy_m, dtype=float)
        if self._hold_xy is None:
            self._hold_xy = np.asarray(anchor_xy_m, dtype=float).copy()
        vx, vy = HOLD_GAIN_PER_S * (self._hold_xy - here)
        speed = math.hypot(vx, vy)
        if speed > HOLD_MAX_SPEED_MPS:
            vx, vy = vx * HOLD_MAX_SPEED_MPS / speed, vy * HOLD_MAX_SPEED_MPS / speed
        target = LAND_TARGET_ALTITUDE_M if self.landing else altitude_m
        return VelocityCommand(float(vx), float(vy), target, 0.0, "world")

    def scale(self, cmd):
        """The planner's command, slowed while degraded."""
        if self.monitor.state != "degraded" or not isinstance(cmd, VelocityCommand):
            return cmd
        k = self.cfg.degraded_speed_scale
        return VelocityCommand(
            cmd.vx_mps * k, cmd.vy_mps * k, cmd.altitude_m, cmd.yaw_rate_rps, cmd.frame
        )

    def summary(self) -> dict:
        """``results.json``'s ``health`` block (:meth:`HealthMonitor.summary`), the holds,
        whether it landed and, if it did, ``land_reason``."""
        out = {**self.monitor.summary(), "holds": self.holds, "landed": self.landing}
        if self.landing:
            out["land_reason"] = self.land_reason
        return out
