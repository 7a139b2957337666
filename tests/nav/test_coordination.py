"""Team coordination in the planners and the safety layer: a claimed goal pushes a teammate's
choice elsewhere (Burgard's discount), a lower id's claim nearby makes a vehicle yield, and
teammates are obstacles with the larger disc for the higher-priority one. A vehicle alone
chooses as the paper's rule does."""

from __future__ import annotations

import numpy as np

from slam_uav.config import SafetyConfig, TargetConfig
from slam_uav.nav.base import NavInput, TeamView
from slam_uav.nav.coordination import discounted_utility, team_order
from slam_uav.nav.safety import SafetyLayer
from slam_uav.nav.target import TargetPlanner
from slam_uav.types import Pose2, VelocityCommand

from .test_planning_grid import room_grid


def _view(me, ids, positions, goals):
    ids = np.asarray(ids, dtype=int)
    return TeamView(me, ids, np.asarray(positions, float).reshape(-1, 2), np.zeros(len(ids)),
                    np.asarray(goals, float).reshape(-1, 2))  # fmt: skip


def _first_goal(team, xy=(2.0, 3.0)):
    planner = TargetPlanner(TargetConfig(), 1.0)
    inp = NavInput(0.0, Pose2(*xy, 0.0), np.eye(3), 1.0, None, room_grid(known_x_max=6.5), True,
                   team)  # fmt: skip
    planner.step(inp)
    return planner


def test_a_claimed_goal_sends_the_teammate_elsewhere():
    alone = _first_goal(None)
    assert alone.goal is not None
    claimed = alone.goal.copy()  # vehicle 0 took the nearest open space
    mate = _first_goal(_view(1, [0], [[2.0, 3.0]], [claimed]))
    assert mate.goal is not None
    # the frontier is the line x = 6.5, y in (0, 6): the claim sits in its middle, so the
    # teammate goes to one of its ends, 2.5 m away, not next to the claim
    assert np.hypot(*(mate.goal - claimed)) >= 2.4
    # with no claim (or no teammate) the choice is the paper's nearest candidate
    unclaimed = _first_goal(_view(1, [0], [[2.0, 3.0]], [[np.nan, np.nan]]))
    np.testing.assert_array_equal(unclaimed.goal, alone.goal)


def test_a_goal_near_a_lower_ids_claim_is_given_up():
    planner = _first_goal(None)
    goal = planner.goal.copy()
    near_claim = goal + np.array([0.0, 0.5])
    # a claim of a higher id does not make vehicle 0 yield, one of a lower id does
    assert not _yields(goal, _view(0, [1], [[1.0, 1.0]], [near_claim]))
    assert _yields(goal, _view(2, [1], [[1.0, 1.0]], [near_claim]))


def _yields(goal, team) -> bool:
    planner = TargetPlanner(TargetConfig(), 1.0)
    planner.goal = goal.copy()
    return planner._yield_goal(team) and planner.goal is None and planner.team_yields == 1


def test_team_order_is_distance_alone_without_claims():
    cands = np.random.default_rng(0).uniform(0, 10, (30, 2))
    here = np.array([1.0, 1.0])
    plain = np.argsort(np.hypot(*(cands - here).T), kind="stable")
    assert np.array_equal(team_order(cands, here, None, 5.0, 15.0), plain)
    no_claims = _view(0, [1], [[3.0, 3.0]], [[np.nan, np.nan]])
    assert np.array_equal(team_order(cands, here, no_claims, 5.0, 15.0), plain)
    u = discounted_utility(cands, np.array([[5.0, 5.0]]), 5.0)
    assert u.min() >= 0.0 and u.max() <= 1.0


def _toward(safety, team, me_xy=(0.0, 0.0), v=(0.8, 0.0)):
    cmd = VelocityCommand(v[0], v[1], 1.0, 0.0, "world")
    out = safety.filter(cmd, Pose2(*me_xy, 0.0), None, None, team)
    return out.vx_mps


def test_teammates_are_obstacles_and_the_higher_id_keeps_the_larger_distance():
    cfg = SafetyConfig()
    safety = SafetyLayer(cfg)
    ahead = [[1.1, 0.0]]  # a teammate 1.1 m ahead, flying at it at 0.8 m/s
    assert _toward(safety, None) == 0.8  # nobody there
    as_lower = _toward(safety, _view(0, [1], ahead, [[np.nan, np.nan]]))
    as_higher = _toward(safety, _view(1, [0], ahead, [[np.nan, np.nan]]))
    assert as_higher < as_lower < 0.8  # both slowed; the higher id more (its disc is larger)
    assert as_higher <= 0.0  # within the larger disc's clearance: it backs off
    # inside the disc: pushed away whatever it was asked
    assert _toward(safety, _view(1, [0], [[0.3, 0.0]], [[np.nan, np.nan]])) < 0.0
