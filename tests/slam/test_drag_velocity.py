"""The rotor-drag velocity (slam/drag_velocity.py) against the simulated airframe's truth.

The simulator's accelerometer reads the specific force of pybullet's motion (thrust along
body z plus the linear drag, with noise); in flight toward generated targets the velocity
recovered from it must follow the true horizontal velocity, where a levelled integration of
the same accelerometer with a tilted attitude would not."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import load_config
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.simulator import Simulator
from slam_uav.slam.drag_velocity import drag_velocity_level
from slam_uav.types import PositionCommand
from slam_uav.world.world_source import resolve_world


def fly(seed: int, target_xy: np.ndarray, seconds: float = 6.0):
    """Fly the small world's start 0 toward ``target_xy`` on the true state; per IMU sample
    the drag velocity (level frame from the TRUE attitude) and the true level-frame
    horizontal velocity."""
    cfg = load_config(None, ["lidar.ray_worker=false"])
    with Simulator(resolve_world("small"), cfg, 0, seed=seed) as sim:
        quad = sim.quad
        drag = np.asarray(cfg.quadrotor.linear_drag_n_per_mps[:2]) / quad.params.mass_kg
        ctrl = FlightController(cfg.controller, quad.params, cfg.physics.gravity_mps2)
        start = sim.step().truth.position_m
        goal = PositionCommand(start[0] + target_xy[0], start[1] + target_xy[1], 1.0)
        est, true = [], []
        for _ in range(int(seconds * cfg.physics.rate_hz)):
            out = sim.step()
            assert out.t < 1.0 or not out.contacts  # free flight after take-off: drag alone
            tr, rot = out.truth, out.rotation
            state = FlightState(
                tr.position_m, tr.velocity_mps, rot, rot.T @ tr.angular_velocity_rps
            )
            sim.command_rotor_speeds(ctrl.update(goal, state, 1.0 / cfg.physics.rate_hz))
            if out.imu is None or out.t < 1.0:
                continue
            yaw = np.arctan2(rot[1, 0], rot[0, 0])
            c, s = np.cos(yaw), np.sin(yaw)
            level = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rot
            v_level = level @ (rot.T @ tr.velocity_mps)
            est.append(drag_velocity_level(out.imu.specific_force_mps2, level, drag, v_level[2]))
            true.append(v_level[:2])
        return np.array(est), np.array(true)


@pytest.mark.parametrize("seed", range(4))
def test_the_drag_velocity_follows_the_true_velocity_in_flight(seed):
    """Flights of 0.3-1.5 m from the small world's start 0 (x 1.5 m from the west wall, in
    free space). Measured on 6 seeds: 0.5 s means within 0.065-0.10 m/s of the truth
    (accelerometer noise x m / c ~ 0.24 m/s per sample, and the rotors' lag in hard
    braking), 0.03-0.05 m/s RMS, at speeds up to 1 m/s."""
    rng = np.random.default_rng(seed)
    target = np.array([rng.uniform(0.3, 1.5), rng.uniform(-0.8, 0.8)])
    est, true = fly(seed, target)
    assert np.abs(true).max() > 0.2  # it flew
    k = 60  # 0.5 s of IMU samples: one sample is noisy, a mean is not
    n = len(est) // k * k
    err = est[:n].reshape(-1, k, 2).mean(axis=1) - true[:n].reshape(-1, k, 2).mean(axis=1)
    assert np.abs(err).max() < 0.15
    assert np.sqrt(np.mean(err**2)) < 0.07
