"""Strapdown IMU (accelerometer + gyro) with white noise and random-walk biases."""

from __future__ import annotations

import math

import numpy as np

from slam_uav.config import ImuConfig
from slam_uav.sim.rate import RateTimer
from slam_uav.types import ImuSample


class Imu:
    """Simulated IMU in the body frame (FLU).

    ``specific_force = R^T (a_world + [0, 0, g]) + b_a + n_a`` (reads ``+g`` on z at rest) and
    ``angular_rate = R^T omega_world + b_g + n_g``, where ``n`` is white noise with the
    per-sample std of the config and each bias starts at zero and random-walks by
    ``N(0, (rw * sqrt(dt))^2)`` per sample, ``dt = 1 / actual rate`` (the rate a
    :class:`RateTimer` delivers on the physics clock, see :attr:`dt_s`). Each sample takes
    one block of 12 standard-normal draws (accel noise, gyro noise, accel bias step, gyro
    bias step). Call :meth:`sample` once per IMU tick.

    Args:
        cfg: IMU parameters.
        rng: the run's generator.
        gravity_mps2: magnitude of gravity, m/s^2 (world -z).
        physics_hz: physics step rate, Hz; with ``cfg.rate_hz`` it fixes the sample period.
    """

    def __init__(
        self, cfg: ImuConfig, rng: np.random.Generator, gravity_mps2: float, physics_hz: float
    ) -> None:
        self._cfg = cfg
        self._rng = rng
        self._g = np.array([0.0, 0.0, float(gravity_mps2)])
        self.timer = RateTimer(cfg.rate_hz, physics_hz)
        self.dt_s = self.timer.period_s
        sq = math.sqrt(self.dt_s)
        # per-sample std of [accel noise, gyro noise, accel bias step, gyro bias step]
        self._scale = np.repeat(
            [
                cfg.accel_noise_std_mps2,
                cfg.gyro_noise_std_rps,
                cfg.accel_bias_rw_mps2_sqrts * sq,
                cfg.gyro_bias_rw_rps_sqrts * sq,
            ],
            3,
        )
        self._accel_bias = np.zeros(3)
        self._gyro_bias = np.zeros(3)

    @property
    def config(self) -> ImuConfig:
        return self._cfg

    @property
    def accel_bias_mps2(self) -> np.ndarray:
        """Current accelerometer bias (body frame), m/s^2 — truth, for evaluation only."""
        return self._accel_bias.copy()

    @property
    def gyro_bias_rps(self) -> np.ndarray:
        """Current gyro bias (body frame), rad/s — truth, for evaluation only."""
        return self._gyro_bias.copy()

    def sample(
        self,
        t: float,
        rotation_world_from_body: np.ndarray,
        accel_world: np.ndarray,
        angular_velocity_world: np.ndarray,
    ) -> ImuSample:
        """One sample at time ``t`` (s).

        Args:
            rotation_world_from_body: (3x3) body orientation.
            accel_world: (3,) true linear acceleration of the IMU in the world frame, m/s^2
                (zero at rest, including resting on the floor), e.g. from
                :class:`AccelerationEstimator`.
            angular_velocity_world: (3,) body angular velocity in the world frame, rad/s, as
                pybullet's ``getBaseVelocity`` reports it.
        """
        rot = np.asarray(rotation_world_from_body, dtype=float).reshape(3, 3)
        a = np.asarray(accel_world, dtype=float).reshape(3)
        w = np.asarray(angular_velocity_world, dtype=float).reshape(3)
        draw = self._rng.standard_normal(12) * self._scale
        self._accel_bias += draw[6:9]
        self._gyro_bias += draw[9:12]
        f = rot.T @ (a + self._g) + self._accel_bias + draw[0:3]
        g = rot.T @ w + self._gyro_bias + draw[3:6]
        return ImuSample(t=float(t), specific_force_mps2=f, angular_rate_rps=g)


class AccelerationEstimator:
    """World-frame acceleration by finite differences of the velocity between physics steps.

    pybullet reports velocities, not accelerations. Call :meth:`update` once after every
    ``stepSimulation`` with the base's world linear velocity (m/s); it returns
    ``(v_k - v_{k-1}) * physics_hz`` (m/s^2), i.e. the mean acceleration over the last step,
    and zeros on the first call. Feed the latest value to :meth:`Imu.sample`.

    Args:
        physics_hz: physics step rate, Hz.
    """

    def __init__(self, physics_hz: float) -> None:
        if not physics_hz > 0.0:
            raise ValueError(f"physics_hz must be positive, got {physics_hz}")
        self._hz = float(physics_hz)
        self._prev: np.ndarray | None = None
        self._accel = np.zeros(3)

    @property
    def accel_world(self) -> np.ndarray:
        """Latest estimate, m/s^2 (a copy)."""
        return self._accel.copy()

    def reset(self) -> None:
        """Forget the previous velocity (e.g. after teleporting the body)."""
        self._prev = None
        self._accel = np.zeros(3)

    def update(self, velocity_world: np.ndarray) -> np.ndarray:
        """Take the velocity after a physics step, return the acceleration estimate (a copy)."""
        v = np.array(velocity_world, dtype=float).reshape(3)
        if self._prev is not None:
            self._accel = (v - self._prev) * self._hz
        self._prev = v
        return self._accel.copy()
