"""What the single- and multi-agent environments share: building a mission whose planners
are the agents' (:mod:`slam_uav.gym.policy_planner`) and stepping it a frame skip at a time."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from slam_uav.config import Config, load_config
from slam_uav.gym.agent import AgentSlot
from slam_uav.gym.config import ExploreEnvConfig
from slam_uav.gym.observation import ObservationBuilder

VELOCITY_PLANNER = "slam_uav.gym.policy_planner:VelocityPolicyPlanner"
GOAL_PLANNER = "slam_uav.gym.policy_planner:GoalPolicyPlanner"
COLLISION = "collision"
ENDS_BY_TIME = ("timeout", "takeoff_failed")  # truncated; every other reason terminates


def planner_path(cfg: ExploreEnvConfig) -> str:
    """The ``--nav`` import path of the agents' planner."""
    return GOAL_PLANNER if cfg.action_type == "goal" else VELOCITY_PLANNER


def mission_config(cfg: ExploreEnvConfig, run_seed: int) -> Config:
    """The mission's configuration for one episode (the file and ``--set`` overrides, then
    the environment's own settings, and the ``--fault`` events)."""
    overrides = [
        *cfg.overrides,
        f"seed={run_seed}",
        f"mission.max_time_s={cfg.max_time_s}",
        f"mission.coverage_complete={cfg.coverage_complete}",
    ]
    if cfg.action_type == "velocity":
        overrides += [
            f"nav.gym_velocity.max_speed_mps={cfg.max_speed_mps}",
            f"nav.gym_velocity.max_yaw_rate_rps={cfg.max_yaw_rate_rps}",
        ]
    return load_config(cfg.config, overrides, cfg.faults)


def agent_action_space(cfg: ExploreEnvConfig) -> spaces.Space:
    """One agent's action space: Discrete(K) goal candidates, or the body-frame velocity
    Box(-1, 1, (3,))."""
    if cfg.action_type == "goal":
        return spaces.Discrete(cfg.num_goals)
    return spaces.Box(-1.0, 1.0, (3,), np.float32)


def observation_builder(cfg: ExploreEnvConfig) -> ObservationBuilder:
    """The observation of ``cfg``'s episodes (sensor sizes from the mission config)."""
    mission = mission_config(cfg, 0)
    return ObservationBuilder(
        cfg, mission.grid.resolution_m, mission.lidar.beams, mission.lidar.range_max_m
    )


def advance(episode, slots: Sequence[AgentSlot], frame_skip: int) -> str | None:
    """Step ``episode`` until every slot's planner flew ``frame_skip`` more navigation periods;
    the reason the run ended on the way (``"collision"`` for a new collision), or None."""
    targets = [s.calls + frame_skip for s in slots]
    counts = [s.evaluation.collisions.count for s in slots]
    while True:
        reason = episode.step()
        if reason is not None:
            return reason
        if any(s.evaluation.collisions.count > c for s, c in zip(slots, counts, strict=True)):
            return COLLISION
        if all(s.calls >= t for s, t in zip(slots, targets, strict=True)):
            return None


def episode_seeds(rng: np.random.Generator) -> int:
    """The mission seed of an episode, drawn from the environment's generator."""
    return int(rng.integers(2**31 - 1))
