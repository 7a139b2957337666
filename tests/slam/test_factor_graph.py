"""The UWB range factor and the iSAM2 pose graph: small graphs with known answers.

In the style of GTSAM's python tests: graphs built inline, ``symbol_shorthand`` keys, custom
Jacobians checked against central differences on the Pose2 tangent (through ``retract``).
"""

from __future__ import annotations

import gtsam
import numpy as np
import pytest
from gtsam.symbol_shorthand import B, S, X

from slam_uav.config import FactorGraphConfig
from slam_uav.slam.factor_graph import PoseGraph, make_range_factor, range_model

ANCHORS = {
    0: np.array([0.0, 0.0, 2.5]),
    1: np.array([10.0, 0.0, 0.3]),
    2: np.array([10.0, 8.0, 1.8]),
    3: np.array([0.0, 8.0, 0.9]),
}
TAG_Z = 1.1


def true_range(xy_yaw: np.ndarray, anchor: np.ndarray, lever=(0.0, 0.0), z=TAG_Z) -> float:
    c, s = np.cos(xy_yaw[2]), np.sin(xy_yaw[2])
    tag = xy_yaw[:2] + np.array([c * lever[0] - s * lever[1], s * lever[0] + c * lever[1]])
    return float(np.sqrt(np.sum((tag - anchor[:2]) ** 2) + (z - anchor[2]) ** 2))


def values_with(pose: gtsam.Pose2, bias: float = 0.0, scale: float = 0.0) -> gtsam.Values:
    v = gtsam.Values()
    v.insert(X(0), pose)
    v.insert(B(1), bias)
    v.insert(S(1), scale)
    return v


# --------------------------------------------------------------------------- the factor


def test_range_model_value_is_3d_distance_with_lever_arm_plus_bias():
    pose = np.array([1.0, 2.0, np.pi / 2])
    anchor = np.array([4.0, 6.0, 3.0])
    # lever arm (0.5, 0) in the body rotates to (0, 0.5) in the world at yaw 90 deg
    r, _, _, dist = range_model(pose, anchor, 1.0, np.array([0.5, 0.0]), bias_m=0.7)
    expected = np.sqrt(3.0**2 + 3.5**2 + 2.0**2)
    assert dist == pytest.approx(expected, abs=1e-12)
    assert r == pytest.approx(expected + 0.7, abs=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.4, np.pi])
def test_range_factor_jacobians_match_central_differences(yaw):
    pose = gtsam.Pose2(1.3, -0.4, yaw)
    anchor = np.array([4.0, 2.5, 2.7])  # 1.6 m above the tag
    lever = np.array([0.35, -0.22])
    noise = gtsam.noiseModel.Unit.Create(1)
    factor = make_range_factor(X(0), anchor, 5.0, TAG_Z, lever, noise, B(1), S(1))
    bias, scale = 0.4, 0.03
    a_mat, b_vec = factor.linearize(values_with(pose, bias, scale)).jacobian()

    def err(p=pose, b=bias, s=scale) -> float:
        return float(factor.unwhitenedError(values_with(p, b, s))[0])

    h = 1e-6
    numeric_pose = [
        (err(p=pose.retract(h * e)) - err(p=pose.retract(-h * e))) / (2 * h) for e in np.eye(3)
    ]
    numeric_bias = (err(b=bias + h) - err(b=bias - h)) / (2 * h)
    numeric_scale = (err(s=scale + h) - err(s=scale - h)) / (2 * h)
    np.testing.assert_allclose(a_mat[0, :3], numeric_pose, atol=1e-7)
    assert a_mat[0, 3] == pytest.approx(numeric_bias, abs=1e-7)
    assert a_mat[0, 4] == pytest.approx(numeric_scale, abs=1e-7)
    assert abs(a_mat[0, 2]) > 0.05  # the lever arm makes the range depend on yaw
    # value: b = -(predicted - measured) for a unit noise model
    predicted = (1 + scale) * true_range(np.array([1.3, -0.4, yaw]), anchor, lever) + bias
    assert -b_vec[0] == pytest.approx(predicted - 5.0, abs=1e-9)


def test_range_factor_matches_gtsams_range_factor_with_transform_at_equal_heights():
    """With the anchor at the tag's height the model is GTSAM's RangeFactorWithTransform2D."""
    from gtsam.symbol_shorthand import L

    pose, lever = gtsam.Pose2(1.3, -0.4, 0.9), np.array([0.35, -0.22])
    anchor = np.array([4.0, 2.5, TAG_Z])
    noise = gtsam.noiseModel.Isotropic.Sigma(1, 0.1)
    ours = make_range_factor(X(0), anchor, 5.0, TAG_Z, lever, noise)
    builtin = gtsam.RangeFactorWithTransform2D(
        X(0), L(0), 5.0, noise, gtsam.Pose2(lever[0], lever[1], 0.0)
    )
    v = gtsam.Values()
    v.insert(X(0), pose)
    v.insert(L(0), anchor[:2])
    a_ours, b_ours = ours.linearize(v).jacobian()
    a_builtin, b_builtin = builtin.linearize(v).jacobian()
    np.testing.assert_allclose(a_ours, a_builtin[:, :3], atol=1e-9)
    np.testing.assert_allclose(b_ours, b_builtin, atol=1e-9)


def test_range_factor_without_calibration_keys_has_one_key():
    noise = gtsam.noiseModel.Unit.Create(1)
    factor = make_range_factor(X(0), ANCHORS[0], 3.0, TAG_Z, np.zeros(2), noise)
    assert list(factor.keys()) == [X(0)]
    v = gtsam.Values()
    v.insert(X(0), gtsam.Pose2(2.0, 1.0, 0.0))
    assert factor.unwhitenedError(v)[0] == pytest.approx(
        true_range(np.array([2.0, 1.0, 0.0]), ANCHORS[0]) - 3.0
    )


# --------------------------------------------------------------------------- pose graph


def ranged_graph(truth: np.ndarray, start: np.ndarray, cfg: FactorGraphConfig) -> PoseGraph:
    graph = PoseGraph(cfg, ANCHORS)
    graph.add_first_pose(0.0, start, sigmas=np.array([100.0, 100.0, 0.01]))
    return graph


def test_pose_held_by_three_ranges_converges_from_a_wrong_start():
    truth = np.array([3.0, 5.0, 0.0])
    # relinearise at every step so that the extra iSAM2 steps are Gauss-Newton iterations
    cfg = FactorGraphConfig(robust_kernel="none", relinearize_threshold=1e-4, relinearize_skip=1)
    graph = ranged_graph(truth, np.array([6.0, 2.0, 0.0]), cfg)
    for j in (0, 1, 2):
        graph.add_range(0, j, true_range(truth, ANCHORS[j]), TAG_Z)
    graph.update(extra_iterations=10)
    np.testing.assert_allclose(graph.pose(0)[:2], truth[:2], atol=1e-5)
    np.testing.assert_allclose(graph.smoothed()[0, :2], truth[:2], atol=1e-5)  # weak prior: 3e-6


def solve_with_outlier(kernel: str, outlier_m: float = 3.0) -> np.ndarray:
    """Three ranging rounds to four anchors (sigma 0.1 m noise), one range too long."""
    rng = np.random.default_rng(7)
    truth = np.array([4.0, 3.0, 0.0])
    graph = ranged_graph(truth, truth + [0.5, -0.5, 0.0], FactorGraphConfig(robust_kernel=kernel))
    for round_ in range(3):
        for j in ANCHORS:
            outlier = outlier_m if (j, round_) == (2, 1) else 0.0
            noise = rng.normal(0.0, 0.1)
            graph.add_range(0, j, true_range(truth, ANCHORS[j]) + noise + outlier, TAG_Z)
    graph.update()
    return graph.smoothed()[0, :2]


@pytest.mark.parametrize("kernel", ["huber", "cauchy", "tukey"])
def test_robust_kernel_downweights_a_3m_outlier_and_no_kernel_does_not(kernel):
    truth = np.array([4.0, 3.0])
    clean = solve_with_outlier(kernel, outlier_m=0.0)
    assert np.linalg.norm(clean - truth) < 0.1  # noise only
    # the outlier moves the robust estimate by a few cm at most...
    assert np.linalg.norm(solve_with_outlier(kernel) - clean) < 0.04
    # ...but drags the least-squares one by decimetres
    moved = np.linalg.norm(solve_with_outlier("none") - solve_with_outlier("none", 0.0))
    assert moved > 0.2


def compose(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    c, s = np.cos(p[2]), np.sin(p[2])
    return np.array([p[0] + c * d[0] - s * d[1], p[1] + s * d[0] + c * d[1], p[2] + d[2]])


SQUARE = np.array(
    [[0, 0, 0], [2, 0, 0], [4, 0, np.pi / 2], [4, 2, np.pi], [2, 2, -np.pi / 2]], dtype=float
)


def test_square_loop_with_a_loop_closure_has_the_known_answer():
    """GTSAM's Pose2SLAMExample: 2 m sides, a closure from x4 back to x1, exact answer."""
    graph = PoseGraph(FactorGraphConfig(robust_kernel="none"), ANCHORS)
    sig = np.array([0.2, 0.2, 0.1])
    graph.add_first_pose(0.0, np.zeros(3), sigmas=np.array([0.3, 0.3, 0.1]))
    odometry = [np.array([2.0, 0.0, 0.0]), *[np.array([2.0, 0.0, np.pi / 2])] * 3]
    for k, d in enumerate(odometry, start=1):
        graph.add_keyframe(k, float(k), d, sigmas=sig)
        graph.update()
    graph.add_loop_closure(4, 1, np.array([2.0, 0.0, np.pi / 2]), sigmas=sig)
    graph.update(extra_iterations=3)
    est = graph.poses()
    np.testing.assert_allclose(est[:, :2], SQUARE[:, :2], atol=1e-6)
    yaw_err = np.angle(np.exp(1j * (est[:, 2] - SQUARE[:, 2])))
    np.testing.assert_allclose(yaw_err, 0.0, atol=1e-6)


def test_loop_closure_pulls_a_drifted_square_back():
    """Odometry that over-turns drifts; the closure brings x4 back near the truth."""
    graph = PoseGraph(FactorGraphConfig(robust_kernel="none"), ANCHORS)
    sig = np.array([0.05, 0.05, 0.05])
    graph.add_first_pose(0.0, np.zeros(3), sigmas=np.array([0.01, 0.01, 0.01]))
    odometry = [np.array([2.0, 0.0, 0.1]), *[np.array([2.0, 0.0, np.pi / 2 + 0.1])] * 3]
    for k, d in enumerate(odometry, start=1):
        graph.add_keyframe(k, float(k), d, sigmas=sig)
    graph.update()
    drift = np.linalg.norm(graph.pose(4)[:2] - SQUARE[4, :2])
    graph.add_loop_closure(4, 1, np.array([2.0, 0.0, np.pi / 2]), sigmas=sig / 10)
    graph.update(extra_iterations=5)
    assert drift > 0.5
    assert np.linalg.norm(graph.pose(4)[:2] - SQUARE[4, :2]) < 0.5 * drift


def test_loop_closure_solution_matches_batch_optimum():
    """iSAM2 after the closure equals GTSAM's own batch LM on the same factors."""
    cfg = FactorGraphConfig(robust_kernel="none")
    graph = PoseGraph(cfg, ANCHORS)
    sig = np.array([0.2, 0.2, 0.1])
    graph.add_first_pose(0.0, np.zeros(3), sigmas=np.array([0.3, 0.3, 0.1]))
    nl = gtsam.NonlinearFactorGraph()
    nl.add(
        gtsam.PriorFactorPose2(
            X(0), gtsam.Pose2(), gtsam.noiseModel.Diagonal.Sigmas(np.array([0.3, 0.3, 0.1]))
        )
    )
    init = gtsam.Values()
    init.insert(X(0), gtsam.Pose2())
    odo = [np.array([2.0, 0.0, 0.0]), *[np.array([2.0, 0.0, np.pi / 2])] * 3]
    noise = gtsam.noiseModel.Diagonal.Sigmas(sig)
    for k, d in enumerate(odo, start=1):
        graph.add_keyframe(k, float(k), d, sigmas=sig)
        nl.add(gtsam.BetweenFactorPose2(X(k - 1), X(k), gtsam.Pose2(*d), noise))
        init.insert(X(k), gtsam.Pose2(*graph.pose(k)))
    closure = np.array([2.1, 0.1, np.pi / 2 + 0.05])
    graph.add_loop_closure(4, 1, closure, sigmas=sig)
    nl.add(gtsam.BetweenFactorPose2(X(4), X(1), gtsam.Pose2(*closure), noise))
    graph.update(extra_iterations=5)
    batch = gtsam.LevenbergMarquardtOptimizer(nl, init).optimize()
    expected = np.array([[batch.atPose2(X(k)).x(), batch.atPose2(X(k)).y()] for k in range(5)])
    np.testing.assert_allclose(graph.poses()[:, :2], expected, atol=2e-3)  # relinearise at 0.1
    np.testing.assert_allclose(graph.smoothed()[:, :2], expected, atol=1e-6)


def drive_with_ranges(
    cfg: FactorGraphConfig, bias_anchor: int, bias_m: float, seed: int = 0, **kwargs
):
    rng = np.random.default_rng(seed)
    graph = PoseGraph(cfg, ANCHORS, **kwargs)
    truth = np.array([2.0, 2.0, 0.0])
    graph.add_first_pose(0.0, truth + [0.3, -0.2, 0.05])
    path = [truth]
    for k in range(1, 121):
        step = np.array([0.25, 0.0, 2 * np.pi / 60])  # circles of radius ~2.4 m
        truth = compose(truth, step)
        path.append(truth)
        graph.add_keyframe(k, 0.1 * k, step + rng.normal(0.0, [0.01, 0.01, 0.003]))
        for j, anchor in ANCHORS.items():
            r = true_range(truth, anchor) + rng.normal(0.0, cfg.range_sigma_m)
            graph.add_range(k, j, r + (bias_m if j == bias_anchor else 0.0), TAG_Z)
        graph.update()
    return graph, np.array(path)


def test_bias_states_recover_a_constant_1m_bias_on_one_anchor():
    cfg = FactorGraphConfig(estimate_range_bias=True, range_bias_prior_sigma_m=2.0)
    graph, path = drive_with_ranges(cfg, bias_anchor=1, bias_m=1.0)
    est = graph.smoothed()
    assert graph.range_bias(1, smoothed=True) == pytest.approx(1.0, abs=0.1)
    for j in (0, 2, 3):
        assert abs(graph.range_bias(j, smoothed=True)) < 0.1
    assert np.sqrt(np.mean(np.sum((est[:, :2] - path[:, :2]) ** 2, axis=1))) < 0.1
    # the online (iSAM2) estimate agrees with the batch one
    assert graph.range_bias(1) == pytest.approx(graph.range_bias(1, smoothed=True), abs=0.05)


def test_a_relinearisation_window_keeps_the_answer():
    cfg = FactorGraphConfig(estimate_range_bias=True, range_bias_prior_sigma_m=2.0)
    full, path = drive_with_ranges(cfg, bias_anchor=1, bias_m=1.0)
    windowed, _ = drive_with_ranges(cfg, bias_anchor=1, bias_m=1.0, relinearize_window=10)

    def rmse(poses: np.ndarray) -> float:
        return float(np.sqrt(np.mean(np.sum((poses[:, :2] - path[:, :2]) ** 2, axis=1))))

    # frozen old keyframes (here only 1 s of them) cost little online accuracy...
    assert rmse(windowed.poses()) < rmse(full.poses()) + 0.02
    assert windowed.range_bias(1) == pytest.approx(full.range_bias(1), abs=0.03)
    # ...and none after the batch smoothing, which relinearises everything
    np.testing.assert_allclose(windowed.smoothed(), full.smoothed(), atol=1e-4)
    with pytest.raises(ValueError):
        PoseGraph(cfg, ANCHORS, relinearize_window=0)


def test_without_bias_states_the_bias_is_absorbed_by_the_kernel_not_estimated():
    cfg = FactorGraphConfig()
    graph, _ = drive_with_ranges(cfg, bias_anchor=1, bias_m=1.0)
    assert graph.range_bias(1) is None
    res = graph.residuals()
    biased = res.anchor_id == 1
    # the biased anchor's ranges read long and are the ones the kernel downweights
    assert np.median(res.residual_m[biased]) > 0.5
    assert np.median(res.weight[biased]) < 0.5 < np.median(res.weight[~biased])


def test_scale_states_recover_a_range_scale_error():
    cfg = FactorGraphConfig(estimate_range_bias=True)
    rng = np.random.default_rng(3)
    graph = PoseGraph(cfg, ANCHORS, estimate_range_scale=True, range_scale_prior_sigma=0.1)
    truth = np.array([2.0, 2.0, 0.0])
    graph.add_first_pose(0.0, truth)
    for k in range(1, 121):
        step = np.array([0.25, 0.0, 2 * np.pi / 60])
        truth = compose(truth, step)
        graph.add_keyframe(k, 0.1 * k, step)
        for j, anchor in ANCHORS.items():
            graph.add_range(k, j, 1.05 * true_range(truth, anchor) + rng.normal(0, 0.05), TAG_Z)
        graph.update()
    graph.smoothed()
    for j in ANCHORS:
        assert graph.range_scale_error(j, smoothed=True) == pytest.approx(0.05, abs=0.01)


def test_covariance_is_world_frame_and_shrinks_with_ranges():
    cfg = FactorGraphConfig(robust_kernel="none")
    graph = PoseGraph(cfg, ANCHORS)
    # a prior that is loose along the body x axis only, at yaw 90 deg: loose along world y
    graph.add_first_pose(0.0, np.array([5.0, 4.0, np.pi / 2]), sigmas=np.array([2.0, 0.1, 0.1]))
    graph.update()
    world = graph.covariance(0)
    body = graph.covariance(0, frame="body")
    assert body[0, 0] == pytest.approx(4.0, rel=1e-6)
    assert world[1, 1] == pytest.approx(4.0, rel=1e-6)
    assert world[0, 0] == pytest.approx(0.01, rel=1e-6)
    graph.add_range(0, 3, true_range(np.array([5.0, 4.0, np.pi / 2]), ANCHORS[3]), TAG_Z)
    graph.add_range(0, 0, true_range(np.array([5.0, 4.0, np.pi / 2]), ANCHORS[0]), TAG_Z)
    graph.update()
    assert graph.covariance(0)[1, 1] < 0.1


def test_api_errors_and_bookkeeping():
    graph = PoseGraph(FactorGraphConfig(), ANCHORS)
    with pytest.raises(ValueError):
        graph.add_keyframe(1, 0.1, np.zeros(3))
    graph.add_first_pose(0.0, np.zeros(3))
    guess = graph.add_keyframe(1, 0.1, np.array([1.0, 0.0, np.pi / 2]))
    np.testing.assert_allclose(guess, [1.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(graph.pose(1), guess)  # pending: the initial guess
    with pytest.raises(ValueError):
        graph.add_keyframe(1, 0.2, np.zeros(3))
    with pytest.raises(KeyError):
        graph.add_range(7, 0, 3.0, TAG_Z)
    with pytest.raises(KeyError):
        graph.add_range(1, 42, 3.0, TAG_Z)
    ms = graph.update()
    assert ms > 0.0 and graph.num_keyframes == 2
    np.testing.assert_allclose(graph.times(), [0.0, 0.1])
    assert graph.poses().shape == (2, 3)
    with pytest.raises(RuntimeError):
        graph.residuals(smoothed=True)
