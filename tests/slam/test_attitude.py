"""AttitudeFilter: convergence to the accelerometer, gyro bias, manoeuvres, gating."""

import math

import numpy as np
import pytest

from slam_uav.slam.attitude import AttitudeFilter, rotation_level
from slam_uav.types import ImuSample

G = 9.81
RATE_HZ = 120.0
DT = 1.0 / RATE_HZ


def specific_force(roll: float, pitch: float, accel_world=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Body-frame specific force of a vehicle at (roll, pitch), yaw 0, accelerating."""
    return rotation_level(roll, pitch).T @ (np.asarray(accel_world) + [0.0, 0.0, G])


def feed(flt: AttitudeFilter, seconds: float, force, rate=(0.0, 0.0, 0.0), t0: float = 0.0):
    """Feed constant samples for ``seconds``; returns the time after the last one."""
    n = round(seconds * RATE_HZ)
    f, w = np.asarray(force, dtype=float), np.asarray(rate, dtype=float)
    for k in range(n):
        flt.update(ImuSample(t0 + k * DT, f, w))
    return t0 + n * DT


@pytest.mark.parametrize("bias_tau", [None, 30.0])
def test_static_tilt_converges_from_level(bias_tau):
    flt = AttitudeFilter(2.0, bias_time_constant_s=bias_tau, align_on_first_sample=False)
    roll, pitch = math.radians(5.0), math.radians(-3.0)
    f = specific_force(roll, pitch)
    t = feed(flt, 1.0, f)
    r1, _ = flt.roll_pitch()
    assert 0.3 * roll < r1 < 0.5 * roll  # first order: 1 - exp(-1 s / 2 s) = 0.39
    # proportional only: 10 time constants; with the bias integral its slow mode must settle
    feed(flt, 20.0 if bias_tau is None else 150.0, f, t0=t)
    r, p = flt.roll_pitch()
    assert r == pytest.approx(roll, abs=math.radians(0.05))
    assert p == pytest.approx(pitch, abs=math.radians(0.05))


def test_first_sample_aligns_and_level_rotation_levels_gravity():
    flt = AttitudeFilter()
    f = specific_force(math.radians(5.0), math.radians(2.0))
    flt.update(ImuSample(0.0, f, np.zeros(3)))
    r, p = flt.roll_pitch()
    assert r == pytest.approx(math.radians(5.0), abs=1e-9)
    assert p == pytest.approx(math.radians(2.0), abs=1e-9)
    np.testing.assert_allclose(flt.rotation_level() @ f, [0.0, 0.0, G], atol=1e-9)


def test_gyro_integration_tracks_rotation():
    flt = AttitudeFilter()
    flt.update(ImuSample(0.0, specific_force(0.0, 0.0), np.zeros(3)))
    feed(flt, 2.0, specific_force(0.0, 0.0), rate=(0.0, 0.0, 0.5), t0=DT)
    assert flt.yaw() == pytest.approx(1.0, abs=0.01)
    assert max(abs(a) for a in flt.roll_pitch()) < 1e-6


def test_swaying_vehicle_is_tracked():
    """Roll oscillating 5 deg at 0.5 Hz with a consistent gyro and accelerometer."""
    flt = AttitudeFilter()
    amp, w = math.radians(5.0), 2 * math.pi * 0.5
    errors = []
    for k in range(round(10 * RATE_HZ)):
        t = k * DT
        roll = amp * math.sin(w * t)
        rate = np.array([amp * w * math.cos(w * t), 0.0, 0.0])
        flt.update(ImuSample(t, specific_force(roll, 0.0), rate))
        errors.append(flt.roll_pitch()[0] - roll)
    assert np.max(np.abs(errors)) < math.radians(0.2)


@pytest.mark.parametrize("bias_tau", [30.0, None])
def test_constant_gyro_bias_gives_bounded_error(bias_tau):
    bias = np.array([0.01, -0.008, 0.0])  # rad/s, large for a MEMS gyro at rest
    tau = 2.0
    flt = AttitudeFilter(time_constant_s=tau, bias_time_constant_s=bias_tau)
    f = specific_force(0.0, 0.0)
    errs = []
    t = 0.0
    for _ in range(60):  # 120 s
        t = feed(flt, 2.0, f, rate=bias, t0=t)
        errs.append(math.hypot(*flt.roll_pitch()))
    # without the accelerometer the tilt would reach |bias| * 120 s = 1.2 rad
    steady = float(np.linalg.norm(bias[:2])) * tau  # proportional-only steady error, rad
    assert max(errs) < 1.2 * steady
    if bias_tau is None:
        assert errs[-1] == pytest.approx(steady, rel=0.05)
    else:
        assert errs[-1] < 0.1 * steady  # the integral has learnt the bias
        np.testing.assert_allclose(flt.gyro_bias_rps[:2], bias[:2], atol=1e-3)


def test_manoeuvre_moves_estimate_slowly():
    """Accelerating at 1 m/s^2 tilted 5.8 deg: the accelerometer reads thrust along body z
    ("level"), the truth stays tilted; the estimate may only creep towards level."""
    a = 1.0
    pitch = math.atan2(a, G)
    flt = AttitudeFilter(time_constant_s=2.0)
    thrust_only = np.array([0.0, 0.0, math.hypot(a, G)])
    flt.update(ImuSample(0.0, specific_force(0.0, pitch), np.zeros(3)))  # aligned in hover
    feed(flt, 1.0, thrust_only, t0=DT)
    _, p = flt.roll_pitch()
    assert 0.5 * pitch < p < 0.75 * pitch  # exp(-1 s / 2 s) = 0.61 of the tilt remains
    assert flt.accel_accepted
    # the 5.8 deg disagreement is above the anti-windup limit: no bogus gyro bias is learnt
    np.testing.assert_array_equal(flt.gyro_bias_rps, 0.0)


def test_gate_rejects_large_specific_force():
    flt = AttitudeFilter()
    tilt = math.radians(4.0)
    flt.update(ImuSample(0.0, specific_force(tilt, 0.0), np.zeros(3)))
    hard = np.array([0.0, 0.0, 1.3 * G])  # a bump or hard climb: 30 % over g
    feed(flt, 3.0, hard, t0=DT)
    assert not flt.accel_accepted
    assert flt.roll_pitch()[0] == pytest.approx(tilt, abs=1e-9)


def test_reset_and_bad_arguments():
    flt = AttitudeFilter()
    feed(flt, 0.5, specific_force(0.1, 0.0))
    flt.reset()
    assert not flt.initialised and flt.roll_pitch() == (0.0, 0.0)
    with pytest.raises(ValueError):
        AttitudeFilter(time_constant_s=0.0)
    with pytest.raises(ValueError):
        AttitudeFilter(bias_time_constant_s=-1.0)
