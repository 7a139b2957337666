"""Roll/pitch from the IMU: a Mahony-style complementary filter (scalar math, no numpy ops).

Frames: body FLU (the IMU's frame; the LIDAR's axes are the body axes). The filter keeps the
attitude as a unit quaternion ``q = (w, x, y, z)`` (world-from-body, ZYX Euler
``R = Rz(yaw) Ry(pitch) Rx(roll)``). The gyro is integrated at the IMU rate; roll and pitch are
pulled towards the accelerometer's "up" direction with time constant ``time_constant_s``
(Mahony's proportional term ``kp = 1 / time_constant_s`` on ``e = f̂ × v̂``, where ``f̂`` is
the measured and ``v̂`` the estimated up direction in the body frame), and a slow integral term
learns the roll/pitch part of the gyro bias. Yaw is the gyro's integral only: nothing corrects
it, so it drifts (use it as a short-term aid, e.g. a scan-matching prior, never as heading).

Why the correction is slow and gated: a multirotor's accelerometer does not see gravity in
flight. It measures specific force, which for a multirotor is thrust plus rotor drag divided by
mass: nearly along body +z whatever the tilt while the vehicle accelerates, so it "looks level"
precisely when the vehicle is tilted. Over many seconds the mean horizontal acceleration of
an indoor flight is ~0, so the accelerometer is right on average; a time constant of ~2 s
averages the manoeuvres away while the gyro carries the fast motion. Samples whose magnitude
deviates from g by more than ``gate_fraction`` (take-off, hard braking, bumps) are not used for
the correction at all.
"""

from __future__ import annotations

import math

import numpy as np

from slam_uav.types import ImuSample

MAX_DT_S = 0.1
"""A gap between samples longer than this (s) is integrated as this long (dropout guard)."""
BIAS_LEARN_MAX_ERROR_RAD = math.radians(2.0)
"""The bias integral only learns while the accelerometer disagrees by less than this (rad):
a gyro bias shows as a small steady error (``bias * time_constant``), whereas a large one is
a manoeuvre or the initial misalignment, and would wind the integral up."""
_BIAS_LEARN_MAX_ERROR_SQ = math.sin(BIAS_LEARN_MAX_ERROR_RAD) ** 2


class AttitudeFilter:
    """Complementary (Mahony) attitude filter; call :meth:`update` once per IMU sample.

    Args:
        time_constant_s: roll/pitch correction time constant towards the accelerometer, s
            (``kp = 1 / time_constant_s``). Default 2 s (see the module docstring).
        bias_time_constant_s: time constant of the gyro-bias integral, s; ``None`` disables it.
            The integral gain is ``ki = 1 / (time_constant_s * bias_time_constant_s)``, which
            for ``bias_time_constant_s >> time_constant_s`` makes the bias converge with this
            time constant. Without it a constant gyro bias ``b`` leaves a steady tilt error of
            about ``b * time_constant_s``. It learns only while the tilt error is below
            :data:`BIAS_LEARN_MAX_ERROR_RAD` (anti-windup).
        gravity_mps2: magnitude of gravity, m/s^2.
        gate_fraction: accelerometer samples with ``| |f| - g | > gate_fraction * g`` are
            ignored for the correction.
        max_bias_rps: clamp of the learnt gyro bias per axis, rad/s.
        align_on_first_sample: initialise roll/pitch from the first (accepted) accelerometer
            sample instead of starting level.
    """

    __slots__ = (
        "_kp",
        "_ki",
        "_g",
        "_gate",
        "_max_bias",
        "_align",
        "_t",
        "_q",
        "_ib",
        "accel_accepted",
        "samples",
    )

    def __init__(
        self,
        time_constant_s: float = 2.0,
        bias_time_constant_s: float | None = 30.0,
        gravity_mps2: float = 9.81,
        gate_fraction: float = 0.15,
        max_bias_rps: float = 0.1,
        align_on_first_sample: bool = True,
    ) -> None:
        if not time_constant_s > 0.0:
            raise ValueError(f"time_constant_s must be positive, got {time_constant_s}")
        if bias_time_constant_s is not None and not bias_time_constant_s > 0.0:
            raise ValueError(f"bias_time_constant_s must be positive, got {bias_time_constant_s}")
        self._kp = 1.0 / time_constant_s
        self._ki = 0.0 if bias_time_constant_s is None else self._kp / float(bias_time_constant_s)
        self._g = float(gravity_mps2)
        self._gate = float(gate_fraction) * self._g
        self._max_bias = float(max_bias_rps)
        self._align = bool(align_on_first_sample)
        self.reset()

    def reset(self) -> None:
        """Back to level, zero yaw, zero bias; the next sample starts the filter again."""
        self._t: float | None = None
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._ib = [0.0, 0.0, 0.0]  # integral feedback, rad/s (= minus the gyro bias)
        #: whether the last sample's accelerometer reading was used for the correction
        self.accel_accepted = False
        #: number of samples processed
        self.samples = 0

    # -- update -------------------------------------------------------------------------

    def update(self, imu: ImuSample) -> None:
        """Fold one IMU sample (body frame) into the estimate; samples must come in time order.

        The first sample only sets the time (and, with ``align_on_first_sample``, roll/pitch);
        a sample not later than the previous one is ignored.
        """
        fx, fy, fz = imu.specific_force_mps2.tolist()
        fn = math.sqrt(fx * fx + fy * fy + fz * fz)
        accepted = fn > 0.0 and abs(fn - self._g) <= self._gate
        self.accel_accepted = accepted
        t = float(imu.t)
        if self._t is None:
            self._t = t
            self.samples = 1
            if self._align and accepted:
                self._q = _quat_from_roll_pitch(
                    math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz))
                )
            return
        dt = t - self._t
        if dt <= 0.0:
            return
        self._t = t
        self.samples += 1
        dt = min(dt, MAX_DT_S)
        gx, gy, gz = imu.angular_rate_rps.tolist()
        ib = self._ib
        if accepted:
            ex, ey, ez = self._up_error(fx / fn, fy / fn, fz / fn)
            if self._ki > 0.0 and ex * ex + ey * ey + ez * ez < _BIAS_LEARN_MAX_ERROR_SQ:
                k, m = self._ki * dt, self._max_bias
                ib[0] = min(m, max(-m, ib[0] + k * ex))
                ib[1] = min(m, max(-m, ib[1] + k * ey))
                ib[2] = min(m, max(-m, ib[2] + k * ez))
            kp = self._kp
            gx += kp * ex
            gy += kp * ey
            gz += kp * ez
        self._integrate(gx + ib[0], gy + ib[1], gz + ib[2], dt)

    def _up_error(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        """``f̂ × v̂``: rotation (body frame, rad, small) that turns the estimate towards ``f̂``."""
        w, x, y, z = self._q
        vx = 2.0 * (x * z - w * y)
        vy = 2.0 * (y * z + w * x)
        vz = w * w - x * x - y * y + z * z
        return ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx

    def _integrate(self, gx: float, gy: float, gz: float, dt: float) -> None:
        """``q <- normalise(q + 0.5 q ⊗ (0, ω) dt)`` for body rate ``ω`` (rad/s)."""
        w, x, y, z = self._q
        h = 0.5 * dt
        w, x, y, z = (
            w + h * (-x * gx - y * gy - z * gz),
            x + h * (w * gx + y * gz - z * gy),
            y + h * (w * gy - x * gz + z * gx),
            z + h * (w * gz + x * gy - y * gx),
        )
        n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        self._q = (w * n, x * n, y * n, z * n)

    # -- outputs ------------------------------------------------------------------------

    @property
    def initialised(self) -> bool:
        """True once a sample has been seen."""
        return self._t is not None

    @property
    def gyro_bias_rps(self) -> np.ndarray:
        """Learnt gyro bias (body frame), rad/s; the yaw-axis part is barely observable."""
        return -np.array(self._ib)

    def roll_pitch(self) -> tuple[float, float]:
        """``(roll, pitch)``, rad (ZYX Euler angles of the body in a level frame)."""
        w, x, y, z = self._q
        roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
        return roll, pitch

    def yaw(self) -> float:
        """Gyro-integrated yaw, rad, relative to the start; drifts (short-term aid only)."""
        w, x, y, z = self._q
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def rotation_level(self) -> np.ndarray:
        """``Ry(pitch) Rx(roll)`` (3x3): from the body frame to the yaw-aligned level frame.

        A point ``p`` in the body (or LIDAR) frame is ``rotation_level() @ p`` in the frame
        that shares the body's heading but has its z axis along gravity (up).
        """
        return rotation_level(*self.roll_pitch())

    def rotation(self) -> np.ndarray:
        """Full world-from-body rotation (3x3) with the gyro-integrated yaw."""
        w, x, y, z = self._q
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )


def rotation_level(roll_rad: float, pitch_rad: float) -> np.ndarray:
    """``Ry(pitch) Rx(roll)`` (3x3): body frame -> yaw-aligned level frame."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    return np.array([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]])


def _quat_from_roll_pitch(roll: float, pitch: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(w, x, y, z)`` of ``Ry(pitch) Rx(roll)``."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    return cp * cr, cp * sr, sp * cr, -sp * sr
