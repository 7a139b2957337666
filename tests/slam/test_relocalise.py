"""Re-localisation after a long blackout (slam/relocalise.py): a scan ray-cast in a known room
is located from a prediction 1.5 m and 15 degrees off; a corridor (no position along it) and
a scan of another room are refused; the process times out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import RelocaliseConfig
from slam_uav.slam import se2
from slam_uav.slam.relocalise import Relocaliser, relocalise, search_window

CFG = RelocaliseConfig()

# A 10 m x 8 m room with a notch and a 1 m box: no symmetry (segments x0, y0, x1, y1, m).
ROOM = np.array(
    [
        [0, 0, 10, 0],
        [10, 0, 10, 5],
        [10, 5, 8, 5],
        [8, 5, 8, 8],
        [8, 8, 0, 8],
        [0, 8, 0, 0],
        [3, 2, 4, 2],
        [4, 2, 4, 3],
        [4, 3, 3, 3],
        [3, 3, 3, 2],
    ],
    dtype=float,
)
# A corridor 2 m wide and 100 m long: its ends are beyond the scanner's 30 m.
CORRIDOR = np.array([[-50, 0, 50, 0], [-50, 2, 50, 2]], dtype=float)


def ray_cast(segments: np.ndarray, pose: np.ndarray, max_range_m: float = 30.0) -> np.ndarray:
    """The returns (N, 2, sensor frame, m) of 1081 beams over 270 degrees from ``pose``."""
    angles = pose[2] + np.radians(np.linspace(-135.0, 135.0, 1081))
    d = np.stack((np.cos(angles), np.sin(angles)), axis=1)  # (B, 2)
    a, b = segments[:, :2], segments[:, 2:]
    e = b - a  # (S, 2)
    w = a - pose[:2]  # (S, 2)
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # (B, S)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    t = np.where((abs(den) > 1e-12) & (u >= 0) & (u <= 1) & (t > 0), t, np.inf)
    r = t.min(axis=1)
    hit = r <= max_range_m
    world = pose[:2] + d[hit] * r[hit, None]
    return se2.transform_points(se2.inverse(pose), world)


def wall_points(segments: np.ndarray, step_m: float = 0.02) -> np.ndarray:
    """Points along every segment every ``step_m`` (the odometry map), m."""
    out = []
    for x0, y0, x1, y1 in segments:
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / step_m) + 1)
        s = np.linspace(0.0, 1.0, n)[:, None]
        out.append(np.array([x0, y0]) + s * np.array([x1 - x0, y1 - y0]))
    return np.vstack(out)


def noisy(points: np.ndarray, seed: int = 0, sigma_m: float = 0.01) -> np.ndarray:
    return points + np.random.default_rng(seed).normal(0.0, sigma_m, points.shape)


def test_a_prediction_1_5_m_and_15_degrees_off_is_corrected_to_the_true_pose():
    truth = np.array([6.0, 3.5, 0.4])
    scan = noisy(ray_cast(ROOM, truth))
    predicted = se2.compose(truth, np.array([1.2, -0.9, math.radians(15.0)]))  # 1.5 m off
    res = relocalise(scan, wall_points(ROOM), predicted, 0.6, math.radians(6.0), CFG)
    assert res.accepted, res.reason
    assert math.hypot(*(res.pose[:2] - truth[:2])) < 0.03
    assert abs(se2.wrap_angle(res.pose[2] - truth[2])) < math.radians(0.5)
    assert res.correction_m == pytest.approx(1.5, abs=0.05)
    assert math.degrees(res.correction_rad) == pytest.approx(15.0, abs=0.5)
    assert res.score > 0.9 and res.runner_up < res.score - CFG.ambiguity_margin


def test_the_window_follows_the_sigmas_within_its_limits():
    assert search_window(0.6, math.radians(6.0), CFG) == pytest.approx((1.8, math.radians(18)))
    assert search_window(0.01, 0.0, CFG) == pytest.approx((0.5, math.radians(5.0)))
    assert search_window(math.inf, math.nan, CFG) == pytest.approx((2.0, math.radians(20.0)))


def test_a_pose_outside_the_window_is_not_found_there():
    """The same scan, the prediction 1.5 m off but a sigma that allows 0.5 m: refused (the
    search does not look beyond what the prediction's uncertainty allows)."""
    truth = np.array([6.0, 3.5, 0.4])
    scan = noisy(ray_cast(ROOM, truth))
    predicted = se2.compose(truth, np.array([1.2, -0.9, 0.0]))
    res = relocalise(scan, wall_points(ROOM), predicted, 0.1, math.radians(1.0), CFG)
    assert not res.accepted
    assert np.array_equal(res.pose, predicted)


def test_a_corridor_gives_no_position_along_it_and_is_refused():
    truth = np.array([0.0, 1.0, 0.0])
    scan = noisy(ray_cast(CORRIDOR, truth))
    predicted = se2.compose(truth, np.array([0.8, 0.2, math.radians(3.0)]))
    res = relocalise(scan, wall_points(CORRIDOR), predicted, 0.5, math.radians(3.0), CFG)
    assert not res.accepted
    assert "ambiguous" in res.reason


def test_a_scan_of_another_room_is_refused():
    other = ROOM.copy()
    other[:, [0, 2]] *= 0.7  # a narrower room with the box elsewhere
    truth = np.array([4.0, 4.0, 0.0])
    scan = noisy(ray_cast(other, truth))
    res = relocalise(scan, wall_points(ROOM), truth, 0.5, math.radians(5.0), CFG)
    assert not res.accepted
    assert res.score < CFG.min_score


def test_the_process_waits_for_a_long_blackout_tries_at_its_rate_and_times_out():
    cfg = RelocaliseConfig(after_blackout_s=5.0, timeout_s=2.0, interval_s=0.5)
    reloc = Relocaliser(cfg)
    assert not reloc.needed(13.0, 10.0) and reloc.status is None  # a 3 s blackout
    assert reloc.needed(20.0, 13.0) and reloc.status == "pending"
    scan = np.zeros((0, 2))  # nothing to locate
    walls = wall_points(ROOM)
    attempts = [reloc.attempt(t, scan, walls, np.zeros(3), 0.1) for t in np.arange(20, 22, 0.25)]
    assert attempts == [None] * len(attempts)
    assert reloc.records[0]["attempts"] == 4 and reloc.status == "pending"
    assert reloc.attempt(22.1, scan, walls, np.zeros(3), 0.1) is None
    assert reloc.status == "failed" and reloc.needed(22.2, 13.0)
    rec = reloc.records[0]
    assert (rec["t"], rec["blackout_s"], rec["relocalised"], rec["relocalise_s"]) == (
        20.0,
        7.0,
        False,
        2.1,
    )
    assert rec["reason"].startswith("too few points")


def test_an_accepted_attempt_closes_the_record():
    reloc = Relocaliser(CFG)
    truth = np.array([6.0, 3.5, 0.4])
    assert reloc.needed(60.0, 40.0)
    predicted = se2.compose(truth, np.array([0.3, 0.2, math.radians(2.0)]))
    pose = reloc.attempt(60.0, noisy(ray_cast(ROOM, truth)), wall_points(ROOM), predicted, 0.2)
    assert pose is not None and math.hypot(*(pose[:2] - truth[:2])) < 0.03
    assert reloc.status is None and not reloc.needed(60.025, 60.0)
    rec = reloc.records[0]
    assert rec["relocalised"] is True and rec["relocalise_s"] == 0.0 and rec["attempts"] == 1
    assert rec["correction_m"] == pytest.approx(0.36, abs=0.03)
