"""UWB fixes for the motion filter during a LIDAR blackout (slam/uwb_aid.py), and the
filter taking them.

Cases are generated (anchor layouts, true positions, prediction errors, seeds): a fix must
land near the truth from line-of-sight ranges; ranges through a wall the map holds, or
reading long beyond the gate, must not enter it; too few ranges give no fix."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slam_uav.config import GridConfig
from slam_uav.grid import OccupancyGrid
from slam_uav.slam.motion_filter import PlanarMotionFilter
from slam_uav.slam.uwb_aid import UwbBlackoutAid
from slam_uav.types import UwbEpoch, UwbRange

TAG = np.array([0.05, -0.03, 0.08])  # tag mount in the body frame, m
SIGMA = 0.1
TAG_HEIGHT = 1.2


def layout(rng, n: int) -> dict[int, np.ndarray]:
    """``n`` anchors on the walls of a room 10-30 m a side, 2-3 m high."""
    w, h = rng.uniform(10, 30, size=2)
    out = {}
    for i in range(n):
        side = i % 4
        u = rng.uniform(0.1, 0.9)
        xy = [(u * w, 0.0), (w, u * h), (u * w, h), (0.0, u * h)][side]
        out[i] = np.array([xy[0], xy[1], rng.uniform(2.0, 3.0)])
    return out


def epoch_at(rng, anchors, body, bias_m=None) -> UwbEpoch:
    """Ranges from the tag of a body at ``body`` (x, y, yaw) with noise; ``bias_m`` id ->
    extra length (NLOS)."""
    c, s = math.cos(body[2]), math.sin(body[2])
    tag = body[:2] + np.array([c * TAG[0] - s * TAG[1], s * TAG[0] + c * TAG[1]])
    ranges = []
    for i, a in anchors.items():
        r = math.sqrt(float(np.sum((tag - a[:2]) ** 2)) + (TAG_HEIGHT - a[2]) ** 2)
        r += rng.normal(0.0, SIGMA) + (bias_m or {}).get(i, 0.0)
        ranges.append(UwbRange(0.0, i, r, a, True))
    return UwbEpoch(1.0, tuple(ranges))


def true_body(rng, anchors) -> np.ndarray:
    xs = np.array([a[0] for a in anchors.values()])
    ys = np.array([a[1] for a in anchors.values()])
    return np.array(
        [
            rng.uniform(xs.min() + 1, xs.max() - 1),
            rng.uniform(ys.min() + 1, ys.max() - 1),
            rng.uniform(-math.pi, math.pi),
        ]
    )


@pytest.mark.parametrize("seed", range(12))
def test_a_fix_from_line_of_sight_ranges_lands_near_the_truth(seed):
    rng = np.random.default_rng(seed)
    anchors = layout(rng, int(rng.integers(4, 10)))
    body = true_body(rng, anchors)
    predicted = body + np.r_[rng.normal(0.0, 0.3, size=2), 0.0]
    aid = UwbBlackoutAid(anchors, TAG, SIGMA, 3.0)
    fix = aid.fix(epoch_at(rng, anchors, body), TAG_HEIGHT, predicted, 0.3, OccupancyGrid())
    assert fix is not None
    err = float(np.hypot(*(fix.xy_m - body[:2])))
    assert err < 4.0 * max(fix.sigma_m, SIGMA)
    assert fix.ranges_used == len(anchors)


@pytest.mark.parametrize("seed", range(8))
def test_ranges_reading_far_too_long_are_gated_out(seed):
    """Three of eight anchors read 1-3 m long (multipath): the fix uses the other five
    (one or more on every wall, so the geometry stays good)."""
    rng = np.random.default_rng(100 + seed)
    anchors = layout(rng, 8)
    body = true_body(rng, anchors)
    biased = {i: rng.uniform(1.0, 3.0) for i in range(3)}
    aid = UwbBlackoutAid(anchors, TAG, SIGMA, 3.0)
    fix = aid.fix(
        epoch_at(rng, anchors, body, biased), TAG_HEIGHT, body.copy(), 0.05, OccupancyGrid()
    )
    assert fix is not None and fix.ranges_used == 5
    assert float(np.hypot(*(fix.xy_m - body[:2]))) < 0.4


def test_an_anchor_behind_a_wall_of_the_map_is_left_out_and_too_few_give_no_fix():
    rng = np.random.default_rng(7)
    anchors = {
        0: np.array([0.0, 5.0, 2.5]),
        1: np.array([10.0, 5.0, 2.5]),
        2: np.array([5.0, 0.0, 2.5]),
        3: np.array([5.0, 10.0, 2.5]),
    }
    body = np.array([5.0, 5.0, 0.0])
    grid = OccupancyGrid(GridConfig(), center_xy_m=(5.0, 5.0))
    # a wall at x = 8 between the body and anchor 1, seen from the far side
    wall = np.column_stack([np.full(200, 8.0), np.linspace(3.0, 7.0, 200)])
    for _ in range(5):
        grid.update_scan(np.array([9.5, 5.0]), wall, np.ones(len(wall), dtype=bool))
    aid = UwbBlackoutAid(anchors, TAG, SIGMA, 3.0)
    fix = aid.fix(epoch_at(rng, anchors, body), TAG_HEIGHT, body, 0.05, grid)
    assert fix is not None and fix.ranges_used == 3
    two = UwbEpoch(1.0, epoch_at(rng, anchors, body).ranges[:2])
    assert aid.fix(two, TAG_HEIGHT, body, 0.05, grid) is None
    assert (aid.fixes, aid.refused) == (1, 1)


@pytest.mark.parametrize("seed", range(5))
def test_fixes_bound_the_motion_filter_under_an_accelerometer_bias(seed):
    """Hovering with a 0.1 m/s^2 bias (0.6 deg of mis-levelling) for 3 s: dead reckoning
    drifts ~0.45 m; with a 0.1 m fix at 10 Hz the filter stays within 0.2 m."""
    rng = np.random.default_rng(seed)
    bias = rng.normal(0.0, 1.0, size=2)
    bias *= 0.1 / np.linalg.norm(bias)
    dead, aided = PlanarMotionFilter(), PlanarMotionFilter()
    for f in (dead, aided):
        f.update(np.zeros(2))
    for k in range(1, 1201):  # 400 Hz IMU
        for f in (dead, aided):
            f.predict(bias, 1.0 / 400.0)
        if k % 40 == 0:
            aided.update(rng.normal(0.0, SIGMA, size=2), SIGMA)
    assert np.linalg.norm(dead.position_m) > 0.4
    assert np.linalg.norm(aided.position_m) < 0.2
