"""The laser-log replay end to end on synthetic logs with known answers (issue 19)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.eval.relations_metric import relations_metric
from slam_uav.io.laser_log import LaserLog
from slam_uav.mission.laser_replay import LaserReplayOptions, run_slam
from slam_uav.slam import se2
from slam_uav.types import LidarScan
from tests.slam.laser_fixtures import box_room, cast

SCAN_RATE_HZ = 10.0
TURN_SAMPLES = 20


def loop_path(width: float, height: float, laps: float, speed: float) -> np.ndarray:
    """Poses ``(N, 3)`` of a robot driving ``laps`` times around a rectangle 1.5 m inside the
    room's walls at ``speed`` m/s, sampled at the scan rate (heading along the path)."""
    m = 1.5
    corners = np.array([[m, m], [width - m, m], [width - m, height - m], [m, height - m], [m, m]])
    seg = np.diff(corners, axis=0)
    lengths = np.hypot(*seg.T)
    s = np.arange(0.0, laps * lengths.sum(), speed / SCAN_RATE_HZ) % lengths.sum()
    edge = np.searchsorted(np.cumsum(lengths), s, side="right")
    start = np.concatenate(([0.0], np.cumsum(lengths)))[edge]
    xy = corners[edge] + seg[edge] * ((s - start) / lengths[edge])[:, None]
    yaw = np.unwrap(np.arctan2(seg[edge, 1], seg[edge, 0]))
    kernel = np.ones(TURN_SAMPLES) / TURN_SAMPLES  # a robot turns over ~2 s, not at once
    yaw = np.convolve(np.pad(yaw, TURN_SAMPLES // 2, mode="edge"), kernel, mode="same")
    return np.column_stack((xy, yaw[TURN_SAMPLES // 2 : TURN_SAMPLES // 2 + len(xy)]))


def synthetic_log(seed: int, width: float, height: float) -> tuple[LaserLog, np.ndarray]:
    """A 180-beam log around a box room with drifting wheel odometry; also the true poses."""
    rng = np.random.default_rng(seed)
    room = box_room(width, height, 3, seed, margin_m=2.8)  # pillars off the path (1.5 m in)
    truth = loop_path(width, height, 1.2, 0.5)
    t = np.arange(len(truth)) / SCAN_RATE_HZ
    scans = []
    for ti, pose in zip(t, truth, strict=True):
        angles, ranges = cast(room, pose, noise_m=0.01, rng=rng)
        inc = angles[1] - angles[0]
        scans.append(LidarScan(float(ti), ranges, float(angles[0]), float(inc), 0.1, 30.0))
    steps = [se2.between(a, b) for a, b in zip(truth[:-1], truth[1:], strict=True)]
    odom = [np.zeros(3)]
    for step in steps:  # 3 % scale error and a heading bias: odometry alone drifts
        noisy = step * np.array([1.03, 1.0, 1.0]) + [0.0, 0.0, 0.002]
        odom.append(se2.compose(odom[-1], noisy + rng.normal(scale=[0.005, 0.005, 0.002])))
    log = LaserLog(tuple(scans), t, np.array(odom), np.zeros(3), f"synthetic seed {seed}")
    return log, truth


def truth_relations(t: np.ndarray, truth: np.ndarray, seed: int):
    """Local relations (1 s apart) and across-the-loop ones (the same place a lap later)."""
    rng = np.random.default_rng(seed)
    i = rng.integers(0, len(t) - 10, 60)
    pairs = [(a, a + 10) for a in i]
    lap = np.argmin(np.hypot(*(truth[len(t) // 2 :, :2] - truth[5, :2]).T)) + len(t) // 2
    pairs += [(5 + k, lap + k) for k in range(0, 20, 4)]
    t1 = np.array([t[a] for a, _ in pairs])
    t2 = np.array([t[b] for _, b in pairs])
    exp = np.array([se2.between(truth[a], truth[b]) for a, b in pairs])
    return t1, t2, exp, len(pairs) - 60


@pytest.mark.parametrize(
    ("seed", "width", "height"), [(0, 10.0, 7.0), (1, 14.0, 6.5), (2, 8.0, 8.0)]
)
def test_the_replay_closes_the_loop_and_meets_the_relations(seed, width, height):
    log, truth = synthetic_log(seed, width, height)
    slam, t, poses = run_slam(log, LaserReplayOptions(record=False))
    t1, t2, exp, loop_relations = truth_relations(t, truth, seed)
    ours = relations_metric(t, poses, t1, t2, exp)
    odom = relations_metric(log.odom_t, log.odom_xy_yaw, t1, t2, exp)
    assert len(slam.loops.edges) >= 1
    assert ours["relations_used"] == len(t1)
    assert ours["trans_error_m_mean"] < 0.02
    assert ours["rot_error_deg_mean"] < 0.3
    assert odom["trans_error_m_mean"] > 5 * ours["trans_error_m_mean"]  # odometry alone drifts


def test_without_odometry_the_replay_still_maps_and_scores(tmp_path):
    log, truth = synthetic_log(3, 10.0, 7.0)
    slam, t, poses = run_slam(log, LaserReplayOptions(odometry="none", record=False))
    t1, t2, exp, _ = truth_relations(t, truth, 3)
    ours = relations_metric(t, poses, t1, t2, exp)
    assert ours["trans_error_m_mean"] < 0.03
    assert math.isfinite(ours["rot_error_deg_mean"])
