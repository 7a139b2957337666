"""One UAV as an agent: its action into the planner, its observation, reward and info.

The observation and the reward come from the estimate (:mod:`slam_uav.gym.observation`, the
estimated grid's free area); ``info`` also carries evaluation figures measured on the truth
(coverage of the reachable floor, distance flown, the position error), as the results of a
``slam-uav run`` do: they are for the experimenter, never part of the observation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slam_uav.eval.exploration import time_to_coverage
from slam_uav.eval.trajectory import path_length_m
from slam_uav.gym.config import ExploreEnvConfig
from slam_uav.gym.observation import ObservationBuilder
from slam_uav.gym.policy_planner import GoalPolicyPlanner, VelocityPolicyPlanner
from slam_uav.mission.evaluation import VehicleEvaluation
from slam_uav.mission.vehicle import Vehicle
from slam_uav.sim.simulator import StepOutput


class AgentSlot:
    """Vehicle ``vehicle`` driven by actions; call :meth:`act`, step the episode until
    :attr:`calls` grew by the frame skip, then :meth:`observe` and :meth:`reward`."""

    def __init__(
        self,
        cfg: ExploreEnvConfig,
        vehicle: Vehicle,
        evaluation: VehicleEvaluation,
        builder: ObservationBuilder,
    ) -> None:
        self.cfg, self.vehicle, self.evaluation, self.builder = cfg, vehicle, evaluation, builder
        planner = vehicle.planner
        assert isinstance(planner, VelocityPolicyPlanner | GoalPolicyPlanner)
        self.planner = planner
        self._goals = np.zeros((0, 2))  # the candidates the last observation offered
        self._free_m2 = self.known_free_m2()
        self._collisions = 0
        self._sq_err_sum, self._err_count = 0.0, 0
        self.last_t = 0.0

    @property
    def goals(self) -> np.ndarray:
        """The goal candidates of the last observation (M, 2), map frame (none: velocity)."""
        return self._goals

    @property
    def calls(self) -> int:
        """Navigation periods this vehicle's planner has flown so far."""
        return self.planner.calls

    def act(self, action: Any) -> None:
        """Hand the planner the agent's action (a velocity triple or a goal index)."""
        if isinstance(self.planner, VelocityPolicyPlanner):
            self.planner.set_action(np.asarray(action, dtype=float))
            return
        k = int(action)
        goals = self._goals
        self.planner.request(
            goals[k] if 0 <= k < len(goals) else (goals[0] if len(goals) else None)
        )

    def observe(self) -> dict[str, np.ndarray]:
        """The observation now (after the last navigation period)."""
        inp = self.planner.last_input
        assert inp is not None, "observe() before the first navigation period"
        est = self.vehicle.estimator
        assert est is not None
        velocity = est.flight_estimate().velocity_mps
        goals = None
        if isinstance(self.planner, GoalPolicyPlanner):
            self._goals = goals = self.planner.goal_candidates(inp, self.cfg.num_goals)
        return self.builder.build(inp, velocity, float(self.vehicle.gyro_rps[2]), goals)

    def known_free_m2(self) -> float:
        """Free area of the estimated grid, m²."""
        est = self.vehicle.estimator
        if est is None:
            return 0.0
        grid = est.grid
        return float(np.count_nonzero(grid.free_mask())) * grid.resolution_m**2

    def reward(self, t: float) -> tuple[float, bool]:
        """The reward since the last call and whether a new collision happened."""
        r = self.cfg.reward
        free = self.known_free_m2()
        gained, self._free_m2 = free - self._free_m2, free
        dt, self.last_t = t - self.last_t, t
        count = self.evaluation.collisions.count
        collided, self._collisions = count > self._collisions, count
        value = r.area_weight * gained - r.time_penalty * dt
        return value - (r.collision_penalty if collided else 0.0), collided

    def track_error(self, out: StepOutput | None) -> None:
        """Accumulate the position error of the estimate (once it is in the world frame)."""
        est = self.vehicle.estimator
        if out is None or est is None or not est.initialised:
            return
        err = est.current_pose()[:2] - out.truth.position_m[:2]
        self._sq_err_sum += float(err @ err)
        self._err_count += 1

    def info(self) -> dict[str, Any]:
        """Evaluation figures (truth-based): coverage, distance, ATE, T_90, collisions."""
        ev = self.evaluation
        latest = ev.latest
        series = ev.coverage.series
        ate = math.sqrt(self._sq_err_sum / self._err_count) if self._err_count else None
        return {
            "coverage": None if latest is None else latest[1],
            "distance_m": path_length_m(ev.trajectory.xyz) if len(ev.trajectory) > 1 else 0.0,
            "ate_m": ate,
            "t90_s": time_to_coverage(series, 0.9),
            "collisions": ev.collisions.count,
            "known_free_m2": self._free_m2,
            "map_frame": self.vehicle.estimator.map_frame if self.vehicle.estimator else None,
        }
