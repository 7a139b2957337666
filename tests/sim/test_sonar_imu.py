"""Sonar altimeter and IMU."""

import math

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from slam_uav.config import ImuConfig, SonarConfig
from slam_uav.sim.collision_groups import VEHICLE_GROUP, VEHICLE_MASK
from slam_uav.sim.imu import AccelerationEstimator, Imu
from slam_uav.sim.sonar import Sonar

G = 9.81


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def box(cid, center, half_extents, mass=0.0):
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents, physicsClientId=cid)
    return p.createMultiBody(mass, shape, basePosition=center, physicsClientId=cid)


def floor_with_table(cid):
    box(cid, [0.0, 0.0, -0.1], [20.0, 20.0, 0.1])  # floor top at z = 0
    box(cid, [3.0, 0.0, 0.2], [0.5, 0.5, 0.2])  # box top at z = 0.4


def sonar(cid, seed=0, **kw):
    return Sonar(cid, SonarConfig(**kw), np.random.default_rng(seed))


# ---------------------------------------------------------------- sonar


def test_sonar_over_floor_and_box(client):
    floor_with_table(client)
    s = sonar(client)
    over_floor = [s.measure(k, [0.0, 0.0, 1.0], np.eye(3)).range_m for k in range(400)]
    over_box = [s.measure(k, [3.0, 0.0, 1.0], np.eye(3)).range_m for k in range(400)]
    sd = 0.005
    assert np.mean(over_floor) == pytest.approx(1.0, abs=4 * sd / 20)
    assert np.mean(over_box) == pytest.approx(0.6, abs=4 * sd / 20)
    assert np.std(over_floor) == pytest.approx(sd, rel=0.15)
    assert np.max(np.abs(np.array(over_box) - 0.6)) < 5 * sd


def test_sonar_measures_along_tilted_axis(client):
    floor_with_table(client)
    s = sonar(client, range_noise_std_m=0.0)
    roll = math.radians(15.0)
    rot = Rotation.from_euler("x", roll).as_matrix()
    r = s.measure(0.0, [0.0, 0.0, 1.0], rot).range_m
    assert r == pytest.approx(1.0 / math.cos(roll), abs=1e-9)


def test_sonar_out_of_range_is_inf_and_close_is_min(client):
    floor_with_table(client)
    s = sonar(client, range_max_m=4.0, range_noise_std_m=0.0)
    assert math.isinf(s.measure(0.0, [0.0, 0.0, 4.5], np.eye(3)).range_m)
    assert s.measure(0.0, [0.0, 0.0, 3.9], np.eye(3)).range_m == pytest.approx(3.9)
    assert s.measure(0.0, [0.0, 0.0, 0.01], np.eye(3)).range_m == pytest.approx(0.03)
    upside_down = Rotation.from_euler("x", 180, degrees=True).as_matrix()
    assert math.isinf(s.measure(0.0, [0.0, 0.0, 1.0], upside_down).range_m)


def test_sonar_ignores_vehicle(client):
    floor_with_table(client)
    body = box(client, [0.0, 0.0, 0.9], [0.2, 0.2, 0.05], mass=1.0)  # right under the sensor
    p.setCollisionFilterGroupMask(body, -1, VEHICLE_GROUP, VEHICLE_MASK, physicsClientId=client)
    s = sonar(client, range_noise_std_m=0.0)
    assert s.measure(0.0, [0.0, 0.0, 1.0], np.eye(3)).range_m == pytest.approx(1.0)


def test_sonar_determinism(client):
    floor_with_table(client)
    sa, sb, sc = sonar(client, seed=1), sonar(client, seed=1), sonar(client, seed=2)
    ra = [sa.measure(k, [0.0, 0.0, 1.0], np.eye(3)).range_m for k in range(50)]
    rb = [sb.measure(k, [0.0, 0.0, 1.0], np.eye(3)).range_m for k in range(50)]
    rc = [sc.measure(k, [0.0, 0.0, 1.0], np.eye(3)).range_m for k in range(50)]
    assert ra == rb
    assert ra != rc
    assert len(set(ra)) > 40


# ---------------------------------------------------------------- IMU


def imu(seed=0, **kw):
    return Imu(ImuConfig(**kw), np.random.default_rng(seed), G, 240)


def run_imu(unit, n, rot=None):
    rot = np.eye(3) if rot is None else rot
    acc, omega = np.zeros(3), np.zeros(3)
    samples = [unit.sample(k * unit.dt_s, rot, acc, omega) for k in range(n)]
    f = np.array([s.specific_force_mps2 for s in samples])
    w = np.array([s.angular_rate_rps for s in samples])
    return f, w


def test_imu_at_rest_reads_plus_g():
    unit = imu(accel_bias_rw_mps2_sqrts=0.0, gyro_bias_rw_rps_sqrts=0.0)
    f, w = run_imu(unit, 2000)
    n = len(f)
    np.testing.assert_allclose(f.mean(axis=0), [0.0, 0.0, G], atol=4 * 0.05 / math.sqrt(n))
    np.testing.assert_allclose(f.std(axis=0), 0.05, rtol=0.1)
    np.testing.assert_allclose(w.mean(axis=0), 0.0, atol=4 * 0.003 / math.sqrt(n))
    np.testing.assert_allclose(w.std(axis=0), 0.003, rtol=0.1)


def test_imu_rotated_body_reads_rotated_gravity_and_rates():
    rot = Rotation.from_euler("xyz", [30, -20, 75], degrees=True).as_matrix()
    omega = np.array([0.1, -0.3, 0.5])
    acc = np.array([0.5, 0.0, -1.0])
    unit = imu(
        accel_noise_std_mps2=0.0,
        gyro_noise_std_rps=0.0,
        accel_bias_rw_mps2_sqrts=0.0,
        gyro_bias_rw_rps_sqrts=0.0,
    )
    s = unit.sample(0.0, rot, acc, omega)
    np.testing.assert_allclose(s.specific_force_mps2, rot.T @ (acc + [0, 0, G]), atol=1e-12)
    np.testing.assert_allclose(s.angular_rate_rps, rot.T @ omega, atol=1e-12)
    roll90 = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    s = unit.sample(0.0, roll90, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(s.specific_force_mps2, [0.0, G, 0.0], atol=1e-12)
    # free fall reads zero specific force
    s = unit.sample(0.0, rot, np.array([0.0, 0.0, -G]), np.zeros(3))
    np.testing.assert_allclose(s.specific_force_mps2, 0.0, atol=1e-12)


def test_imu_bias_random_walk_grows_like_sqrt_t():
    rw_a, rw_g = 0.02, 0.005
    n1, n4 = 120, 480  # 1 s and 4 s at 120 Hz
    bias_a = {n1: [], n4: []}
    bias_g = {n1: [], n4: []}
    for seed in range(60):
        unit = imu(
            seed=seed,
            accel_noise_std_mps2=0.0,
            gyro_noise_std_rps=0.0,
            accel_bias_rw_mps2_sqrts=rw_a,
            gyro_bias_rw_rps_sqrts=rw_g,
        )
        assert unit.dt_s == pytest.approx(1 / 120)
        f, w = run_imu(unit, n4)
        for n in (n1, n4):
            bias_a[n].extend(f[n - 1] - [0.0, 0.0, G])
            bias_g[n].extend(w[n - 1])
        np.testing.assert_allclose(unit.accel_bias_mps2, f[-1] - [0.0, 0.0, G], atol=1e-12)
        np.testing.assert_allclose(unit.gyro_bias_rps, w[-1], atol=1e-12)
    for n in (n1, n4):
        t = n / 120
        assert np.std(bias_a[n]) == pytest.approx(rw_a * math.sqrt(t), rel=0.2)
        assert np.std(bias_g[n]) == pytest.approx(rw_g * math.sqrt(t), rel=0.2)
    ratio = np.std(bias_a[n4]) / np.std(bias_a[n1])
    assert 1.6 < ratio < 2.4


def test_imu_period_follows_physics_clock():
    unit = Imu(ImuConfig(rate_hz=100.0), np.random.default_rng(0), G, 240)
    assert unit.timer.period_steps == 2
    assert unit.dt_s == pytest.approx(1 / 120)


def test_imu_determinism():
    rot = Rotation.from_euler("z", 40, degrees=True).as_matrix()
    fa, wa = run_imu(imu(seed=9), 100, rot)
    fb, wb = run_imu(imu(seed=9), 100, rot)
    fc, _ = run_imu(imu(seed=10), 100, rot)
    np.testing.assert_array_equal(fa, fb)
    np.testing.assert_array_equal(wa, wb)
    assert not np.array_equal(fa, fc)
    assert np.all(np.isfinite(fa)) and np.all(np.isfinite(wa))


def test_acceleration_estimator_on_falling_body(client):
    p.setGravity(0, 0, -G, physicsClientId=client)
    body = box(client, [0.0, 0.0, 10.0], [0.1, 0.1, 0.1], mass=1.0)
    p.changeDynamics(body, -1, linearDamping=0.0, physicsClientId=client)
    est = AccelerationEstimator(240)
    v0, _ = p.getBaseVelocity(body, physicsClientId=client)
    np.testing.assert_array_equal(est.update(v0), 0.0)  # first call: no history
    for _ in range(10):
        p.stepSimulation(physicsClientId=client)
        v, _ = p.getBaseVelocity(body, physicsClientId=client)
        a = est.update(v)
    np.testing.assert_allclose(a, [0.0, 0.0, -G], atol=1e-6)
    unit = imu(accel_noise_std_mps2=0.0, accel_bias_rw_mps2_sqrts=0.0)
    s = unit.sample(0.0, np.eye(3), a, np.zeros(3))
    np.testing.assert_allclose(s.specific_force_mps2, 0.0, atol=1e-6)  # free fall
    est.reset()
    np.testing.assert_array_equal(est.accel_world, 0.0)
