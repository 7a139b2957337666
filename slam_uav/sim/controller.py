"""Cascaded flight controller: position -> velocity -> attitude -> body rate -> motor mixing.

* Position (P) gives a horizontal velocity setpoint, limited to ``max_speed_mps``; altitude (P)
  gives a vertical speed setpoint limited to ``max_vz_mps``.
* Velocity (PI, world frame) gives a desired acceleration; with gravity this is the desired
  thrust vector, tilted at most ``max_tilt_deg``.
* Attitude: the geometric attitude error of Lee et al. (2010) on SO(3) between the current
  rotation and the one whose z axis is the thrust vector at the desired yaw, times a P gain,
  gives body-rate setpoints.
* Body rates (PI on the inertia-scaled error plus the gyroscopic term) give body torques. The
  integral (as in PX4's rate controller) holds the torque a disturbance needs (a rotor that
  lost thrust, an off-centre mass), so the attitude error goes to zero; it is bounded per
  axis and frozen while the mixer saturates (roll, pitch) or cuts yaw (yaw): anti-windup.
* Mixing inverts the X-quad allocation (collective thrust, three torques -> four rotor
  thrusts), clips every rotor to its speed limits and returns rotor speed commands, rad/s.

The controller sees a :class:`FlightState`: whatever estimate of the vehicle the mission gives
it (altitude from the sonar filter, attitude/rates from the autopilot's attitude source). It
never reads pybullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slam_uav.config import ControllerConfig
from slam_uav.sim.quadrotor import VehicleParams
from slam_uav.types import PositionCommand, Setpoint, VelocityCommand


@dataclass(frozen=True, slots=True)
class FlightState:
    """Vehicle state as the controller sees it: world-frame position m (z = altitude above the
    floor), world velocity m/s, rotation world-from-body, body angular rate rad/s."""

    position_m: np.ndarray
    velocity_mps: np.ndarray
    rotation: np.ndarray
    body_rate_rps: np.ndarray


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class FlightController:
    """Turns setpoints into rotor speed commands. Call :meth:`update` at ``cfg.rate_hz``."""

    def __init__(self, cfg: ControllerConfig, vehicle: VehicleParams, gravity_mps2: float) -> None:
        self.cfg = cfg
        self.vehicle = vehicle
        self.g = gravity_mps2
        self._inertia_f = vehicle.inertia_diag_kgm2.tolist()
        xy = vehicle.rotor_positions_body_m
        yaw_per_thrust = -vehicle.rotor_spin_ccw * vehicle.torque_coeff / vehicle.thrust_coeff
        allocation = np.vstack([np.ones(4), xy[:, 1], -xy[:, 0], yaw_per_thrust])
        self._mix = np.linalg.inv(allocation)
        self._mix_yaw = self._mix[:, 3].tolist()
        kf = vehicle.thrust_coeff
        self._thrust_min = kf * vehicle.rotor_speed_min_rads**2
        self._thrust_max = kf * vehicle.rotor_speed_max_rads**2
        self._tan_tilt = math.tan(math.radians(cfg.max_tilt_deg))
        self.reset()

    def reset(self) -> None:
        self._vel_integral = [0.0, 0.0, 0.0]
        self._rate_integral_nm = [0.0, 0.0, 0.0]  # body torque of the rate integral, N m
        self._yaw_ref: float | None = None
        self.saturated = False
        self.yaw_limited = False
        self.tilt_error_rad = 0.0

    def reframe(self, dyaw_rad: float) -> None:
        """The navigation frame turned by ``dyaw_rad`` (the estimator aligned its map frame
        with the world): turn the remembered heading and horizontal integral with it."""
        if self._yaw_ref is not None:
            self._yaw_ref = _wrap(self._yaw_ref + dyaw_rad)
        c, s = math.cos(dyaw_rad), math.sin(dyaw_rad)
        ix, iy, iz = self._vel_integral
        self._vel_integral = [c * ix - s * iy, s * ix + c * iy, iz]

    def velocity_setpoint(
        self, sp: Setpoint, state: FlightState
    ) -> tuple[tuple[float, float, float], float]:
        """World velocity setpoint (vx, vy, vz) m/s and yaw-rate feed-forward rad/s."""
        cfg = self.cfg
        px, py, pz = state.position_m.tolist()
        vz = cfg.alt_kp * (sp.altitude_m - pz)
        vz = min(max(vz, -cfg.max_vz_mps), cfg.max_vz_mps)
        if isinstance(sp, PositionCommand):
            vx = cfg.pos_kp * (sp.x_m - px)
            vy = cfg.pos_kp * (sp.y_m - py)
            yaw_rate = 0.0
            if sp.yaw_rad is not None:
                self._yaw_ref = sp.yaw_rad
        elif isinstance(sp, VelocityCommand):
            vx, vy = sp.vx_mps, sp.vy_mps
            if sp.frame == "body":
                yaw = math.atan2(state.rotation[1, 0], state.rotation[0, 0])
                c, s = math.cos(yaw), math.sin(yaw)
                vx, vy = c * vx - s * vy, s * vx + c * vy
            yaw_rate = min(max(sp.yaw_rate_rps, -cfg.max_yaw_rate_rps), cfg.max_yaw_rate_rps)
        else:
            raise TypeError(f"not a setpoint: {sp!r}")
        speed = math.hypot(vx, vy)
        if speed > cfg.max_speed_mps:
            vx, vy = vx * cfg.max_speed_mps / speed, vy * cfg.max_speed_mps / speed
        return (vx, vy, vz), yaw_rate

    def update(self, sp: Setpoint, state: FlightState, dt: float) -> np.ndarray:
        """One control step; returns the four rotor speed commands, rad/s.

        Written with scalar floats rather than small numpy arrays: this runs at every
        physics step, and numpy's per-call overhead on 3-vectors would cost 5x more.
        """
        r = state.rotation.tolist()
        r02, r12, r22 = r[0][2], r[1][2], r[2][2]
        yaw = math.atan2(r[1][0], r[0][0])
        if self._yaw_ref is None:
            self._yaw_ref = yaw
        v_sp, yaw_rate = self.velocity_setpoint(sp, state)
        # keep the yaw reference within reach so a blocked yaw cannot wind up
        self._yaw_ref = yaw + max(-0.5, min(0.5, _wrap(self._yaw_ref + yaw_rate * dt - yaw)))

        fx, fy, fz = self._thrust_per_mass(v_sp, state.velocity_mps.tolist(), dt)
        rates = self._attitude_rates(fx, fy, fz, r, yaw_rate)
        tx, ty, tz = self._body_torques(rates, state.body_rate_rps.tolist(), dt)

        collective = self.vehicle.mass_kg * (fx * r02 + fy * r12 + fz * r22)
        return self._mix_to_rotor_speeds(collective, tx, ty, tz)

    def _thrust_per_mass(
        self, v_sp: tuple[float, float, float], velocity: list[float], dt: float
    ) -> tuple[float, float, float]:
        """Velocity PI -> the desired thrust vector per unit mass (world, m/s^2), tilt-limited;
        integrates the velocity error unless limited (anti-windup)."""
        cfg = self.cfg
        # velocity PI -> desired acceleration (world)
        vx, vy, vz = velocity
        ex, ey, ez = v_sp[0] - vx, v_sp[1] - vy, v_sp[2] - vz
        ix, iy, iz = self._vel_integral
        fx = cfg.vel_kp * ex + cfg.vel_ki * ix
        fy = cfg.vel_kp * ey + cfg.vel_ki * iy
        # thrust vector per unit mass, tilt-limited (the horizontal part is cut, not the vertical)
        fz = max(cfg.vz_kp * ez + cfg.vz_ki * iz + self.g, 0.2 * self.g)
        horizontal = math.hypot(fx, fy)
        limit = self._tan_tilt * fz
        tilt_limited = horizontal > limit
        if tilt_limited:
            fx *= limit / horizontal
            fy *= limit / horizontal
        if not (tilt_limited or self.saturated):  # conditional integration (anti-windup)
            lim = 2.0
            self._vel_integral = [
                min(lim, max(-lim, ix + ex * dt)),
                min(lim, max(-lim, iy + ey * dt)),
                min(lim, max(-lim, iz + ez * dt)),
            ]
        return fx, fy, fz

    def _attitude_rates(
        self, fx: float, fy: float, fz: float, r: list[list[float]], yaw_rate: float
    ) -> tuple[float, float, float]:
        """Body-rate setpoints (rad/s) from the geometric attitude error to the rotation whose
        z axis is the thrust vector at the yaw reference; ``r`` is world-from-body."""
        cfg = self.cfg
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
        # desired rotation: b3 along the thrust vector, b1 toward the desired yaw
        n = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3x, b3y, b3z = fx / n, fy / n, fz / n
        hx, hy = math.cos(self._yaw_ref), math.sin(self._yaw_ref)
        b2x, b2y, b2z = -b3z * hy, b3z * hx, b3x * hy - b3y * hx  # b3 x heading (heading z = 0)
        n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
        b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
        b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
        # e_R = 0.5 vee(Rd^T R - R^T Rd); with columns d_i of Rd and c_i of R,
        # (Rd^T R)_ij = d_i . c_j
        d1, d2, d3 = (b1x, b1y, b1z), (b2x, b2y, b2z), (b3x, b3y, b3z)
        c1, c2, c3 = (r00, r10, r20), (r01, r11, r21), (r02, r12, r22)

        def dot(a, b):
            return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

        e_x = 0.5 * (dot(d3, c2) - dot(c3, d2))
        e_y = 0.5 * (dot(d1, c3) - dot(c1, d3))
        e_z = 0.5 * (dot(d2, c1) - dot(c2, d1))
        self.tilt_error_rad = math.hypot(e_x, e_y)  # |roll, pitch| of vee(e_R), diagnostics
        rate_x = -cfg.att_kp * e_x
        rate_y = -cfg.att_kp * e_y
        rate_z = -cfg.yaw_kp * e_z + yaw_rate * r22
        return rate_x, rate_y, rate_z

    def _body_torques(
        self, rates: tuple[float, float, float], body_rate: list[float], dt: float
    ) -> tuple[float, float, float]:
        """Body torques (N m): PI on the inertia-scaled rate error plus the gyroscopic term.

        The integral is kept as a torque, body frame, clamped to ``rate_integral_limit_nm``;
        it integrates only on axes the last mix did not limit (conditional integration).
        """
        cfg = self.cfg
        rate_x, rate_y, rate_z = rates
        wx, wy, wz = body_rate
        jx, jy, jz = self._inertia_f
        ex, ey, ez = rate_x - wx, rate_y - wy, rate_z - wz
        ix, iy, iz = self._rate_integral_nm
        if cfg.rate_ki > 0.0:
            ki_dt = cfg.rate_ki * dt
            lx, ly, lz = cfg.rate_integral_limit_nm
            if not self.saturated:
                ix = min(lx, max(-lx, ix + jx * ki_dt * ex))
                iy = min(ly, max(-ly, iy + jy * ki_dt * ey))
            if not (self.saturated or self.yaw_limited):
                iz = min(lz, max(-lz, iz + jz * ki_dt * ez))
            self._rate_integral_nm = [ix, iy, iz]
        k = cfg.rate_kp
        tx = jx * k * ex + ix + (wy * jz * wz - wz * jy * wy)
        ty = jy * k * ey + iy + (wz * jx * wx - wx * jz * wz)
        tz = jz * k * ez + iz + (wx * jy * wy - wy * jx * wx)
        return tx, ty, tz

    def _mix_to_rotor_speeds(
        self, collective: float, tx: float, ty: float, tz: float
    ) -> np.ndarray:
        """Allocate thrust and torques to the rotors, yaw last.

        Yaw authority of a quadrotor is small (reaction torque is ~1.6 % of thrust per metre), so
        a full yaw demand would saturate rotors and cost roll/pitch control. Yaw torque is cut to
        what the rotors have left after thrust, roll and pitch; what still does not fit is clipped.
        """
        base = (self._mix[:, :3] @ (collective, tx, ty)).tolist()
        yaw_col = self._mix_yaw
        lo, hi = self._thrust_min, self._thrust_max
        limit = abs(tz)
        for b, m in zip(base, yaw_col, strict=True):
            room = (hi - b) if m * tz > 0 else (b - lo)
            limit = min(limit, max(room, 0.0) / abs(m))
        self.yaw_limited = limit < abs(tz)
        tz = math.copysign(limit, tz)
        thrusts = np.array([b + tz * m for b, m in zip(base, yaw_col, strict=True)])
        clipped = np.clip(thrusts, lo, hi)
        # thrust, roll or pitch did not fit (a yaw cut alone is not a saturation)
        self.saturated = bool(np.abs(clipped - thrusts).max() > 1e-9 * hi)
        return np.sqrt(clipped / self.vehicle.thrust_coeff)
