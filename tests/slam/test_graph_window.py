"""The bounded pose graph: retired keyframes marginalised out of iSAM2 (slam/graph_window.py).

Small synthetic graphs with known answers: a square-ish loop flown again and again, odometry
with noise, UWB ranges to four anchors. The bounded graph's estimate is compared with the
unbounded one, and its size and the work of an update are checked by structure (variables
re-eliminated, factors held), never by timing.
"""

from __future__ import annotations

import gtsam
import numpy as np
import pytest
from gtsam.symbol_shorthand import X

from slam_uav.config import FactorGraphConfig
from slam_uav.slam import se2
from slam_uav.slam.factor_graph import PoseGraph
from slam_uav.slam.graph_window import KeyframeArchive, marginalize
from slam_uav.slam.map_keyframes import MapKeyframes

ANCHORS = {
    0: np.array([0.0, 0.0, 2.5]),
    1: np.array([10.0, 0.0, 0.3]),
    2: np.array([10.0, 8.0, 1.8]),
    3: np.array([0.0, 8.0, 0.9]),
}
TAG_Z = 1.1


def truth(k: int) -> np.ndarray:
    """Keyframe ``k`` of a 40-keyframe loop around (5, 4), heading along it."""
    a = 2 * np.pi * k / 40
    return np.array([5 + 4 * np.cos(a), 4 + 3 * np.sin(a), a + np.pi / 2])


def fly(graph: PoseGraph, n: int, seed: int = 0, loop_every: int = 0) -> list[int]:
    """``n`` keyframes of the loop with noisy odometry and ranges; a loop closure to the
    keyframe one lap back every ``loop_every`` keyframes (0: none). Returns the closures'
    newer keyframes."""
    rng = np.random.default_rng(seed)
    graph.add_first_pose(0.0, truth(0), np.array([0.05, 0.05, 0.02]))
    graph.update()
    closed = []
    for k in range(1, n):
        step = se2.between(truth(k - 1), truth(k)) + rng.normal(0, [0.01, 0.01, 0.003])
        graph.add_keyframe(k, 0.4 * k, step)
        for j, a in ANCHORS.items():
            r = float(np.sqrt(np.sum((truth(k)[:2] - a[:2]) ** 2) + (TAG_Z - a[2]) ** 2))
            graph.add_range(k, j, r + rng.normal(0, 0.05), TAG_Z)
        graph.update()
        if loop_every and k >= 40 and k % loop_every == 0:
            delta = se2.between(truth(k - 40), truth(k))
            graph.add_loop_closure(k - 40, k, delta, np.array([0.02, 0.02, 0.005]))
            graph.update()
            closed.append(k)
    return closed


def bounded(window: int = 20, batch: int = 10) -> PoseGraph:
    cfg = FactorGraphConfig()
    return PoseGraph(
        cfg, ANCHORS, relinearize_window=100, window_keyframes=window, retire_batch_keyframes=batch
    )


def unbounded() -> PoseGraph:
    return PoseGraph(FactorGraphConfig(), ANCHORS, relinearize_window=100)


def test_below_the_bound_the_graph_is_exactly_the_unbounded_one():
    a, b = bounded(window=40, batch=20), unbounded()
    fly(a, 60, loop_every=7)
    fly(b, 60, loop_every=7)
    assert a.size().graph_keyframes == 60
    assert not a.take_retired()
    np.testing.assert_array_equal(a.poses(), b.poses())


def test_window_estimate_matches_the_full_estimate():
    a, b = bounded(), unbounded()
    fly(a, 120, loop_every=9)
    fly(b, 120, loop_every=9)
    pa, pb = a.poses(), b.poses()
    assert pa.shape == pb.shape == (120, 3)
    np.testing.assert_array_equal(a.indices, b.indices)
    # the window (the retired part marginalised at its estimate then, closures one lap back
    # turned into priors at archived poses) stays well within the range noise (0.05 m) of
    # full smoothing; the archived poses are fixed-lag estimates
    assert np.abs(pa[-20:, :2] - pb[-20:, :2]).max() < 0.015
    assert np.abs(pa[:, :2] - pb[:, :2]).max() < 0.03
    truths = np.array([truth(k) for k in range(120)])
    err_a = np.hypot(*(pa[:, :2] - truths[:, :2]).T)
    err_b = np.hypot(*(pb[:, :2] - truths[:, :2]).T)
    assert np.sqrt(np.mean(err_a**2)) < 1.1 * np.sqrt(np.mean(err_b**2))


def test_graph_size_stays_bounded_and_every_keyframe_is_kept():
    g = bounded(window=20, batch=10)
    fly(g, 200)
    size = g.size()
    assert size.keyframes == 200 and g.num_keyframes == 200
    assert 20 <= size.graph_keyframes <= 30
    # odometry, 4 ranges and the marginal per keyframe at most: a bound, not the mission
    assert size.factors <= 6 * 30
    assert g.num_ranges == 4 * 199
    assert len(g.times()) == 200 and np.all(np.diff(g.times()) > 0)
    assert g.is_retired(0) and not g.is_retired(199)
    with pytest.raises(KeyError):
        g.covariance(0)
    assert g.covariance(199).shape == (3, 3)


def test_loop_closure_work_does_not_grow_with_the_mission():
    """Closures back to the first lap (a revisit of the explored map): in the bounded graph
    each re-eliminates a few variables and the graph's factors stay bounded, over a mission
    ten laps long; the unbounded graph's factors grow with it."""
    a, b = bounded(window=20, batch=10), unbounded()
    work: dict[int, list[tuple[int, int]]] = {id(a): [], id(b): []}
    for g in (a, b):
        fly(g, 41)
        for k in range(41, 401):
            g.add_keyframe(k, 0.4 * k, se2.between(truth(k - 1), truth(k)))
            g.update()
            if k % 20 == 0:
                first_lap = (7 * k // 20) % 40  # a different old keyframe each time
                g.add_loop_closure(first_lap, k, se2.between(truth(first_lap), truth(k)))
                g.update()
                work[id(g)].append((g.last_result.getVariablesReeliminated(), g.size().factors))
    reelim_a, factors_a = zip(*work[id(a)], strict=True)
    _, factors_b = zip(*work[id(b)], strict=True)
    assert max(reelim_a) <= 5  # the new keyframe and its neighbours: a prior, not a loop
    assert max(factors_a) <= 2 * 31  # odometry, closures and marginals of <= 30 keyframes
    assert factors_b[-1] > 500 and factors_b[-1] > 2 * factors_b[0]


def test_closure_to_a_retired_keyframe_becomes_a_prior_at_its_archived_pose():
    cfg = FactorGraphConfig(robust_kernel="none")  # the exact weighted answer
    g = PoseGraph(cfg, ANCHORS, window_keyframes=20, retire_batch_keyframes=10)
    fly(g, 60)
    assert g.is_retired(5)
    before = g.pose(5)
    g.add_keyframe(60, 24.0, se2.between(truth(59), truth(60)) + np.array([0.1, 0.0, 0.0]))
    g.update()
    assert np.hypot(*(g.pose(60)[:2] - truth(60)[:2])) > 0.08
    delta = se2.between(g.pose(5), truth(60))
    g.add_loop_closure(5, 60, delta, np.array([0.005, 0.005, 0.001]))
    g.update()
    np.testing.assert_array_equal(g.pose(5), before)  # the map does not move
    err = se2.between(truth(60), g.pose(60))  # yaw wrapped
    np.testing.assert_allclose(err, 0.0, atol=0.01)


def test_marginalize_keeps_the_information_of_a_chain():
    """Eliminating x0 from prior(x0) + between(x0, x1) leaves x1's marginal: the same
    covariance as the full graph gives for x1."""
    noise = gtsam.noiseModel.Diagonal.Sigmas(np.array([0.1, 0.2, 0.05]))
    g = gtsam.NonlinearFactorGraph()
    g.add(gtsam.PriorFactorPose2(X(0), gtsam.Pose2(0, 0, 0), noise))
    g.add(gtsam.BetweenFactorPose2(X(0), X(1), gtsam.Pose2(1, 0, 0.3), noise))
    v = gtsam.Values()
    v.insert(X(0), gtsam.Pose2(0, 0, 0))
    v.insert(X(1), gtsam.Pose2(1, 0, 0.3))
    full = gtsam.Marginals(g, v).marginalCovariance(X(1))
    reduced = marginalize(g, v, [X(0)])
    assert reduced.dropped == 2 and not reduced.kept and len(reduced.marginals) == 1
    only = gtsam.Values()
    only.insert(X(1), gtsam.Pose2(1, 0, 0.3))
    cov = gtsam.Marginals(reduced.graph(), only).marginalCovariance(X(1))
    np.testing.assert_allclose(cov, full, rtol=1e-9, atol=1e-12)


def test_archive_and_map_keyframes():
    arc = KeyframeArchive()
    for i in range(100):
        arc.add(i, 0.5 * i, np.array([i, 0.0, 0.1]))
    assert len(arc) == 100 and 42 in arc and 100 not in arc
    np.testing.assert_array_equal(arc.pose(42), [42.0, 0.0, 0.1])
    with pytest.raises(ValueError):
        arc.add(50, 1.0, np.zeros(3))
    maps = MapKeyframes(1.0, np.radians(60))
    assert maps.keep(np.array([0.0, 0.0, 0.0]))
    assert not maps.keep(np.array([0.5, 0.0, 0.5]))  # near, same heading: a revisit
    assert maps.keep(np.array([0.5, 0.0, 2.0]))  # near but turned: a new view
    assert maps.keep(np.array([3.0, 0.0, 0.0]))  # far
    assert len(maps) == 3 and maps.dropped == 1
