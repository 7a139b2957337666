"""The failsafes around a re-localisation (mission/failsafe.py): the hold's clock stops once
the scans are back, a failed re-localisation lands at once; a small-world mission whose
scans stop for 6 s holds, re-localises and flies on."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import HealthConfig, load_config
from slam_uav.mission.failsafe import Failsafe
from slam_uav.mission.mission import Mission
from slam_uav.slam.health import HealthInputs
from slam_uav.world.world_spec import load_world_spec

CFG = HealthConfig()


def _inputs(t: float, scan_t: float, relocalising: str | None = None) -> HealthInputs:
    return HealthInputs(
        t=t,
        last_imu_t=t,
        last_scan_t=scan_t,
        last_altitude_t=t,
        last_range_t=t,
        return_fraction=0.95,
        uwb_nis=2.0,
        position_std_m=0.05,
        aligned=True,
        relocalising=relocalising,
    )


def _fly(fs: Failsafe, times: np.ndarray, inputs) -> list[bool]:
    held = []
    for t in times:
        fs.monitor.update(inputs(t))
        held.append(fs.lost(t))
    return held


def test_the_hold_clock_stops_while_relocalising_and_the_vehicle_recovers():
    """Scans stop at 10 s for 9.9 s, then re-localising takes 2 s: lost 11.9 s in all, more
    than land_after_lost_s (10 s), but the scans came back within it: no landing."""
    fs = Failsafe(CFG)

    def inputs(t):
        if t < 10.0:
            return _inputs(t, t)
        if t < 19.9:
            return _inputs(t, 10.0)
        return _inputs(t, t, "pending" if t < 21.9 else None)

    held = _fly(fs, np.arange(0.0, 25.0, 0.05), inputs)
    assert not fs.landing and any(held) and not held[-1]
    reasons = [m["reasons"] for m in fs.monitor.transitions if m["to"] == "lost"]
    assert reasons == [["lidar_stale"]]
    assert fs.monitor.state == "ok" and "land_reason" not in fs.summary()


def test_lost_too_long_without_scans_still_lands():
    fs = Failsafe(CFG)
    _fly(fs, np.arange(0.0, 25.0, 0.05), lambda t: _inputs(t, min(t, 10.0)))
    summary = fs.summary()
    assert fs.landing and summary["landed"] and summary["land_reason"] == "lost_too_long"


def test_a_failed_relocalisation_lands_at_once():
    fs = Failsafe(CFG)

    def inputs(t):
        if t < 10.0:
            return _inputs(t, t)
        if t < 16.0:
            return _inputs(t, 10.0)
        return _inputs(t, t, "pending" if t < 18.0 else "failed")

    held = _fly(fs, np.arange(0.0, 18.2, 0.05), inputs)
    assert held[-1] and fs.landing and fs.summary()["land_reason"] == "relocalise_failed"
    assert "relocalise_failed" in fs.monitor.wanted_reasons


@pytest.mark.slow
def test_a_long_lidar_blackout_holds_relocalises_and_flies_on():
    """Scans stop for 6 s in flight (more than slam.relocalise.after_blackout_s): the vehicle
    holds within 0.5 m, the first scans are located in the map before odometry resumes, the
    monitor stays lost until then, and the mission goes on without a collision."""
    start, length = 12.0, 6.0
    cfg = load_config(
        None, ["seed=0", "mission.max_time_s=35"], faults=[f"lidar_blackout@{start}:{length}"]
    )
    assert length > cfg.slam.relocalise.after_blackout_s
    mission = Mission(load_world_spec("small"), "target", 0, cfg)
    with mission.open_episode() as ep:
        positions, reason = [], None
        while reason is None:
            reason = ep.step()
            if start <= ep.last_out.t < start + length:
                positions.append(ep.last_out.truth.position_m[:2].copy())
        results = ep.finish(reason).results
    health = results["health"]
    (rec,) = health["relocalisations"]
    assert rec["relocalised"] is True and rec["t"] == pytest.approx(start + length, abs=0.06)
    assert rec["blackout_s"] > length and rec["relocalise_s"] <= cfg.slam.relocalise.timeout_s
    moves = [(m["to"], m["t"]) for m in health["transitions"]]
    lost_t = [t for to, t in moves if to == "lost"]
    ok_t = [t for to, t in moves if to == "ok"]
    assert len(lost_t) == 1 and start < lost_t[0] < start + 0.5
    assert ok_t and ok_t[-1] >= rec["t"] + rec["relocalise_s"] + cfg.health.recover_s - 0.06
    assert health["final"] == "ok" and not health["landed"] and health["holds"] == 1
    held = np.array(positions)
    assert np.hypot(*(held - held[0]).T).max() < 0.5
    (fault,) = results["faults"]
    assert fault["relocalised"] is True and fault["relocalise_s"] == rec["relocalise_s"]
    assert results["collisions"] == 0 and results["reason"] != "failsafe_land"


@pytest.mark.slow
def test_a_relocalisation_that_never_succeeds_lands_with_its_reason():
    """The same blackout with every fit refused (an ambiguity margin of 1: any runner-up,
    even none, is as good as the best): no scan is registered after the blackout, the
    vehicle holds for slam.relocalise.timeout_s, then lands (failsafe_land, land_reason
    relocalise_failed) without a collision; the records say relocalised false."""
    start, length = 12.0, 6.0
    cfg = load_config(
        None,
        ["seed=0", "mission.max_time_s=40", "slam.relocalise.ambiguity_margin=1.0"],
        faults=[f"lidar_blackout@{start}:{length}"],
    )
    results = Mission(load_world_spec("small"), "target", 0, cfg).run().results
    health = results["health"]
    (rec,) = health["relocalisations"]
    timeout = cfg.slam.relocalise.timeout_s
    assert rec["relocalised"] is False and rec["relocalise_s"] == pytest.approx(timeout, abs=0.06)
    assert rec["attempts"] >= timeout / cfg.slam.relocalise.interval_s
    assert rec["reason"].startswith("ambiguous")
    failed = [m for m in health["transitions"] if "relocalise_failed" in m["reasons"]]
    assert health["landed"] and health["land_reason"] == "relocalise_failed"
    assert health["final"] == "lost" and not failed  # lost all along: no new transition
    assert results["reason"] == "failsafe_land" and results["collisions"] == 0
    assert results["faults"][0]["relocalised"] is False
    assert results["sim_time_s"] < start + length + timeout + 10.0
