"""Messages passed between the stages of a mission (numpy only, no pybullet, no rerun).

Frames follow REP-103: world x forward, y left, z up; yaw counter-clockwise from +x.
Quaternions are ``(x, y, z, w)``. Times are simulation seconds on the one physics clock.
Every message is a frozen dataclass; arrays inside are not copied, so producers must not
mutate an array after they have put it into a message.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, slots=True)
class LidarScan:
    """One planar scan, like a ``sensor_msgs/LaserScan``.

    ``ranges_m[i]`` is the range along beam ``angle_min_rad + i * angle_increment_rad``
    (sensor frame, counter-clockwise from the sensor's +x). Beams with no return are ``inf``.
    """

    t: float
    ranges_m: np.ndarray
    angle_min_rad: float
    angle_increment_rad: float
    range_min_m: float
    range_max_m: float

    @property
    def angles_rad(self) -> np.ndarray:
        """Beam angles in the sensor frame, rad."""
        return self.angle_min_rad + self.angle_increment_rad * np.arange(self.ranges_m.size)

    def points_sensor(self) -> np.ndarray:
        """Finite returns as an ``(N, 3)`` array of points in the sensor frame (z = 0), m."""
        ok = np.isfinite(self.ranges_m)
        a = self.angles_rad[ok]
        r = self.ranges_m[ok]
        return np.column_stack((r * np.cos(a), r * np.sin(a), np.zeros_like(r)))


@dataclass(frozen=True, slots=True)
class UwbRange:
    """One two-way-ranging measurement from the tag to one anchor.

    ``anchor_position_m`` is the anchor's surveyed 3D position in the world frame (the
    estimator knows the anchors). ``los`` is what the simulator decided for the radio path;
    it is recorded for evaluation and visualisation only, an estimator must not use it.
    """

    t: float
    anchor_id: int
    range_m: float
    anchor_position_m: np.ndarray
    los: bool


@dataclass(frozen=True, slots=True)
class UwbEpoch:
    """All ranges of one ranging round (anchors out of range or dropped are absent)."""

    t: float
    ranges: tuple[UwbRange, ...]


@dataclass(frozen=True, slots=True)
class Altitude:
    """Sonar reading: distance along the sensor's axis (body -z) to whatever is below, m.

    ``range_m`` is ``inf`` when nothing is within the sonar's maximum range.
    """

    t: float
    range_m: float


@dataclass(frozen=True, slots=True)
class ImuSample:
    """Strapdown IMU sample in the body frame (FLU).

    ``specific_force_mps2`` is acceleration minus gravity (reads +9.81 on z at rest),
    ``angular_rate_rps`` is the body angular velocity; both include noise and bias.
    """

    t: float
    specific_force_mps2: np.ndarray
    angular_rate_rps: np.ndarray


@dataclass(frozen=True, slots=True)
class GroundTruth:
    """The simulator's true rigid-body state of the vehicle base (evaluation only)."""

    t: float
    position_m: np.ndarray
    quaternion_xyzw: np.ndarray
    velocity_mps: np.ndarray
    angular_velocity_rps: np.ndarray  # world frame, as pybullet reports it


@dataclass(frozen=True, slots=True)
class Pose2:
    """Planar pose in the world frame: position m, heading rad."""

    x: float
    y: float
    yaw: float

    def as_array(self) -> np.ndarray:
        return np.array([self.x, self.y, self.yaw])


@dataclass(frozen=True, slots=True)
class PoseEstimate:
    """What estimation tells planning: planar pose, its 3x3 covariance (x, y, yaw), altitude."""

    t: float
    pose: Pose2
    covariance: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    altitude_m: float = float("nan")


@dataclass(frozen=True, slots=True)
class VelocityCommand:
    """Velocity setpoint for the flight controller.

    ``frame`` is ``"world"`` or ``"body"`` (body = yaw-rotated, level). Altitude is absolute
    above the floor, m; ``yaw_rate_rps`` counter-clockwise.
    """

    vx_mps: float
    vy_mps: float
    altitude_m: float
    yaw_rate_rps: float = 0.0
    frame: str = "world"


@dataclass(frozen=True, slots=True)
class PositionCommand:
    """Position setpoint for the flight controller (world frame)."""

    x_m: float
    y_m: float
    altitude_m: float
    yaw_rad: float | None = None  # None keeps the current heading


Setpoint = VelocityCommand | PositionCommand
