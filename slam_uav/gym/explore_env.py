"""``slam_uav/Explore-v0``: one UAV exploring a world on its live SLAM estimate.

The mission is the one ``slam-uav run`` flies (rotor forces in PyBullet, ray-tested sensors,
KISS-ICP + UWB in iSAM2, the safety layer), with the planner replaced by the agent's actions
(:mod:`slam_uav.gym.policy_planner`). One env step is ``frame_skip`` navigation periods of
1/20 s of simulated time.

* Observation: :mod:`slam_uav.gym.observation` (a heading-aligned crop of the estimated grid,
  the estimated pose and velocity, optionally the ranges and the goal candidates).
* Action: ``action_type="velocity"``: Box(-1, 1, (3,)) = body-frame vx, vy, yaw rate scaled by
  ``max_speed_mps`` / ``max_yaw_rate_rps``; ``action_type="goal"``: Discrete(K), the ``k``-th
  row of the observation's ``goals`` (an empty row: the nearest candidate), flown with A*.
* Reward: :class:`~slam_uav.gym.config.RewardConfig`.
* ``terminated``: coverage of the reachable floor ≥ ``coverage_complete`` (judged on the map
  as the run would write it), a collision, or the goal planner's own end (``explored`` /
  ``unreachable``); ``truncated``: ``max_time_s`` (or a failed take-off). ``info["reason"]``
  says which; ``info`` has coverage, distance, ATE, T_90 (truth-based evaluation).
* ``reset(seed=s)``: the same seed gives the same episode (world, start, noise draws).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from slam_uav.gym.agent import AgentSlot
from slam_uav.gym.config import env_config
from slam_uav.gym.render import TopDownRenderer
from slam_uav.gym.session import (
    COLLISION,
    ENDS_BY_TIME,
    advance,
    agent_action_space,
    episode_seeds,
    mission_config,
    observation_builder,
    planner_path,
)
from slam_uav.gym.worlds import EpisodeWorlds
from slam_uav.mission.mission import Episode, Mission


class ExploreEnv(gymnasium.Env):
    """Gymnasium environment of one exploring UAV (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **settings: Any) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.settings = env_config(**settings)
        self._worlds = EpisodeWorlds(self.settings)
        self._builder = observation_builder(self.settings)
        self.observation_space = self._builder.space()
        self.action_space = agent_action_space(self.settings)
        self._episode: Episode | None = None
        self._slot: AgentSlot | None = None
        self._renderer: TopDownRenderer | None = None
        self._over = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._close_episode()
        spec = self._worlds.next(self.np_random)
        start = self._worlds.start_of(spec, self.np_random)
        cfg = mission_config(self.settings, episode_seeds(self.np_random))
        self._episode = Mission(spec, planner_path(self.settings), start, cfg).open_episode()
        episode = self._episode
        self._slot = AgentSlot(self.settings, episode.vehicle, episode.evaluation, self._builder)
        self._renderer = TopDownRenderer(spec.bounds_xy()) if self.render_mode else None
        reason = advance(episode, [self._slot], 1)  # take off: up to the first nav period
        self._over = reason is not None
        self._slot.reward(episode.sim.t)  # the reward counts from here
        info = self._info(reason)
        return self._slot.observe(), info

    def step(self, action):
        if self._over or self._episode is None or self._slot is None:
            raise gymnasium.error.ResetNeeded("call reset() before step() (the episode is over)")
        slot, episode = self._slot, self._episode
        slot.act(action)
        reason = advance(episode, [slot], self.settings.frame_skip)
        slot.track_error(episode.last_out)
        reward, _ = slot.reward(episode.sim.t)
        self._over = reason is not None
        terminated = reason is not None and reason not in ENDS_BY_TIME
        truncated = reason in ENDS_BY_TIME
        return slot.observe(), float(reward), terminated, truncated, self._info(reason)

    def _info(self, reason: str | None) -> dict[str, Any]:
        assert self._slot is not None and self._episode is not None
        info = self._slot.info()
        info.update(sim_time_s=self._episode.sim.t, reason=reason)
        info["collided"] = reason == COLLISION
        return info

    def render(self):
        if self.render_mode != "rgb_array" or self._slot is None or self._renderer is None:
            return None
        inp = self._slot.planner.last_input
        if inp is None:
            return None
        pose = np.array([inp.pose.x, inp.pose.y, inp.pose.yaw])
        return self._renderer.render(inp.grid, [pose], [self._slot.goals])

    def close(self) -> None:
        self._close_episode()
        super().close()

    def _close_episode(self) -> None:
        if self._episode is not None:
            self._episode.close()
        self._episode, self._slot = None, None
