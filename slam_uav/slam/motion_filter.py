"""Horizontal position and velocity of the body for the flight controller, from IMU + odometry.

The scan odometry gives a precise pose 40 times a second but no velocity, and differencing it
amplifies its millimetre noise into decimetres per second. This filter is a constant-velocity
Kalman filter per horizontal axis, driven by the accelerometer between scans (the horizontal
part of the specific force, levelled with the estimated roll/pitch and turned by the odometry
heading) and corrected by the odometry position at every scan. Both axes share one 2x2
covariance because they see the same noise and the same measurements.

Frame: the odometry frame (KISS-ICP's, metres); the estimator maps the result into the map
frame. No bias state: the scan corrections arrive every 25 ms, so an accelerometer bias of
``b`` m/s^2 only shifts the velocity by about ``b`` x the filter's time constant (~0.1 s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class MotionState:
    """A copy of :class:`PlanarMotionFilter`'s state (odometry frame)."""

    x: np.ndarray  # (2, 2) rows: axis x, y; columns: position m, velocity m/s
    p: np.ndarray  # (2, 2) covariance shared by both axes
    initialised: bool

    @property
    def position_m(self) -> np.ndarray:
        """Filtered position (x, y), m (a copy)."""
        return self.x[:, 0].copy()


class PlanarMotionFilter:
    """``[p, v]`` per axis (x, y), odometry frame, m and m/s.

    ``accel_sigma_mps2`` is the white acceleration noise driving the model (accelerometer noise
    plus mis-levelling and vibration), ``position_sigma_m`` the odometry position noise.
    """

    def __init__(self, accel_sigma_mps2: float = 0.5, position_sigma_m: float = 0.005) -> None:
        self._q = accel_sigma_mps2**2
        self._r = position_sigma_m**2
        self._x = np.zeros((2, 2))  # rows: axis x, y; columns: position, velocity
        self._p = np.diag([1.0, 1.0])
        self.initialised = False

    @property
    def position_m(self) -> np.ndarray:
        """Filtered position (x, y), odometry frame, m."""
        return self._x[:, 0].copy()

    @property
    def velocity_mps(self) -> np.ndarray:
        """Filtered velocity (vx, vy), odometry frame, m/s."""
        return self._x[:, 1].copy()

    @property
    def position_sigma_m(self) -> float:
        """1-sigma of the filtered position per axis, m."""
        return math.sqrt(max(float(self._p[0, 0]), 0.0))

    def state(self) -> MotionState:
        """A copy of the filter's state, for :meth:`restore`."""
        return MotionState(self._x.copy(), self._p.copy(), self.initialised)

    def restore(self, state: MotionState) -> None:
        """Go back to a state from :meth:`state` (to apply a measurement that arrived late)."""
        self._x = state.x.copy()
        self._p = state.p.copy()
        self.initialised = state.initialised

    def predict(
        self, accel_xy_mps2: np.ndarray, dt: float, accel_sigma_mps2: float | None = None
    ) -> None:
        """Propagate by ``dt`` s under horizontal acceleration ``accel_xy_mps2`` (odom frame);
        ``accel_sigma_mps2`` replaces the model's acceleration noise for this step."""
        if not self.initialised or dt <= 0.0:
            return
        a = np.asarray(accel_xy_mps2, dtype=float)
        x = self._x
        x[:, 0] += x[:, 1] * dt + 0.5 * a * dt * dt
        x[:, 1] += a * dt
        # P <- F P F^T + q g g^T with F = [[1, dt], [0, 1]], g = [dt^2 / 2, dt], written out
        # (this runs at the IMU rate and again for every late scan's replay)
        (p00, p01), (_, p11) = self._p.tolist()
        q = self._q if accel_sigma_mps2 is None else accel_sigma_mps2**2
        dt2 = dt * dt
        n00 = p00 + 2.0 * dt * p01 + dt2 * p11 + q * 0.25 * dt2 * dt2
        n01 = p01 + dt * p11 + q * 0.5 * dt2 * dt
        self._p = np.array([[n00, n01], [n01, p11 + q * dt2]])

    def update(self, position_xy_m: np.ndarray, sigma_m: float | None = None) -> None:
        """Correct with a position (x, y), odometry frame, m: the scan odometry's (noise
        ``position_sigma_m``) or another source's with its own isotropic ``sigma_m``."""
        z = np.asarray(position_xy_m, dtype=float)
        r = self._r if sigma_m is None else sigma_m**2
        if not self.initialised:
            self._x[:, 0] = z
            self._x[:, 1] = 0.0
            self._p = np.diag([r, 1.0])
            self.initialised = True
            return
        p = self._p
        s = p[0, 0] + r
        k = p[:, 0] / s  # gain (2,) for position and velocity
        innovation = z - self._x[:, 0]
        self._x += np.outer(innovation, k)
        self._p = p - np.outer(k, p[0, :])
        self._p = 0.5 * (self._p + self._p.T)

    def update_velocity(self, velocity_xy_mps: np.ndarray, sigma_mps: float) -> None:
        """Correct with a velocity (vx, vy), odometry frame, m/s, isotropic 1-sigma
        ``sigma_mps`` (the rotor-drag velocity of :mod:`slam_uav.slam.drag_velocity`)."""
        if not self.initialised:
            return
        z = np.asarray(velocity_xy_mps, dtype=float)
        p = self._p
        k = p[:, 1] / (p[1, 1] + sigma_mps**2)  # gain (2,) for position and velocity
        self._x += np.outer(z - self._x[:, 1], k)
        self._p = p - np.outer(k, p[1, :])
        self._p = 0.5 * (self._p + self._p.T)


def rotate_xy(yaw_rad: float, xy: np.ndarray) -> np.ndarray:
    """``xy`` (2,) turned by ``yaw_rad`` counter-clockwise."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([c * xy[0] - s * xy[1], s * xy[0] + c * xy[1]])
