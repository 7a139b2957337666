"""slam_uav/Explore-v0 and the PettingZoo team environment on short small-world episodes."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import slam_uav.gym  # noqa: F401  (registers the environment)
from slam_uav.errors import UserError
from slam_uav.gym import ENV_ID
from slam_uav.gym.explore_env import ExploreEnv
from slam_uav.gym.observation import OCCUPIED
from slam_uav.gym.render import VEHICLE_RGB

pytestmark = pytest.mark.slow


def _rollout(env, seed: int, steps: int):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    trace = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        trace.append((obs, reward, terminated, truncated, info["distance_m"]))
        if terminated or truncated:
            break
    return trace


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(np.array_equal(a, b))


def test_make_finds_it_with_the_documented_spaces():
    env = gymnasium.make(ENV_ID, world="small", include_scan=True, max_time_s=4)
    try:
        space = env.observation_space
        assert set(space.spaces) == {"map", "pose", "velocity", "scan"}
        assert space["map"].shape == (64, 64) and space["scan"].shape == (1081,)
        assert env.action_space.shape == (3,)
        obs, info = env.reset(seed=0)
        assert space.contains(obs)
        assert info["reason"] is None and info["sim_time_s"] > 0
    finally:
        env.close()


def test_check_env_passes_for_both_action_types():
    for kind in ("velocity", "goal"):
        env = ExploreEnv(world="small", action_type=kind, max_time_s=3)
        try:
            check_env(env, skip_render_check=True)
        finally:
            env.close()


def test_the_same_seed_gives_the_same_episode():
    a = ExploreEnv(world="small", max_time_s=4)
    b = ExploreEnv(world="small", max_time_s=4)
    try:
        first, second = _rollout(a, 7, 15), _rollout(b, 7, 15)
        assert _same(first, second)
        assert not _same(first, _rollout(a, 8, 15))  # another seed: another start or noise
    finally:
        a.close()
        b.close()


def test_observation_is_the_estimate_not_the_truth():
    env = ExploreEnv(world="small", max_time_s=20)
    try:
        env.reset(seed=1)
        errors = []
        for _ in range(60):
            obs, *_ = env.step(np.array([0.6, 0.0, 0.3], dtype=np.float32))
            est = env.unwrapped._slot.vehicle.estimator
            assert np.allclose(obs["pose"][:2], est.current_pose()[:2], atol=1e-5)
            truth = env.unwrapped._episode.last_out.truth.position_m[:2]
            errors.append(float(np.hypot(*(obs["pose"][:2] - truth))))
        assert max(errors) > 1e-4  # never the true position itself
    finally:
        env.close()


def test_flying_into_a_wall_without_the_safety_layer_terminates_with_the_penalty():
    env = ExploreEnv(world="small", max_time_s=60, overrides=["nav.safety.enabled=false"])
    try:
        env.reset(seed=0)
        for _ in range(1200):
            obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0, 0.0]))
            if terminated or truncated:
                break
        assert terminated and info["reason"] == "collision" and info["collided"]
        assert reward < -0.5 * env.settings.reward.collision_penalty
        assert (obs["map"] == OCCUPIED).any()
        with pytest.raises(gymnasium.error.ResetNeeded):
            env.step(np.zeros(3))
    finally:
        env.close()


def test_goal_actions_explore_the_small_world_and_render():
    env = ExploreEnv(
        world="small", action_type="goal", frame_skip=10, max_time_s=120, render_mode="rgb_array"
    )
    try:
        obs, first = env.reset(seed=2)
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(0)  # the nearest: Algorithm 4
            total += reward
            if terminated or truncated:
                break
        assert terminated and info["reason"] == "coverage", info
        assert info["coverage"] >= 0.95 and info["t90_s"] is not None
        assert info["ate_m"] is not None and info["ate_m"] < 0.2
        # the reward's bookkeeping: the estimated free area gained minus 0.1 per second
        gained = info["known_free_m2"] - first["known_free_m2"]
        assert total == pytest.approx(gained - 0.1 * (info["sim_time_s"] - first["sim_time_s"]))
        assert gained > 5.0
        img = env.render()
        assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
        assert (img == VEHICLE_RGB[0]).all(axis=2).any()
    finally:
        env.close()


def test_generated_worlds_change_with_the_seed_and_repeat_with_it():
    env = ExploreEnv(world="generated", max_time_s=2)
    try:
        env.reset(seed=3)
        first = env.unwrapped._episode.mission.spec
        env.reset(seed=4)
        other = env.unwrapped._episode.mission.spec
        env.reset(seed=3)
        again = env.unwrapped._episode.mission.spec
        assert first.name != other.name and first.name == again.name
        assert first.model_dump() == again.model_dump()
    finally:
        env.close()


def test_vector_env_runs_workers_in_processes():
    envs = gymnasium.vector.AsyncVectorEnv(
        [lambda: gymnasium.make(ENV_ID, world="small", max_time_s=3) for _ in range(2)]
    )
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["map"].shape == (2, 64, 64)
        for _ in range(3):
            obs, reward, terminated, truncated, _ = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and np.isfinite(reward).all()
    finally:
        envs.close()


def test_bad_settings_are_one_line_user_errors():
    with pytest.raises(UserError, match="action_type"):
        ExploreEnv(action_type="teleport")
    with pytest.raises(UserError, match="unknown config key 'env.speed'"):
        ExploreEnv(speed=3)
    with pytest.raises(UserError, match="unknown world"):
        ExploreEnv(world="no_such_world")


def test_faults_reach_every_episode_and_a_bad_one_is_a_user_error():
    from slam_uav.gym.config import env_config
    from slam_uav.gym.session import mission_config

    cfg = env_config(world="small", faults=["lidar_blackout@1:0.5", "wind@0:1.0"])
    events = mission_config(cfg, 3).faults
    assert [(e.kind, e.t_s) for e in events] == [("lidar_blackout", 1.0), ("wind", 0.0)]
    env = ExploreEnv(world="small", max_time_s=3, faults=["lidar_blackout@1:0.5"])
    try:
        _rollout(env, 0, 30)  # flies through the blackout
    finally:
        env.close()
    with pytest.raises(UserError, match="--fault 'lidar_blackout@x'"):
        ExploreEnv(faults=["lidar_blackout@x"])
