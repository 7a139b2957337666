"""Where a vehicle's planner and flight controller get its state from.

A vehicle has one localisation source (``results.json`` names it in ``localisation``):

* :class:`EstimateLocalisation` (``"estimate"``, every exploration planner): the planner sees
  the estimator's pose, grid and the latest scan in its map frame, and the controller's
  horizontal position, velocity and heading come from the estimator
  (:meth:`~slam_uav.slam.estimator.Estimator.flight_estimate`). When the map frame changes
  (the alignment with the anchors) the planner, controller and setpoint are carried across.
* :class:`TruthLocalisation` (``"truth"``, the scripted tour of the SLAM benchmark): the true
  planar state. It never follows the estimator's map frame.

In both, roll/pitch and body rates for the inner attitude loops come from the true attitude
(an AHRS stand-in) and the IMU gyro; with the estimate, the heading is replaced by the
estimated one.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.nav.base import NavInput, ScanView
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightState
from slam_uav.sim.simulator import StepOutput
from slam_uav.slam.estimator import Estimator
from slam_uav.types import LidarScan, Pose2, PositionCommand


def yaw_of(rotation: np.ndarray) -> float:
    """Heading (rad) of a world-from-body rotation matrix."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def nav_input(est: Estimator, scan: LidarScan | None, lidar_offset_xy: np.ndarray) -> NavInput:
    """What a planner may know now: the estimator's outputs and the latest scan (map frame)."""
    e = est.estimate()
    return NavInput(
        t=e.t,
        pose=e.pose,
        covariance=e.covariance,
        altitude_m=e.altitude_m,
        scan=None if scan is None else ScanView.from_scan(scan, lidar_offset_xy),
        grid=est.grid,
        frame_settled=est.map_frame_settled,
    )


class EstimateLocalisation:
    """The vehicle flies on its estimator's outputs (map frame)."""

    name = "estimate"
    follows_map_frame = True

    def __init__(self, estimator: Estimator, lidar_offset_xy: np.ndarray) -> None:
        self.estimator = estimator
        self._lidar_xy = np.asarray(lidar_offset_xy, dtype=float)[:2]

    def first_setpoint(self, altitude_m: float) -> PositionCommand | None:
        """Hold where the take-off begins, once the estimator has a pose (None before)."""
        if not self.estimator.has_odometry:
            return None
        here = self.estimator.flight_estimate()
        return PositionCommand(float(here.xy_m[0]), float(here.xy_m[1]), altitude_m, here.yaw_rad)

    def nav_input(self, out: StepOutput, altitude: AltitudeFilter, scan: LidarScan | None):
        return nav_input(self.estimator, scan, self._lidar_xy)

    def flight_state(
        self, out: StepOutput, altitude: AltitudeFilter, gyro: np.ndarray
    ) -> FlightState:
        """The estimate's horizontal state; the AHRS stand-in's roll/pitch turned to the
        estimated heading."""
        here = self.estimator.flight_estimate()
        xy, vxy = here.xy_m, here.velocity_mps
        turn = here.yaw_rad - yaw_of(out.rotation)
        c, s = math.cos(turn), math.sin(turn)
        rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ out.rotation
        return FlightState(
            position_m=np.array([xy[0], xy[1], altitude.altitude_m]),
            velocity_mps=np.array([vxy[0], vxy[1], altitude.vertical_speed_mps]),
            rotation=rotation,
            body_rate_rps=gyro,
        )


class TruthLocalisation:
    """The vehicle flies on its true planar state (world frame): the scripted tour only."""

    name = "truth"
    follows_map_frame = False

    def __init__(self, start_pose: Pose2, grid_cfg: GridConfig) -> None:
        self._start = start_pose
        self._no_map = OccupancyGrid(grid_cfg)  # a vehicle on the truth has no map of its own

    def first_setpoint(self, altitude_m: float) -> PositionCommand:
        """Hold above the start pose."""
        s = self._start
        return PositionCommand(s.x, s.y, altitude_m, s.yaw)

    def nav_input(self, out: StepOutput, altitude: AltitudeFilter, scan: LidarScan | None):
        """The true planar pose; no scan and no map (the tour reads only ``t`` and ``pose``,
        so no scan is converted on this path)."""
        pos = out.truth.position_m
        return NavInput(
            t=out.t,
            pose=Pose2(float(pos[0]), float(pos[1]), yaw_of(out.rotation)),
            covariance=np.zeros((3, 3)),
            altitude_m=altitude.altitude_m,
            scan=None,
            grid=self._no_map,
        )

    def flight_state(
        self, out: StepOutput, altitude: AltitudeFilter, gyro: np.ndarray
    ) -> FlightState:
        truth = out.truth
        return FlightState(
            position_m=np.array([truth.position_m[0], truth.position_m[1], altitude.altitude_m]),
            velocity_mps=np.array(
                [truth.velocity_mps[0], truth.velocity_mps[1], altitude.vertical_speed_mps]
            ),
            rotation=out.rotation,
            body_rate_rps=gyro,
        )


Localisation = EstimateLocalisation | TruthLocalisation
