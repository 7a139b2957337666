"""The vehicle: URDF consistency and the rotor/drag force model in pybullet."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import QuadrotorConfig
from slam_uav.sim.airframe import ROTOR_LINKS, Airframe, quadrotor_urdf_text
from slam_uav.sim.quadrotor import Quadrotor, quat_to_matrix
from slam_uav.world.world_spec import worlds_dir

HZ = 240


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setTimeStep(1 / HZ, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def make(cid, cfg=None, z=5.0):
    return Quadrotor(
        cid, worlds_dir() / "quadrotor.urdf", cfg or QuadrotorConfig(), HZ, (0, 0, z), 0.0
    )


def run(cid, quad, omega, seconds):
    quad.command_rotor_speeds(np.asarray(omega, dtype=float))
    for k in range(int(seconds * HZ)):
        s = quad.read_state(k / HZ)
        quad.apply_forces(s, quat_to_matrix(s.quaternion_xyzw))
        p.stepSimulation(physicsClientId=cid)
    return quad.read_state(seconds)


def test_committed_vehicle_urdf_is_up_to_date():
    committed = (worlds_dir() / "quadrotor.urdf").read_text()
    assert committed == quadrotor_urdf_text(), "run python tools/build_worlds.py"


def test_mass_and_inertia_are_consistent(client):
    frame = Airframe()
    quad = make(client)
    assert quad.params.mass_kg == pytest.approx(1.5, abs=0.01)
    ixx, iyy, izz = quad.params.inertia_diag_kgm2
    assert np.allclose([ixx, iyy, izz], np.diag(frame.inertia_about_com()), rtol=1e-4)
    # a physical inertia obeys the triangle inequalities; a flat X frame has Izz the largest
    assert ixx + iyy > izz and ixx + izz > iyy and iyy + izz > ixx
    assert izz > max(ixx, iyy)
    assert abs(frame.center_of_mass()[:2]).max() < 1e-9


def test_rotors_are_found_by_name(client):
    quad = make(client)
    hubs = quad.params.rotor_positions_body_m
    assert hubs.shape == (4, 3)
    assert np.allclose(np.hypot(hubs[:, 0], hubs[:, 1]), Airframe().arm_length_m, atol=1e-6)
    assert sorted(quad.params.rotor_spin_ccw) == [-1, -1, 1, 1]
    assert set(ROTOR_LINKS) <= set(quad.link_index)


def test_hover_thrust_balances_gravity(client):
    cfg = QuadrotorConfig()
    quad = make(client, cfg)
    w = np.sqrt(quad.params.mass_kg * 9.81 / 4 / cfg.thrust_coeff_n_per_rad2s2)
    quad.rotor_speeds_rads[:] = w  # motors already spun up
    s = run(client, quad, [w] * 4, 1.0)
    assert abs(s.position_m[2] - 5.0) < 1e-3
    assert np.abs(s.angular_velocity_rps).max() < 1e-6


def test_no_hidden_damping_free_fall(client):
    """Rotors at idle and no drag: the fall is ballistic (pybullet's default damping is off)."""
    cfg = QuadrotorConfig(linear_drag_n_per_mps=[0.0, 0.0, 0.0], rotor_speed_min_rads=0.0)
    quad = make(client, cfg, z=50.0)
    s = run(client, quad, [0.0] * 4, 2.0)
    assert s.velocity_mps[2] == pytest.approx(-9.81 * 2.0, rel=2e-3)


def test_linear_drag_terminal_speed(client):
    """Falling with idle rotors, vertical speed settles where drag equals weight."""
    cfg = QuadrotorConfig(rotor_speed_min_rads=0.0)
    quad = make(client, cfg, z=400.0)
    s = run(client, quad, [0.0] * 4, 40.0)
    terminal = quad.params.mass_kg * 9.81 / cfg.linear_drag_n_per_mps[2]
    assert -s.velocity_mps[2] == pytest.approx(terminal, rel=0.02)


def test_reaction_torque_yaws_against_the_faster_rotors(client):
    cfg = QuadrotorConfig()
    quad = make(client, cfg)
    w = np.sqrt(quad.params.mass_kg * 9.81 / 4 / cfg.thrust_coeff_n_per_rad2s2)
    spins = quad.params.rotor_spin_ccw
    omega = np.where(spins > 0, w * 1.05, w * 0.95)  # counter-clockwise rotors faster
    quad.rotor_speeds_rads[:] = omega
    s = run(client, quad, omega, 0.5)
    assert s.angular_velocity_rps[2] < -0.05  # the body turns clockwise
    assert np.abs(s.angular_velocity_rps[:2]).max() < 1e-3


def test_motor_lag_is_first_order(client):
    cfg = QuadrotorConfig()
    quad = make(client, cfg)
    target = 800.0
    quad.rotor_speeds_rads[:] = cfg.rotor_speed_min_rads
    run(client, quad, [target] * 4, cfg.motor_time_constant_s)
    expected = target + (cfg.rotor_speed_min_rads - target) * np.exp(-1.0)
    assert quad.rotor_speeds_rads[0] == pytest.approx(expected, rel=0.03)


def test_commands_are_clipped_to_rotor_limits(client):
    cfg = QuadrotorConfig()
    quad = make(client, cfg)
    quad.command_rotor_speeds(np.array([5000.0, -3.0, 500.0, 1e9]))
    for k in range(HZ):
        s = quad.read_state(k / HZ)
        quad.apply_forces(s, quat_to_matrix(s.quaternion_xyzw))
    assert quad.rotor_speeds_rads.max() <= cfg.rotor_speed_max_rads
    assert quad.rotor_speeds_rads.min() >= cfg.rotor_speed_min_rads
