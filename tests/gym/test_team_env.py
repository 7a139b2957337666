"""The PettingZoo ParallelEnv of a team, on short small-world episodes."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

from slam_uav.gym.team_env import ExploreParallelEnv

pytestmark = pytest.mark.slow


def test_parallel_api_test_passes():
    env = ExploreParallelEnv(vehicles=2, world="small", max_time_s=4)
    try:
        parallel_api_test(env, num_cycles=10)
    finally:
        env.close()


def test_a_team_of_two_explores_the_small_world_with_goal_actions():
    env = ExploreParallelEnv(
        vehicles=2,
        world="small",
        action_type="goal",
        frame_skip=10,
        max_time_s=120,
        render_mode="rgb_array",
    )
    try:
        obs, infos = env.reset(seed=4)
        assert set(obs) == {"uav_0", "uav_1"}
        returns = dict.fromkeys(env.possible_agents, 0.0)
        while env.agents:
            obs, rewards, terms, truncs, infos = env.step({a: 0 for a in env.agents})
            for a, r in rewards.items():
                returns[a] += r
        info = infos["uav_0"]
        assert info["reason"] == "coverage" and info["coverage"] >= 0.95
        assert all(i["collisions"] == 0 for i in infos.values())
        assert info["min_separation_m"] > 0.8
        assert all(np.isfinite(r) for r in returns.values())
        assert env.render().shape[2] == 3
    finally:
        env.close()
