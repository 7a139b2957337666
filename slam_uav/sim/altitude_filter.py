"""Altitude and vertical speed from the sonar and the IMU: a 3-state Kalman filter.

State ``[z, vz, b]``: height of the centre of mass above the floor (m), vertical velocity
(m/s) and the bias of the IMU's world-vertical acceleration (m/s^2). The IMU drives the
prediction (specific force rotated to the world, minus gravity); each sonar reading is a
measurement ``z = range * R22 - (R @ sonar_offset)_z`` (exact for a level floor below). A reading
that jumps far from the prediction (an edge of an obstacle below) is rejected by a 5-sigma gate.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import Config


class AltitudeFilter:
    """Sonar/IMU altitude estimate for the flight controller's altitude hold."""

    def __init__(
        self,
        sonar_offset_body_m: np.ndarray,
        sonar_noise_std_m: float,
        accel_noise_std_mps2: float,
        accel_bias_rw_mps2_sqrts: float,
        gravity_mps2: float,
        initial_z_m: float = 0.0,
    ) -> None:
        self._offset = np.asarray(sonar_offset_body_m, dtype=float)
        self._r = max(sonar_noise_std_m, 1e-3) ** 2
        self._q_acc = max(accel_noise_std_mps2, 1e-3) ** 2
        self._q_bias = max(accel_bias_rw_mps2_sqrts, 1e-5) ** 2
        self._g = gravity_mps2
        self.x = np.array([initial_z_m, 0.0, 0.0])
        self.P = np.diag([0.05**2, 0.05**2, 0.05**2])
        self.rejected = 0
        self._streak = 0

    @classmethod
    def from_config(
        cls, cfg: Config, sonar_offset_body_m: np.ndarray, initial_z_m: float
    ) -> AltitudeFilter:
        """A filter with the run's sonar and IMU noise figures."""
        return cls(
            sonar_offset_body_m,
            cfg.sonar.range_noise_std_m,
            cfg.imu.accel_noise_std_mps2,
            cfg.imu.accel_bias_rw_mps2_sqrts,
            cfg.physics.gravity_mps2,
            initial_z_m,
        )

    @property
    def altitude_m(self) -> float:
        return float(self.x[0])

    @property
    def vertical_speed_mps(self) -> float:
        return float(self.x[1])

    def predict(self, specific_force_body: np.ndarray, rotation: np.ndarray, dt: float) -> None:
        """Propagate with one IMU sample over ``dt`` seconds.

        ``F = [[1, dt, -dt^2/2], [0, 1, -dt], [0, 0, 1]]``, process noise from the accelerometer
        white noise (through ``G = [dt^2/2, dt, 0]``) and the bias random walk; written out in
        scalars because it runs at the IMU rate and numpy's call overhead on 3x3 would dominate.
        """
        r2 = rotation[2]
        f = specific_force_body
        z, vz, b = self.x.tolist()
        az = float(r2[0] * f[0] + r2[1] * f[1] + r2[2] * f[2]) - self._g - b
        h = 0.5 * dt * dt
        self.x = np.array([z + vz * dt + h * az, vz + az * dt, b])
        (p00, p01, p02), (_, p11, p12), (_, _, p22) = self.P.tolist()
        # A = F P, then F P F^T, symmetric
        a00, a01, a02 = p00 + dt * p01 - h * p02, p01 + dt * p11 - h * p12, p02 + dt * p12 - h * p22
        a10, a11, a12 = p01 - dt * p02, p11 - dt * p12, p12 - dt * p22
        a20, a21, a22 = p02, p12, p22
        n00 = a00 + dt * a01 - h * a02
        n01 = a01 - dt * a02
        n02 = a02
        n11 = a11 - dt * a12
        n12 = a12
        n22 = a22
        q = self._q_acc
        n00 += q * h * h
        n01 += q * h * dt
        n11 += q * dt * dt
        n22 += self._q_bias * dt
        del a10, a20, a21
        self.P = np.array([[n00, n01, n02], [n01, n11, n12], [n02, n12, n22]])

    def update_sonar(self, range_m: float, rotation: np.ndarray) -> bool:
        """Fuse one sonar reading; returns False if it was rejected or invalid."""
        if not math.isfinite(range_m) or rotation[2, 2] < 0.5:
            return False
        z_meas = range_m * rotation[2, 2] - float(rotation[2] @ self._offset)
        innovation = z_meas - self.x[0]
        s = self.P[0, 0] + self._r
        if innovation * innovation > 25.0 * s and self._streak < 10:
            # a step in the surface below; a persistent one (10 readings) is believed
            self.rejected += 1
            self._streak += 1
            return False
        self._streak = 0
        k = self.P[:, 0] / s
        self.x = self.x + k * innovation
        self.P = self.P - np.outer(k, self.P[0, :])
        return True
