"""Planners that fly what an agent decides: the environments' actions enter the mission here.

Both are planners in the sense of :class:`slam_uav.nav.base.Planner` (the mission's loop calls
:meth:`step` at the navigation rate and the safety layer filters what it returns), so an agent
flies through exactly the stack the built-in planners use. ``calls`` counts the navigation
periods seen, which is how an environment knows its frame skip has elapsed; ``last_input`` is
the estimate the last command was made from (the observation is built from it).

* :class:`VelocityPolicyPlanner` (``action_type="velocity"``): a body-frame command (vx, vy,
  yaw rate), each in [-1, 1] times the limits, turned into the map frame at the estimated
  heading.
* :class:`GoalPolicyPlanner` (``action_type="goal"``): the target planner (frontier candidates,
  A*, path following, the explored verdict) whose next destination is the candidate the
  agent chose instead of the nearest one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from slam_uav.config import Section, TargetConfig
from slam_uav.nav.base import NavInput, NavVisuals, transform_xy
from slam_uav.nav.target import TargetPlanner
from slam_uav.types import VelocityCommand


class VelocityPolicyConfig(Section):
    """Scales of the velocity action (each component of the action is in [-1, 1])."""

    max_speed_mps: float = Field(0.8, gt=0.0, le=3.0, description="|vx|, |vy| at action 1")
    max_yaw_rate_rps: float = Field(1.0, gt=0.0, le=5.0, description="yaw rate at action 1")


class VelocityPolicyPlanner:
    """Flies the agent's body-frame velocity action (hover until the first one)."""

    name = "gym_velocity"
    config_type = VelocityPolicyConfig

    def __init__(self, cfg: VelocityPolicyConfig, altitude_m: float) -> None:
        self.cfg, self.altitude_m = cfg, altitude_m
        self.stops, self.done, self.done_reason = 0, False, None
        self.calls = 0
        self.last_input: NavInput | None = None
        self._action = np.zeros(3)

    def set_action(self, action: np.ndarray) -> None:
        """``action`` = (vx, vy, yaw rate) in [-1, 1] (clipped), body frame."""
        self._action = np.clip(np.asarray(action, dtype=float).reshape(3), -1.0, 1.0)

    def step(self, inp: NavInput) -> VelocityCommand:
        self.calls += 1
        self.last_input = inp
        vx, vy = self._action[:2] * self.cfg.max_speed_mps
        c, s = math.cos(inp.pose.yaw), math.sin(inp.pose.yaw)
        rate = float(self._action[2]) * self.cfg.max_yaw_rate_rps
        return VelocityCommand(c * vx - s * vy, s * vx + c * vy, self.altitude_m, rate, "world")

    def reframe(self, old_in_new: np.ndarray) -> None:
        """Nothing remembered in the map frame (the action is body-frame)."""

    def visuals(self) -> NavVisuals:
        return NavVisuals()

    def stats(self) -> dict[str, Any]:
        return {"policy_steps": self.calls}


class GoalPolicyPlanner(TargetPlanner):
    """The target planner with the agent choosing its destinations (``nav.gym_goal``, the
    target planner's settings)."""

    name = "gym_goal"
    config_type = TargetConfig

    def __init__(self, cfg: TargetConfig, altitude_m: float) -> None:
        super().__init__(cfg, altitude_m)
        self.calls = 0
        self.last_input: NavInput | None = None
        self.requested: np.ndarray | None = None  # map frame xy, m

    def request(self, goal_xy: np.ndarray | None) -> None:
        """Fly to the candidate nearest ``goal_xy`` (map frame, m) from the next step on;
        None: the nearest candidate (the paper's rule)."""
        self.requested = None if goal_xy is None else np.asarray(goal_xy, dtype=float).copy()

    def step(self, inp: NavInput) -> VelocityCommand:
        self.calls += 1
        self.last_input = inp
        if self._changed_mind():
            self.goal = None  # select again, the agent's choice first
        return super().step(inp)

    def _changed_mind(self) -> bool:
        """The agent asked for a destination other than the one being flown to."""
        if self.requested is None or self.goal is None or self._approaching:
            return False
        return float(np.hypot(*(self.goal - self.requested))) > self.cfg.visit_radius_m

    def _order(self, cands: np.ndarray, here: np.ndarray, inp: NavInput) -> np.ndarray:
        if self.requested is None:
            return super()._order(cands, here, inp)
        return np.argsort(np.hypot(*(cands - self.requested).T), kind="stable")

    def goal_candidates(self, inp: NavInput, k: int) -> np.ndarray:
        """Up to ``k`` candidate destinations (M, 2), map frame, nearest first: the frontier
        points of FindOpenSpaces in the vehicle's flyable region, as :meth:`_select` sees them."""
        pg = self._planning_grid(inp)
        cands = self._candidates(pg)
        here = np.array([inp.pose.x, inp.pose.y])
        if len(cands):
            cands = cands[pg.reachable_from(here, cands)]
        order = np.argsort(np.hypot(*(cands - here).T), kind="stable")[:k]
        return cands[order].reshape(-1, 2)

    def reframe(self, old_in_new: np.ndarray) -> None:
        super().reframe(old_in_new)
        if self.requested is not None:
            self.requested = transform_xy(np.asarray(old_in_new, dtype=float), self.requested)[0]
