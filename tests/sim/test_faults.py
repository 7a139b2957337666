"""Fault injection (issue 18): each fault acts in its window and only then, on what it acts on.

Sensor faults are checked against a clean run of the same seed: the faults draw from their own
stream, so outside a fault's window every message is the clean run's, bit for bit, and inside
it the difference is the fault's. Airframe faults are checked against their formulas in
pybullet: a degraded rotor's thrust ``(1 - f) kf w^2``, the drag ``-R diag(c) R^T (v - w)``.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from slam_uav.config import (
    AnchorOutageFault,
    CommsConfig,
    CommsLossFault,
    Config,
    WindFault,
    load_config,
    parse_fault,
)
from slam_uav.errors import UserError
from slam_uav.sim.controller import FlightController, FlightState
from slam_uav.sim.faults import FaultSchedule, GaussMarkov
from slam_uav.sim.quadrotor import Quadrotor, quat_to_matrix
from slam_uav.sim.radio import RadioChannel
from slam_uav.sim.simulator import Simulator
from slam_uav.types import PositionCommand
from slam_uav.world.world_source import resolve_world
from slam_uav.world.world_spec import worlds_dir

HZ = 240
SECONDS = 1.6
SENSOR_FAULTS = [
    "lidar_blackout@0.5:0.25",
    "anchor_outage@0.3:anchor_ids=0/1,duration_s=0.5",
    "uwb_multipath_burst@1.0:0.5",
    "lidar_degraded@1.0:0.5",
    "imu_bias_step@0.6:0/0/0.1,0.2/0/0,0.4",
    "sonar_dropout@0.8:0.4",
]


def fly_sim(faults, seconds=SECONDS, seed=1, rotor_rads=500.0, overrides=()):
    """Every step's output of vehicle 0 in the small world (rotors at ``rotor_rads``) and the
    fault records."""
    cfg = load_config(None, ["lidar.ray_worker=false", *overrides], faults)
    with Simulator(resolve_world("small"), cfg, 0, seed=seed) as sim:
        outs = []
        for _ in range(int(seconds * HZ)):
            sim.command_rotor_speeds(np.full(4, rotor_rads))
            outs.append(sim.step())
        return outs, (sim.faults.records() if sim.faults is not None else None)


@pytest.fixture(scope="module")
def runs():
    clean, _ = fly_sim([])
    faulty, records = fly_sim(SENSOR_FAULTS)
    return clean, faulty, {r["kind"]: r for r in records}


def within(t, t0, t1):
    return t0 <= t < t1


def epoch(msg):
    """A UWB epoch as comparable values (None: no epoch)."""
    return None if msg is None else [(r.t, r.anchor_id, r.range_m, r.los) for r in msg.ranges]


def imu(msg):
    return None if msg is None else (msg.t, *msg.specific_force_mps2, *msg.angular_rate_rps)


def test_lidar_blackout_delivers_no_scans_in_its_window_and_resumes(runs):
    clean, faulty, rec = runs
    counts = {"before": 0, "during": 0, "after": 0}
    for c, f in zip(clean, faulty, strict=True):
        if within(f.t, 0.5, 0.75):
            assert f.scan is None and f.lidar_origin_m is None
            counts["during"] += c.scan is not None  # what the clean run delivered meanwhile
        elif c.scan is not None:
            assert f.scan is not None
            counts["before" if f.t < 0.5 else "after"] += 1
            if not within(f.t, 1.0, 1.5):  # outside lidar_degraded too: the clean scan
                assert np.array_equal(f.scan.ranges_m, c.scan.ranges_m)
    assert counts["before"] >= 15 and counts["after"] >= 25
    assert rec["lidar_blackout"]["fired"] and rec["lidar_blackout"]["applied"] == counts["during"]


def test_anchor_outage_removes_exactly_its_anchors_in_its_window(runs):
    clean, faulty, rec = runs
    seen_out = 0
    for c, f in zip(clean, faulty, strict=True):
        if c.uwb is None:
            assert f.uwb is None
            continue
        ids_c = [r.anchor_id for r in c.uwb.ranges]
        ids_f = [r.anchor_id for r in f.uwb.ranges]
        if within(f.t, 0.3, 0.8):
            assert ids_f == [i for i in ids_c if i not in (0, 1)]
            seen_out += any(i in (0, 1) for i in ids_c)
        elif not within(f.t, 1.0, 1.5):  # outside the multipath burst: the clean epoch
            assert epoch(f.uwb) == epoch(c.uwb)
    assert seen_out >= 3  # the clean run had ranges from them then
    assert rec["anchor_outage"]["anchor_ids"] == [0, 1] and rec["anchor_outage"]["fired"]


def test_uwb_multipath_burst_only_lengthens_ranges_in_its_window(runs):
    clean, faulty, rec = runs
    excess, outliers = [], 0
    for c, f in zip(clean, faulty, strict=True):
        if c.uwb is None or not within(f.t, 1.0, 1.5):
            continue
        assert [r.anchor_id for r in f.uwb.ranges] == [r.anchor_id for r in c.uwb.ranges]
        for rc, rf in zip(c.uwb.ranges, f.uwb.ranges, strict=True):
            excess.append(rf.range_m - rc.range_m)
            outliers += rc.los and not rf.los
    excess = np.array(excess)
    assert excess.min() >= 0.3 - 1e-9  # bias_m on every range
    assert ((excess > 0.3 + 0.5 - 1e-9) | (np.abs(excess - 0.3) < 1e-9)).all()  # + U(0.5, 3)
    assert 0.1 < np.mean(excess > 0.31) < 0.6 and outliers > 0  # outlier_probability 0.3
    assert rec["uwb_multipath_burst"]["applied"] == 5  # 10 Hz for 0.5 s


def test_lidar_degraded_drops_beams_and_adds_short_returns(runs):
    clean, faulty, _ = runs
    dropped, finite, glints = 0, 0, 0
    for c, f in zip(clean, faulty, strict=True):
        if c.scan is None or not within(f.t, 1.0, 1.5):
            continue
        rc, rf = np.asarray(c.scan.ranges_m), np.asarray(f.scan.ranges_m)
        ok = np.isfinite(rc)
        finite += ok.sum()
        dropped += (ok & np.isinf(rf)).sum()
        changed = np.isfinite(rf) & (rf != rc)
        assert (rf[changed] < rc[changed]).all() and (rf[changed] <= 1.5).all()  # in front
        glints += changed.sum()
    assert dropped / finite == pytest.approx(0.3, abs=0.03)
    assert 0.005 < glints / finite < 0.03  # 0.02 of the beams, where the wall is beyond


def test_imu_bias_step_adds_its_bias_exactly_in_its_window(runs):
    clean, faulty, rec = runs
    n = 0
    for c, f in zip(clean, faulty, strict=True):
        if c.imu is None:
            continue
        bias_g, bias_a = (np.array([0, 0, 0.1]), np.array([0.2, 0, 0]))
        on = within(f.t, 0.6, 1.0)
        n += on
        assert np.allclose(f.imu.angular_rate_rps, c.imu.angular_rate_rps + on * bias_g, 0, 1e-12)
        assert np.allclose(
            f.imu.specific_force_mps2, c.imu.specific_force_mps2 + on * bias_a, 0, 1e-12
        )
    assert n == rec["imu_bias_step"]["applied"] == 48  # 120 Hz for 0.4 s


def test_sonar_dropout_hears_no_echo_in_its_window(runs):
    clean, faulty, _ = runs
    for c, f in zip(clean, faulty, strict=True):
        if c.altitude is None:
            assert f.altitude is None
        elif within(f.t, 0.8, 1.2):
            assert math.isinf(f.altitude.range_m) and math.isfinite(c.altitude.range_m)
        else:
            assert f.altitude == c.altitude


def test_silent_sonar_sends_nothing():
    outs, rec = fly_sim(["sonar_dropout@0.2:0.3,mode=silent"], seconds=0.7)
    during = [o for o in outs if within(o.t, 0.2, 0.5)]
    assert all(o.altitude is None for o in during)
    assert sum(o.altitude is not None for o in outs if o.t >= 0.5) >= 3
    assert rec[0]["fired"] and rec[0]["applied"] == 6  # 20 Hz for 0.3 s


def test_a_fault_that_never_starts_changes_nothing(runs):
    clean = runs[0]
    later, rec = fly_sim(["lidar_blackout@100:3", "wind@50:3.0,gust_std_mps=1"], seconds=1.0)
    for c, f in zip(clean, later, strict=False):  # the clean run is longer
        assert np.array_equal(c.truth.position_m, f.truth.position_m)
        assert (c.scan is None) == (f.scan is None) and epoch(c.uwb) == epoch(f.uwb)
        assert imu(c.imu) == imu(f.imu) and c.altitude == f.altitude
        if c.scan is not None:
            assert np.array_equal(c.scan.ranges_m, f.scan.ranges_m)
    assert [(r["fired"], r["applied"]) for r in rec] == [(False, 0), (False, 0)]
    assert rec[0]["t"] == 100.0 and rec[0]["t_end"] == 103.0 and rec[1]["t_end"] is None


def test_the_same_seed_and_faults_give_the_same_run():
    faults = ["wind@0.1:1.5,45,0.5,0.5", "motor_degradation@0.3:0.2,2", "lidar_degraded@0.2"]
    faults.append("anchor_outage@0.1:0.5")
    (a, ra), (b, rb) = (fly_sim(faults, 1.0, seed=5, rotor_rads=570.0) for _ in range(2))
    assert ra == rb
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.truth.position_m, y.truth.position_m)
        assert np.array_equal(x.truth.quaternion_xyzw, y.truth.quaternion_xyzw)
        assert epoch(x.uwb) == epoch(y.uwb) and (x.scan is None) == (y.scan is None)
        if x.scan is not None:
            assert np.array_equal(x.scan.ranges_m, y.scan.ranges_m)
    clean, _ = fly_sim([], 1.0, seed=5, rotor_rads=570.0)
    assert not np.array_equal(clean[-1].truth.position_m, a[-1].truth.position_m)


def test_an_anchor_fraction_is_chosen_from_the_fault_stream():
    events = [AnchorOutageFault(t_s=1.0, fraction=0.5)]
    ids = [3, 5, 8, 13, 21, 34, 55, 89]
    chosen = [FaultSchedule(events, 1, ids, seed, 1 / HZ).records()[0] for seed in range(6)]
    for rec in chosen:
        assert len(rec["anchor_ids"]) == 4 and set(rec["anchor_ids"]) <= set(ids)
    assert chosen[0] == FaultSchedule(events, 1, ids, 0, 1 / HZ).records()[0]
    assert len({tuple(r["anchor_ids"]) for r in chosen}) > 1
    # another fault before it takes another stream; adding one after it changes nothing
    after = [*events, WindFault(gust_std_mps=1.0)]
    assert FaultSchedule(after, 1, ids, 0, 1 / HZ).records()[0] == chosen[0]


def test_faults_naming_what_the_run_lacks_are_user_errors():
    with pytest.raises(UserError, match="no anchor 99"):
        FaultSchedule([parse_fault("anchor_outage@1:anchor_ids=99")], 1, [0, 1], 0, 1 / HZ)
    with pytest.raises(UserError, match="vehicle 2, but the run flies 2"):
        FaultSchedule([parse_fault("lidar_blackout@1:vehicle=2")], 2, [0], 0, 1 / HZ)


class Recorder:
    """A stand-in airframe: what the schedule set."""

    def __init__(self):
        self.calls = []

    def set_disturbance(self, thrust_loss, wind_mps):
        self.calls.append((list(thrust_loss), list(wind_mps)))


def test_airframe_faults_set_each_vehicle_in_their_window_only():
    events = [
        parse_fault("motor_degradation@1:0.25,3,2,vehicle=1"),
        parse_fault("motor_degradation@2:0.5,3"),
        parse_fault("wind@0.5:2.0,90,t_end_s=1.5"),
    ]
    sched = FaultSchedule(events, 2, [], 0, 1 / HZ)
    quads = [Recorder(), Recorder()]
    for t in (0.0, 0.5, 1.0, 2.0, 3.5):
        sched.before_step(t, quads)
    v0 = [(loss[3], round(w[1], 9)) for loss, w in quads[0].calls]
    v1 = [(loss[3], round(w[1], 9)) for loss, w in quads[1].calls]
    assert v0 == [(0.0, 0.0), (0.0, 2.0), (0.0, 2.0), (0.5, 0.0), (0.5, 0.0)]
    assert v1 == [(0.0, 0.0), (0.0, 2.0), (0.25, 2.0), (1 - 0.75 * 0.5, 0.0), (0.5, 0.0)]


@pytest.fixture()
def client():
    cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setTimeStep(1 / HZ, physicsClientId=cid)
    yield cid
    p.disconnect(cid)


def make_quad(cid, cfg=None, z=5.0, yaw=0.0):
    cfg = cfg or Config().quadrotor
    return Quadrotor(cid, worlds_dir() / cfg.urdf, cfg, HZ, (0, 0, z), yaw)


def one_step(cid, quad):
    """Apply the forces once from the current state; the accelerations pybullet integrated,
    linear (world, m/s^2) and angular (world, rad/s^2)."""
    s = quad.read_state(0.0)
    quad.apply_forces(s, quat_to_matrix(s.quaternion_xyzw))
    p.stepSimulation(physicsClientId=cid)
    s2 = quad.read_state(1 / HZ)
    return (s2.velocity_mps - s.velocity_mps) * HZ, (
        s2.angular_velocity_rps - s.angular_velocity_rps
    ) * HZ


def test_a_degraded_rotor_gives_the_thrust_and_torque_of_the_formula(client):
    quad = make_quad(client)
    par = quad.params
    w = math.sqrt(par.mass_kg * 9.81 / 4 / par.thrust_coeff)
    quad.rotor_speeds_rads[:] = w
    quad.command_rotor_speeds(np.full(4, w))  # the motors stay at w
    f = 0.3
    quad.set_disturbance([0.0, 0.0, f, 0.0], [0.0, 0.0, 0.0])  # rotor 2, rear-right
    thrusts = quad.rotor_thrusts_n()
    expected = np.array([1.0, 1.0, 1.0 - f, 1.0]) * par.thrust_coeff * w**2
    assert np.allclose(thrusts, expected, rtol=1e-12)
    accel, alpha = one_step(client, quad)
    assert accel[2] == pytest.approx(thrusts.sum() / par.mass_kg - 9.81, rel=1e-6, abs=1e-9)
    # the torque of the thrust imbalance: sum r_i x (0, 0, T_i); the reaction torques cancel
    torque = np.cross(par.rotor_positions_body_m, np.outer(thrusts, [0, 0, 1])).sum(axis=0)
    assert np.allclose(alpha, torque / par.inertia_diag_kgm2, rtol=1e-5, atol=1e-9)
    assert alpha[0] > 0.1 and alpha[1] < -0.1  # rolls right, pitches back: toward rotor 2
    quad.set_disturbance([0.0] * 4, [0.0] * 3)
    assert np.allclose(quad.rotor_thrusts_n(), par.thrust_coeff * w**2, rtol=1e-12)


def test_wind_enters_the_drag_as_the_relative_air_velocity(client):
    p.setGravity(0, 0, 0, physicsClientId=client)
    cfg = Config().quadrotor.model_copy(update={"rotor_speed_min_rads": 0.0})
    quad = make_quad(client, cfg)
    quad.rotor_speeds_rads[:] = 0.0
    quad.command_rotor_speeds(np.zeros(4))
    q = p.getQuaternionFromEuler((0.3, -0.2, 0.7))
    p.resetBasePositionAndOrientation(quad.body_id, (0, 0, 5), q, physicsClientId=client)
    v0, wind = np.array([0.4, -0.3, 0.2]), np.array([1.0, 0.5, -0.3])
    p.resetBaseVelocity(quad.body_id, v0.tolist(), [0, 0, 0], physicsClientId=client)
    quad.set_disturbance([0.0] * 4, wind)
    accel, _ = one_step(client, quad)
    rot = quat_to_matrix(q)
    drag = -rot @ np.diag(cfg.linear_drag_n_per_mps) @ rot.T @ (v0 - wind)
    assert np.allclose(accel * quad.params.mass_kg, drag, rtol=1e-6, atol=1e-9)


def test_a_hover_under_steady_wind_drifts_downwind_level(client):
    quad = make_quad(client)
    par = quad.params
    w = math.sqrt(par.mass_kg * 9.81 / 4 / par.thrust_coeff)
    quad.rotor_speeds_rads[:] = w
    quad.command_rotor_speeds(np.full(4, w))
    quad.set_disturbance([0.0] * 4, [1.0, 0.0, 0.0])
    for _ in range(2 * HZ):
        one_step(client, quad)
    s = quad.read_state(2.0)
    c = Config().quadrotor.linear_drag_n_per_mps[0]
    # first-order approach to the air's speed: v = w (1 - exp(-c t / m))
    assert s.velocity_mps[0] == pytest.approx(1.0 - math.exp(-c * 2.0 / par.mass_kg), rel=0.01)
    assert abs(s.velocity_mps[1]) < 1e-6 and np.abs(s.angular_velocity_rps).max() < 1e-6


def test_a_held_hover_leans_into_steady_wind(client):
    cfg = Config()
    quad = make_quad(client, z=1.0)
    ctrl = FlightController(cfg.controller, quad.params, 9.81)
    wind = 3.0
    quad.set_disturbance([0.0] * 4, [wind, 0.0, 0.0])
    every = HZ // cfg.controller.rate_hz
    for k in range(10 * HZ):
        s = quad.read_state(k / HZ)
        rot = quat_to_matrix(s.quaternion_xyzw)
        if k % every == 0:
            fs = FlightState(s.position_m, s.velocity_mps, rot, rot.T @ s.angular_velocity_rps)
            quad.command_rotor_speeds(ctrl.update(PositionCommand(0, 0, 1.0), fs, every / HZ))
        quad.apply_forces(s, rot)
        p.stepSimulation(physicsClientId=client)
    c, m = cfg.quadrotor.linear_drag_n_per_mps, quad.params.mass_kg
    # held still, the thrust's horizontal part cancels the drag c_x w: tan(tilt) = c w / (m g)
    # (the body z axis leans upwind, toward -x); the integrator takes the offset away
    assert -rot[0, 2] / rot[2, 2] == pytest.approx(c[0] * wind / (m * 9.81), rel=0.1)
    assert np.linalg.norm(s.position_m - [0, 0, 1.0]) < 0.1


def test_gusts_have_the_configured_std_and_time_constant():
    gm = GaussMarkov(0.5, 2.0, 2, np.random.default_rng(0))
    dt = 0.05
    x = np.array([gm.step(dt) for _ in range(80000)])
    assert x.std(axis=0) == pytest.approx([0.5, 0.5], rel=0.1)
    lag = int(2.0 / dt)
    corr = [np.corrcoef(x[:-lag, i], x[lag:, i])[0, 1] for i in range(2)]
    assert corr == pytest.approx([math.exp(-1.0)] * 2, abs=0.07)
    still = GaussMarkov(0.0, 2.0, 2, np.random.default_rng(0))
    assert still.step(dt) == [0.0, 0.0] and still.rng.random() == np.random.default_rng(0).random()


def test_comms_loss_drops_every_message_in_its_window_and_only_then():
    sched = FaultSchedule([CommsLossFault(t_s=1.0, duration_s=1.0)], 2, [], 0, 1 / HZ)
    cfg = CommsConfig(loss_probability=0.0, bandwidth_bps=1e9, latency_s=0.005)
    ch = RadioChannel(cfg, 2, lambda a, b: 0, 0, outage=sched.comms_down)
    assert "dropped_comms_loss" not in ch.stats.as_dict()
    got = []
    pos = [np.zeros(3), np.array([3.0, 0, 0])]
    for k in range(60):  # a message every 0.05 s, 0 .. 2.95 s
        ch.send(k / 20, 0, 1, str(k).encode())
        ch.step(k / 20 + 0.001, pos)
        got += [int(d.payload) for d in ch.receive(k / 20 + 0.02, 1)]
    lost = sorted(set(range(60)) - set(got))
    assert lost == list(range(20, 40))  # sent at 1.00 .. 1.95 s
    assert ch.stats.as_dict()["dropped_comms_loss"] == len(lost) == 20
    assert sched.records()[0]["fired"] and sched.records()[0]["applied"] == 20
