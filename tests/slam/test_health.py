"""The estimator's health monitor and the failsafes: synthetic inputs with known answers, and a
small-world mission whose scans stop for 3 s."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import HealthConfig, load_config
from slam_uav.mission.failsafe import HOLD_GAIN_PER_S, HOLD_MAX_SPEED_MPS, Failsafe
from slam_uav.mission.mission import Mission
from slam_uav.slam.health import HealthInputs, HealthMonitor, assess, nis_of
from slam_uav.types import VelocityCommand
from slam_uav.world.world_spec import load_world_spec

CFG = HealthConfig()


def _healthy(t: float, **change) -> HealthInputs:
    base = dict(
        t=t,
        last_imu_t=t,
        last_scan_t=t - 0.03,
        last_altitude_t=t - 0.05,
        last_range_t=t - 0.1,
        return_fraction=0.95,
        uwb_nis=2.0,
        position_std_m=0.05,
        aligned=True,
    )
    return HealthInputs(**{**base, **change})


@pytest.mark.parametrize(
    ("change", "state", "reason"),
    [
        ({}, "ok", None),
        ({"last_imu_t": 9.0}, "lost", "imu_stale"),
        ({"last_scan_t": 8.5}, "lost", "lidar_stale"),
        ({"last_scan_t": 8.5, "last_range_t": 5.0}, "lost", "lidar_and_uwb_stale"),
        ({"last_scan_t": 9.88}, "degraded", "lidar_stale"),
        ({"last_altitude_t": 9.0}, "degraded", "sonar_stale"),
        ({"return_fraction": 0.2}, "degraded", "few_returns"),
        ({"uwb_nis": 400.0}, "degraded", "uwb_inconsistent"),
        ({"last_range_t": 8.0}, "degraded", "uwb_stale"),
        ({"last_range_t": 8.0, "aligned": False}, "ok", None),
        ({"position_std_m": 0.8}, "degraded", "position_uncertain"),
        ({"position_std_m": 3.0}, "lost", "position_uncertain"),
        ({"position_std_m": math.nan}, "ok", None),
    ],
)
def test_each_condition_gives_its_state_and_reason(change, state, reason):
    got, why = assess(CFG, _healthy(10.0, **change))
    assert got == state
    assert (reason in why) if reason else why == []


def test_worse_at_once_better_after_the_recovery_time_and_the_time_adds_up():
    mon = HealthMonitor(CFG)
    t = np.arange(0.0, 10.0, 0.01)
    for ti in t:
        blackout = 3.0 <= ti < 6.0
        mon.update(_healthy(ti, last_scan_t=3.0 if blackout else ti - 0.005))
    moves = [(m["to"], m["t"]) for m in mon.transitions]
    assert moves[0] == ("degraded", pytest.approx(3.0 + CFG.lidar_stale_s, abs=0.011))
    assert moves[1] == ("lost", pytest.approx(3.0 + CFG.lidar_lost_s, abs=0.011))
    assert moves[2] == ("ok", pytest.approx(6.0 + CFG.recover_s, abs=0.011))
    assert sum(mon.time_in_s.values()) == pytest.approx(t[-1])


def test_median_nis_ignores_a_few_outliers():
    innov = np.r_[np.full(17, 0.1), [3.0, 4.0, 5.0]]
    assert nis_of(innov, 0.1) == pytest.approx(1.0)


def test_failsafe_holds_when_lost_slows_when_degraded_and_lands_after_the_limit():
    fs = Failsafe(CFG)
    cmd = VelocityCommand(0.8, 0.0, 1.0, 0.2, "world")
    fs.monitor.state = "degraded"
    assert fs.scale(cmd).vx_mps == pytest.approx(0.8 * CFG.degraded_speed_scale)
    fs.monitor.state = "lost"
    assert fs.lost(20.0) and not fs.landing
    hold = fs.hold(1.0, np.array([2.0, 3.0]), np.array([2.0, 3.0]))  # the hold point
    assert (hold.vx_mps, hold.vy_mps, hold.yaw_rate_rps, hold.altitude_m) == (0, 0, 0, 1.0)
    back = fs.hold(
        1.0, np.array([9.0, 9.0]), np.array([2.1, 3.0])
    )  # drifted 0.1 m in +x: pulled back
    assert back.vx_mps == pytest.approx(-0.1 * HOLD_GAIN_PER_S) and back.vy_mps == 0.0
    far = fs.hold(1.0, np.array([9.0, 9.0]), np.array([12.0, 3.0]))
    assert math.hypot(far.vx_mps, far.vy_mps) == pytest.approx(HOLD_MAX_SPEED_MPS)
    assert fs.lost(20.0 + CFG.land_after_lost_s) and fs.landing
    assert fs.hold(1.0, np.array([2.0, 3.0]), np.array([2.0, 3.0])).altitude_m == 0.0
    assert fs.summary()["holds"] == 1


@pytest.mark.slow
def test_a_lidar_and_uwb_blackout_makes_the_vehicle_hold_then_it_flies_on():
    """Scans and every anchor stop for 3 s in flight (faults lidar_blackout, anchor_outage):
    the monitor goes lost (the scans first), the vehicle stays within 0.5 m of where it
    was when the blackout began, then recovers and the mission goes on."""
    start, end = 12.0, 15.0
    cfg = load_config(
        None,
        ["seed=0", "mission.max_time_s=40"],
        faults=[f"lidar_blackout@{start}:3", f"anchor_outage@{start}:1.0,3"],
    )
    mission = Mission(load_world_spec("small"), "target", 0, cfg)
    with mission.open_episode() as ep:
        positions = []
        reason = None
        while reason is None:
            reason = ep.step()
            out = ep.last_out
            if start <= out.t < end + 0.3:
                positions.append((out.t, out.truth.position_m[:2].copy()))
        results = ep.finish(reason).results
    health = results["health"]
    lost = [m for m in health["transitions"] if m["to"] == "lost"]
    assert lost and {"lidar_stale", "lidar_and_uwb_stale"} & set(lost[0]["reasons"])
    assert start < lost[0]["t"] < start + 0.5
    assert health["final"] == "ok" and health["holds"] == 1 and not health["landed"]
    held = np.array([p for t, p in positions])
    assert np.hypot(*(held - held[0]).T).max() < 0.5
    assert results["collisions"] == 0 and results["reason"] != "failsafe_land"
    assert [f["kind"] for f in results["faults"] if f["fired"]] == [
        "lidar_blackout",
        "anchor_outage",
    ]
