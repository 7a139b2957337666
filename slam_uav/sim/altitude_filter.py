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

    @property
    def altitude_m(self) -> float:
        return float(self.x[0])

    @property
    def vertical_speed_mps(self) -> float:
        return float(self.x[1])

    def predict(self, specific_force_body: np.ndarray, rotation: np.ndarray, dt: float) -> None:
        """Propagate with one IMU sample over ``dt`` seconds."""
        az = float(rotation[2] @ specific_force_body) - self._g - self.x[2]
        z, vz, b = self.x
        self.x = np.array([z + vz * dt + 0.5 * az * dt * dt, vz + az * dt, b])
        f = np.array([[1.0, dt, -0.5 * dt * dt], [0.0, 1.0, -dt], [0.0, 0.0, 1.0]])
        g = np.array([0.5 * dt * dt, dt, 0.0])
        self.P = f @ self.P @ f.T + self._q_acc * np.outer(g, g)
        self.P[2, 2] += self._q_bias * dt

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
