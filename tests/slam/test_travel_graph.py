"""The travel graph (shortest travel through odometry steps and closures) and the loop
closer's drift gate built on it."""

import numpy as np
import pytest

from slam_uav.slam import se2
from slam_uav.slam.laser_loops import LaserLoopCloser, LoopConfig
from slam_uav.slam.travel_graph import TravelGraph


def _chain(n: int, step: np.ndarray, turn_travel: float = 0.5) -> TravelGraph:
    graph = TravelGraph(turn_travel)
    for k in range(1, n):
        graph.add_step(k, step)
    return graph


@pytest.mark.parametrize("n", [2, 7, 40])
def test_travel_along_a_chain_is_the_sum_of_its_steps(n):
    travel = _chain(n, np.array([0.3, 0.4, 0.0])).travel_from(0)
    np.testing.assert_allclose(travel, 0.5 * np.arange(n))


def test_a_turn_counts_as_travel():
    travel = _chain(3, np.array([0.0, 0.0, -0.2]), turn_travel=0.5).travel_from(2)
    np.testing.assert_allclose(travel, [0.2, 0.1, 0.0])


def test_a_closure_shortcuts_the_path():
    graph = _chain(21, np.array([1.0, 0.0, 0.0]))
    graph.add_link(2, 18)
    travel = graph.travel_from(20)
    assert travel[18] == pytest.approx(2.0)
    assert travel[2] == pytest.approx(2.0, abs=1e-5)
    assert travel[10] == pytest.approx(10.0)  # 20 -> 18 -> 2 -> 10 is 10 m too


def _closer_on_a_square_loop(side_steps: int) -> tuple[LaserLoopCloser, np.ndarray]:
    """A closer whose keyframes went round a square of ``side_steps`` 0.5 m steps a side."""
    closer = LaserLoopCloser(LoopConfig())
    poses = [np.zeros(3)]
    for k in range(1, 4 * side_steps + 1):
        turn = np.pi / 2 if k % side_steps == 0 else 0.0
        step = np.array([0.5, 0.0, turn])
        closer.add_step(k, step)
        poses.append(se2.compose(poses[-1], step))
    return closer, np.array(poses)


@pytest.mark.parametrize("side_steps", [10, 25])
def test_the_drift_gate_takes_the_estimate_and_refuses_flips_and_far_shifts(side_steps):
    closer, poses = _closer_on_a_square_loop(side_steps)
    cfg = closer.cfg
    c, k = 1, len(poses) - 1
    travel = float(closer._travel.travel_from(k)[c])
    estimate = se2.between(poses[c], poses[k])
    allowed_m = cfg.drift_base_m + cfg.drift_fraction * travel
    allowed_rad = cfg.heading_drift_base_rad + cfg.heading_drift_rad_per_m * travel
    assert closer._within_drift(c, k, estimate, poses)
    inside = se2.compose(estimate, np.array([0.9 * allowed_m, 0.0, 0.9 * allowed_rad]))
    assert closer._within_drift(c, k, inside, poses)
    flipped = se2.compose(estimate, np.array([0.0, 0.0, np.pi]))
    assert not closer._within_drift(c, k, flipped, poses)
    shifted = se2.compose(estimate, np.array([0.0, 1.1 * allowed_m, 0.0]))
    assert not closer._within_drift(c, k, shifted, poses)
