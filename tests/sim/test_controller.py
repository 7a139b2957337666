"""Flight controller on the real pybullet vehicle: hover, position step, rotor limits.

The vehicle is the generated quadrotor URDF over a floor box; the controller gets the true
state here (the mission gives it sonar altitude and IMU rates) so the test isolates the loops.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import Config
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.quadrotor import Quadrotor, quat_to_matrix
from slam_uav.types import PositionCommand, VelocityCommand
from slam_uav.world.world_spec import worlds_dir

HZ = 240


@pytest.fixture()
def vehicle():
    cfg = Config()
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -cfg.physics.gravity_mps2, physicsClientId=cid)
    p.setTimeStep(1 / HZ, physicsClientId=cid)
    floor = p.createCollisionShape(p.GEOM_BOX, halfExtents=[30, 30, 0.05], physicsClientId=cid)
    p.createMultiBody(0, floor, basePosition=[0, 0, -0.05], physicsClientId=cid)
    quad = Quadrotor(cid, worlds_dir() / cfg.quadrotor.urdf, cfg.quadrotor, HZ, (0, 0, 1.0), 0.4)
    ctrl = FlightController(cfg.controller, quad.params, cfg.physics.gravity_mps2)
    yield cid, quad, ctrl
    p.disconnect(cid)


def fly(cid, quad, ctrl, setpoint_at, seconds):
    """Run the closed loop (controller at its configured rate, zero-order hold between);
    returns (t, position (N,3), yaw (N,), rotor commands (N,4)) at the physics rate."""
    every = round(HZ / ctrl.cfg.rate_hz)
    ts, xyz, yaw, cmds = [], [], [], []
    omega = np.zeros(4)
    for k in range(int(seconds * HZ)):
        t = k / HZ
        s = quad.read_state(t)
        rot = quat_to_matrix(s.quaternion_xyzw)
        if k % every == 0:
            fs = FlightState(s.position_m, s.velocity_mps, rot, rot.T @ s.angular_velocity_rps)
            omega = ctrl.update(setpoint_at(t), fs, every / HZ)
            quad.command_rotor_speeds(omega)
        quad.apply_forces(s, rot)
        p.stepSimulation(physicsClientId=cid)
        ts.append(t)
        xyz.append(s.position_m)
        yaw.append(np.arctan2(rot[1, 0], rot[0, 0]))
        cmds.append(omega)
    return np.array(ts), np.array(xyz), np.array(yaw), np.array(cmds)


def test_hover_holds_within_2cm(vehicle):
    cid, quad, ctrl = vehicle
    t, xyz, _, cmds = fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0), 8.0)
    steady = t > 3.0
    err = np.linalg.norm(xyz[steady] - [0.0, 0.0, 1.0], axis=1)
    assert err.max() < 0.02
    hover_w = np.sqrt(quad.params.mass_kg * 9.81 / 4 / quad.params.thrust_coeff)
    assert np.allclose(cmds[-1], hover_w, rtol=0.05)


def test_position_step_settles_in_3s_without_overshoot(vehicle):
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0), 4.0)
    t, xyz, _, _ = fly(cid, quad, ctrl, lambda t: PositionCommand(2.0, 0.0, 1.0), 6.0)
    x = xyz[:, 0]
    overshoot = (x.max() - 2.0) / 2.0
    assert overshoot < 0.10
    outside = np.nonzero(np.abs(x - 2.0) > 0.05 * 2.0)[0]
    settle_time = t[outside[-1] + 1] if len(outside) else 0.0
    assert settle_time < 3.0
    assert np.abs(xyz[:, 2] - 1.0).max() < 0.05  # altitude held during the manoeuvre
    assert abs(xyz[-1, 1]) < 0.02


def test_rotor_commands_stay_within_limits(vehicle):
    cid, quad, ctrl = vehicle
    prm = quad.params

    def aggressive(t):
        return PositionCommand(8.0 * np.sign(np.sin(t)), 3.0, 1.5 if t % 4 < 2 else 0.7)

    _, xyz, _, cmds = fly(cid, quad, ctrl, aggressive, 8.0)
    assert cmds.min() >= prm.rotor_speed_min_rads - 1e-9
    assert cmds.max() <= prm.rotor_speed_max_rads + 1e-9
    assert xyz[:, 2].min() > 0.3  # still flying


def test_velocity_command_body_frame_and_yaw_rate(vehicle):
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.0), 4.0)
    # 0.5 m/s forward in the body frame at heading 0 moves along world +x
    _, xyz, _, _ = fly(cid, quad, ctrl, lambda t: VelocityCommand(0.5, 0.0, 1.0, 0.0, "body"), 4.0)
    vx = np.diff(xyz[-HZ:, 0]).mean() * HZ
    assert vx == pytest.approx(0.5, abs=0.05)
    assert abs(np.diff(xyz[-HZ:, 1]).mean() * HZ) < 0.05
    # a yaw rate command turns the vehicle counter-clockwise at about that rate
    _, _, yaw, _ = fly(cid, quad, ctrl, lambda t: VelocityCommand(0.0, 0.0, 1.0, 0.5), 3.0)
    rate = np.diff(np.unwrap(yaw[-HZ:])).mean() * HZ
    assert rate == pytest.approx(0.5, abs=0.08)


def test_large_yaw_demand_keeps_position_and_altitude(vehicle):
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.0), 4.0)
    _, xyz, yaw, cmds = fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 3.0), 5.0)
    assert abs(np.unwrap(yaw)[-1] - 3.0) < 0.05
    assert np.abs(xyz[:, 2] - 1.0).max() < 0.03
    assert np.hypot(xyz[:, 0], xyz[:, 1]).max() < 0.05
    assert not ctrl.saturated


@pytest.mark.parametrize("rotor", [0, 1])
def test_a_rotor_at_80_percent_thrust_leaves_no_steady_attitude_error(vehicle, rotor):
    """One rotor's thrust constant drops 20 % in hover: the rate integral takes over the
    roll/pitch torque it no longer gives (about 0.12 N m), so the attitude error goes to zero
    and the vehicle stays put, also through a yaw turn (the imbalance is body-fixed). Rate P
    alone (rate_ki 0) kept a 4.8 deg attitude error, drifted 0.26 m and 0.4 m in the turn;
    with the integral (measured): 0.07 m at the onset, 0.015 m after 2 s, 0.02 m in the turn."""
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.4), 3.0)
    loss = [0.0] * 4
    loss[rotor] = 0.2
    quad.set_disturbance(loss, [0.0, 0.0, 0.0])
    t, xyz, _, _ = fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.4), 6.0)
    drift = np.hypot(xyz[:, 0], xyz[:, 1])
    assert drift.max() < 0.1
    assert drift[t > 2.0].max() < 0.03
    assert np.degrees(ctrl.tilt_error_rad) < 0.1
    assert abs(ctrl._rate_integral_nm[0]) == pytest.approx(0.12, abs=0.03)
    # 5 % of the total thrust lost: the vertical PI recovers a dip of about 5 cm
    assert np.abs(xyz[:, 2] - 1.0).max() < 0.07 and abs(xyz[-1, 2] - 1.0) < 0.01
    _, xyz, yaw, _ = fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 3.0), 5.0)
    assert abs(np.unwrap(yaw)[-1] - 3.0) < 0.05
    assert np.hypot(xyz[:, 0], xyz[:, 1]).max() < 0.05


def test_the_rate_integral_is_bounded_and_frozen_while_saturated(vehicle):
    """Anti-windup: a rotor at 40 % thrust needs more roll/pitch torque than the bound, so the
    integral sits at ``rate_integral_limit_nm``; while the mixer clips it does not move."""
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.0), 2.0)
    quad.set_disturbance([0.6, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.0), 2.0)
    lx, ly, lz = ctrl.cfg.rate_integral_limit_nm
    ix, iy, iz = ctrl._rate_integral_nm
    assert abs(ix) <= lx + 1e-12 and abs(iy) <= ly + 1e-12 and abs(iz) <= lz + 1e-12
    assert max(abs(ix), abs(iy)) == pytest.approx(lx)
    ctrl.saturated = True
    before = list(ctrl._rate_integral_nm)
    s = quad.read_state(0.0)
    rot = quat_to_matrix(s.quaternion_xyzw)
    fs = FlightState(s.position_m, s.velocity_mps, rot, rot.T @ s.angular_velocity_rps + 1.0)
    ctrl._body_torques((0.0, 0.0, 0.0), fs.body_rate_rps.tolist(), 0.01)
    assert ctrl._rate_integral_nm == before


def test_a_step_in_crosswind_is_taken_out_of_the_velocity(vehicle):
    """Flying 0.5 m/s along +x, a 3 m/s wind along +y starts: the drag (0.75 N) pushes the
    vehicle sideways until the velocity PI's integral holds it (1.06 of its 2.0 bound,
    vel_ki 0.4 1/s^2: a time constant of about vel_kp / vel_ki = 6 s). Measured: a peak
    error of 0.18 m/s, 0.04 m/s 10 s after the step."""
    cid, quad, ctrl = vehicle
    fly(cid, quad, ctrl, lambda t: PositionCommand(0.0, 0.0, 1.0, 0.0), 3.0)

    def along_x(t):
        return VelocityCommand(0.5, 0.0, 1.0, 0.0, "world")

    fly(cid, quad, ctrl, along_x, 3.0)
    quad.set_disturbance([0.0] * 4, [0.0, 3.0, 0.0])
    t, xyz, _, _ = fly(cid, quad, ctrl, along_x, 12.0)
    v = np.diff(xyz[:, :2], axis=0) * HZ
    err = np.hypot(v[:, 0] - 0.5, v[:, 1])
    assert 0.1 < err.max() < 0.25  # the step is felt, and held
    assert err[t[1:] > 10.0].max() < 0.06
    assert err[-HZ:].mean() < err[: 2 * HZ].mean() / 3
    assert abs(ctrl._vel_integral[1]) < 2.0  # inside its bound: no windup
    assert np.abs(xyz[:, 2] - 1.0).max() < 0.05
