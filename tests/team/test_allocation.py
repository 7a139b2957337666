"""Goal assignment: one goal per vehicle while there are enough, the cheapest such choice."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from slam_uav.nav.coordination import discounted_utility
from slam_uav.team.allocation import assign_goals


@pytest.mark.parametrize("seed", range(20))
def test_never_the_same_goal_twice_and_optimal_when_there_are_enough(seed):
    rng = np.random.default_rng(seed)
    n_vehicles = int(rng.integers(1, 5))
    n_goals = int(rng.integers(n_vehicles, 8))
    cost = rng.uniform(1.0, 60.0, size=(n_vehicles, n_goals))
    got = assign_goals(cost)
    assert None not in got and len(set(got)) == n_vehicles
    best = min(
        sum(cost[i, g] for i, g in enumerate(perm))
        for perm in itertools.permutations(range(n_goals), n_vehicles)
    )
    assert sum(cost[i, g] for i, g in enumerate(got)) == pytest.approx(best)


def test_fewer_goals_than_vehicles_leave_some_without_and_unreachable_is_never_given():
    cost = np.array([[5.0, np.inf], [1.0, np.inf], [np.inf, np.inf]])
    assert assign_goals(cost) == [None, 0, None]
    assert assign_goals(np.zeros((3, 0))) == [None, None, None]


def test_utility_can_outweigh_a_longer_trip():
    cost = np.array([[10.0, 12.0]])
    assert assign_goals(cost) == [0]
    assert assign_goals(cost, utility=np.array([1.0, 5.0]), utility_weight=1.0) == [1]


def test_discount_near_claimed_goals():
    goals = np.array([[0.0, 0.0], [2.0, 0.0], [10.0, 0.0]])
    u = discounted_utility(goals, np.array([[0.0, 0.0]]), range_m=4.0)
    assert u.tolist() == [0.0, 0.5, 1.0]
