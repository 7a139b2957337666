"""Scans that arrive late (the scanner's latency) give the estimator the same result as scans
on time: each is levelled and fused at its own time, the motion filter replays the IMU since,
UWB epochs wait for the odometry of their time."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.config import load_config
from slam_uav.mission import Mission
from slam_uav.mission import mission as mission_core
from slam_uav.mission import vehicle as mission_mod
from slam_uav.slam.estimator import Estimator
from slam_uav.slam.front_end import FrontEnd
from slam_uav.world.world_spec import load_world_spec

LATE_STEPS = 6  # 25 ms at 240 Hz


@pytest.fixture(scope="module")
def recorded():
    """Per-step sensor messages of a 30 s tour of the small world (flown on the truth, so the
    flight does not depend on the estimate), scans on time."""
    cfg = load_config(None, ["seed=1", "mission.max_time_s=30", "lidar.latency_s=0"])
    steps = []
    made = []
    original = mission_mod.feed_estimator

    class Recording(Estimator):
        def __init__(self, *args, **kwargs):
            made.append(args)
            super().__init__(*args, **kwargs)

    def spy(est, out):
        steps.append((out.imu, out.altitude, out.scan, out.uwb))
        original(est, out)

    mp = pytest.MonkeyPatch()
    mp.setattr(mission_mod, "feed_estimator", spy)
    mp.setattr(mission_core, "Estimator", Recording)
    try:
        Mission(load_world_spec("small"), "tour", 0, cfg).run()
    finally:
        mp.undo()
    _, anchors, lidar, sonar, tag = made[-1][:5]  # the mounts the mission gave the estimator
    return cfg, steps, (anchors, lidar, sonar, tag)


def _replay(cfg, steps, mounts, late: int) -> Estimator:
    anchors, lidar, sonar, tag = mounts
    est = Estimator(cfg, anchors, lidar, sonar, tag)
    due: dict[int, object] = {}
    for k, (imu, alt, scan, uwb) in enumerate(steps):
        if scan is not None:
            due[k + late] = scan
        if imu is not None:
            est.on_imu(imu)
        if alt is not None:
            est.on_altitude(alt)
        if k in due:
            est.on_scan(due.pop(k))
        if uwb is not None:
            est.on_uwb(uwb)
    for k in sorted(due):  # the flight ended with scans still on their way
        est.on_scan(due.pop(k))
    return est


def test_late_scans_give_the_on_time_estimate(recorded):
    cfg, steps, mounts = recorded
    assert sum(s[2] is not None for s in steps) > 400
    on_time = _replay(cfg, steps, mounts, late=0)
    late = _replay(cfg, steps, mounts, late=LATE_STEPS)
    assert on_time.initialised and late.initialised
    np.testing.assert_array_equal(late.odometry_track().poses, on_time.odometry_track().poses)
    np.testing.assert_array_equal(late.current_pose(), on_time.current_pose())
    fl, fo = late.flight_estimate(), on_time.flight_estimate()
    for field in ("xy_m", "yaw_rad", "velocity_mps"):
        np.testing.assert_array_equal(np.asarray(getattr(fl, field)), getattr(fo, field))
    assert late.stats().keyframes == on_time.stats().keyframes
    # every range met the same state
    assert late.range_stats().innovations_m == on_time.range_stats().innovations_m


def test_without_the_replay_late_scans_would_differ(recorded, monkeypatch):
    """The test above can fail: levelling a late scan with the attitude of its arrival and
    fusing it into the filter's present state gives another estimate."""
    cfg, steps, mounts = recorded
    on_time = _replay(cfg, steps, mounts, late=0)
    monkeypatch.setattr(FrontEnd, "_snapshot_at", lambda self, t: None)
    naive = _replay(cfg, steps, mounts, late=LATE_STEPS)
    assert not np.array_equal(naive.current_pose(), on_time.current_pose())
