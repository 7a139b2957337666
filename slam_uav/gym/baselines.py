"""Baseline policies for the exploration environments: the built-in planners' rules as
policies of the goal action, and random ones. Each maps an observation to an action.

* :class:`NearestGoalPolicy` (``target``): always candidate 0, the nearest one: the target
  planner's SelectNextDestination (Algorithm 4) through the goal action.
* :class:`TourGoalPolicy` (``tsp``): the first stop of the shortest open tour from the vehicle
  through the candidates (straight-line costs, LKH via :mod:`slam_uav.nav.atsp`): the tsp
  planner's rule on the K candidates of the observation (the tsp planner itself also
  clusters viewpoints and costs paths on the map).
* :class:`RandomPolicy`: a uniformly random action (either action type).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from slam_uav.nav.atsp import solve_open_atsp


class NearestGoalPolicy:
    """The nearest candidate (goal action)."""

    name = "target"

    def __call__(self, obs: dict[str, np.ndarray]) -> int:
        return 0


class TourGoalPolicy:
    """The first stop of the open tour through the candidates (goal action)."""

    name = "tsp"

    def __call__(self, obs: dict[str, np.ndarray]) -> int:
        goals = obs["goals"]
        valid = np.flatnonzero(goals[:, 2] > 0.5)
        if len(valid) <= 1:
            return 0
        nodes = np.vstack([np.zeros(2), goals[valid, :2]])  # the vehicle is the origin
        cost = np.hypot(*(nodes[:, None, :] - nodes[None, :, :]).transpose(2, 0, 1))
        order = solve_open_atsp(cost)
        return int(valid[order[1] - 1])


class RandomPolicy:
    """A uniformly random action of ``action_space`` (seeded)."""

    name = "random"

    def __init__(self, action_space: spaces.Space, seed: int = 0) -> None:
        self.space = action_space
        self.space.seed(seed)

    def __call__(self, obs: dict[str, np.ndarray]) -> Any:
        return self.space.sample()


def run_episode(env, policy, seed: int) -> dict[str, Any]:
    """One episode of ``policy`` in ``env`` from ``reset(seed=seed)``: its return, length and
    final ``info``."""
    obs, info = env.reset(seed=seed)
    total, steps = 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
    return {"return": total, "steps": steps, "terminated": terminated, **info}
