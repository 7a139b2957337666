"""A PettingZoo ``ParallelEnv`` of N UAVs exploring together (the team mission).

The mission is :class:`~slam_uav.mission.team_mission.TeamMission` (one PyBullet world, the
radio, map sharing, the safety discs around teammates) with every vehicle's planner replaced
by its agent's actions. Agents are ``uav_0`` .. ``uav_{N-1}``; each has the spaces of
``slam_uav/Explore-v0`` (:mod:`slam_uav.gym.explore_env`). Once a vehicle flies on the shared
map (after its UWB alignment), its map crop and goal candidates are the shared map's.

* Reward per agent: the free area its *own* estimator added (m²) minus the time penalty,
  minus the collision penalty for a collision of its own airframe.
* The episode ends for every agent at once: ``terminated`` when the merged map covers
  ``coverage_complete`` of the reachable floor, on any collision, or when every goal planner
  ended; ``truncated`` at ``max_time_s``. ``info`` per agent: its own figures, with
  ``coverage`` and ``t90_s`` of the merged map.
* Starts: ``start`` for ``uav_0`` (drawn per reset if None), the others spread from it as
  ``slam-uav run --vehicles N`` does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from slam_uav.eval.exploration import time_to_coverage
from slam_uav.gym.agent import AgentSlot
from slam_uav.gym.config import env_config
from slam_uav.gym.render import TopDownRenderer
from slam_uav.gym.session import (
    ENDS_BY_TIME,
    advance,
    agent_action_space,
    episode_seeds,
    mission_config,
    observation_builder,
    planner_path,
)
from slam_uav.gym.worlds import EpisodeWorlds
from slam_uav.mission.team_mission import TeamEpisode, TeamMission, spread_starts
from slam_uav.sim.simulator import MAX_VEHICLES


class ExploreParallelEnv(ParallelEnv):
    """N exploring UAVs as a PettingZoo parallel environment (see the module docstring)."""

    metadata = {"name": "slam_uav_explore_v0", "render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, vehicles: int = 2, render_mode: str | None = None, **settings: Any):
        if not 1 <= vehicles <= MAX_VEHICLES:
            raise ValueError(f"vehicles must be 1..{MAX_VEHICLES}, got {vehicles}")
        self.render_mode = render_mode
        self.settings = env_config(**settings)
        self.possible_agents = [f"uav_{i}" for i in range(vehicles)]
        self.agents: list[str] = []
        self._worlds = EpisodeWorlds(self.settings)
        self._builder = observation_builder(self.settings)
        obs_space = self._builder.space()
        act_space = agent_action_space(self.settings)
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: act_space for a in self.possible_agents}
        self._rng, _ = seeding.np_random(None)
        self._episode: TeamEpisode | None = None
        self._slots: list[AgentSlot] = []
        self._renderer: TopDownRenderer | None = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None or self._episode is None:
            self._rng, _ = seeding.np_random(seed)
        self._close_episode()
        spec = self._worlds.next(self._rng)
        first = self._worlds.start_of(spec, self._rng)
        starts = spread_starts(spec, len(self.possible_agents), first)
        cfg = mission_config(self.settings, episode_seeds(self._rng))
        mission = TeamMission(spec, planner_path(self.settings), starts, cfg)
        episode = self._episode = mission.open_episode()
        self._slots = [
            AgentSlot(self.settings, v, e, self._builder)
            for v, e in zip(episode.parts.vehicles, episode.parts.evaluations, strict=True)
        ]
        self._renderer = TopDownRenderer(spec.bounds_xy()) if self.render_mode else None
        reason = advance(episode, self._slots, 1)
        for slot in self._slots:
            slot.reward(episode.sim.t)
        self.agents = [] if reason is not None else list(self.possible_agents)
        observations = {
            a: s.observe() for a, s in zip(self.possible_agents, self._slots, strict=True)
        }
        return observations, self._infos(reason)

    def step(self, actions: dict[str, Any]):
        episode = self._episode
        if episode is None or not self.agents:
            raise RuntimeError("call reset() before step() (the episode is over)")
        for agent, slot in zip(self.possible_agents, self._slots, strict=True):
            if agent in actions:
                slot.act(actions[agent])
        reason = advance(episode, self._slots, self.settings.frame_skip)
        t = episode.sim.t
        agents = list(self.agents)
        observations, rewards = {}, {}
        for agent, slot in zip(self.possible_agents, self._slots, strict=True):
            slot.track_error(episode.last_outs[slot.vehicle.index])
            observations[agent] = slot.observe()
            rewards[agent] = float(slot.reward(t)[0])
        over = reason is not None
        terminated = {a: over and reason not in ENDS_BY_TIME for a in agents}
        truncated = {a: over and reason in ENDS_BY_TIME for a in agents}
        infos = self._infos(reason)
        if over:
            self.agents = []
        return observations, rewards, terminated, truncated, infos

    def _infos(self, reason: str | None) -> dict[str, dict[str, Any]]:
        assert self._episode is not None
        team = self._episode.parts.team
        series = team.series
        shared = {
            "coverage": series[-1][1] if series else None,
            "t90_s": time_to_coverage(series, 0.9),
            "sim_time_s": self._episode.sim.t,
            "reason": reason,
            "min_separation_m": team.min_separation_m,
        }
        return {
            a: {**slot.info(), **shared}
            for a, slot in zip(self.possible_agents, self._slots, strict=True)
        }

    def render(self):
        if self.render_mode != "rgb_array" or self._renderer is None or not self._slots:
            return None
        inputs = [s.planner.last_input for s in self._slots]
        if any(inp is None for inp in inputs):
            return None
        poses = [np.array([i.pose.x, i.pose.y, i.pose.yaw]) for i in inputs]
        return self._renderer.render(inputs[0].grid, poses, [s.goals for s in self._slots])

    def close(self) -> None:
        self._close_episode()

    def _close_episode(self) -> None:
        if self._episode is not None:
            self._episode.close()
        self._episode, self._slots = None, []
