"""Altitude hold on the sensors: take off and hover on the sonar + IMU altitude filter."""

from __future__ import annotations

import numpy as np

from slam_uav.config import Config
from slam_uav.sim.altitude_filter import AltitudeFilter
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.rate import RateTimer
from slam_uav.sim.simulator import Simulator
from slam_uav.types import PositionCommand
from slam_uav.world.world_spec import load_world_spec


def test_sonar_altitude_hold_within_2cm():
    cfg = Config()
    spec = load_world_spec("small")
    with Simulator(spec, cfg, 0, seed=1) as sim:
        g = cfg.physics.gravity_mps2
        ctrl = FlightController(cfg.controller, sim.quad.params, g)
        alt = AltitudeFilter(
            sim.quad.sonar_offset_m,
            cfg.sonar.range_noise_std_m,
            cfg.imu.accel_noise_std_mps2,
            cfg.imu.accel_bias_rw_mps2_sqrts,
            g,
            float(sim.state.position_m[2]),
        )
        timer = RateTimer(cfg.controller.rate_hz, cfg.physics.rate_hz)
        start = spec.starts[0]
        sp = PositionCommand(start.x, start.y, 1.0, start.yaw_rad)
        gyro = np.zeros(3)
        z_true, z_est = [], []
        for _ in range(int(12 * cfg.physics.rate_hz)):
            out = sim.step()
            if out.imu is not None:
                gyro = out.imu.angular_rate_rps
                alt.predict(out.imu.specific_force_mps2, out.rotation, 1 / cfg.imu.rate_hz)
            if out.altitude is not None:
                alt.update_sonar(out.altitude.range_m, out.rotation)
            if timer.due(out.step):
                s = out.truth
                state = FlightState(
                    np.array([s.position_m[0], s.position_m[1], alt.altitude_m]),
                    np.array([s.velocity_mps[0], s.velocity_mps[1], alt.vertical_speed_mps]),
                    out.rotation,
                    gyro,
                )
                sim.command_rotor_speeds(ctrl.update(sp, state, 1 / timer.actual_rate_hz))
            z_true.append(out.truth.position_m[2])
            z_est.append(alt.altitude_m)
    z_true = np.array(z_true)
    hover = z_true[int(6 * cfg.physics.rate_hz) :]
    assert np.abs(hover - 1.0).max() < 0.02
    assert np.abs(np.array(z_est)[-len(hover) :] - hover).max() < 0.02
    assert z_true[: cfg.physics.rate_hz // 2].max() < 0.4  # it really started on the floor
