"""What a vehicle does when its estimate is not healthy (:mod:`slam_uav.slam.health`).

* ``degraded``: the planner flies on, its horizontal speed scaled by
  ``health.degraded_speed_scale``;
* ``lost``: the planner is not asked (never fly on a lost estimate): the vehicle holds its
  position on what is left (zero velocity on the estimator's motion filter: IMU + UWB or
  IMU + odometry, through the safety layer), and recovers when the monitor says so;
* lost for ``health.land_after_lost_s``: it lands where it is and the run ends with
  ``reason: "failsafe_land"`` once the altitude is below ``health.landed_altitude_m``.
"""

from __future__ import annotations

from slam_uav.config import HealthConfig
from slam_uav.slam.health import HealthMonitor
from slam_uav.types import VelocityCommand

LAND_TARGET_ALTITUDE_M = 0.0
"""The landing setpoint: the floor (the controller's vertical speed limit sets the descent)."""


class Failsafe:
    """The monitor's state turned into the vehicle's policy, one navigation tick at a time."""

    def __init__(self, cfg: HealthConfig) -> None:
        self.cfg = cfg
        self.monitor = HealthMonitor(cfg)
        self.landing = False
        self._lost_since: float | None = None
        self.holds = 0  # times the vehicle started holding

    def lost(self, t: float) -> bool:
        """True while the planner must not fly (lost or landing); counts the hold time."""
        if self.monitor.state != "lost":
            self._lost_since = None
            return self.landing
        if self._lost_since is None:
            self._lost_since = t
            self.holds += 1
        if t - self._lost_since >= self.cfg.land_after_lost_s:
            self.landing = True
        return True

    def hold(self, altitude_m: float) -> VelocityCommand:
        """Hold here (or descend, once landing), map frame."""
        target = LAND_TARGET_ALTITUDE_M if self.landing else altitude_m
        return VelocityCommand(0.0, 0.0, target, 0.0, "world")

    def scale(self, cmd):
        """The planner's command, slowed while degraded."""
        if self.monitor.state != "degraded" or not isinstance(cmd, VelocityCommand):
            return cmd
        k = self.cfg.degraded_speed_scale
        return VelocityCommand(
            cmd.vx_mps * k, cmd.vy_mps * k, cmd.altitude_m, cmd.yaw_rate_rps, cmd.frame
        )

    def summary(self) -> dict:
        return {**self.monitor.summary(), "holds": self.holds, "landed": self.landing}
