"""The point-to-line scan matcher on synthetic rooms: known answers, a family of cases."""

from __future__ import annotations

import numpy as np
import pytest

from slam_uav.slam import se2
from slam_uav.slam.scan_matcher import LineMap, MatcherConfig, match
from tests.slam.laser_fixtures import box_room, cast, points

CASES = [
    (w, h, boxes, seed)
    for seed, (w, h, boxes) in enumerate(
        [(8, 6, 2), (12, 5, 4), (6, 6, 0), (20, 10, 6), (10, 14, 3)]
    )
]


@pytest.mark.parametrize(("width", "height", "boxes", "seed"), CASES)
def test_a_moved_scan_is_registered_back_to_its_true_pose(width, height, boxes, seed):
    rng = np.random.default_rng(seed)
    room = box_room(width, height, boxes, seed)
    a = np.array([width * 0.3, height * 0.4, rng.uniform(-np.pi, np.pi)])
    step = np.array([0.25, 0.05, 0.08])  # a keyframe step of a robot, in a's frame
    b = se2.compose(a, step)
    ref = se2.transform_points(a, points(*cast(room, a, noise_m=0.005, rng=rng)))
    scan = points(*cast(room, b, noise_m=0.005, rng=rng))
    guess = se2.compose(b, np.array([0.12, -0.1, 0.04]))  # 16 cm and 2.3 deg off
    res = match(scan, LineMap(ref, 0.03), guess, None, MatcherConfig())
    assert res.ok
    assert np.hypot(*(res.pose[:2] - b[:2])) < 0.01
    assert abs(se2.wrap_angle(res.pose[2] - b[2])) < np.radians(0.2)
    assert res.fitness > 0.8


def test_in_a_corridor_the_prior_holds_the_unobservable_direction():
    corridor = np.array([[[0.0, 0.0], [200.0, 0.0]], [[0.0, 2.0], [200.0, 2.0]]])
    truth = np.array([100.0, 1.0, 0.0])
    ref = se2.transform_points(truth, points(*cast(corridor, truth)))
    scan = points(*cast(corridor, truth))
    prior = truth + np.array([0.3, 0.0, 0.0])  # the odometry says 30 cm further on
    res = match(scan, LineMap(ref, 0.03), prior, prior, MatcherConfig())
    assert res.weakest_points < 5.0  # nothing fixes the along-corridor direction
    assert res.pose[0] == pytest.approx(prior[0], abs=0.01)  # the prior keeps it
    assert res.pose[1] == pytest.approx(truth[1], abs=0.005)  # the walls fix the rest


def test_too_few_points_fail_and_return_the_prior():
    room = box_room(8, 6, 0, 0)
    ref = points(*cast(room, np.array([3.0, 3.0, 0.0])))
    prior = np.array([3.0, 3.0, 0.1])
    res = match(np.zeros((3, 2)), LineMap(ref), prior, prior, MatcherConfig())
    assert not res.ok
    assert np.array_equal(res.pose, prior)
    empty = match(ref, LineMap(np.zeros((0, 2))), prior, None, MatcherConfig())
    assert not empty.ok


def test_the_same_inputs_give_the_same_pose():
    room = box_room(10, 7, 3, 4)
    a, b = np.array([4.0, 3.0, 0.3]), np.array([4.2, 3.1, 0.35])
    ref = se2.transform_points(a, points(*cast(room, a)))
    scan = points(*cast(room, b))
    one = match(scan, LineMap(ref, 0.03), a, a, MatcherConfig())
    two = match(scan, LineMap(ref, 0.03), a, a, MatcherConfig())
    assert np.array_equal(one.pose, two.pose)
